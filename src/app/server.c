/*
 * server.c — the HTTP transport of avanet serve on libmicrohttpd (STACK.md): binding,
 * limits, body collection, authentication, content type, access log; the answers
 * themselves come from api.c.
 *
 * Checks that need no body run on the first call of a request, before its body is read,
 * so an oversized Content-Length or a missing token is refused at once. A chunked body has
 * no length up front: past the limit its data is dropped and 413 is the final answer
 * (libmicrohttpd cannot answer while body data is still arriving).
 *
 * Around the answers: validators and Cache-Control as the handlers set them (no-store for
 * the rest of the API), Retry-After, gzip for text bodies the client accepts (compress.h),
 * a count per status code for /metrics, and one access-log line per request (logline.h)
 * written from the request target as it arrived, query included, escaped.
 *
 * The request line and headers are limited here below libmicrohttpd's own buffer, so that
 * an oversized one gets the API's JSON error (414, 431) rather than the library's HTML
 * page; what libmicrohttpd 0.9.75 refuses itself (a request line or header block larger
 * than its buffer, a malformed line, an HTTP version other than 1.x) it answers with its
 * built-in HTML, whose bodies cannot be replaced.
 */
#include <arpa/inet.h>
#include <microhttpd.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <unistd.h>

#include "compress.h"
#include "gzcache.h"
#include "logline.h"
#include "request.h"
#include "serve.h"

/* Request target and header block above these get 414 and 431 from the checks here;
 * libmicrohttpd's buffer (AV_MHD_MEMORY) holds both with room to spare. */
#define AV_URI_LIMIT 8192
#define AV_HEADERS_LIMIT 16384
#define AV_MHD_MEMORY (64 * 1024)
/* Static files are read to be compressed up to this size, sent as they are beyond. */
#define AV_GZIP_FILE_MAX (64 * 1024 * 1024)

typedef struct request {
    double t0;
    double wall0;
    char *target; /* the request target as received (not decoded), for the log */
    char client[48];
    int started;   /* the first call of the access handler has run */
    uint64_t sent; /* body bytes of the answer */
    char method[16];
    char *path;
    av_route_hit hit;
    char *body;
    size_t len, cap;
    int too_large;
    int answered; /* a response was queued before the body was read */
    unsigned status;
} request;

/* Read a whole file (the answer's fd, closed here) into memory; NULL when it is too large
 * or cannot be read. */
static char *slurp_fd(int fd, uint64_t size) {
    char *buf = size <= AV_GZIP_FILE_MAX ? malloc(size + 1) : NULL;
    size_t got = 0;
    while (buf && got < size) {
        ssize_t n = pread(fd, buf + got, size - got, (off_t)got);
        if (n <= 0) {
            free(buf);
            buf = NULL;
        } else {
            got += (size_t)n;
        }
    }
    return buf;
}

/* Compress the answer in place when the client takes gzip and it is worth it; returns 1
 * when the body is now gzip. A file answer becomes a memory one. */
static int maybe_gzip(struct MHD_Connection *c, av_response *resp) {
    uint64_t len = resp->fd >= 0 ? resp->fd_size : resp->len;
    const char *ae =
        MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_ACCEPT_ENCODING);
    if (resp->status != 200 || !av_gzip_worth(resp->type) || len <= AV_GZIP_MIN ||
        !av_accepts_gzip(ae))
        return 0;
    char *z = NULL;
    size_t zlen = 0;
    int file = resp->fd >= 0; /* a static file: its ETag names this very content */
    if (!file || !resp->etag[0] || !av_gzcache_get(resp->etag, &z, &zlen)) {
        char *plain = file ? slurp_fd(resp->fd, resp->fd_size) : resp->body;
        if (!plain || av_gzip(plain, (size_t)len, &z, &zlen) != 0) {
            if (plain != resp->body) free(plain);
            return 0;
        }
        if (file) {
            free(plain);
            if (resp->etag[0]) av_gzcache_put(resp->etag, z, zlen);
        }
    }
    if (file) {
        close(resp->fd);
        resp->fd = -1;
    } else {
        free(resp->body);
    }
    resp->body = z;
    resp->len = zlen;
    return 1;
}

static void count_response(av_server *s, unsigned status) {
    if (status >= AV_CODE_MIN && status <= AV_CODE_MAX)
        atomic_fetch_add(&s->responses[status - AV_CODE_MIN], 1);
}

static enum MHD_Result send_response(av_server *s, struct MHD_Connection *c, request *r,
                                     av_response *resp) {
    struct MHD_Response *m;
    int gz = maybe_gzip(c, resp);
    if (resp->fd >= 0) {
        m = MHD_create_response_from_fd64(resp->fd_size, resp->fd);
        if (!m) close(resp->fd);
        r->sent = resp->fd_size;
    } else {
        if (!resp->body || resp->status == 304) resp->len = 0;
        m = MHD_create_response_from_buffer(resp->len, resp->body ? resp->body : "",
                                            resp->body ? MHD_RESPMEM_MUST_FREE
                                                       : MHD_RESPMEM_PERSISTENT);
        if (!m) free(resp->body);
        r->sent = resp->len;
    }
    resp->body = NULL;
    if (!m) return MHD_NO;
    if (resp->type) MHD_add_response_header(m, MHD_HTTP_HEADER_CONTENT_TYPE, resp->type);
    MHD_add_response_header(m, "X-Content-Type-Options", "nosniff");
    if (resp->cache)
        MHD_add_response_header(m, MHD_HTTP_HEADER_CACHE_CONTROL, resp->cache);
    else if (strncmp(r->path, "/api/", 5) == 0 || strcmp(r->path, "/metrics") == 0)
        MHD_add_response_header(m, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    if (resp->etag[0]) {
        char tag[sizeof resp->etag + 8];
        size_t n = strlen(resp->etag);
        /* the gzip variant is another representation: its own strong tag; a 304 names the
         * variant the client holds */
        snprintf(tag, sizeof tag, "%.*s-gzip\"", (int)(n - 1), resp->etag);
        const char *inm =
            MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_IF_NONE_MATCH);
        if (!gz && !(resp->status == 304 && inm && strstr(inm, tag)))
            snprintf(tag, sizeof tag, "%s", resp->etag);
        MHD_add_response_header(m, MHD_HTTP_HEADER_ETAG, tag);
    }
    if (resp->last_modified > 0) {
        char date[40];
        av_http_date(resp->last_modified, date, sizeof date);
        MHD_add_response_header(m, MHD_HTTP_HEADER_LAST_MODIFIED, date);
    }
    if (gz) MHD_add_response_header(m, MHD_HTTP_HEADER_CONTENT_ENCODING, "gzip");
    if (gz || av_gzip_worth(resp->type) || resp->status == 304)
        MHD_add_response_header(m, MHD_HTTP_HEADER_VARY, "Accept-Encoding");
    if (resp->retry_after_s > 0) {
        char secs[16];
        snprintf(secs, sizeof secs, "%d", resp->retry_after_s);
        MHD_add_response_header(m, MHD_HTTP_HEADER_RETRY_AFTER, secs);
    }
    if (resp->allow[0]) MHD_add_response_header(m, MHD_HTTP_HEADER_ALLOW, resp->allow);
    if (resp->location[0]) MHD_add_response_header(m, MHD_HTTP_HEADER_LOCATION, resp->location);
    if (resp->disposition[0])
        MHD_add_response_header(m, MHD_HTTP_HEADER_CONTENT_DISPOSITION, resp->disposition);
    if (resp->auth_challenge)
        MHD_add_response_header(m, MHD_HTTP_HEADER_WWW_AUTHENTICATE, "Bearer realm=\"avanet\"");
    enum MHD_Result ret = MHD_queue_response(c, resp->status, m);
    MHD_destroy_response(m);
    r->status = resp->status;
    count_response(s, resp->status);
    return ret;
}

static enum MHD_Result send_error(av_server *s, struct MHD_Connection *c, request *r,
                                  unsigned status, const char *code, const char *msg) {
    av_response resp = {.fd = -1};
    av_api_error(&resp, status, code, "", "%s", msg);
    if (status == 401) resp.auth_challenge = 1;
    if (status == 405) snprintf(resp.allow, sizeof resp.allow, "%s", r->hit.allow);
    return send_response(s, c, r, &resp);
}

typedef struct header_scan {
    const char *content_length; /* the first Content-Length */
    int differ;                 /* another one with a different value */
    size_t bytes;               /* size of the header block */
} header_scan;

static enum MHD_Result scan_header(void *cls, enum MHD_ValueKind kind, const char *key,
                                   const char *value) {
    (void)kind;
    header_scan *h = cls;
    h->bytes += strlen(key) + (value ? strlen(value) : 0) + 4;
    if (value && h->content_length && strcasecmp(key, MHD_HTTP_HEADER_CONTENT_LENGTH) == 0 &&
        strcmp(value, h->content_length) != 0)
        h->differ = 1;
    return MHD_YES;
}

/* First call of a request: everything that can be decided from the headers. Returns 1 when
 * an answer was queued (into *ret). */
static int early_answer(av_server *s, struct MHD_Connection *c, request *r, enum MHD_Result *ret) {
    av_http_headers h = {
        .content_type =
            MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONTENT_TYPE),
        .authorization =
            MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_AUTHORIZATION),
        .content_length =
            MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONTENT_LENGTH),
        .transfer_encoding =
            MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_TRANSFER_ENCODING),
    };
    header_scan scan = {h.content_length, 0, 0};
    MHD_get_connection_values(c, MHD_HEADER_KIND, scan_header, &scan);
    h.content_lengths_differ = scan.differ;
    av_response resp = {.fd = -1};
    if (r->target && strlen(r->target) > AV_URI_LIMIT) {
        av_api_error(&resp, 414, "uri_too_long", "", "the request target exceeds %d bytes",
                     AV_URI_LIMIT);
    } else if (scan.bytes > AV_HEADERS_LIMIT) {
        av_api_error(&resp, 431, "headers_too_large", "", "the headers exceed %d bytes",
                     AV_HEADERS_LIMIT);
    } else if (!av_http_precheck(s, r->method, r->path, &h, &r->hit, &resp)) {
        return 0;
    }
    r->answered = 1;
    *ret = send_response(s, c, r, &resp);
    return 1;
}

static int append_body(request *r, const char *data, size_t n) {
    if (r->too_large || r->len + n > AV_BODY_LIMIT) {
        r->too_large = 1;
        return 0;
    }
    if (r->len + n + 1 > r->cap) {
        size_t ncap = r->cap ? r->cap : 16384;
        while (ncap < r->len + n + 1)
            ncap *= 2;
        char *nb = realloc(r->body, ncap);
        if (!nb) return -1;
        r->body = nb;
        r->cap = ncap;
    }
    memcpy(r->body + r->len, data, n);
    r->len += n;
    r->body[r->len] = '\0';
    return 0;
}

/* RFC 9112 3.2.2: a server accepts a request target in absolute form ("http://host/path");
 * the resource is its path ("/" when it has none), checked like any other. */
static const char *origin_form(const char *url) {
    const char *rest = strncasecmp(url, "http://", 7) == 0    ? url + 7
                       : strncasecmp(url, "https://", 8) == 0 ? url + 8
                                                              : NULL;
    if (!rest) return url;
    const char *slash = strchr(rest, '/');
    return slash ? slash : "/";
}

static void client_address(struct MHD_Connection *c, char *out, size_t n) {
    const union MHD_ConnectionInfo *info =
        MHD_get_connection_info(c, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
    const struct sockaddr *a = info ? info->client_addr : NULL;
    out[0] = '\0';
    if (a && a->sa_family == AF_INET)
        inet_ntop(AF_INET, &((const struct sockaddr_in *)a)->sin_addr, out, (socklen_t)n);
    else if (a && a->sa_family == AF_INET6)
        inet_ntop(AF_INET6, &((const struct sockaddr_in6 *)a)->sin6_addr, out, (socklen_t)n);
    if (!out[0]) snprintf(out, n, "-");
}

/* libmicrohttpd's URI log callback, called first for every request with the target as it
 * arrived: the request's state starts here, so that the log has the query too. */
static void *on_uri(void *cls, const char *uri, struct MHD_Connection *c) {
    (void)cls;
    request *r = calloc(1, sizeof *r);
    if (!r) return NULL;
    r->t0 = av_mono_s();
    r->wall0 = av_wall_s();
    r->target = strdup(uri ? uri : "");
    client_address(c, r->client, sizeof r->client);
    return r;
}

static enum MHD_Result on_request(void *cls, struct MHD_Connection *c, const char *url,
                                  const char *method, const char *version, const char *upload_data,
                                  size_t *upload_data_size, void **con_cls) {
    (void)version;
    av_server *s = cls;
    request *r = *con_cls;
    if (!r) return MHD_NO; /* the URI callback could not allocate it */
    if (!r->started) {
        r->started = 1;
        snprintf(r->method, sizeof r->method, "%s", method);
        r->path = strdup(origin_form(url));
        if (!r->path) return MHD_NO;
        enum MHD_Result ret;
        if (early_answer(s, c, r, &ret)) return ret;
        return MHD_YES;
    }
    if (*upload_data_size) {
        if (!r->answered && append_body(r, upload_data, *upload_data_size) != 0) return MHD_NO;
        *upload_data_size = 0;
        return MHD_YES;
    }
    if (r->answered) return MHD_YES;
    r->answered = 1;
    if (r->too_large) return send_error(s, c, r, 413, "body_too_large", "the body exceeds 1 MiB");
    av_request req = {
        .method = r->method,
        .path = r->path,
        .hit = r->hit,
        .body = r->body ? r->body : "",
        .body_len = r->len,
        .format = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "format"),
        .limit = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "limit"),
        .client = r->client,
        .if_none_match =
            MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_IF_NONE_MATCH),
        .if_modified_since =
            MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_IF_MODIFIED_SINCE),
    };
    av_response resp = {.fd = -1};
    av_api_handle(s, &req, &resp);
    return send_response(s, c, r, &resp);
}

static size_t unescape(void *cls, struct MHD_Connection *c, char *s) {
    (void)cls;
    (void)c;
    return av_url_unescape(s);
}

static void on_completed(void *cls, struct MHD_Connection *c, void **con_cls,
                         enum MHD_RequestTerminationCode toe) {
    (void)cls;
    (void)c;
    (void)toe;
    request *r = *con_cls;
    if (!r) return;
    char when[32], method[sizeof r->method * 4], target[1024], status[16] = "-";
    av_log_time(r->wall0, when, sizeof when);
    av_log_escape(r->method[0] ? r->method : "-", method, sizeof method, AV_LOG_FIELD);
    av_log_escape(r->target && r->target[0] ? r->target : "-", target, sizeof target, AV_LOG_FIELD);
    /* One line per request, written by one call so lines from threads do not interleave. */
    /* "-": refused by libmicrohttpd itself before the handler ran (its status is not told) */
    if (r->status) snprintf(status, sizeof status, "%u", r->status);
    fprintf(stderr, "%s %s %s %s %s %llu B %.1f ms\n", when, r->client[0] ? r->client : "-", method,
            target, status, (unsigned long long)r->sent, 1e3 * (av_mono_s() - r->t0));
    free(r->target);
    free(r->path);
    free(r->body);
    free(r);
    *con_cls = NULL;
}

int av_server_start(av_server *s, char *err, int errlen) {
    struct sockaddr_storage addr;
    memset(&addr, 0, sizeof addr);
    /* poll(), not epoll: with libmicrohttpd 0.9.75's edge-triggered epoll and a thread pool,
     * keep-alive connections under load (200 clients) were left with a request unread until
     * the idle timeout closed them (tests/integration/test_many_connections.py). */
    unsigned flags =
        MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_POLL | MHD_USE_ERROR_LOG | MHD_USE_ITC;
    struct sockaddr_in *a4 = (struct sockaddr_in *)&addr;
    struct sockaddr_in6 *a6 = (struct sockaddr_in6 *)&addr;
    if (inet_pton(AF_INET, s->cfg.listen, &a4->sin_addr) == 1) {
        a4->sin_family = AF_INET;
        a4->sin_port = htons((uint16_t)s->cfg.port);
    } else if (inet_pton(AF_INET6, s->cfg.listen, &a6->sin6_addr) == 1) {
        a6->sin6_family = AF_INET6;
        a6->sin6_port = htons((uint16_t)s->cfg.port);
        flags |= MHD_USE_IPv6;
    } else {
        snprintf(err, (size_t)errlen, "--listen %s is not an IPv4 or IPv6 address", s->cfg.listen);
        return -1;
    }
    struct MHD_Daemon *d = MHD_start_daemon(
        flags, (uint16_t)s->cfg.port, NULL, NULL, on_request, s, MHD_OPTION_SOCK_ADDR,
        (struct sockaddr *)&addr, MHD_OPTION_THREAD_POOL_SIZE, (unsigned)s->cfg.http_threads,
        MHD_OPTION_CONNECTION_LIMIT, (unsigned)s->cfg.conn_limit,
        MHD_OPTION_PER_IP_CONNECTION_LIMIT, (unsigned)s->cfg.per_ip_limit,
        MHD_OPTION_CONNECTION_TIMEOUT, (unsigned)s->cfg.timeout_s, MHD_OPTION_NOTIFY_COMPLETED,
        on_completed, s, MHD_OPTION_UNESCAPE_CALLBACK, unescape, NULL, MHD_OPTION_URI_LOG_CALLBACK,
        on_uri, s, MHD_OPTION_CONNECTION_MEMORY_LIMIT, (size_t)AV_MHD_MEMORY, MHD_OPTION_END);
    if (!d) {
        snprintf(err, (size_t)errlen, "cannot listen on %s port %d", s->cfg.listen, s->cfg.port);
        return -1;
    }
    const union MHD_DaemonInfo *info = MHD_get_daemon_info(d, MHD_DAEMON_INFO_BIND_PORT);
    if (info) s->cfg.port = info->port;
    s->daemon = d;
    return 0;
}

void av_server_quiesce(av_server *s) {
    if (!s->daemon) return;
    MHD_socket fd = MHD_quiesce_daemon(s->daemon);
    if (fd != MHD_INVALID_SOCKET) close(fd);
}

void av_server_stop(av_server *s) {
    if (s->daemon) MHD_stop_daemon(s->daemon);
    s->daemon = NULL;
    av_gzcache_clear();
}
