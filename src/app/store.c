/*
 * store.c — the functions of cache.h, through the table of the store a connection belongs
 * to (store.h), and each thread's own connection.
 */
#include <pthread.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cache.h"
#include "store.h"

int av_cache_is_pg(const char *where) {
    return strncmp(where, "postgresql://", 13) == 0 || strncmp(where, "postgres://", 11) == 0;
}

av_cache *av_cache_open(const char *where, char *err, int errlen) {
    err[0] = '\0';
    return (av_cache_is_pg(where) ? &av_store_pg : &av_store_sqlite)->open(where, err, errlen);
}

void av_cache_close(av_cache *c) {
    if (c) c->ops->close(c);
}

const char *av_cache_storage(const av_cache *c) {
    return c->ops->name;
}

int av_cache_shared(const av_cache *c) {
    return c->ops->shared;
}

int av_cache_checkpoint(av_cache *c) {
    return c->ops->checkpoint(c);
}

static pthread_key_t thread_key;
static pthread_once_t thread_once = PTHREAD_ONCE_INIT;

static void thread_close(void *p) {
    av_cache_close(p);
}
static void thread_key_make(void) {
    pthread_key_create(&thread_key, thread_close);
}

av_cache *av_cache_thread(const char *where) {
    pthread_once(&thread_once, thread_key_make);
    av_cache *c = pthread_getspecific(thread_key);
    if (c) return c;
    char err[512];
    c = av_cache_open(where, err, sizeof err);
    if (!c) {
        fprintf(stderr, "avanet serve: %s\n", err);
        return NULL;
    }
    pthread_setspecific(thread_key, c);
    return c;
}

void av_cache_thread_release(void) {
    pthread_once(&thread_once, thread_key_make);
    av_cache_close(pthread_getspecific(thread_key));
    pthread_setspecific(thread_key, NULL);
}

int av_cache_result_get(av_cache *c, const char *key, char **json) {
    return c->ops->result_get(c, key, json);
}

int av_cache_result_state(av_cache *c, const char *key, av_job_state *state, char **message) {
    return c->ops->result_state(c, key, state, message);
}

int av_cache_job_insert(av_cache *c, const av_job_new *job, int64_t *id) {
    return c->ops->job_insert(c, job, id);
}

int av_cache_job_delete(av_cache *c, int64_t id) {
    return c->ops->job_delete(c, id);
}

int av_cache_job_get(av_cache *c, int64_t id, av_job_row *row) {
    return c->ops->job_get(c, id, row);
}

int av_cache_job_design(av_cache *c, int64_t id, char **design) {
    return c->ops->job_design(c, id, design);
}

int av_cache_job_move(av_cache *c, int64_t id, av_job_state from, av_job_state to, double progress,
                      const char *message) {
    return c->ops->job_move(c, id, from, to, progress, message);
}

int av_cache_job_finish(av_cache *c, int64_t id, const av_result_new *r) {
    return c->ops->job_finish(c, id, r);
}

int av_cache_prune(av_cache *c, int keep_jobs, double max_age_s, int64_t *removed) {
    return c->ops->prune(c, keep_jobs, max_age_s, removed);
}

int av_cache_size(av_cache *c, int64_t *bytes) {
    return c->ops->size(c, bytes);
}

int av_cache_jobs_recent(av_cache *c, int limit, void (*fn)(void *ctx, const av_job_row *row),
                         void *ctx) {
    return c->ops->jobs_recent(c, limit, fn, ctx);
}

int av_cache_requeue(av_cache *c, void (*fn)(void *ctx, int64_t id), void *ctx) {
    return c->ops->requeue(c, fn, ctx);
}

int av_cache_counts(av_cache *c, int64_t counts[AV_JOB_NSTATES]) {
    return c->ops->counts(c, counts);
}

/* The shared-store functions fail loudly on a store that has none (a caller's bug). */
static int unshared(const av_cache *c, const char *what) {
    fprintf(stderr, "avanet serve: %s: %s is not a shared store\n", what, c->ops->name);
    return -1;
}

int av_cache_claim(av_cache *c, const char *owner, double lease_s, int64_t *id) {
    return c->ops->claim ? c->ops->claim(c, owner, lease_s, id) : unshared(c, "claim");
}

int av_cache_renew(av_cache *c, int64_t id, const char *owner, double lease_s, double progress,
                   double eta_s) {
    return c->ops->renew ? c->ops->renew(c, id, owner, lease_s, progress, eta_s)
                         : unshared(c, "renew");
}

int av_cache_wait(av_cache *c, double timeout_s) {
    return c->ops->wait ? c->ops->wait(c, timeout_s) : unshared(c, "wait");
}

static char daemon_id[320];
static pthread_once_t daemon_once = PTHREAD_ONCE_INIT;

static void daemon_make(void) {
    char host[256] = "localhost";
    gethostname(host, sizeof host - 1);
    host[sizeof host - 1] = '\0';
    snprintf(daemon_id, sizeof daemon_id, "%s:%ld:%lld", host, (long)getpid(),
             (long long)time(NULL));
}

const char *av_cache_daemon(void) {
    pthread_once(&daemon_once, daemon_make);
    return daemon_id;
}
