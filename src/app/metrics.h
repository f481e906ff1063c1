/*
 * metrics.h — GET /metrics in the Prometheus text exposition format (version 0.0.4).
 * Pure formatting of a snapshot the server gathers.
 */
#ifndef AVANET_METRICS_H
#define AVANET_METRICS_H

#include <stdint.h>

#include "cache.h"

/** Counters and gauges at one instant. */
typedef struct av_metrics {
    int64_t jobs[AV_JOB_NSTATES]; /**< jobs in the database by state */
    int queue_depth, queue_limit; /**< waiting jobs, and the bound */
    int workers, busy;            /**< pool size, solving now */
    int64_t solves;               /**< solves finished since start */
    double solve_s;               /**< their total wall time, s */
    int64_t cache_hits;           /**< submissions answered from the cache */
    int64_t cache_misses;         /**< submissions queued for a solve */
    int64_t responses[6];         /**< HTTP responses by class: [1] 1xx … [5] 5xx */
    double uptime_s;
} av_metrics;

/** The exposition text (the caller frees it), or NULL when memory ran out. */
char *av_metrics_format(const av_metrics *m);

#endif
