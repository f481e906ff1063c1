/*
 * metrics.c — Prometheus text format of the service counters (see metrics.h).
 */
#include "metrics.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

const double av_solve_buckets[AV_SOLVE_BUCKETS] = {0.1, 0.25, 0.5, 1,   2.5,  5,
                                                   10,  30,   60,  300, 1800, 3600};

void av_histogram_add(av_histogram *h, double x) {
    int i = 0;
    while (i < AV_SOLVE_BUCKETS && x > av_solve_buckets[i])
        i++;
    h->bucket[i]++;
    h->count++;
    h->sum += x;
}

typedef struct buf {
    char *p;
    size_t len, cap;
    int failed;
} buf;

static void put(buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void put(buf *b, const char *fmt, ...) {
    if (b->failed) return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int n = vsnprintf(b->p + b->len, b->cap - b->len, fmt, ap);
        va_end(ap);
        if (n < 0) {
            b->failed = 1;
            return;
        }
        if ((size_t)n < b->cap - b->len) {
            b->len += (size_t)n;
            return;
        }
        size_t ncap = b->cap * 2 + (size_t)n;
        char *np = realloc(b->p, ncap);
        if (!np) {
            b->failed = 1;
            return;
        }
        b->p = np;
        b->cap = ncap;
    }
}

static void head(buf *b, const char *name, const char *type, const char *help) {
    put(b, "# HELP %s %s\n# TYPE %s %s\n", name, help, name, type);
}

char *av_metrics_format(const av_metrics *m) {
    buf b = {malloc(2048), 0, 2048, 0};
    if (!b.p) return NULL;
    b.p[0] = '\0';
    head(&b, "avanet_jobs", "gauge", "Jobs in the database by state.");
    for (int i = 0; i < AV_JOB_NSTATES; i++)
        put(&b, "avanet_jobs{status=\"%s\"} %lld\n", av_job_state_name((av_job_state)i),
            (long long)m->jobs[i]);
    head(&b, "avanet_queue_depth", "gauge", "Jobs waiting for a worker.");
    put(&b, "avanet_queue_depth %d\n", m->queue_depth);
    head(&b, "avanet_queue_limit", "gauge", "Waiting jobs beyond which submissions get 429.");
    put(&b, "avanet_queue_limit %d\n", m->queue_limit);
    head(&b, "avanet_workers", "gauge", "Solver worker threads.");
    put(&b, "avanet_workers %d\n", m->workers);
    head(&b, "avanet_workers_busy", "gauge", "Workers solving now.");
    put(&b, "avanet_workers_busy %d\n", m->busy);
    head(&b, "avanet_solve_seconds", "histogram", "Wall time of finished solves.");
    int64_t below = 0;
    for (int i = 0; i < AV_SOLVE_BUCKETS; i++) {
        below += m->solve.bucket[i];
        put(&b, "avanet_solve_seconds_bucket{le=\"%g\"} %lld\n", av_solve_buckets[i],
            (long long)below);
    }
    put(&b, "avanet_solve_seconds_bucket{le=\"+Inf\"} %lld\n", (long long)m->solve.count);
    put(&b, "avanet_solve_seconds_sum %.6f\n", m->solve.sum);
    put(&b, "avanet_solve_seconds_count %lld\n", (long long)m->solve.count);
    head(&b, "avanet_cache_hits_total", "counter", "Submissions answered from the cache.");
    put(&b, "avanet_cache_hits_total %lld\n", (long long)m->cache_hits);
    head(&b, "avanet_cache_misses_total", "counter", "Submissions queued for a solve.");
    put(&b, "avanet_cache_misses_total %lld\n", (long long)m->cache_misses);
    head(&b, "avanet_http_responses_total", "counter", "HTTP responses by status code.");
    for (int c = AV_CODE_MIN; c <= AV_CODE_MAX && m->responses; c++)
        if (m->responses[c - AV_CODE_MIN])
            put(&b, "avanet_http_responses_total{code=\"%d\"} %lld\n", c,
                (long long)m->responses[c - AV_CODE_MIN]);
    head(&b, "avanet_uptime_seconds", "gauge", "Seconds since the service started.");
    put(&b, "avanet_uptime_seconds %.3f\n", m->uptime_s);
    head(&b, "process_start_time_seconds", "gauge", "Start time of the process, Unix seconds.");
    put(&b, "process_start_time_seconds %.3f\n", m->start_time_s);
    head(&b, "avanet_build_info", "gauge", "Always 1; the labels name the build.");
    put(&b, "avanet_build_info{version=\"%s\"} 1\n", m->version ? m->version : "");
    if (m->storage) {
        head(&b, "avanet_storage_info", "gauge",
             "Always 1; the labels name the store and this daemon's identity in it.");
        put(&b, "avanet_storage_info{storage=\"%s\",daemon=\"%s\"} 1\n", m->storage,
            m->daemon ? m->daemon : "");
    }
    if (b.failed) {
        free(b.p);
        return NULL;
    }
    return b.p;
}
