/*
 * cmd_serve.c — avanet serve: options, start-up and orderly shutdown of the design service.
 *
 * Shutdown (SIGINT, SIGTERM): stop accepting connections, answer 503 to requests still
 * arriving on open ones, let running solves stop at their next step and return to
 * "queued", close the HTTP side, checkpoint the WAL and exit 0. The signals are blocked in
 * every thread the service starts, so no handler runs inside a worker; their handler only
 * writes the signal's number to a pipe this thread reads. (sigwait() alone is not enough:
 * OpenBLAS starts its threads when it is loaded, before main, with the signals open, and
 * one of them took SIGTERM's default action, killing the daemon mid-shutdown.)
 */
#define _XOPEN_SOURCE 700 /* realpath */
#include <errno.h>
#include <limits.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <arpa/inet.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cache.h"
#include "commands.h"
#include "dblock.h"
#include "logline.h"
#include "serve.h"

/* Client addresses the rate limit tracks at once (the least recently seen gives way). */
#define AV_RATE_CLIENTS 1024

const av_command_help av_help_serve = {
    .name = "serve",
    .synopsis = "[OPTION]...",
    .summary = "Serve the design API (API.md \"HTTP\") and the web page over HTTP",
    .description =
        "Jobs and results live in the SQLite file --db (one daemon per file), or in a\n"
        "PostgreSQL database that any number of daemons share (--db postgresql://...,\n"
        "docs/storage.md); a design solved before is answered from it. SIGINT or SIGTERM stops the "
        "service in order (running solves go back to\n"
        "\"queued\" and resume at the next start). The page and the examples are looked for\n"
        "in ../share/avanet/ beside the binary (an installed avanet), else in ./web and\n"
        "./cases (the source tree).\n",
    .options =
        (const av_option[]){
            {"--listen", "ADDR", "IPv4 or IPv6 address to bind (default 127.0.0.1)"},
            {"--port", "N", "TCP port, 0 for any free one (default 8080)"},
            {"--db", "DB", "SQLite file or postgresql:// URI of the jobs (default avanet.db)"},
            {"--lease-s", "S", "PostgreSQL: a claimed job's lease, 1 to 3600 s (default 30)"},
            {"--web", "DIR", "static files of the page at / (default: see above)"},
            {"--cases", "DIR", "example designs for /api/v1/examples (default: see above)"},
            {"--workers", "N", "solver threads, 1 to 256 (default: the number of cores)"},
            {"--queue", "N", "waiting jobs before 429 queue_full (default 64)"},
            {"--budget-s", "S", "largest estimated cost of a design, s (default 3600)"},
            {"--token-file", "FILE", "POST and DELETE need 'Bearer TOKEN', FILE's first line"},
            {"--timeout-s", "S", "close a connection idle this long, 1 to 86400 (default 30)"},
            {"--keep-jobs", "N", "finished jobs kept, the oldest pruned first (default 10000)"},
            {"--keep-days", "D", "finished jobs older than D days are pruned (default 30)"},
            {"--max-db-mb", "M", "refuse new solves with 507 past M MB of store, 0 none (1024)"},
            {"--rate-per-min", "R", "submissions per minute per client before 429 (default 60)"},
            {0},
        },
};

/* dir/name when it is a directory, into out; 0 if not. */
static int is_dir_in(const char *dir, const char *name, char *out, size_t n) {
    struct stat st;
    int len = snprintf(out, n, "%s/%s", dir, name);
    return len > 0 && (size_t)len < n && stat(out, &st) == 0 && S_ISDIR(st.st_mode);
}

/* The default of --web or --cases: SHARE/name of an installed avanet (SHARE being
 * ../share/avanet from the binary's directory, as `make install` lays it out), else name in
 * the working directory (the source tree). */
static const char *default_dir(const char *name, char *out, size_t n) {
    char exe[PATH_MAX], share[PATH_MAX];
    ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (len <= 0) return name;
    exe[len] = '\0';
    char *slash = strrchr(exe, '/');
    if (!slash) return name;
    *slash = '\0';
    if ((size_t)snprintf(share, sizeof share, "%s/../share/avanet", exe) >= sizeof share)
        return name;
    return is_dir_in(share, name, out, n) ? out : name;
}

/* 1 when s is an IPv4 or IPv6 address as the server binds it (server.c). */
static int is_address(const char *s) {
    struct in6_addr a;
    return inet_pton(AF_INET, s, &a) == 1 || inet_pton(AF_INET6, s, &a) == 1;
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

/* The defaults' paths live in defaults (two PATH_MAX buffers), which must outlive c. */
static int parse_args(int argc, char **argv, av_serve_config *c, char defaults[2][PATH_MAX]) {
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    *c = (av_serve_config){
        .listen = "127.0.0.1",
        .port = 8080,
        .db_path = "avanet.db",
        .lease_s = 30,
        .web_dir = default_dir("web", defaults[0], PATH_MAX),
        .cases_dir = default_dir("cases", defaults[1], PATH_MAX),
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
    for (int i = 1; i < argc; i += 2) { /* every option takes a value */
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        int bad = 0;
        if (a[0] != '-') return av_usage_error(&av_help_serve, "unexpected argument %s", a);
        if (!v) return av_usage_error(&av_help_serve, "%s needs a value", a);
        if (strcmp(a, "--listen") == 0) {
            c->listen = v;
            if (!is_address(v))
                return av_usage_error(&av_help_serve, "--listen %s is not an IPv4 or IPv6 address",
                                      v);
        } else if (strcmp(a, "--port") == 0)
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
        else if (strcmp(a, "--lease-s") == 0)
            bad = parse_real(v, 1, 3600, &c->lease_s);
        else if (strcmp(a, "--rate-per-min") == 0)
            bad = parse_real(v, 0, 1e9, &c->rate_per_min) || c->rate_per_min == 0;
        else
            return av_usage_error(&av_help_serve, "unknown option %s", a);
        if (bad) return av_usage_error(&av_help_serve, "bad value for %s: %s", a, v);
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

/* The stop signals' pipe: written by the handler, read by av_cmd_serve's thread. */
static int stop_pipe[2] = {-1, -1};

static void on_stop_signal(int sig) {
    unsigned char b = (unsigned char)sig;
    ssize_t n = write(stop_pipe[1], &b, 1); /* async-signal-safe; a full pipe has one already */
    (void)n;
}

int av_cmd_serve(int argc, char **argv) {
    av_server s;
    char err[512];
    int rc = AV_EXIT_INTERNAL, sig = 0, lock_fd = -1, pg = 0;
    sigset_t set;

    char defaults[2][PATH_MAX]; /* s.cfg points into it */

    memset(&s, 0, sizeof s);
    if (parse_args(argc, argv, &s.cfg, defaults) != 0) return AV_EXIT_INPUT;
    pg = av_cache_is_pg(s.cfg.db_path);
    if (s.cfg.token_file && !(s.token = read_token(s.cfg.token_file)))
        return av_usage_error(&av_help_serve, "--token-file %s: missing or empty",
                              s.cfg.token_file);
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

    /* Before the service's threads exist, so that each inherits the mask. */
    signal(SIGPIPE, SIG_IGN);
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    if (pipe(stop_pipe) != 0) {
        perror("avanet serve: pipe");
        return AV_EXIT_INTERNAL;
    }
    struct sigaction sa = {.sa_handler = on_stop_signal};
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    pthread_sigmask(SIG_BLOCK, &set, NULL);

    int locked = pg ? AV_DBLOCK_OK : av_dblock_take(s.cfg.db_path, &lock_fd, err, sizeof err);
    if (locked != AV_DBLOCK_OK) {
        fprintf(stderr, "avanet serve: %s\n", err);
        rc = locked == AV_DBLOCK_HELD ? AV_EXIT_DB_IN_USE : AV_EXIT_INTERNAL;
        goto cleanup;
    }
    s.jobs = av_jobs_start(s.cfg.db_path, s.cfg.workers, s.cfg.queue_limit, s.cfg.lease_s, err,
                           sizeof err);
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
        s.cfg.listen, s.cfg.port, pg ? "postgresql" : s.cfg.db_path, s.cfg.workers,
        s.cfg.queue_limit, s.cfg.budget_s, s.token ? ", token required" : "");
    if (pg) /* the URI is not printed: it may hold a password */
        fprintf(stderr, "avanet serve: daemon %s, leases of %g s\n", av_cache_daemon(),
                s.cfg.lease_s);
    pthread_sigmask(SIG_UNBLOCK, &set, NULL);
    unsigned char got = 0;
    ssize_t n;
    while ((n = read(stop_pipe[0], &got, 1)) < 0 && errno == EINTR)
        ;
    if (n != 1) goto cleanup;
    sig = got;
    fprintf(stderr, "avanet serve: %s: shutting down\n", sig == SIGINT ? "SIGINT" : "SIGTERM");
    rc = AV_EXIT_OK;
cleanup:
    atomic_store(&s.stopping, 1);
    av_server_quiesce(&s);
    av_jobs_stop(s.jobs); /* the HTTP side still answers (503) while solves wind down */
    av_server_stop(&s);
    av_jobs_free(s.jobs);
    if (lock_fd >= 0 || pg) { /* leave the store checkpointed */
        av_cache *db = av_cache_thread(s.cfg.db_path);
        if (db && av_cache_checkpoint(db) != 0 && rc == AV_EXIT_OK) rc = AV_EXIT_INTERNAL;
        av_cache_thread_release();
        if (lock_fd >= 0) close(lock_fd);
    }
    free(s.token);
    free(s.examples);
    av_ratelimit_free(s.rate);
    return rc;
}
