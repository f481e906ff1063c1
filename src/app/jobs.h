/*
 * jobs.h — the worker pool that solves queued designs (API.md "HTTP": job lifecycle).
 *
 * Jobs live in the database (cache.h); the pool holds the ids waiting for a worker and
 * what each worker is doing now (job id, progress, ETA, cancel flag). A job goes
 * queued -> running -> done | failed | cancelled. Cancelling and shutting down both reach a
 * running solve through the progress hook (design.h av_run_json), which the solver calls
 * within and after every step: a cancelled job ends "cancelled", a job stopped by shutdown goes
 * back to "queued" and runs again at the next start.
 */
#ifndef AVANET_JOBS_H
#define AVANET_JOBS_H

#include <stdint.h>

#include "metrics.h"

typedef struct av_jobs av_jobs;

/** Results of av_jobs_submit(). */
enum { AV_SUBMIT_OK = 0, AV_SUBMIT_FULL = 1, AV_SUBMIT_STOPPING = 2, AV_SUBMIT_NOMEM = 3 };
/** Results of av_jobs_cancel(). */
enum { AV_CANCEL_UNKNOWN = 0, AV_CANCEL_DEQUEUED = 1, AV_CANCEL_SIGNALLED = 2 };

/** Counters for /metrics and /health. */
typedef struct av_jobs_stats {
    int queue_depth;    /**< jobs waiting for a worker */
    int queue_limit;    /**< submissions beyond it are refused */
    int workers, busy;  /**< pool size, workers solving now */
    av_histogram solve; /**< wall times of solves finished (done or failed) since start */
} av_jobs_stats;

/**
 * Start workers threads over the database at db_path (each opens its own connection) with
 * room for queue_limit waiting jobs. First moves jobs left "running" by an earlier process
 * back to "queued" and queues every queued job, oldest first. Over a shared store (cache.h
 * av_cache_shared) the workers claim jobs from it instead, under leases of lease_s that
 * they renew every lease_s / 3 of solving, and queue_limit counts the cluster's queued jobs.
 * Returns NULL with a message in err on failure. The pool is the caller's to stop with
 * av_jobs_stop().
 */
av_jobs *av_jobs_start(const char *db_path, int workers, int queue_limit, double lease_s, char *err,
                       int errlen);

/**
 * Queue job id (already in the database as "queued"). Returns AV_SUBMIT_OK, AV_SUBMIT_FULL
 * when queue_limit jobs are waiting, AV_SUBMIT_STOPPING during shutdown, AV_SUBMIT_NOMEM.
 */
int av_jobs_submit(av_jobs *j, int64_t id);

/**
 * Queue the n jobs of a parameter study at once, all or none: admitted, as one submission,
 * while fewer than queue_limit jobs wait (a study may then take the queue past the limit
 * by its own size, at most AV_SWEEP_MAX_VARIANTS). Returns as av_jobs_submit().
 */
int av_jobs_submit_all(av_jobs *j, const int64_t *ids, int n);

/**
 * Whether a submission would be queued now (AV_SUBMIT_OK, AV_SUBMIT_FULL or
 * AV_SUBMIT_STOPPING), asked before the job is stored so that a refusal writes nothing.
 */
int av_jobs_room(av_jobs *j);

/**
 * Cancel job id: a waiting job leaves the queue (AV_CANCEL_DEQUEUED; the caller records the
 * new state), a running one is told to stop at its next step (AV_CANCEL_SIGNALLED; the
 * worker records "cancelled"). AV_CANCEL_UNKNOWN when the pool holds no such job.
 */
int av_jobs_cancel(av_jobs *j, int64_t id);

/**
 * Progress (0..1) and ETA (s, negative when unknown) of a running job, as a fraction of its
 * wall time (progress.h): from the solver's estimate of the time left once it has one,
 * before that from the design's cost estimate (av_design_cost_s); the ETA is the one the
 * progress implies. Returns 1 if running.
 */
int av_jobs_progress(av_jobs *j, int64_t id, double *progress, double *eta_s);

/** Snapshot of the counters. */
void av_jobs_stats_get(av_jobs *j, av_jobs_stats *s);

/**
 * Stop: no new work is taken, running solves stop at their next step and return to
 * "queued", and the workers are joined. The other functions stay usable (submissions are
 * refused) until av_jobs_free(). NULL is a no-op.
 */
void av_jobs_stop(av_jobs *j);
/** Stop (if not done yet) and free the pool. NULL is a no-op. */
void av_jobs_free(av_jobs *j);

#endif
