/*
 * serve.h — the design service (avanet serve, API.md "HTTP"): its configuration, shared
 * state, and the split between the HTTP transport (server.c, libmicrohttpd) and the API
 * handlers (api.c), which see a request and fill a response without knowing about sockets.
 */
#ifndef AVANET_SERVE_H
#define AVANET_SERVE_H

#include <limits.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>

#include <cjson/cJSON.h>

#include "jobs.h"
#include "metrics.h"
#include "ratelimit.h"
#include "route.h"

/** Largest request body accepted, bytes (413 beyond). */
#define AV_BODY_LIMIT (1024 * 1024)

/* Retry-After of 429, 503 and 507, s: a full queue frees a place when a solve starts; shutdown
 * lasts until the running solves reach their next step; a full store until the retention frees
 * rows. */
#define AV_RETRY_QUEUE_S 5
#define AV_RETRY_STOPPING_S 10
#define AV_RETRY_STORAGE_S 600

typedef struct av_serve_config {
    const char *listen;     /**< address to bind, default 127.0.0.1 */
    int port;               /**< 0: any free port (printed at start) */
    const char *db_path;    /**< SQLite file, or a PostgreSQL URI (cache.h) */
    double lease_s;         /**< PostgreSQL: the lease on a job a worker claims, s */
    const char *web_dir;    /**< static files; NULL or missing: none served */
    const char *cases_dir;  /**< example designs for GET /api/v1/examples */
    const char *token_file; /**< NULL: no authentication */
    int workers;            /**< solver threads */
    int queue_limit;        /**< waiting jobs before 429 */
    double budget_s;        /**< largest accepted cost estimate, s (av_design_cost_s) */
    int http_threads;       /**< libmicrohttpd thread pool */
    int conn_limit;         /**< simultaneous connections */
    int per_ip_limit;       /**< simultaneous connections per client address */
    int timeout_s;          /**< idle connection timeout */
    int keep_jobs;          /**< retention: finished jobs kept beyond, newest first */
    double keep_days;       /**< retention: finished jobs and unused results kept, days */
    double max_db_mb;       /**< new solves refused (507) once the store holds this; 0: none */
    double rate_per_min;    /**< submissions a minute per client address (429 beyond) */
} av_serve_config;

typedef struct av_server {
    av_serve_config cfg;
    char web_root[PATH_MAX]; /**< realpath of cfg.web_dir; "" when none */
    char *token;             /**< bearer token; NULL when none; owned */
    char *examples;          /**< JSON text of GET /api/v1/examples; owned */
    av_jobs *jobs;
    void *daemon; /**< struct MHD_Daemon */
    atomic_int stopping;
    atomic_llong cache_hits, cache_misses;
    atomic_llong responses[AV_CODE_MAX - AV_CODE_MIN + 1]; /**< by status code */
    atomic_llong submissions;                              /**< jobs stored, for pruning */
    av_ratelimit *rate;
    double started_s;      /**< CLOCK_MONOTONIC at start */
    double started_wall_s; /**< Unix time at start */
} av_server;

/** A request as the handlers see it; all borrowed. */
typedef struct av_request {
    const char *method, *path;
    av_route_hit hit;
    const char *body; /**< NUL-terminated, body_len bytes */
    size_t body_len;
    const char *format, *limit; /**< query arguments, NULL when absent */
    const char *client;         /**< the client's address as text ("" when unknown) */
    const char *if_none_match, *if_modified_since; /**< conditional headers, NULL when absent */
} av_request;

/** What a handler answers: a body it allocated, or an open file. */
typedef struct av_response {
    unsigned status;
    char *body; /**< malloc'd; the transport frees it */
    size_t len;
    const char *type; /**< Content-Type (static) */
    int fd;           /**< >= 0: send this file of fd_size bytes instead of body */
    uint64_t fd_size;
    char allow[64];        /**< Allow header for 405 */
    char location[64];     /**< Location header for 202 */
    char disposition[128]; /**< Content-Disposition for downloads */
    int auth_challenge;    /**< add WWW-Authenticate (401) */
    int retry_after_s;     /**< > 0: Retry-After header (429, 503, 507) */
    char etag[96];         /**< strong validator, quoted; "" when none */
    int64_t last_modified; /**< > 0: Last-Modified (Unix seconds) */
    const char *cache;     /**< Cache-Control; NULL: the default (no-store for the API) */
} av_response;

/** Monotonic clock, s. */
double av_mono_s(void);

/**
 * Fill resp with the API's error shape {"error": {"code", "message", "path"}}.
 * path is a JSON Pointer ("" when the error concerns no field).
 */
void av_api_error(av_response *resp, unsigned status, const char *code, const char *path,
                  const char *fmt, ...) __attribute__((format(printf, 5, 6)));

/** Answer with a JSON object (deleted here); 500 when it is NULL or cannot be printed. */
void av_api_reply_json(av_response *resp, unsigned status, cJSON *obj);

/**
 * The ?limit= of a list (1..max) into *limit, which keeps its default when absent.
 * Returns 1, or answers 400 and returns 0.
 */
int av_api_limit(const av_request *req, av_response *resp, long max, long *limit);

/** Answer one routed request (req->hit from av_route_match()). */
void av_api_handle(av_server *s, const av_request *req, av_response *resp);

/**
 * The JSON text of GET /api/v1/examples from the designs (*.json files) in dir and
 * in dir/reference: {"examples": [{"name", "description", "design"}]}. A missing
 * directory gives an empty list; unreadable files are skipped with a note on stderr.
 * Returns a string the caller frees, or NULL when memory ran out.
 */
char *av_examples_load(const char *dir);

/** The OpenAPI 3 document of the API (docs/openapi.json, built in), NUL-terminated. */
const char *av_openapi_text(void);

/** Start listening (libmicrohttpd). Returns 0, or -1 with a message in err. */
int av_server_start(av_server *s, char *err, int errlen);
/** Stop accepting new connections (open ones get 503 from the handlers). */
void av_server_quiesce(av_server *s);
/** Close every connection and stop the HTTP threads. */
void av_server_stop(av_server *s);

#endif
