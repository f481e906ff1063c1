/*
 * cache.h — the service's store: jobs, the designs they run and the results they produced,
 * keyed by the design key (SHA-256 of the canonical design + solver version, design.h
 * av_design_key). Each design and each result is held once by key; job rows name the key.
 * This header is the whole interface of the store, with two implementations behind it
 * (store.h): SQLite (cache.c; a FILE, one daemon) and PostgreSQL (store_pg.c; a
 * postgresql:// or postgres:// libpq URI, any number of daemons). docs/storage.md has both
 * schemas.
 *
 * One av_cache per thread (connections are never shared); av_cache_thread() hands each
 * thread its own, opened on first use and closed when the thread exits. SQLite connections
 * run WAL, synchronous=NORMAL, foreign keys and a 5 s busy timeout; writes take BEGIN
 * IMMEDIATE; statements are prepared once per connection.
 * Functions return 0 on success and -1 on a database error (logged on stderr).
 */
#ifndef AVANET_CACHE_H
#define AVANET_CACHE_H

#include <stdint.h>

/** Job states of API.md; the integer values are not stored (the database keeps text). */
typedef enum {
    AV_JOB_QUEUED = 0,
    AV_JOB_RUNNING,
    AV_JOB_DONE,
    AV_JOB_FAILED,
    AV_JOB_CANCELLED,
    AV_JOB_NSTATES
} av_job_state;

/** "queued", "running", …; static strings. */
const char *av_job_state_name(av_job_state s);
/** The state a name names; AV_JOB_FAILED for anything else. */
av_job_state av_job_state_parse(const char *s);

/** The schema version this build writes (PRAGMA user_version). */
#define AV_CACHE_SCHEMA 2

typedef struct av_cache av_cache;

/** One row of the jobs table, as the API shows it. Strings are owned (av_job_row_free). */
typedef struct av_job_row {
    int64_t id;
    av_job_state state;
    double progress; /**< 0..1 */
    double eta_s;    /**< negative when unknown */
    int cached;      /**< answered from the cache without a solve */
    int has_result;  /**< a stored result ends it (done, or failed with a result) */
    char key[65];
    char *name;                  /**< the design's "name" ("" when none) */
    char *message;               /**< why it failed, or "" */
    double created_s, updated_s; /**< Unix time, s */
} av_job_row;

void av_job_row_free(av_job_row *r);

/** Whether where names a PostgreSQL database (a postgresql:// or postgres:// URI). */
int av_cache_is_pg(const char *where);

/**
 * Open (creating and migrating if needed) the database where (a SQLite file or a
 * PostgreSQL URI) for the calling thread. Returns NULL on failure with a message in err.
 */
av_cache *av_cache_open(const char *path, char *err, int errlen);
/** Finalize the statements and close. NULL is a no-op. */
void av_cache_close(av_cache *c);
/** "sqlite" or "postgresql". */
const char *av_cache_storage(const av_cache *c);
/**
 * Whether several daemons share the store: then workers take work with av_cache_claim()
 * rather than from their own daemon's queue, and a job running elsewhere is cancelled by
 * moving its row (its daemon sees it when it renews the lease).
 */
int av_cache_shared(const av_cache *c);
/** PRAGMA wal_checkpoint(TRUNCATE) and PRAGMA optimize, for a clean shutdown. */
int av_cache_checkpoint(av_cache *c);

/**
 * The calling thread's connection to path (opened on first call, closed at thread exit).
 * Returns NULL when it cannot be opened (the error is logged).
 */
av_cache *av_cache_thread(const char *path);
/** Close the calling thread's connection now (the main thread, which never exits early). */
void av_cache_thread_release(void);

/** Result text of key into *json (caller frees). Returns 1 found, 0 absent, -1 error. */
int av_cache_result_get(av_cache *c, const char *key, char **json);
/**
 * The state a stored result ends a job in (AV_JOB_DONE or AV_JOB_FAILED) and its message
 * (caller frees), without reading the result: what a resubmission of key is answered with.
 * A result stored with reuse = 0 counts as absent. Returns 1 found, 0 absent, -1 error.
 */
int av_cache_result_state(av_cache *c, const char *key, av_job_state *state, char **message);

/** A job to insert; strings borrowed. */
typedef struct av_job_new {
    const char *key;
    const char *name;    /**< the design's "name", NULL or "" when none */
    const char *design;  /**< the design text to solve, stored once per key; NULL: none */
    av_job_state state;  /**< AV_JOB_QUEUED, or AV_JOB_DONE / AV_JOB_FAILED when cached */
    int cached;          /**< answered from the results table (which must hold key) */
    const char *message; /**< the cached result's message, or NULL */
} av_job_new;

/** Insert a job (and its design, when its key has none yet). *id receives the job id. */
int av_cache_job_insert(av_cache *c, const av_job_new *job, int64_t *id);
/** Delete a job row (a submission the queue refused). */
int av_cache_job_delete(av_cache *c, int64_t id);
/** Read one job. Returns 1 found, 0 absent, -1 error. */
int av_cache_job_get(av_cache *c, int64_t id, av_job_row *row);
/** The submitted design text of a job (caller frees). Returns 1, 0 absent, -1 error. */
int av_cache_job_design(av_cache *c, int64_t id, char **design);
/**
 * Move a job from state from to state to (progress and message set, message may be
 * NULL). Returns 1 when the row was in state from and changed, 0 when not, -1 on error.
 */
int av_cache_job_move(av_cache *c, int64_t id, av_job_state from, av_job_state to, double progress,
                      const char *message);
/** A result to store; strings borrowed. */
typedef struct av_result_new {
    const char *key;
    const char *result;  /**< the result JSON text */
    double solve_s;      /**< wall time of the solve */
    av_job_state state;  /**< AV_JOB_DONE or AV_JOB_FAILED: the job's end */
    const char *message; /**< the job's message ("" or NULL for none) */
    int reuse;           /**< 0: served for this job, never as the cache (a capped run) */
} av_result_new;

/**
 * A solve finished: store r under its key (replacing an older one) and move job id to
 * r->state with r->message, in one transaction. A shared store moves the job only while it
 * is still running (not cancelled meanwhile from another daemon).
 */
int av_cache_job_finish(av_cache *c, int64_t id, const av_result_new *r);
/**
 * Retention: delete finished jobs (done, failed, cancelled) beyond the newest keep_jobs jobs
 * or unchanged for max_age_s, the designs no job names any more, and the results
 * no job points to that are older than max_age_s. *removed receives the jobs deleted.
 */
int av_cache_prune(av_cache *c, int keep_jobs, double max_age_s, int64_t *removed);
/** Bytes the store's live data takes (free pages left by deletions not counted). */
int av_cache_size(av_cache *c, int64_t *bytes);
/** The most recent jobs, newest first: calls fn for each of at most limit rows. */
int av_cache_jobs_recent(av_cache *c, int limit, void (*fn)(void *ctx, const av_job_row *row),
                         void *ctx);
/**
 * After a restart: every running job back to queued, then fn for each queued job in
 * submission order.
 */
int av_cache_requeue(av_cache *c, void (*fn)(void *ctx, int64_t id), void *ctx);
/** Number of jobs in each state into counts[AV_JOB_NSTATES]. */
int av_cache_counts(av_cache *c, int64_t counts[AV_JOB_NSTATES]);

/* ---- shared stores only (av_cache_shared()) ---------------------------------------------- */

/**
 * Claim the oldest job that is queued, or running under a lease that expired (its daemon
 * died), whose key no other job is running: it becomes "running", owned by owner until
 * lease_s from now (the database server's clock). Jobs whose key has a reusable result by
 * then are ended from it on the way (solved once in the cluster). Returns 1 with *id, 0
 * when there is nothing to claim, -1 on error.
 */
int av_cache_claim(av_cache *c, const char *owner, double lease_s, int64_t *id);
/**
 * Extend owner's lease on running job id to lease_s from now and store its progress and
 * ETA (read by every daemon). Returns 1, 0 when the job is no longer running under owner
 * (cancelled, or taken over after the lease expired): the solve should stop; -1 on error.
 */
int av_cache_renew(av_cache *c, int64_t id, const char *owner, double lease_s, double progress,
                   double eta_s);
/**
 * Wait up to timeout_s for a job to be queued anywhere in the cluster (LISTEN/NOTIFY on
 * this connection, which should serve nothing else). Returns 1 when told, 0 on timeout, -1
 * when the connection failed.
 */
int av_cache_wait(av_cache *c, double timeout_s);

/**
 * This daemon's identity in a cluster, "HOST:PID:START" (START: Unix seconds it first asked),
 * the owner of the leases it takes. A static string.
 */
const char *av_cache_daemon(void);

/* ---- for the parameter studies' tables (sweep_store.h) ---------------------------------- */

/**
 * The SQLite connection itself, for a module that keeps tables of its own (never closed by
 * it); NULL for another store (the parameter studies are SQLite-only, docs/storage.md).
 */
struct sqlite3 *av_cache_sqlite(av_cache *c);
/**
 * Begin a write transaction (BEGIN IMMEDIATE, queued behind this process's other writers)
 * and end it: av_cache_end() commits when ok, else rolls back. Every successful
 * av_cache_begin() is paired with one av_cache_end(). Return 0, or -1.
 */
int av_cache_begin(av_cache *c);
int av_cache_end(av_cache *c, int ok);

#endif
