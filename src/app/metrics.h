/*
 * metrics.h — GET /metrics in the Prometheus text exposition format (version 0.0.4).
 * Pure formatting of a snapshot the server gathers.
 */
#ifndef AVANET_METRICS_H
#define AVANET_METRICS_H

#include <stdint.h>

#include "cache.h"

/** Upper bounds (s) of the solve-time histogram's buckets, +Inf not included. */
#define AV_SOLVE_BUCKETS 12
extern const double av_solve_buckets[AV_SOLVE_BUCKETS];

/** A histogram of solve times: counts per bucket (not cumulative), their count and sum. */
typedef struct av_histogram {
    int64_t bucket[AV_SOLVE_BUCKETS + 1]; /**< [i]: le av_solve_buckets[i]; last: above all */
    int64_t count;
    double sum;
} av_histogram;

/** Count x (s) into h. */
void av_histogram_add(av_histogram *h, double x);

/** HTTP status codes counted one by one: 100 to 599. */
#define AV_CODE_MIN 100
#define AV_CODE_MAX 599

/** Counters and gauges at one instant. */
typedef struct av_metrics {
    int64_t jobs[AV_JOB_NSTATES]; /**< jobs in the database by state */
    int queue_depth, queue_limit; /**< waiting jobs, and the bound */
    int workers, busy;            /**< pool size, solving now */
    av_histogram solve;           /**< wall times of solves finished since start */
    int64_t cache_hits;           /**< submissions answered from the cache */
    int64_t cache_misses;         /**< submissions queued for a solve */
    const int64_t *responses;     /**< [code - AV_CODE_MIN]: HTTP responses by status code */
    double uptime_s;
    double start_time_s; /**< Unix time the process started */
    const char *version; /**< the build's version (AV_VERSION) */
    const char *storage; /**< "sqlite" | "postgresql"; NULL: not said */
    const char *daemon;  /**< the daemon's identity in a cluster (cache.h av_cache_daemon) */
} av_metrics;

/** The exposition text (the caller frees it), or NULL when memory ran out. */
char *av_metrics_format(const av_metrics *m);

#endif
