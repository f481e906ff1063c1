/*
 * fuzz_http.c — libFuzzer target for the HTTP request handling below the socket.
 *
 * The input is a request as it arrives on the wire, "METHOD TARGET HTTP/1.1\r\n", header
 * lines, an empty line, the body; the harness splits it the way libmicrohttpd does (query
 * arguments apart, percent-decoding through the daemon's own callback) and then takes the
 * daemon's path: av_http_precheck, the body limit, av_api_handle. The service behind it is
 * real, with no solver threads (jobs only queue), an in-memory SQLite store holding one
 * solved design (so results, CSV and VTK exports are reachable), and a bearer token.
 *
 * Traps when an answer breaks the API contract: a status outside 200..599, a 5xx, or an
 * error (4xx) whose body is not {"error": {"code", "message", "path"}} with path "" or a
 * JSON Pointer.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "avanet/design.h"
#include "cache.h"
#include "commands.h"
#include "request.h"
#include "serve.h"

#define TOKEN "fuzz-token"
#define REFERENCE "cases/reference/column_one_layer.json"

static av_server server;

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Store one solved design so that GET .../result and its exports have something to say. */
static void store_reference(void) {
    size_t len = 0;
    char *text = av_read_file(REFERENCE, &len);
    cJSON *result = NULL, *root = NULL;
    av_errors e;
    av_errors_init(&e);
    if (!text) {
        fprintf(stderr, "fuzz_http: %s not found (run from the repository root)\n", REFERENCE);
        goto cleanup;
    }
    if (av_run_json(text, len, NULL, &result, &e) != AV_OK) goto cleanup;
    root = av_json_parse(text, len, &e);
    char *canon = root ? av_design_canonical(root, &e) : NULL;
    char *out = cJSON_PrintUnformatted(result);
    char key[65];
    int64_t id = 0;
    av_cache *db = av_cache_thread(server.cfg.db_path);
    if (canon && out && db) {
        av_design_key(canon, key);
        av_job_new job = {key, "reference", text, AV_JOB_QUEUED, 0, NULL};
        av_result_new done = {key, out, 0.1, AV_JOB_DONE, NULL, 1};
        if (av_cache_job_insert(db, &job, &id) == 0) av_cache_job_finish(db, id, &done);
    }
    free(canon);
    free(out);
cleanup:
    cJSON_Delete(result);
    cJSON_Delete(root);
    av_errors_free(&e);
    free(text);
}

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc;
    (void)argv;
    char err[256];
    server.cfg = (av_serve_config){
        .listen = "127.0.0.1",
        .db_path = ":memory:",
        .workers = 0,
        .queue_limit = 8,
        .budget_s = 3600.0,
    };
    server.token = strdup(TOKEN);
    server.examples = strdup("{\"examples\":[]}");
    server.started_s = av_mono_s();
    server.jobs =
        av_jobs_start(server.cfg.db_path, 0, server.cfg.queue_limit, 30.0, err, sizeof err);
    if (!server.jobs) {
        fprintf(stderr, "fuzz_http: %s\n", err);
        abort();
    }
    store_reference();
    return 0;
}

/* The next line of [*p, end) without its CR LF, NUL-terminated in a copy (caller frees). */
static char *next_line(const char **p, const char *end) {
    const char *s = *p, *nl = memchr(s, '\n', (size_t)(end - s));
    const char *stop = nl ? nl : end;
    *p = nl ? nl + 1 : end;
    size_t n = (size_t)(stop - s);
    if (n && s[n - 1] == '\r') n--;
    char *out = malloc(n + 1);
    if (!out) abort();
    memcpy(out, s, n);
    out[n] = '\0';
    return out;
}

/* The first value of argument name in a query "a=1&b=2", decoded (into buf). */
static const char *query_arg(const char *query, const char *name, char *buf, size_t n) {
    size_t len = strlen(name);
    for (const char *q = query; q && *q; q = strchr(q, '&') ? strchr(q, '&') + 1 : NULL) {
        if (strncmp(q, name, len) != 0 || (q[len] != '=' && q[len] != '&' && q[len] != '\0'))
            continue;
        const char *v = q[len] == '=' ? q + len + 1 : q + len;
        size_t vn = strcspn(v, "&");
        if (vn >= n) vn = n - 1;
        memcpy(buf, v, vn);
        buf[vn] = '\0';
        av_url_unescape(buf);
        return buf;
    }
    return NULL;
}

static void check_answer(const av_response *resp) {
    if (resp->status < 200 || resp->status > 599 || resp->status >= 500) __builtin_trap();
    if (resp->status < 400) return;
    cJSON *root = cJSON_ParseWithLength(resp->body, resp->len);
    const cJSON *err = cJSON_GetObjectItemCaseSensitive(root, "error");
    const cJSON *code = cJSON_GetObjectItemCaseSensitive(err, "code");
    const cJSON *msg = cJSON_GetObjectItemCaseSensitive(err, "message");
    const cJSON *path = cJSON_GetObjectItemCaseSensitive(err, "path");
    if (!cJSON_IsString(code) || !cJSON_IsString(msg) || !msg->valuestring[0] ||
        !cJSON_IsString(path) || (path->valuestring[0] && path->valuestring[0] != '/'))
        __builtin_trap();
    cJSON_Delete(root);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    const char *p = (const char *)data, *end = p + size;
    char *line = next_line(&p, end);
    char *headers[3] = {NULL, NULL, NULL};
    static const char *const names[3] = {"Content-Type", "Authorization", "Content-Length"};
    /* libmicrohttpd answers malformed request lines itself (400) before any callback. */
    char *sp1 = strchr(line, ' '), *sp2 = sp1 ? strchr(sp1 + 1, ' ') : NULL;
    if (!sp1 || !sp2 || sp1 == line || sp2 == sp1 + 1) goto cleanup;
    *sp1 = *sp2 = '\0';
    char method[16];
    snprintf(method, sizeof method, "%s", line);
    char *target = sp1 + 1, *query = strchr(target, '?');
    if (query) *query++ = '\0';
    av_url_unescape(target);
    while (p < end) {
        char *h = next_line(&p, end);
        if (!h[0]) {
            free(h);
            break;
        }
        for (int i = 0; i < 3; i++) {
            size_t n = strlen(names[i]);
            if (!headers[i] && strncasecmp(h, names[i], n) == 0 && h[n] == ':') {
                const char *v = h + n + 1;
                while (*v == ' ' || *v == '\t')
                    v++;
                headers[i] = strdup(v);
            }
        }
        free(h);
    }
    av_http_headers hh = {headers[0], headers[1], headers[2], NULL, 0};
    av_response resp = {.fd = -1};
    av_route_hit hit;
    if (!av_http_precheck(&server, method, target, &hh, &hit, &resp)) {
        size_t len = (size_t)(end - p);
        if (len > AV_BODY_LIMIT) {
            av_api_error(&resp, 413, "body_too_large", "", "the body exceeds 1 MiB");
        } else {
            char *body = malloc(len + 1);
            char fmt[64], lim[64];
            if (!body) abort();
            memcpy(body, p, len);
            body[len] = '\0';
            av_request req = {
                .method = method,
                .path = target,
                .hit = hit,
                .body = body,
                .body_len = len,
                .format = query_arg(query, "format", fmt, sizeof fmt),
                .limit = query_arg(query, "limit", lim, sizeof lim),
            };
            av_api_handle(&server, &req, &resp);
            free(body);
        }
    }
    check_answer(&resp);
    free(resp.body);
    if (resp.fd >= 0) close(resp.fd);
cleanup:
    for (int i = 0; i < 3; i++)
        free(headers[i]);
    free(line);
    return 0;
}
