/*
 * store.h — the table of functions behind cache.h: one per storage implementation.
 *
 * av_cache is the handle every implementation's own connection struct begins with; the
 * functions of cache.h (store.c) call through its ops. cache.c implements it with SQLite
 * (one daemon per file), store_pg.c with PostgreSQL (any number of daemons share the
 * database: claims, leases, NOTIFY). Only this header and those two files know which.
 */
#ifndef AVANET_STORE_H
#define AVANET_STORE_H

#include "cache.h"

typedef struct av_store_ops {
    const char *name; /**< "sqlite" | "postgresql", as /api/v1/health says it */
    int shared;       /**< several daemons share it: workers claim from it (cache.h) */
    av_cache *(*open)(const char *where, char *err, int errlen);
    void (*close)(av_cache *c);
    int (*checkpoint)(av_cache *c);
    int (*result_get)(av_cache *c, const char *key, char **json);
    int (*result_state)(av_cache *c, const char *key, av_job_state *state, char **message);
    int (*job_insert)(av_cache *c, const av_job_new *job, int64_t *id);
    int (*job_delete)(av_cache *c, int64_t id);
    int (*job_get)(av_cache *c, int64_t id, av_job_row *row);
    int (*job_design)(av_cache *c, int64_t id, char **design);
    int (*job_move)(av_cache *c, int64_t id, av_job_state from, av_job_state to, double progress,
                    const char *message);
    int (*job_finish)(av_cache *c, int64_t id, const av_result_new *r);
    int (*prune)(av_cache *c, int keep_jobs, double max_age_s, int64_t *removed);
    int (*size)(av_cache *c, int64_t *bytes);
    int (*jobs_recent)(av_cache *c, int limit, void (*fn)(void *ctx, const av_job_row *row),
                       void *ctx);
    int (*requeue)(av_cache *c, void (*fn)(void *ctx, int64_t id), void *ctx);
    int (*counts)(av_cache *c, int64_t counts[AV_JOB_NSTATES]);
    /* Shared stores only (NULL otherwise): see av_cache_claim() and the next two. */
    int (*claim)(av_cache *c, const char *owner, double lease_s, int64_t *id);
    int (*renew)(av_cache *c, int64_t id, const char *owner, double lease_s, double progress,
                 double eta_s);
    int (*wait)(av_cache *c, double timeout_s);
} av_store_ops;

/** The head of every implementation's connection. */
struct av_cache {
    const av_store_ops *ops;
};

extern const av_store_ops av_store_sqlite;
extern const av_store_ops av_store_pg;

#endif
