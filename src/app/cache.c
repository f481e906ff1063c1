/*
 * cache.c — SQLite store of jobs and results (see cache.h), one daemon per file (the
 * daemon holds an exclusive lock on it, dblock.h). Behind av_store_sqlite (store.h).
 *
 * Schema changes are migrations: migrations[i] takes user_version i to i + 1, all pending
 * ones run inside one BEGIN IMMEDIATE transaction so that two processes opening a fresh
 * file cannot both create the tables.
 *
 * Schema 2 keeps each design once, by key, in its own table (a job row names its key), so
 * that resubmitting one design, however padded, adds a row of a few hundred bytes; the
 * design text is the parsed body written without white space. Results carry the state they
 * end a job in (done or failed) and that job's message.
 */
#include "cache.h"
#include "store.h"

#include <pthread.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "sweep_store.h"

static const char *const state_names[AV_JOB_NSTATES] = {"queued", "running", "done", "failed",
                                                        "cancelled"};

const char *av_job_state_name(av_job_state s) {
    return (unsigned)s < AV_JOB_NSTATES ? state_names[s] : "failed";
}

av_job_state av_job_state_parse(const char *s) {
    for (int i = 0; i < AV_JOB_NSTATES; i++)
        if (s && strcmp(s, state_names[i]) == 0) return (av_job_state)i;
    return AV_JOB_FAILED;
}

static const char *const migrations[AV_CACHE_SCHEMA] = {
    /* 0 -> 1 */
    "CREATE TABLE results("
    " key TEXT PRIMARY KEY,"
    " result TEXT NOT NULL,"
    " solve_s REAL NOT NULL,"
    " created_s REAL NOT NULL);"
    "CREATE TABLE jobs("
    " id INTEGER PRIMARY KEY AUTOINCREMENT,"
    " key TEXT NOT NULL,"
    " name TEXT NOT NULL DEFAULT '',"
    " design TEXT NOT NULL,"
    " state TEXT NOT NULL"
    "  CHECK (state IN ('queued','running','done','failed','cancelled')),"
    " progress REAL NOT NULL DEFAULT 0,"
    " message TEXT NOT NULL DEFAULT '',"
    " cached INTEGER NOT NULL DEFAULT 0,"
    " result_key TEXT REFERENCES results(key),"
    " created_s REAL NOT NULL,"
    " updated_s REAL NOT NULL);"
    "CREATE INDEX jobs_state ON jobs(state, id);"
    "CREATE INDEX jobs_key ON jobs(key);",
    /* 1 -> 2 */
    "CREATE TABLE designs("
    " key TEXT PRIMARY KEY,"
    " design TEXT NOT NULL);"
    "INSERT OR IGNORE INTO designs(key, design) SELECT key, design FROM jobs ORDER BY id;"
    "ALTER TABLE jobs DROP COLUMN design;"
    "ALTER TABLE results ADD COLUMN state TEXT NOT NULL DEFAULT 'done'"
    "  CHECK (state IN ('done','failed'));"
    "ALTER TABLE results ADD COLUMN message TEXT NOT NULL DEFAULT '';"
    "ALTER TABLE results ADD COLUMN reuse INTEGER NOT NULL DEFAULT 1;"
    "CREATE INDEX jobs_result ON jobs(result_key);"
    "CREATE INDEX jobs_updated ON jobs(updated_s);",
};

enum {
    ST_BEGIN,
    ST_COMMIT,
    ST_ROLLBACK,
    ST_RESULT_GET,
    ST_RESULT_STATE,
    ST_RESULT_PUT,
    ST_DESIGN_PUT,
    ST_JOB_INSERT,
    ST_JOB_DELETE,
    ST_JOB_GET,
    ST_JOB_DESIGN,
    ST_JOB_MOVE,
    ST_JOB_DONE,
    ST_JOBS_RECENT,
    ST_REQUEUE,
    ST_QUEUED,
    ST_COUNTS,
    ST_PRUNE_JOBS,
    ST_PRUNE_DESIGNS,
    ST_PRUNE_RESULTS,
    ST_SIZE,
    ST_COUNT
};

static const char *const statements[ST_COUNT] = {
    [ST_BEGIN] = "BEGIN IMMEDIATE",
    [ST_COMMIT] = "COMMIT",
    [ST_ROLLBACK] = "ROLLBACK",
    [ST_RESULT_GET] = "SELECT result FROM results WHERE key = ?1",
    [ST_RESULT_STATE] = "SELECT state, message FROM results WHERE key = ?1 AND reuse",
    [ST_RESULT_PUT] = "INSERT INTO results(key, result, solve_s, created_s, state, message, reuse)"
                      " VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)"
                      " ON CONFLICT(key) DO UPDATE SET result = excluded.result,"
                      " solve_s = excluded.solve_s, created_s = excluded.created_s,"
                      " state = excluded.state, message = excluded.message,"
                      " reuse = excluded.reuse",
    [ST_DESIGN_PUT] =
        "INSERT INTO designs(key, design) VALUES (?1, ?2) ON CONFLICT(key) DO NOTHING",
    [ST_JOB_INSERT] = "INSERT INTO jobs(key, name, state, progress, cached, result_key, message,"
                      " created_s, updated_s) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?8)",
    [ST_JOB_DELETE] = "DELETE FROM jobs WHERE id = ?1",
    [ST_JOB_GET] = "SELECT id, state, progress, cached, key, name, message, created_s, updated_s,"
                   " result_key IS NOT NULL FROM jobs WHERE id = ?1",
    [ST_JOB_DESIGN] = "SELECT d.design FROM jobs j JOIN designs d ON d.key = j.key WHERE j.id = ?1",
    [ST_JOB_MOVE] = "UPDATE jobs SET state = ?3, progress = ?4, message = ?5, updated_s = ?6"
                    " WHERE id = ?1 AND state = ?2",
    [ST_JOB_DONE] = "UPDATE jobs SET state = ?4, progress = 1, message = ?5,"
                    " result_key = ?2, updated_s = ?3 WHERE id = ?1",
    [ST_JOBS_RECENT] = "SELECT id, state, progress, cached, key, name, message, created_s,"
                       " updated_s, result_key IS NOT NULL FROM jobs ORDER BY id DESC LIMIT ?1",
    [ST_REQUEUE] = "UPDATE jobs SET state = 'queued', progress = 0, updated_s = ?1"
                   " WHERE state = 'running'",
    [ST_QUEUED] = "SELECT id FROM jobs WHERE state = 'queued' ORDER BY id",
    [ST_COUNTS] = "SELECT state, count(*) FROM jobs GROUP BY state",
    /* Finished jobs beyond the newest ?1 jobs, or last changed before ?2. */
    [ST_PRUNE_JOBS] = "DELETE FROM jobs WHERE state IN ('done','failed','cancelled') AND"
                      " (id <= (SELECT id FROM jobs ORDER BY id DESC LIMIT 1 OFFSET ?1)"
                      " OR updated_s < ?2)",
    /* A design is kept while a job names it. */
    [ST_PRUNE_DESIGNS] = "DELETE FROM designs WHERE key NOT IN (SELECT key FROM jobs)",
    /* A result is kept while a job points to it, and as the cache until it is ?1 old. */
    [ST_PRUNE_RESULTS] = "DELETE FROM results WHERE created_s < ?1 AND key NOT IN"
                         " (SELECT result_key FROM jobs WHERE result_key IS NOT NULL)",
    [ST_SIZE] = "SELECT (SELECT page_count FROM pragma_page_count())"
                " - (SELECT freelist_count FROM pragma_freelist_count),"
                " (SELECT page_size FROM pragma_page_size())",
};

typedef struct sq_cache {
    av_cache base;
    sqlite3 *db;
    sqlite3_stmt *st[ST_COUNT];
} sq_cache;

static sq_cache *sq(av_cache *c) {
    return (sq_cache *)c;
}

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int fail(av_cache *c, const char *what) {
    fprintf(stderr, "avanet serve: sqlite: %s: %s\n", what, sqlite3_errmsg(sq(c)->db));
    return -1;
}

/* Reset a statement after use so it holds no read lock between calls. */
static sqlite3_stmt *stmt(av_cache *c, int i) {
    sqlite3_stmt *s = sq(c)->st[i];
    sqlite3_reset(s);
    sqlite3_clear_bindings(s);
    return s;
}

static int exec_simple(av_cache *c, int i) {
    sqlite3_stmt *s = stmt(c, i);
    int rc = sqlite3_step(s);
    sqlite3_reset(s);
    return rc == SQLITE_DONE ? 0 : fail(c, statements[i]);
}

/* Writers of this process queue on a mutex rather than in SQLite's busy handler, whose
 * sleeps of up to 100 ms would dominate the latency tail; busy_timeout still covers other
 * processes. Every begin() is paired with one finish(). */
static pthread_mutex_t write_lock = PTHREAD_MUTEX_INITIALIZER;

static int begin(av_cache *c) {
    pthread_mutex_lock(&write_lock);
    if (exec_simple(c, ST_BEGIN) == 0) return 0;
    pthread_mutex_unlock(&write_lock);
    return -1;
}

/* Commit when ok (rolling back if that fails), else roll back. Returns 0 when committed. */
static int finish(av_cache *c, int ok) {
    int rc = ok ? exec_simple(c, ST_COMMIT) : -1;
    if (rc != 0 && !sqlite3_get_autocommit(sq(c)->db)) exec_simple(c, ST_ROLLBACK);
    pthread_mutex_unlock(&write_lock);
    return rc;
}

static int user_version(sqlite3 *db, int *v) {
    sqlite3_stmt *s = NULL;
    int rc = sqlite3_prepare_v2(db, "PRAGMA user_version", -1, &s, NULL);
    if (rc == SQLITE_OK && sqlite3_step(s) == SQLITE_ROW)
        *v = sqlite3_column_int(s, 0);
    else
        rc = SQLITE_ERROR;
    sqlite3_finalize(s);
    return rc == SQLITE_OK ? 0 : -1;
}

static int migrate(sqlite3 *db, char *err, int errlen) {
    int rc = -1, v = 0;
    char *msg = NULL;
    if (sqlite3_exec(db, "BEGIN IMMEDIATE", NULL, NULL, &msg) != SQLITE_OK) goto cleanup;
    if (user_version(db, &v) != 0) goto cleanup;
    if (v > AV_CACHE_SCHEMA) {
        snprintf(err, (size_t)errlen, "database schema %d is newer than this build's (%d)", v,
                 AV_CACHE_SCHEMA);
        goto cleanup;
    }
    for (; v < AV_CACHE_SCHEMA; v++) {
        char set[64];
        if (sqlite3_exec(db, migrations[v], NULL, NULL, &msg) != SQLITE_OK) goto cleanup;
        snprintf(set, sizeof set, "PRAGMA user_version = %d", v + 1);
        if (sqlite3_exec(db, set, NULL, NULL, &msg) != SQLITE_OK) goto cleanup;
    }
    if (sqlite3_exec(db, "COMMIT", NULL, NULL, &msg) != SQLITE_OK) goto cleanup;
    rc = 0;
cleanup:
    if (rc != 0) {
        if (msg)
            snprintf(err, (size_t)errlen, "migration: %s", msg);
        else if (!err[0])
            snprintf(err, (size_t)errlen, "migration: %s", sqlite3_errmsg(db));
        if (!sqlite3_get_autocommit(db)) sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
    }
    sqlite3_free(msg);
    return rc;
}

static void sq_close(av_cache *c);

static av_cache *sq_open(const char *path, char *err, int errlen) {
    av_cache *c = calloc(1, sizeof(sq_cache));
    char *msg = NULL;
    err[0] = '\0';
    if (!c) {
        snprintf(err, (size_t)errlen, "out of memory");
        return NULL;
    }
    c->ops = &av_store_sqlite;
    int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX;
    if (sqlite3_open_v2(path, &sq(c)->db, flags, NULL) != SQLITE_OK) goto fail;
    sqlite3_busy_timeout(sq(c)->db, 5000);
    /* Debian builds default WAL to synchronous=FULL; NORMAL keeps a commit durable against
     * a process crash, which is what a restart needs. */
    if (sqlite3_exec(sq(c)->db,
                     "PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;"
                     " PRAGMA foreign_keys=ON;",
                     NULL, NULL, &msg) != SQLITE_OK)
        goto fail;
    if (migrate(sq(c)->db, err, errlen) != 0) goto fail;
    if (av_sweep_store_schema(sq(c)->db, err, errlen) != 0) goto fail;
    for (int i = 0; i < ST_COUNT; i++)
        if (sqlite3_prepare_v3(sq(c)->db, statements[i], -1, SQLITE_PREPARE_PERSISTENT,
                               &sq(c)->st[i], NULL) != SQLITE_OK)
            goto fail;
    return c;
fail:
    if (!err[0])
        snprintf(err, (size_t)errlen, "%s: %s", path, msg ? msg : sqlite3_errmsg(sq(c)->db));
    sqlite3_free(msg);
    sq_close(c);
    return NULL;
}

static void sq_close(av_cache *c) {
    if (!c) return;
    for (int i = 0; i < ST_COUNT; i++)
        sqlite3_finalize(sq(c)->st[i]);
    sqlite3_close(sq(c)->db);
    free(c);
}

static int sq_checkpoint(av_cache *c) {
    char *msg = NULL;
    int rc = sqlite3_exec(sq(c)->db, "PRAGMA wal_checkpoint(TRUNCATE); PRAGMA optimize;", NULL,
                          NULL, &msg);
    if (rc != SQLITE_OK) fprintf(stderr, "avanet serve: sqlite: checkpoint: %s\n", msg);
    sqlite3_free(msg);
    return rc == SQLITE_OK ? 0 : -1;
}

static char *column_dup(sqlite3_stmt *s, int col) {
    const unsigned char *t = sqlite3_column_text(s, col);
    return strdup(t ? (const char *)t : "");
}

/* Step a bound statement that selects one text column into *out (caller frees). */
static int one_text(av_cache *c, sqlite3_stmt *s, const char *what, char **out) {
    int rc = sqlite3_step(s), found = 0;
    *out = NULL;
    if (rc == SQLITE_ROW) {
        *out = column_dup(s, 0);
        found = *out ? 1 : -1;
    } else if (rc != SQLITE_DONE) {
        found = fail(c, what);
    }
    sqlite3_reset(s);
    return found;
}

static int sq_result_get(av_cache *c, const char *key, char **json) {
    sqlite3_stmt *s = stmt(c, ST_RESULT_GET);
    sqlite3_bind_text(s, 1, key, -1, SQLITE_STATIC);
    return one_text(c, s, "result get", json);
}

/* Finish the write transaction the caller began with one bound statement. Returns the
 * number of rows changed (COMMIT leaves sqlite3_changes() alone), or -1. */
static int write_one(av_cache *c, sqlite3_stmt *s, const char *what) {
    int rc = sqlite3_step(s);
    sqlite3_reset(s);
    if (rc != SQLITE_DONE) fail(c, what);
    int changed = sqlite3_changes(sq(c)->db);
    return finish(c, rc == SQLITE_DONE) == 0 ? changed : -1;
}

static int sq_result_state(av_cache *c, const char *key, av_job_state *state, char **message) {
    sqlite3_stmt *s = stmt(c, ST_RESULT_STATE);
    sqlite3_bind_text(s, 1, key, -1, SQLITE_STATIC);
    int rc = sqlite3_step(s), found = 0;
    *message = NULL;
    if (rc == SQLITE_ROW) {
        *state = av_job_state_parse((const char *)sqlite3_column_text(s, 0));
        *message = column_dup(s, 1);
        found = *message ? 1 : -1;
    } else if (rc != SQLITE_DONE) {
        found = fail(c, "result state");
    }
    sqlite3_reset(s);
    return found;
}

/* Step a bound statement inside the caller's transaction; 0, or -1 logged. */
static int step_done(av_cache *c, sqlite3_stmt *s, const char *what) {
    int rc = sqlite3_step(s);
    sqlite3_reset(s);
    return rc == SQLITE_DONE ? 0 : fail(c, what);
}

static int sq_job_insert(av_cache *c, const av_job_new *job, int64_t *id) {
    int finished = job->state == AV_JOB_DONE || job->state == AV_JOB_FAILED;
    if (begin(c) != 0) return -1;
    sqlite3_stmt *s = stmt(c, ST_DESIGN_PUT);
    sqlite3_bind_text(s, 1, job->key, -1, SQLITE_STATIC);
    sqlite3_bind_text(s, 2, job->design ? job->design : "", -1, SQLITE_STATIC);
    if (job->design && step_done(c, s, "design put") != 0) return finish(c, 0);
    s = stmt(c, ST_JOB_INSERT);
    sqlite3_bind_text(s, 1, job->key, -1, SQLITE_STATIC);
    sqlite3_bind_text(s, 2, job->name ? job->name : "", -1, SQLITE_STATIC);
    sqlite3_bind_text(s, 3, av_job_state_name(job->state), -1, SQLITE_STATIC);
    sqlite3_bind_double(s, 4, finished ? 1.0 : 0.0);
    sqlite3_bind_int(s, 5, job->cached != 0);
    if (finished)
        sqlite3_bind_text(s, 6, job->key, -1, SQLITE_STATIC);
    else
        sqlite3_bind_null(s, 6);
    sqlite3_bind_text(s, 7, job->message ? job->message : "", -1, SQLITE_STATIC);
    sqlite3_bind_double(s, 8, now_s());
    if (write_one(c, s, "job insert") < 0) return -1;
    *id = sqlite3_last_insert_rowid(sq(c)->db);
    return 0;
}

static int sq_job_delete(av_cache *c, int64_t id) {
    if (begin(c) != 0) return -1;
    sqlite3_stmt *s = stmt(c, ST_JOB_DELETE);
    sqlite3_bind_int64(s, 1, id);
    return write_one(c, s, "job delete") < 0 ? -1 : 0;
}

void av_job_row_free(av_job_row *r) {
    free(r->name);
    free(r->message);
    r->name = r->message = NULL;
}

static void read_row(sqlite3_stmt *s, av_job_row *r) {
    memset(r, 0, sizeof *r);
    r->id = sqlite3_column_int64(s, 0);
    r->state = av_job_state_parse((const char *)sqlite3_column_text(s, 1));
    r->progress = sqlite3_column_double(s, 2);
    r->eta_s = r->state == AV_JOB_DONE ? 0.0 : -1.0;
    r->cached = sqlite3_column_int(s, 3);
    const unsigned char *k = sqlite3_column_text(s, 4);
    snprintf(r->key, sizeof r->key, "%s", k ? (const char *)k : "");
    r->name = column_dup(s, 5);
    r->message = column_dup(s, 6);
    r->created_s = sqlite3_column_double(s, 7);
    r->updated_s = sqlite3_column_double(s, 8);
    r->has_result = sqlite3_column_int(s, 9);
}

static int sq_job_get(av_cache *c, int64_t id, av_job_row *row) {
    sqlite3_stmt *s = stmt(c, ST_JOB_GET);
    sqlite3_bind_int64(s, 1, id);
    int rc = sqlite3_step(s), out = 0;
    if (rc == SQLITE_ROW) {
        read_row(s, row);
        out = row->name && row->message ? 1 : -1;
        if (out < 0) av_job_row_free(row);
    } else if (rc != SQLITE_DONE) {
        out = fail(c, "job get");
    }
    sqlite3_reset(s);
    return out;
}

static int sq_job_design(av_cache *c, int64_t id, char **design) {
    sqlite3_stmt *s = stmt(c, ST_JOB_DESIGN);
    sqlite3_bind_int64(s, 1, id);
    return one_text(c, s, "job design", design);
}

static int sq_job_move(av_cache *c, int64_t id, av_job_state from, av_job_state to, double progress,
                       const char *message) {
    if (begin(c) != 0) return -1;
    sqlite3_stmt *s = stmt(c, ST_JOB_MOVE);
    sqlite3_bind_int64(s, 1, id);
    sqlite3_bind_text(s, 2, av_job_state_name(from), -1, SQLITE_STATIC);
    sqlite3_bind_text(s, 3, av_job_state_name(to), -1, SQLITE_STATIC);
    sqlite3_bind_double(s, 4, progress);
    sqlite3_bind_text(s, 5, message ? message : "", -1, SQLITE_STATIC);
    sqlite3_bind_double(s, 6, now_s());
    int changed = write_one(c, s, "job move");
    return changed < 0 ? -1 : changed > 0;
}

static int sq_job_finish(av_cache *c, int64_t id, const av_result_new *r) {
    int ok = 0;
    double t = now_s();
    const char *st = av_job_state_name(r->state == AV_JOB_DONE ? AV_JOB_DONE : AV_JOB_FAILED);
    const char *msg = r->message ? r->message : "";
    if (begin(c) != 0) return -1;
    sqlite3_stmt *s = stmt(c, ST_RESULT_PUT);
    sqlite3_bind_text(s, 1, r->key, -1, SQLITE_STATIC);
    sqlite3_bind_text(s, 2, r->result, -1, SQLITE_STATIC);
    sqlite3_bind_double(s, 3, r->solve_s);
    sqlite3_bind_double(s, 4, t);
    sqlite3_bind_text(s, 5, st, -1, SQLITE_STATIC);
    sqlite3_bind_text(s, 6, msg, -1, SQLITE_STATIC);
    sqlite3_bind_int(s, 7, r->reuse != 0);
    if (step_done(c, s, "result put") == 0) {
        s = stmt(c, ST_JOB_DONE);
        sqlite3_bind_int64(s, 1, id);
        sqlite3_bind_text(s, 2, r->key, -1, SQLITE_STATIC);
        sqlite3_bind_double(s, 3, t);
        sqlite3_bind_text(s, 4, st, -1, SQLITE_STATIC);
        sqlite3_bind_text(s, 5, msg, -1, SQLITE_STATIC);
        ok = step_done(c, s, "job done") == 0;
    }
    return finish(c, ok);
}

static int sq_prune(av_cache *c, int keep_jobs, double max_age_s, int64_t *removed) {
    double before = now_s() - max_age_s;
    int ok = 0;
    *removed = 0;
    if (begin(c) != 0) return -1;
    sqlite3_stmt *s = stmt(c, ST_PRUNE_JOBS);
    sqlite3_bind_int(s, 1, keep_jobs);
    sqlite3_bind_double(s, 2, before);
    if (step_done(c, s, "prune jobs") == 0) {
        *removed = sqlite3_changes(sq(c)->db);
        s = stmt(c, ST_PRUNE_RESULTS);
        sqlite3_bind_double(s, 1, before);
        ok = step_done(c, stmt(c, ST_PRUNE_DESIGNS), "prune designs") == 0 &&
             step_done(c, s, "prune results") == 0;
    }
    return finish(c, ok);
}

static int sq_size(av_cache *c, int64_t *bytes) {
    sqlite3_stmt *s = stmt(c, ST_SIZE);
    int rc = sqlite3_step(s);
    if (rc == SQLITE_ROW) *bytes = sqlite3_column_int64(s, 0) * sqlite3_column_int64(s, 1);
    sqlite3_reset(s);
    return rc == SQLITE_ROW ? 0 : fail(c, "size");
}

static int sq_jobs_recent(av_cache *c, int limit, void (*fn)(void *ctx, const av_job_row *row),
                          void *ctx) {
    sqlite3_stmt *s = stmt(c, ST_JOBS_RECENT);
    sqlite3_bind_int(s, 1, limit);
    int rc;
    while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
        av_job_row r;
        read_row(s, &r);
        if (r.name && r.message) fn(ctx, &r);
        av_job_row_free(&r);
    }
    sqlite3_reset(s);
    return rc == SQLITE_DONE ? 0 : fail(c, "jobs recent");
}

static int sq_requeue(av_cache *c, void (*fn)(void *ctx, int64_t id), void *ctx) {
    if (begin(c) != 0) return -1;
    sqlite3_stmt *s = stmt(c, ST_REQUEUE);
    sqlite3_bind_double(s, 1, now_s());
    if (write_one(c, s, "requeue") < 0) return -1;
    int rc;
    s = stmt(c, ST_QUEUED);
    while ((rc = sqlite3_step(s)) == SQLITE_ROW)
        fn(ctx, sqlite3_column_int64(s, 0));
    sqlite3_reset(s);
    return rc == SQLITE_DONE ? 0 : fail(c, "queued jobs");
}

static int sq_counts(av_cache *c, int64_t counts[AV_JOB_NSTATES]) {
    for (int i = 0; i < AV_JOB_NSTATES; i++)
        counts[i] = 0;
    sqlite3_stmt *s = stmt(c, ST_COUNTS);
    int rc;
    while ((rc = sqlite3_step(s)) == SQLITE_ROW)
        counts[av_job_state_parse((const char *)sqlite3_column_text(s, 0))] +=
            sqlite3_column_int64(s, 1);
    sqlite3_reset(s);
    return rc == SQLITE_DONE ? 0 : fail(c, "counts");
}

/* ---- for the parameter studies' tables (sweep_store.h) ---------------------------------- */

const av_store_ops av_store_sqlite = {
    .name = "sqlite",
    .open = sq_open,
    .close = sq_close,
    .checkpoint = sq_checkpoint,
    .result_get = sq_result_get,
    .result_state = sq_result_state,
    .job_insert = sq_job_insert,
    .job_delete = sq_job_delete,
    .job_get = sq_job_get,
    .job_design = sq_job_design,
    .job_move = sq_job_move,
    .job_finish = sq_job_finish,
    .prune = sq_prune,
    .size = sq_size,
    .jobs_recent = sq_jobs_recent,
    .requeue = sq_requeue,
    .counts = sq_counts,
};

struct sqlite3 *av_cache_sqlite(av_cache *c) {
    return c->ops == &av_store_sqlite ? sq(c)->db : NULL;
}

int av_cache_begin(av_cache *c) {
    return begin(c);
}

int av_cache_end(av_cache *c, int ok) {
    return finish(c, ok);
}
