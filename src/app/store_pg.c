/*
 * store_pg.c — PostgreSQL store of jobs and results (cache.h), shared by any number of
 * daemons on any machines (docs/storage.md). Behind av_store_pg (store.h).
 *
 * Work is claimed, not handed out: a worker takes the oldest queued job with SELECT ... FOR
 * UPDATE SKIP LOCKED and holds a lease on it (owner = the daemon's identity, expiry on the
 * database server's clock, so that the machines' clocks need not agree) which it renews
 * while it solves, storing the progress in the row. A job whose lease expired is claimable
 * again; a renewal that finds the job no longer running under its owner (cancelled from any
 * daemon, or taken over) tells the solve to stop. At most one job per key runs at a time (a
 * partial unique index), and a job whose key got a reusable result while it waited is ended
 * from it when claimed, so the cluster solves one design once. Queuing a job NOTIFYs
 * channel avanet_jobs; idle daemons LISTEN, and poll as the fallback.
 *
 * Schema migrations are versioned in table schema_version, applied in one transaction under
 * an advisory lock so that daemons starting together on an empty database do not race.
 */
#define _DEFAULT_SOURCE /* select's fd_set macros */
#include <errno.h>
#include <libpq-fe.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <signal.h>
#include <sys/select.h>
#include <unistd.h>

#include "cache.h"
#include "store.h"

#define PG_SCHEMA 1
#define PG_MIGRATE_LOCK "4242018" /* pg_advisory_xact_lock key of the migrations */
#define NOW "extract(epoch from clock_timestamp())"

static const char *const migrations[PG_SCHEMA] = {
    /* 0 -> 1: SQLite's schema 2, with the claim's columns. */
    "CREATE TABLE results("
    " key TEXT PRIMARY KEY,"
    " result TEXT NOT NULL,"
    " solve_s DOUBLE PRECISION NOT NULL,"
    " created_s DOUBLE PRECISION NOT NULL,"
    " state TEXT NOT NULL DEFAULT 'done' CHECK (state IN ('done','failed')),"
    " message TEXT NOT NULL DEFAULT '',"
    " reuse BOOLEAN NOT NULL DEFAULT true);"
    "CREATE TABLE designs("
    " key TEXT PRIMARY KEY,"
    " design TEXT NOT NULL);"
    "CREATE TABLE jobs("
    " id BIGSERIAL PRIMARY KEY,"
    " key TEXT NOT NULL,"
    " name TEXT NOT NULL DEFAULT '',"
    " state TEXT NOT NULL"
    "  CHECK (state IN ('queued','running','done','failed','cancelled')),"
    " progress DOUBLE PRECISION NOT NULL DEFAULT 0,"
    " eta_s DOUBLE PRECISION NOT NULL DEFAULT -1,"
    " message TEXT NOT NULL DEFAULT '',"
    " cached BOOLEAN NOT NULL DEFAULT false,"
    " result_key TEXT REFERENCES results(key),"
    " owner TEXT,"
    " lease_expires_s DOUBLE PRECISION,"
    " created_s DOUBLE PRECISION NOT NULL,"
    " updated_s DOUBLE PRECISION NOT NULL);"
    "CREATE INDEX jobs_state ON jobs(state, id);"
    "CREATE INDEX jobs_key ON jobs(key);"
    "CREATE INDEX jobs_result ON jobs(result_key);"
    "CREATE INDEX jobs_updated ON jobs(updated_s);"
    "CREATE UNIQUE INDEX jobs_one_running ON jobs(key) WHERE state = 'running';",
};

#define JOB_COLUMNS                                                                                \
    "id, state, progress, cached::int, key, name, message, created_s, updated_s,"                  \
    " (result_key IS NOT NULL)::int, eta_s"

typedef struct pg_cache {
    av_cache base;
    PGconn *conn;
    int listening;
} pg_cache;

static PGconn *conn_of(av_cache *c) {
    return ((pg_cache *)c)->conn;
}

static void quiet(void *arg, const char *message) {
    (void)arg;
    (void)message; /* "relation already exists, skipping" and the like */
}

/* Log a failed statement; returns -1. */
static int fail(av_cache *c, const char *what, const PGresult *res) {
    const char *m = res ? PQresultErrorMessage(res) : PQerrorMessage(conn_of(c));
    fprintf(stderr, "avanet serve: postgresql: %s: %s", what, m && *m ? m : "failed\n");
    return -1;
}

/* Run sql with n text parameters (NULL entries are SQL NULL). A connection found lost (a
 * server restart, a network cut) is opened again, and a statement it failed is run once more
 * when it was outside a transaction (the server never saw it, or rolled it back). */
static PGresult *run(av_cache *c, const char *sql, int n, const char *const *params) {
    PGconn *conn = conn_of(c);
    int idle = PQtransactionStatus(conn) == PQTRANS_IDLE;
    PGresult *res = PQexecParams(conn, sql, n, NULL, params, NULL, NULL, 0);
    if (PQstatus(conn) != CONNECTION_BAD) return res;
    PQreset(conn);
    ((pg_cache *)c)->listening = 0;
    if (!idle || PQstatus(conn) != CONNECTION_OK) return res;
    PQclear(res);
    return PQexecParams(conn, sql, n, NULL, params, NULL, NULL, 0);
}

/* A statement that returns no rows: the rows it changed, or -1 (logged). */
static int command(av_cache *c, const char *what, const char *sql, int n,
                   const char *const *params) {
    PGresult *res = run(c, sql, n, params);
    int rc = PQresultStatus(res) == PGRES_COMMAND_OK ? atoi(PQcmdTuples(res)) : fail(c, what, res);
    PQclear(res);
    return rc;
}

static int simple(av_cache *c, const char *sql) {
    return command(c, sql, sql, 0, NULL) < 0 ? -1 : 0;
}

/* A query: the result when it succeeded (the caller clears it), else NULL (logged). */
static PGresult *query(av_cache *c, const char *what, const char *sql, int n,
                       const char *const *params) {
    PGresult *res = run(c, sql, n, params);
    if (PQresultStatus(res) == PGRES_TUPLES_OK) return res;
    fail(c, what, res);
    PQclear(res);
    return NULL;
}

static void pg_close(av_cache *c) {
    if (!c) return;
    PQfinish(conn_of(c));
    free(c);
}

static int migrate(av_cache *c, char *err, int errlen) {
    PGresult *res = PQexec(conn_of(c), "BEGIN; SELECT pg_advisory_xact_lock(" PG_MIGRATE_LOCK ");"
                                       " CREATE TABLE IF NOT EXISTS schema_version("
                                       " version INTEGER NOT NULL);"
                                       " SELECT coalesce(max(version), 0) FROM schema_version");
    int v = PQresultStatus(res) == PGRES_TUPLES_OK ? atoi(PQgetvalue(res, 0, 0)) : -1;
    PQclear(res);
    if (v > PG_SCHEMA)
        snprintf(err, (size_t)errlen, "database schema %d is newer than this build's (%d)", v,
                 PG_SCHEMA);
    for (; v >= 0 && v < PG_SCHEMA; v++) {
        char set[96];
        snprintf(set, sizeof set,
                 "WITH old AS (DELETE FROM schema_version) INSERT INTO schema_version VALUES (%d)",
                 v + 1);
        res = PQexec(conn_of(c), migrations[v]);
        int ok = PQresultStatus(res) == PGRES_COMMAND_OK;
        PQclear(res);
        if (!ok || simple(c, set) != 0) v = -2;
    }
    if (v == PG_SCHEMA && simple(c, "COMMIT") == 0) return 0;
    if (!err[0]) snprintf(err, (size_t)errlen, "migration: %s", PQerrorMessage(conn_of(c)));
    PQclear(PQexec(conn_of(c), "ROLLBACK"));
    return -1;
}

static av_cache *pg_open(const char *url, char *err, int errlen) {
    pg_cache *p = calloc(1, sizeof *p);
    if (!p) {
        snprintf(err, (size_t)errlen, "out of memory");
        return NULL;
    }
    p->base.ops = &av_store_pg;
    p->conn = PQconnectdb(url);
    if (PQstatus(p->conn) != CONNECTION_OK) {
        snprintf(err, (size_t)errlen, "postgresql: %s", PQerrorMessage(p->conn));
        pg_close(&p->base);
        return NULL;
    }
    PQsetNoticeProcessor(p->conn, quiet, NULL);
    if (migrate(&p->base, err, errlen) != 0) {
        pg_close(&p->base);
        return NULL;
    }
    return &p->base;
}

/* Nothing to do: the server owns its write-ahead log. */
static int pg_checkpoint(av_cache *c) {
    (void)c;
    return 0;
}

/* The first column of the only row of a query into *out (caller frees): 1, 0 none, -1. */
static int one_text(av_cache *c, const char *what, const char *sql, int n,
                    const char *const *params, char **out) {
    PGresult *res = query(c, what, sql, n, params);
    *out = NULL;
    if (!res) return -1;
    int found = PQntuples(res) > 0;
    if (found && !(*out = strdup(PQgetvalue(res, 0, 0)))) found = -1;
    PQclear(res);
    return found;
}

static int pg_result_get(av_cache *c, const char *key, char **json) {
    return one_text(c, "result get", "SELECT result FROM results WHERE key = $1", 1, &key, json);
}

static int pg_result_state(av_cache *c, const char *key, av_job_state *state, char **message) {
    PGresult *res = query(c, "result state",
                          "SELECT state, message FROM results WHERE key = $1 AND reuse", 1, &key);
    *message = NULL;
    if (!res) return -1;
    int found = PQntuples(res) > 0;
    if (found) {
        *state = av_job_state_parse(PQgetvalue(res, 0, 0));
        if (!(*message = strdup(PQgetvalue(res, 0, 1)))) found = -1;
    }
    PQclear(res);
    return found;
}

/* Wake the idle workers of every daemon (LISTEN avanet_jobs); a lost one is polled for. */
static void notify(av_cache *c) {
    simple(c, "NOTIFY avanet_jobs");
}

static int pg_job_insert(av_cache *c, const av_job_new *job, int64_t *id) {
    int finished = job->state == AV_JOB_DONE || job->state == AV_JOB_FAILED;
    const char *p[7] = {job->key,
                        job->name ? job->name : "",
                        av_job_state_name(job->state),
                        finished ? "1" : "0",
                        job->cached ? "true" : "false",
                        finished ? job->key : NULL,
                        job->message ? job->message : ""};
    const char *d[2] = {job->key, job->design};
    if (job->design &&
        command(c, "design put",
                "INSERT INTO designs(key, design) VALUES ($1, $2) ON CONFLICT (key) DO NOTHING", 2,
                d) < 0)
        return -1;
    PGresult *res = query(c, "job insert",
                          "INSERT INTO jobs(key, name, state, progress, cached, result_key,"
                          " message, created_s, updated_s) VALUES ($1, $2, $3, $4, $5, $6, $7, " NOW
                          ", " NOW ") RETURNING id",
                          7, p);
    if (!res) return -1;
    *id = strtoll(PQgetvalue(res, 0, 0), NULL, 10);
    PQclear(res);
    if (job->state == AV_JOB_QUEUED) notify(c);
    return 0;
}

static int pg_job_delete(av_cache *c, int64_t id) {
    char ids[24];
    snprintf(ids, sizeof ids, "%lld", (long long)id);
    const char *p[1] = {ids};
    return command(c, "job delete", "DELETE FROM jobs WHERE id = $1", 1, p) < 0 ? -1 : 0;
}

static double num(const PGresult *res, int row, int col) {
    return strtod(PQgetvalue(res, row, col), NULL);
}

static void read_row(const PGresult *res, int i, av_job_row *r) {
    memset(r, 0, sizeof *r);
    r->id = strtoll(PQgetvalue(res, i, 0), NULL, 10);
    r->state = av_job_state_parse(PQgetvalue(res, i, 1));
    r->progress = num(res, i, 2);
    r->eta_s = r->state == AV_JOB_DONE ? 0.0 : r->state == AV_JOB_RUNNING ? num(res, i, 10) : -1.0;
    r->cached = atoi(PQgetvalue(res, i, 3));
    snprintf(r->key, sizeof r->key, "%s", PQgetvalue(res, i, 4));
    r->name = strdup(PQgetvalue(res, i, 5));
    r->message = strdup(PQgetvalue(res, i, 6));
    r->created_s = num(res, i, 7);
    r->updated_s = num(res, i, 8);
    r->has_result = atoi(PQgetvalue(res, i, 9));
}

static int pg_job_get(av_cache *c, int64_t id, av_job_row *row) {
    char ids[24];
    snprintf(ids, sizeof ids, "%lld", (long long)id);
    const char *p[1] = {ids};
    PGresult *res = query(c, "job get", "SELECT " JOB_COLUMNS " FROM jobs WHERE id = $1", 1, p);
    if (!res) return -1;
    int out = PQntuples(res) > 0;
    if (out) {
        read_row(res, 0, row);
        if (!row->name || !row->message) {
            av_job_row_free(row);
            out = -1;
        }
    }
    PQclear(res);
    return out;
}

static int pg_job_design(av_cache *c, int64_t id, char **design) {
    char ids[24];
    snprintf(ids, sizeof ids, "%lld", (long long)id);
    const char *p[1] = {ids};
    return one_text(c, "job design",
                    "SELECT d.design FROM jobs j JOIN designs d ON d.key = j.key WHERE j.id = $1",
                    1, p, design);
}

/* A job that leaves "running" leaves its lease too. */
static int pg_job_move(av_cache *c, int64_t id, av_job_state from, av_job_state to, double progress,
                       const char *message) {
    char ids[24], prog[32];
    snprintf(ids, sizeof ids, "%lld", (long long)id);
    snprintf(prog, sizeof prog, "%.17g", progress);
    const char *p[5] = {ids, av_job_state_name(from), av_job_state_name(to), prog,
                        message ? message : ""};
    int changed = command(c, "job move",
                          "UPDATE jobs SET state = $3, progress = $4, message = $5,"
                          " updated_s = " NOW ", owner = CASE WHEN $3 = 'running' THEN owner END,"
                          " lease_expires_s = CASE WHEN $3 = 'running' THEN lease_expires_s END"
                          " WHERE id = $1 AND state = $2",
                          5, p);
    if (changed > 0 && to == AV_JOB_QUEUED) notify(c);
    return changed < 0 ? -1 : changed > 0;
}

static int pg_job_finish(av_cache *c, int64_t id, const av_result_new *r) {
    char ids[24], solve[32];
    snprintf(ids, sizeof ids, "%lld", (long long)id);
    snprintf(solve, sizeof solve, "%.17g", r->solve_s);
    const char *st = av_job_state_name(r->state == AV_JOB_DONE ? AV_JOB_DONE : AV_JOB_FAILED);
    const char *msg = r->message ? r->message : "";
    const char *pr[6] = {r->key, r->result, solve, st, msg, r->reuse ? "true" : "false"};
    const char *pj[4] = {ids, r->key, st, msg};
    int ok = simple(c, "BEGIN") == 0 &&
             command(c, "result put",
                     "INSERT INTO results(key, result, solve_s, created_s, state, message, reuse)"
                     " VALUES ($1, $2, $3, " NOW ", $4, $5, $6) ON CONFLICT (key) DO UPDATE SET"
                     " result = excluded.result, solve_s = excluded.solve_s,"
                     " created_s = excluded.created_s, state = excluded.state,"
                     " message = excluded.message, reuse = excluded.reuse",
                     6, pr) >= 0 &&
             command(c, "job done",
                     "UPDATE jobs SET state = $3, progress = 1, message = $4, result_key = $2,"
                     " updated_s = " NOW ", owner = NULL, lease_expires_s = NULL"
                     " WHERE id = $1 AND state = 'running'",
                     4, pj) >= 0 &&
             simple(c, "COMMIT") == 0;
    if (!ok) {
        PQclear(PQexec(conn_of(c), "ROLLBACK"));
        return -1;
    }
    notify(c); /* jobs of the same key waited for this one */
    return 0;
}

static int pg_prune(av_cache *c, int keep_jobs, double max_age_s, int64_t *removed) {
    char keep[24], age[32];
    snprintf(keep, sizeof keep, "%d", keep_jobs);
    snprintf(age, sizeof age, "%.17g", max_age_s);
    const char *p[2] = {keep, age};
    *removed = 0;
    if (simple(c, "BEGIN") != 0) return -1;
    int jobs = command(c, "prune jobs",
                       "DELETE FROM jobs WHERE state IN ('done','failed','cancelled') AND"
                       " (id <= (SELECT id FROM jobs ORDER BY id DESC LIMIT 1 OFFSET $1)"
                       " OR updated_s < " NOW " - $2)",
                       2, p);
    int ok = jobs >= 0 &&
             simple(c, "DELETE FROM designs d WHERE NOT EXISTS"
                       " (SELECT 1 FROM jobs j WHERE j.key = d.key)") == 0 &&
             command(c, "prune results",
                     "DELETE FROM results r WHERE created_s < " NOW " - $1 AND NOT EXISTS"
                     " (SELECT 1 FROM jobs j WHERE j.result_key = r.key)",
                     1, p + 1) >= 0 &&
             simple(c, "COMMIT") == 0;
    if (!ok) {
        PQclear(PQexec(conn_of(c), "ROLLBACK"));
        return -1;
    }
    *removed = jobs;
    return 0;
}

static int pg_size(av_cache *c, int64_t *bytes) {
    PGresult *res = query(c, "size", "SELECT pg_database_size(current_database())", 0, NULL);
    if (!res) return -1;
    *bytes = strtoll(PQgetvalue(res, 0, 0), NULL, 10);
    PQclear(res);
    return 0;
}

static int pg_jobs_recent(av_cache *c, int limit, void (*fn)(void *ctx, const av_job_row *row),
                          void *ctx) {
    char lim[24];
    snprintf(lim, sizeof lim, "%d", limit);
    const char *p[1] = {lim};
    PGresult *res =
        query(c, "jobs recent", "SELECT " JOB_COLUMNS " FROM jobs ORDER BY id DESC LIMIT $1", 1, p);
    if (!res) return -1;
    for (int i = 0; i < PQntuples(res); i++) {
        av_job_row r;
        read_row(res, i, &r);
        if (r.name && r.message) fn(ctx, &r);
        av_job_row_free(&r);
    }
    PQclear(res);
    return 0;
}

/* Whether owner ("HOST:PID:START") is a daemon of this host that no longer runs: its pid is
 * gone, or is ours (so the old process is). Other hosts' daemons are left to their leases. */
static int dead_here(const char *owner, const char *me) {
    const char *colon = strchr(me, ':');
    size_t host = colon ? (size_t)(colon - me) : 0;
    if (!colon || strncmp(owner, me, host + 1) != 0 || strcmp(owner, me) == 0) return 0;
    long pid = strtol(owner + host + 1, NULL, 10);
    if (pid <= 0) return 0;
    return pid == (long)getpid() || (kill((pid_t)pid, 0) != 0 && errno == ESRCH);
}

/* At start: the running jobs of a daemon of this host that died (kill -9, a crash) are
 * queued again at once rather than after their leases; those of other hosts' daemons wait
 * for their leases, those of a daemon that stopped in order it queued itself. The shared
 * queue is the database's, so fn is not called. */
static int pg_requeue(av_cache *c, void (*fn)(void *ctx, int64_t id), void *ctx) {
    (void)fn;
    (void)ctx;
    PGresult *res = query(c, "owners",
                          "SELECT DISTINCT owner FROM jobs WHERE state = 'running'"
                          " AND owner IS NOT NULL",
                          0, NULL);
    if (!res) return -1;
    int rc = 0;
    for (int i = 0; i < PQntuples(res) && rc == 0; i++) {
        const char *owner = PQgetvalue(res, i, 0);
        if (!dead_here(owner, av_cache_daemon())) continue;
        const char *p[1] = {owner};
        int n = command(c, "requeue",
                        "UPDATE jobs SET state = 'queued', progress = 0, owner = NULL,"
                        " lease_expires_s = NULL, updated_s = " NOW
                        " WHERE state = 'running' AND owner = $1",
                        1, p);
        if (n > 0)
            fprintf(stderr, "avanet serve: %d job(s) queued from an earlier run (daemon %s)\n", n,
                    owner);
        rc = n < 0 ? -1 : 0;
    }
    PQclear(res);
    if (rc == 0) notify(c);
    return rc;
}

static int pg_counts(av_cache *c, int64_t counts[AV_JOB_NSTATES]) {
    for (int i = 0; i < AV_JOB_NSTATES; i++)
        counts[i] = 0;
    PGresult *res = query(c, "counts", "SELECT state, count(*) FROM jobs GROUP BY state", 0, NULL);
    if (!res) return -1;
    for (int i = 0; i < PQntuples(res); i++)
        counts[av_job_state_parse(PQgetvalue(res, i, 0))] +=
            strtoll(PQgetvalue(res, i, 1), NULL, 10);
    PQclear(res);
    return 0;
}

/* One claiming transaction: 1 claimed, 2 a job ended from the cache (claim again), 0 none or
 * lost a race on the key (unique index), -1 error. */
static int claim_once(av_cache *c, const char *owner, const char *lease, int64_t *id) {
    if (simple(c, "BEGIN") != 0) return -1;
    PGresult *res = query(c, "claim",
                          "SELECT id FROM jobs j WHERE (state = 'queued' OR (state = 'running' AND"
                          " lease_expires_s < " NOW ")) AND NOT EXISTS (SELECT 1 FROM jobs o WHERE"
                          " o.key = j.key AND o.state = 'running' AND o.id <> j.id)"
                          " ORDER BY id LIMIT 1 FOR UPDATE SKIP LOCKED",
                          0, NULL);
    int rc = res ? PQntuples(res) > 0 : -1;
    char ids[24] = "";
    if (rc == 1) snprintf(ids, sizeof ids, "%s", PQgetvalue(res, 0, 0));
    PQclear(res);
    const char *p[3] = {ids, owner, lease};
    if (rc == 1) {
        int cached = command(c, "claim from cache",
                             "UPDATE jobs j SET state = r.state, progress = 1, message = r.message,"
                             " cached = true, result_key = r.key, updated_s = " NOW ","
                             " owner = NULL, lease_expires_s = NULL FROM results r"
                             " WHERE j.id = $1 AND r.key = j.key AND r.reuse",
                             1, p);
        rc = cached < 0 ? -1 : cached > 0 ? 2 : 1;
    }
    if (rc == 1) {
        res = run(c,
                  "UPDATE jobs SET state = 'running', owner = $2, lease_expires_s = " NOW " + $3,"
                  " progress = 0, eta_s = -1, updated_s = " NOW " WHERE id = $1",
                  3, p);
        const char *sqlstate = PQresultErrorField(res, PG_DIAG_SQLSTATE);
        if (PQresultStatus(res) != PGRES_COMMAND_OK)
            rc = sqlstate && strcmp(sqlstate, "23505") == 0 ? 0 : fail(c, "claim", res);
        PQclear(res);
    }
    if (rc < 1 || simple(c, "COMMIT") != 0) {
        PQclear(PQexec(conn_of(c), "ROLLBACK"));
        return rc < 0 ? -1 : 0;
    }
    *id = strtoll(ids, NULL, 10);
    return rc;
}

static int pg_claim(av_cache *c, const char *owner, double lease_s, int64_t *id) {
    char lease[32];
    snprintf(lease, sizeof lease, "%.17g", lease_s);
    int rc;
    while ((rc = claim_once(c, owner, lease, id)) == 2)
        ;
    return rc;
}

static int pg_renew(av_cache *c, int64_t id, const char *owner, double lease_s, double progress,
                    double eta_s) {
    char ids[24], lease[32], prog[32], eta[32];
    snprintf(ids, sizeof ids, "%lld", (long long)id);
    snprintf(lease, sizeof lease, "%.17g", lease_s);
    snprintf(prog, sizeof prog, "%.17g", progress);
    snprintf(eta, sizeof eta, "%.17g", eta_s);
    const char *p[5] = {ids, owner, lease, prog, eta};
    int changed = command(c, "renew",
                          "UPDATE jobs SET lease_expires_s = " NOW " + $3, progress = $4,"
                          " eta_s = $5, updated_s = " NOW
                          " WHERE id = $1 AND state = 'running' AND owner = $2",
                          5, p);
    return changed < 0 ? -1 : changed > 0;
}

/* Drain the notifications received; returns how many. */
static int drain(PGconn *conn) {
    int n = 0;
    PGnotify *note;
    PQconsumeInput(conn);
    while ((note = PQnotifies(conn))) {
        PQfreemem(note);
        n++;
    }
    return n;
}

static int pg_wait(av_cache *c, double timeout_s) {
    pg_cache *p = (pg_cache *)c;
    if (!p->listening && simple(c, "LISTEN avanet_jobs") != 0) return -1;
    p->listening = 1;
    if (drain(p->conn) > 0) return 1;
    int fd = PQsocket(p->conn);
    if (fd < 0 || PQstatus(p->conn) != CONNECTION_OK) return -1;
    fd_set in;
    FD_ZERO(&in);
    FD_SET(fd, &in);
    struct timeval tv = {(long)timeout_s, (long)((timeout_s - (long)timeout_s) * 1e6)};
    int ready = select(fd + 1, &in, NULL, NULL, &tv);
    if (ready < 0) return errno == EINTR ? 0 : -1;
    if (ready == 0) return 0;
    if (!PQconsumeInput(p->conn)) return -1;
    return drain(p->conn) > 0;
}

const av_store_ops av_store_pg = {
    .name = "postgresql",
    .shared = 1,
    .open = pg_open,
    .close = pg_close,
    .checkpoint = pg_checkpoint,
    .result_get = pg_result_get,
    .result_state = pg_result_state,
    .job_insert = pg_job_insert,
    .job_delete = pg_job_delete,
    .job_get = pg_job_get,
    .job_design = pg_job_design,
    .job_move = pg_job_move,
    .job_finish = pg_job_finish,
    .prune = pg_prune,
    .size = pg_size,
    .jobs_recent = pg_jobs_recent,
    .requeue = pg_requeue,
    .counts = pg_counts,
    .claim = pg_claim,
    .renew = pg_renew,
    .wait = pg_wait,
};
