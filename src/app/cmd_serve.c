/*
 * cmd_serve.c — avanet serve: options, start-up and orderly shutdown of the design service.
 *
 * Shutdown (SIGINT, SIGTERM): stop accepting connections, answer 503 to requests still
 * arriving on open ones, let running solves stop at their next step and return to
 * "queued", close the HTTP side, checkpoint the WAL and exit 0. Signals are blocked in
 * every thread and taken by sigwait() in this one, so no handler runs inside a worker.
 */
#define _XOPEN_SOURCE 700 /* realpath */
#include <errno.h>
#include <limits.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cache.h"
#include "commands.h"
#include "logline.h"
#include "serve.h"

/* Client addresses the rate limit tracks at once (the least recently seen gives way). */
#define AV_RATE_CLIENTS 1024

static void usage(void) {
    fputs("usage: avanet serve [--listen 127.0.0.1] [--port 8080] [--db avanet.db] [--web web]\n"
          "                    [--workers N] [--token-file F] [--budget-s S] [--queue N]\n"
          "                    [--cases DIR] [--timeout-s S] [--keep-jobs N] [--keep-days D]\n"
          "                    [--max-db-mb M] [--rate-per-min R]\n",
          stderr);
}

static int parse_int(const char *s, int lo, int hi, int *out) {
    char *end = NULL;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno || !*s || *end || v < lo || v > hi) return -1;
    *out = (int)v;
    return 0;
}

/* A real number in [lo, hi]. */
static int parse_real(const char *s, double lo, double hi, double *out) {
    char *end = NULL;
    double v = strtod(s, &end);
    if (!*s || *end || !(v >= lo && v <= hi)) return -1;
    *out = v;
    return 0;
}

static int parse_args(int argc, char **argv, av_serve_config *c) {
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    *c = (av_serve_config){
        .listen = "127.0.0.1",
        .port = 8080,
        .db_path = "avanet.db",
        .web_dir = "web",
        .cases_dir = "cases",
        .workers = cores > 0 ? (int)cores : 1,
        .queue_limit = 64,
        .budget_s = 3600.0,
        .http_threads = cores > 2 ? (cores < 4 ? (int)cores : 4) : 2,
        .conn_limit = 256,
        .per_ip_limit = 64,
        .timeout_s = 30,
        .keep_jobs = 10000,
        .keep_days = 30,
        .max_db_mb = 1024,
        .rate_per_min = 60,
    };
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        int bad = 0;
        if (!v) {
            fprintf(stderr, "avanet serve: %s needs a value\n", a);
            return -1;
        }
        if (strcmp(a, "--listen") == 0)
            c->listen = v;
        else if (strcmp(a, "--port") == 0)
            bad = parse_int(v, 0, 65535, &c->port);
        else if (strcmp(a, "--db") == 0)
            c->db_path = v;
        else if (strcmp(a, "--web") == 0)
            c->web_dir = v;
        else if (strcmp(a, "--cases") == 0)
            c->cases_dir = v;
        else if (strcmp(a, "--token-file") == 0)
            c->token_file = v;
        else if (strcmp(a, "--workers") == 0)
            bad = parse_int(v, 1, 256, &c->workers);
        else if (strcmp(a, "--queue") == 0)
            bad = parse_int(v, 1, 1000000, &c->queue_limit);
        else if (strcmp(a, "--timeout-s") == 0) /* 0 would be libmicrohttpd's "never" */
            bad = parse_int(v, 1, 86400, &c->timeout_s);
        else if (strcmp(a, "--keep-jobs") == 0)
            bad = parse_int(v, 1, 100000000, &c->keep_jobs);
        else if (strcmp(a, "--budget-s") == 0)
            bad = parse_real(v, 0, 1e12, &c->budget_s) || c->budget_s == 0;
        else if (strcmp(a, "--keep-days") == 0)
            bad = parse_real(v, 0, 36500, &c->keep_days) || c->keep_days == 0;
        else if (strcmp(a, "--max-db-mb") == 0) /* 0: no limit */
            bad = parse_real(v, 0, 1e9, &c->max_db_mb);
        else if (strcmp(a, "--rate-per-min") == 0)
            bad = parse_real(v, 0, 1e9, &c->rate_per_min) || c->rate_per_min == 0;
        else {
            fprintf(stderr, "avanet serve: unknown option %s\n", a);
            return -1;
        }
        if (bad) {
            fprintf(stderr, "avanet serve: bad value for %s: %s\n", a, v);
            return -1;
        }
        i++;
    }
    return 0;
}

/* The token is the file's first line without surrounding white space; it must not be empty. */
static char *read_token(const char *path) {
    size_t len = 0;
    char *t = av_read_file(path, &len);
    if (!t) return NULL;
    size_t start = strspn(t, " \t\r\n");
    size_t n = strcspn(t + start, " \t\r\n");
    memmove(t, t + start, n);
    t[n] = '\0';
    if (n == 0) {
        free(t);
        return NULL;
    }
    return t;
}

int av_cmd_serve(int argc, char **argv) {
    av_server s;
    char err[512];
    int rc = AV_EXIT_INTERNAL, sig = 0;
    sigset_t set;

    memset(&s, 0, sizeof s);
    if (argc > 1 && (strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "--help") == 0)) {
        usage();
        return AV_EXIT_OK;
    }
    if (parse_args(argc, argv, &s.cfg) != 0) {
        usage();
        return AV_EXIT_INPUT;
    }
    if (s.cfg.token_file && !(s.token = read_token(s.cfg.token_file))) {
        fprintf(stderr, "avanet serve: --token-file %s: missing or empty\n", s.cfg.token_file);
        return AV_EXIT_INPUT;
    }
    if (s.cfg.web_dir && !realpath(s.cfg.web_dir, s.web_root)) {
        fprintf(stderr, "avanet serve: --web %s not found; no web page is served\n", s.cfg.web_dir);
        s.web_root[0] = '\0';
    }
    s.examples = av_examples_load(s.cfg.cases_dir);
    s.started_s = av_mono_s();
    s.started_wall_s = av_wall_s();
    if (!(s.rate = av_ratelimit_new(s.cfg.rate_per_min, AV_RATE_CLIENTS))) {
        fprintf(stderr, "avanet serve: out of memory\n");
        goto cleanup;
    }

    /* Before any thread exists, so that every thread inherits the mask. */
    signal(SIGPIPE, SIG_IGN);
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set, NULL);

    s.jobs = av_jobs_start(s.cfg.db_path, s.cfg.workers, s.cfg.queue_limit, err, sizeof err);
    if (!s.jobs) {
        fprintf(stderr, "avanet serve: %s\n", err);
        goto cleanup;
    }
    av_cache *store = av_cache_thread(s.cfg.db_path);
    int64_t pruned = 0;
    if (store && av_cache_prune(store, s.cfg.keep_jobs, s.cfg.keep_days * 86400.0, &pruned) == 0 &&
        pruned > 0)
        fprintf(stderr, "avanet serve: retention: %lld finished job(s) removed\n",
                (long long)pruned);
    if (av_server_start(&s, err, sizeof err) != 0) {
        fprintf(stderr, "avanet serve: %s\n", err);
        goto cleanup;
    }
    fprintf(
        stderr,
        "avanet serve: listening on http://%s:%d (db %s, %d workers, queue %d, budget %g s%s)\n",
        s.cfg.listen, s.cfg.port, s.cfg.db_path, s.cfg.workers, s.cfg.queue_limit, s.cfg.budget_s,
        s.token ? ", token required" : "");
    if (sigwait(&set, &sig) != 0) goto cleanup;
    fprintf(stderr, "avanet serve: %s: shutting down\n", sig == SIGINT ? "SIGINT" : "SIGTERM");
    rc = AV_EXIT_OK;
cleanup:
    atomic_store(&s.stopping, 1);
    av_server_quiesce(&s);
    av_jobs_stop(s.jobs); /* the HTTP side still answers (503) while solves wind down */
    av_server_stop(&s);
    av_jobs_free(s.jobs);
    av_cache *db = av_cache_thread(s.cfg.db_path);
    if (db && av_cache_checkpoint(db) != 0 && rc == AV_EXIT_OK) rc = AV_EXIT_INTERNAL;
    av_cache_thread_release();
    free(s.token);
    free(s.examples);
    av_ratelimit_free(s.rate);
    return rc;
}
