/*
 * sweep_store.h — the service's record of parameter studies (API.md "Sweeps"), in the
 * database of cache.h, in two tables of their own beside its jobs and results:
 *
 *   sweeps(id, name, paths, combine, variants, created_s)
 *   sweep_variants(sweep, idx, job, vals, outcome, summary)
 *
 * A variant points to the job that solves it (two variants with one design share a job);
 * the job's state is read from the jobs table, never copied. outcome and summary are the
 * result's status and "summary", recorded the first time a finished variant is read (a
 * result never changes), so tables and polls do not re-read whole results. Functions
 * return 0 (or 1 found / 0 absent for lookups) and -1 on a database error (logged).
 */
#ifndef AVANET_SWEEP_STORE_H
#define AVANET_SWEEP_STORE_H

#include <sqlite3.h>
#include <stdint.h>

#include "cache.h"

/** One study. Strings owned (av_sweep_rec_free). */
typedef struct av_sweep_rec {
    int64_t id;
    char *name;    /**< "" when none */
    char *paths;   /**< JSON array of the varied pointers */
    char *combine; /**< "product" or "zip" */
    int variants;
    double created_s; /**< Unix time, s */
} av_sweep_rec;

/** One variant. Strings owned (av_sweep_vars_free); outcome and summary NULL until known. */
typedef struct av_sweep_var {
    int index;
    int64_t job;
    char *values;  /**< JSON array, one value per varied path */
    char *outcome; /**< the result's status: "ok", "unstable", "failed" */
    char *summary; /**< the result's "summary" as JSON text */
    int fresh;     /**< set by the caller: outcome and summary are new, to be recorded */
} av_sweep_var;

/** Create the two tables when absent (each connection, at open; see cache.c). */
int av_sweep_store_schema(sqlite3 *db, char *err, int errlen);

void av_sweep_rec_free(av_sweep_rec *r);
void av_sweep_vars_free(av_sweep_var *v, int n);

/**
 * Record a study with its n variants (rec's id and created_s are ignored) in one
 * transaction; *id receives the study's id.
 */
int av_sweep_store_insert(av_cache *c, const av_sweep_rec *rec, const av_sweep_var *vars, int n,
                          int64_t *id);
/** Read study id. Returns 1 found, 0 absent, -1 error. */
int av_sweep_store_get(av_cache *c, int64_t id, av_sweep_rec *rec);
/** Its variants in index order into *vars (malloc'd, av_sweep_vars_free) and *n. */
int av_sweep_store_variants(av_cache *c, int64_t id, av_sweep_var **vars, int *n);
/** Record outcome and summary of every variant marked fresh, in one transaction. */
int av_sweep_store_outcomes(av_cache *c, int64_t id, const av_sweep_var *vars, int n);
/** The ids of at most limit studies, newest first, into ids (room for limit); *n of them. */
int av_sweep_store_recent(av_cache *c, int limit, int64_t *ids, int *n);
/** Forget a study and its variants (a submission the queue refused); its jobs stay. */
int av_sweep_store_delete(av_cache *c, int64_t id);

#endif
