/*
 * jobs.c — worker pool, queue and job lifecycle (see jobs.h).
 *
 * Over a store of one daemon (SQLite) the workers take job ids from this daemon's queue.
 * Over a shared store (PostgreSQL, av_cache_shared()) they claim jobs from the database
 * itself under a lease they renew from the progress hook (which also stores the progress in
 * the row), and sleep until a listener thread hears a NOTIFY, a local submission arrives or
 * the poll interval passes; a renewal that fails (cancelled from another daemon, or taken
 * over) stops the solve without writing to the job.
 */
#include "jobs.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "avanet/design.h"
#include "cache.h"
#include "jobq.h"
#include "logline.h"
#include "metrics.h"
#include "progress.h"

/* Shared stores: how often an idle worker looks for claimable work (expired leases, a lost
 * NOTIFY), and how long the listener waits for one NOTIFY before it looks at stopping. */
#define AV_CLAIM_POLL_S 1.0
#define AV_LISTEN_WAIT_S 0.5

typedef struct worker {
    av_jobs *pool;
    pthread_t thread;
    int started;
    /* Guarded by pool->lock. */
    int64_t job; /* 0 when idle */
    int cancel;
    double progress, eta_s; /* as the solver last said; eta_s < 0 while it has no estimate */
    double cost_s, start_s; /* the design's cost estimate (< 0: none) and when it started */
    double shown;           /* the progress shown so far (progress.h): it never goes back */
    /* Shared stores only; the worker thread's own. */
    av_cache *db;
    double renewed_s; /* when the lease was last renewed (av_progress_now_s) */
    int lost;         /* a renewal found the job no longer ours */
} worker;

struct av_jobs {
    char *db_path;
    pthread_mutex_t lock;
    pthread_cond_t wake;
    av_jobq queue;
    int queue_limit;
    int stopping;
    int n_workers;
    worker *workers;
    av_histogram solve_hist;    /* solves finished (done or failed) since start */
    av_calibration calibration; /* their wall times against their cost estimates */
    int shared;                 /* workers claim from the store (av_cache_shared) */
    double lease_s;
    unsigned long wakes; /* counts wake-ups of idle claimers (guarded by lock) */
    pthread_t listener;
    int listener_started;
};

/* The solver's per-step hook: record progress, and ask it to stop when cancelled or when the
 * service shuts down. */
static int on_progress(void *ctx, double fraction, double eta_s) {
    worker *w = ctx;
    av_jobs *j = w->pool;
    double now = av_progress_now_s(), shown = 0, eta = -1;
    pthread_mutex_lock(&j->lock);
    if (fraction >= 0 && fraction <= 1) w->progress = fraction;
    w->eta_s = eta_s;
    int renew = j->shared && now - w->renewed_s >= j->lease_s / 3;
    if (renew) {
        av_progress_in in = {now - w->start_s, av_calibration_apply(&j->calibration, w->cost_s),
                             w->progress, w->eta_s};
        eta = av_progress_update(&in, &w->shown);
        shown = w->shown;
    }
    int64_t id = w->job;
    pthread_mutex_unlock(&j->lock);
    if (renew) { /* outside the lock: a round trip to the database */
        int rc = av_cache_renew(w->db, id, av_cache_daemon(), j->lease_s, shown, eta);
        if (rc == 0) w->lost = 1;
        w->renewed_s = now; /* after an error too: tried again in lease / 3, not every step */
    }
    pthread_mutex_lock(&j->lock);
    int stop = w->cancel || j->stopping || w->lost;
    pthread_mutex_unlock(&j->lock);
    return stop;
}

/* The status string inside a result ("ok", "unstable", "failed"). */
static const char *result_status(const cJSON *r) {
    const cJSON *st = cJSON_GetObjectItemCaseSensitive(r, "status");
    return cJSON_IsString(st) ? st->valuestring : "failed";
}

/* Every message of a result, or of the errors e when result is NULL, joined by "; " (the
 * job's message). Returns a string the caller frees, or NULL when memory ran out. */
static char *all_messages(const cJSON *result, const av_errors *e, const char *fallback) {
    const cJSON *list = result ? cJSON_GetObjectItemCaseSensitive(result, "messages") : e->list;
    size_t len = 1;
    const cJSON *m;
    cJSON_ArrayForEach(m, list) {
        const cJSON *t = cJSON_IsString(m) ? m : cJSON_GetObjectItemCaseSensitive(m, "message");
        if (cJSON_IsString(t)) len += strlen(t->valuestring) + 2;
    }
    char *out = malloc(len + strlen(fallback));
    if (!out) return NULL;
    out[0] = '\0';
    cJSON_ArrayForEach(m, list) {
        const cJSON *t = cJSON_IsString(m) ? m : cJSON_GetObjectItemCaseSensitive(m, "message");
        if (!cJSON_IsString(t)) continue;
        if (out[0]) strcat(out, "; ");
        strcat(out, t->valuestring);
    }
    if (!out[0]) strcpy(out, fallback);
    return out;
}

/* A failed run is a property of its design (and the solver version in its key), so its
 * result is the cache's answer to the same design, except when the solver stopped at one of
 * its caps on work: an iteration count or the dynamic integrator's step count. */
static int stopped_by_cap(const char *message) {
    return strstr(message, "equilibrium not reached in") || strstr(message, "more than its cap");
}

static void log_end(int64_t id, av_job_state st, double wall, const char *message) {
    char esc[1024];
    av_log_escape(message ? message : "", esc, sizeof esc, AV_LOG_TEXT);
    if (st == AV_JOB_DONE)
        av_log_line("job %lld done %.1f s", (long long)id, wall);
    else
        av_log_line("job %lld %s after %.1f s: %s", (long long)id, av_job_state_name(st), wall,
                    esc);
}

/* Store the result of a finished run and end the job with it. */
static void store_result(av_cache *db, int64_t id, const char *key, const cJSON *result,
                         double wall, const av_errors *e) {
    int failed = strcmp(result_status(result), "failed") == 0;
    char *text = cJSON_PrintUnformatted(result);
    char *msg = failed ? all_messages(result, e, "the solver failed") : NULL;
    av_result_new r = {key, text, wall, failed ? AV_JOB_FAILED : AV_JOB_DONE, msg, 1};
    if (msg) r.reuse = !stopped_by_cap(msg);
    if (!text || (failed && !msg) || av_cache_job_finish(db, id, &r) != 0) {
        av_cache_job_move(db, id, AV_JOB_RUNNING, AV_JOB_FAILED, 0.0, "result not stored");
        log_end(id, AV_JOB_FAILED, wall, "result not stored");
    } else {
        log_end(id, r.state, wall, msg);
    }
    free(msg);
    free(text);
}

/* Solve job id; claimed: it is "running" already (a shared store's claim). */
static void solve_one(worker *w, av_cache *db, int64_t id, int claimed) {
    av_jobs *j = w->pool;
    char *design = NULL;
    cJSON *result = NULL;
    av_job_row row = {0};
    av_errors e;
    av_errors_init(&e);

    if (!claimed && av_cache_job_move(db, id, AV_JOB_QUEUED, AV_JOB_RUNNING, 0.0, NULL) != 1)
        goto cleanup;
    if (av_cache_job_get(db, id, &row) != 1 || av_cache_job_design(db, id, &design) != 1) {
        av_cache_job_move(db, id, AV_JOB_RUNNING, AV_JOB_FAILED, 0.0, "job record unreadable");
        log_end(id, AV_JOB_FAILED, 0.0, "job record unreadable");
        goto cleanup;
    }
    av_log_line("job %lld started", (long long)id);
    /* Until the solver has its own estimate (two steps done) the job's progress and ETA
     * come from the predicted cost (progress.h). */
    double cost = av_progress_cost_s(design);
    pthread_mutex_lock(&j->lock);
    w->cost_s = cost;
    w->start_s = av_progress_now_s();
    w->renewed_s = w->start_s;
    w->lost = 0;
    pthread_mutex_unlock(&j->lock);
    av_hooks hooks = {on_progress, w};
    double t0 = av_progress_now_s();
    int rc = av_run_json(design, strlen(design), &hooks, &result, &e);
    double wall = av_progress_now_s() - t0;

    pthread_mutex_lock(&j->lock);
    int cancelled = w->cancel;
    if (rc != AV_ECANCEL) {
        av_histogram_add(&j->solve_hist, wall);
        av_calibration_add(&j->calibration, cost, wall);
    }
    pthread_mutex_unlock(&j->lock);

    if (rc == AV_ECANCEL && w->lost) { /* the job's row is another daemon's business now */
        av_log_line("job %lld stopped after %.1f s: cancelled or taken over elsewhere",
                    (long long)id, wall);
    } else if (rc == AV_ECANCEL) {
        if (cancelled) {
            av_cache_job_move(db, id, AV_JOB_RUNNING, AV_JOB_CANCELLED, 0.0,
                              "cancelled on request");
            log_end(id, AV_JOB_CANCELLED, wall, "cancelled on request");
        } else { /* shutdown: run it again at the next start */
            av_cache_job_move(db, id, AV_JOB_RUNNING, AV_JOB_QUEUED, 0.0, NULL);
        }
    } else if (rc != AV_OK || !result) {
        char *m = all_messages(NULL, &e, "the solver failed");
        av_cache_job_move(db, id, AV_JOB_RUNNING, AV_JOB_FAILED, 0.0, m ? m : "out of memory");
        log_end(id, AV_JOB_FAILED, wall, m ? m : "out of memory");
        free(m);
    } else {
        store_result(db, id, row.key, result, wall, &e);
    }
cleanup:
    cJSON_Delete(result);
    free(design);
    av_job_row_free(&row);
    av_errors_free(&e);
}

/* Begin job id on w; j->lock held. */
static void take_locked(worker *w, int64_t id) {
    w->job = id;
    w->cancel = 0;
    w->progress = 0.0;
    w->eta_s = -1.0;
    w->cost_s = -1.0;
    w->shown = 0.0;
}

/* The next job id from this daemon's queue into *id; 0 when stopping. */
static int next_local(av_jobs *j, worker *w, int64_t *id) {
    pthread_mutex_lock(&j->lock);
    while (!j->stopping && j->queue.len == 0)
        pthread_cond_wait(&j->wake, &j->lock);
    int go = !j->stopping;
    /* Taken under the lock, so a DELETE finds the job either queued or here. */
    if (go && av_jobq_pop(&j->queue, id)) take_locked(w, *id);
    pthread_mutex_unlock(&j->lock);
    return go;
}

/* The next job claimed from a shared store into *id, waiting for a wake-up or the poll
 * interval while there is none; 0 when stopping. */
static int next_claimed(av_jobs *j, worker *w, av_cache *db, int64_t *id) {
    for (;;) {
        pthread_mutex_lock(&j->lock);
        unsigned long seen = j->wakes;
        int stopping = j->stopping;
        pthread_mutex_unlock(&j->lock);
        if (stopping) return 0;
        if (av_cache_claim(db, av_cache_daemon(), j->lease_s, id) == 1) {
            pthread_mutex_lock(&j->lock);
            take_locked(w, *id);
            pthread_mutex_unlock(&j->lock);
            return 1;
        }
        struct timespec until;
        clock_gettime(CLOCK_REALTIME, &until);
        until.tv_sec += (time_t)AV_CLAIM_POLL_S;
        pthread_mutex_lock(&j->lock);
        while (!j->stopping && j->wakes == seen &&
               pthread_cond_timedwait(&j->wake, &j->lock, &until) == 0)
            ;
        pthread_mutex_unlock(&j->lock);
    }
}

static void *worker_main(void *arg) {
    worker *w = arg;
    av_jobs *j = w->pool;
    av_cache *db = av_cache_thread(j->db_path);
    if (!db) {
        fprintf(stderr, "avanet serve: a worker cannot open %s and stops\n", j->db_path);
        return NULL;
    }
    w->db = db;
    int64_t id = 0;
    while (j->shared ? next_claimed(j, w, db, &id) : next_local(j, w, &id)) {
        if (!w->job) continue;
        solve_one(w, db, id, j->shared);
        pthread_mutex_lock(&j->lock);
        w->job = 0;
        pthread_mutex_unlock(&j->lock);
    }
    return NULL;
}

/* Wake every idle claimer; j->lock held. */
static void wake_locked(av_jobs *j) {
    j->wakes++;
    pthread_cond_broadcast(&j->wake);
}

/* Shared stores: LISTEN on a connection of its own and wake the idle workers at each
 * NOTIFY; a connection that fails is opened again. */
static void *listener_main(void *arg) {
    av_jobs *j = arg;
    av_cache *c = NULL;
    char err[512];
    for (;;) {
        pthread_mutex_lock(&j->lock);
        int stopping = j->stopping;
        pthread_mutex_unlock(&j->lock);
        if (stopping) break;
        if (!c && !(c = av_cache_open(j->db_path, err, sizeof err))) {
            fprintf(stderr, "avanet serve: listener: %s\n", err);
            nanosleep(&(struct timespec){1, 0}, NULL); /* the workers poll meanwhile */
            continue;
        }
        int rc = av_cache_wait(c, AV_LISTEN_WAIT_S);
        if (rc < 0) {
            av_cache_close(c);
            c = NULL;
        } else if (rc > 0) {
            pthread_mutex_lock(&j->lock);
            wake_locked(j);
            pthread_mutex_unlock(&j->lock);
        }
    }
    av_cache_close(c);
    return NULL;
}

static void requeue_one(void *ctx, int64_t id) {
    av_jobs *j = ctx;
    if (av_jobq_push(&j->queue, id) != 0)
        fprintf(stderr, "avanet serve: out of memory re-queueing job %lld\n", (long long)id);
}

av_jobs *av_jobs_start(const char *db_path, int workers, int queue_limit, double lease_s, char *err,
                       int errlen) {
    av_jobs *j = calloc(1, sizeof *j);
    if (!j || !(j->db_path = strdup(db_path)) ||
        !(j->workers = calloc((size_t)workers, sizeof *j->workers))) {
        snprintf(err, (size_t)errlen, "out of memory");
        goto fail;
    }
    pthread_mutex_init(&j->lock, NULL);
    pthread_cond_init(&j->wake, NULL);
    av_jobq_init(&j->queue);
    j->queue_limit = queue_limit;
    j->n_workers = workers;
    j->lease_s = lease_s;

    av_cache *db = av_cache_thread(db_path);
    if (!db || av_cache_requeue(db, requeue_one, j) != 0) {
        snprintf(err, (size_t)errlen, "cannot open or read the database %s", db_path);
        goto fail;
    }
    j->shared = av_cache_shared(db);
    if (j->shared && workers > 0) {
        if (pthread_create(&j->listener, NULL, listener_main, j) != 0) {
            snprintf(err, (size_t)errlen, "cannot start the listener thread");
            goto fail;
        }
        j->listener_started = 1;
    }
    if (j->queue.len)
        fprintf(stderr, "avanet serve: %d job(s) queued from an earlier run\n", j->queue.len);
    for (int i = 0; i < workers; i++) {
        j->workers[i].pool = j;
        if (pthread_create(&j->workers[i].thread, NULL, worker_main, &j->workers[i]) != 0) {
            snprintf(err, (size_t)errlen, "cannot start worker thread %d", i);
            goto fail;
        }
        j->workers[i].started = 1;
    }
    return j;
fail:
    av_jobs_free(j);
    return NULL;
}

/* Whether a job may be queued now; j->lock held. */
static int room_locked(const av_jobs *j) {
    return j->stopping                      ? AV_SUBMIT_STOPPING
           : j->queue.len >= j->queue_limit ? AV_SUBMIT_FULL
                                            : AV_SUBMIT_OK;
}

/* Jobs queued in the whole cluster (shared stores), or -1 when they cannot be counted. */
static int64_t queued_shared(av_jobs *j) {
    int64_t counts[AV_JOB_NSTATES];
    av_cache *db = av_cache_thread(j->db_path);
    return db && av_cache_counts(db, counts) == 0 ? counts[AV_JOB_QUEUED] : -1;
}

int av_jobs_room(av_jobs *j) {
    int64_t queued = j->shared ? queued_shared(j) : 0;
    pthread_mutex_lock(&j->lock);
    int rc = room_locked(j);
    if (rc == AV_SUBMIT_OK && queued >= j->queue_limit) rc = AV_SUBMIT_FULL;
    pthread_mutex_unlock(&j->lock);
    return rc;
}

int av_jobs_submit(av_jobs *j, int64_t id) {
    return av_jobs_submit_all(j, &id, 1);
}

int av_jobs_submit_all(av_jobs *j, const int64_t *ids, int n) {
    pthread_mutex_lock(&j->lock);
    int rc = room_locked(j);
    if (j->shared) { /* the jobs wait in the store, which told every daemon (NOTIFY) */
        if (rc == AV_SUBMIT_OK) wake_locked(j);
        pthread_mutex_unlock(&j->lock);
        return rc;
    }
    for (int i = 0; rc == AV_SUBMIT_OK && i < n; i++)
        if (av_jobq_push(&j->queue, ids[i]) != 0) {
            rc = AV_SUBMIT_NOMEM;
            while (i-- > 0) /* all or none */
                av_jobq_remove(&j->queue, ids[i]);
        }
    if (rc == AV_SUBMIT_OK && n == 1)
        pthread_cond_signal(&j->wake);
    else if (rc == AV_SUBMIT_OK)
        pthread_cond_broadcast(&j->wake);
    pthread_mutex_unlock(&j->lock);
    return rc;
}

int av_jobs_cancel(av_jobs *j, int64_t id) {
    int rc = AV_CANCEL_UNKNOWN;
    pthread_mutex_lock(&j->lock);
    if (av_jobq_remove(&j->queue, id)) {
        rc = AV_CANCEL_DEQUEUED;
    } else {
        for (int i = 0; i < j->n_workers; i++)
            if (j->workers[i].job == id) {
                j->workers[i].cancel = 1;
                rc = AV_CANCEL_SIGNALLED;
            }
    }
    pthread_mutex_unlock(&j->lock);
    return rc;
}

int av_jobs_progress(av_jobs *j, int64_t id, double *progress, double *eta_s) {
    int found = 0;
    pthread_mutex_lock(&j->lock);
    for (int i = 0; i < j->n_workers && !found; i++)
        if (j->workers[i].job == id) {
            worker *w = &j->workers[i];
            av_progress_in in = {av_progress_now_s() - w->start_s,
                                 av_calibration_apply(&j->calibration, w->cost_s), w->progress,
                                 w->eta_s};
            *eta_s = av_progress_update(&in, &w->shown);
            *progress = w->shown;
            found = 1;
        }
    pthread_mutex_unlock(&j->lock);
    return found;
}

void av_jobs_stats_get(av_jobs *j, av_jobs_stats *s) {
    int64_t queued = j->shared ? queued_shared(j) : 0;
    pthread_mutex_lock(&j->lock);
    s->queue_depth = j->shared ? (int)(queued > 0 ? queued : 0) : j->queue.len;
    s->queue_limit = j->queue_limit;
    s->workers = j->n_workers;
    s->busy = 0;
    for (int i = 0; i < j->n_workers; i++)
        s->busy += j->workers[i].job != 0;
    s->solve = j->solve_hist;
    pthread_mutex_unlock(&j->lock);
}

void av_jobs_stop(av_jobs *j) {
    if (!j || !j->workers) return;
    pthread_mutex_lock(&j->lock);
    j->stopping = 1;
    pthread_cond_broadcast(&j->wake);
    pthread_mutex_unlock(&j->lock);
    for (int i = 0; i < j->n_workers; i++)
        if (j->workers[i].started) pthread_join(j->workers[i].thread, NULL);
    for (int i = 0; i < j->n_workers; i++)
        j->workers[i].started = 0;
    if (j->listener_started) pthread_join(j->listener, NULL);
    j->listener_started = 0;
}

void av_jobs_free(av_jobs *j) {
    if (!j) return;
    if (j->workers) {
        av_jobs_stop(j);
        pthread_cond_destroy(&j->wake);
        pthread_mutex_destroy(&j->lock);
        av_jobq_free(&j->queue);
    }
    free(j->workers);
    free(j->db_path);
    free(j);
}
