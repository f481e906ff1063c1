/*
 * server.c — the HTTP transport of avanet serve on libmicrohttpd (STACK.md): binding,
 * limits, body collection, authentication, content type, access log; the answers
 * themselves come from api.c.
 *
 * Checks that need no body run on the first call of a request, before its body is read,
 * so an oversized Content-Length or a missing token is refused at once. A chunked body has
 * no length up front: past the limit its data is dropped and 413 is the final answer
 * (libmicrohttpd cannot answer while body data is still arriving).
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

#include "request.h"
#include "serve.h"

typedef struct request {
    double t0;
    char method[16];
    char *path;
    av_route_hit hit;
    char *body;
    size_t len, cap;
    int too_large;
    int answered; /* a response was queued before the body was read */
    unsigned status;
} request;

static enum MHD_Result send_response(av_server *s, struct MHD_Connection *c, request *r,
                                     av_response *resp) {
    struct MHD_Response *m;
    if (resp->fd >= 0) {
        m = MHD_create_response_from_fd64(resp->fd_size, resp->fd);
        if (!m) close(resp->fd);
    } else {
        if (!resp->body) resp->len = 0;
        m = MHD_create_response_from_buffer(resp->len, resp->body ? resp->body : "",
                                            resp->body ? MHD_RESPMEM_MUST_FREE
                                                       : MHD_RESPMEM_PERSISTENT);
        if (!m) free(resp->body);
    }
    resp->body = NULL;
    if (!m) return MHD_NO;
    MHD_add_response_header(m, MHD_HTTP_HEADER_CONTENT_TYPE, resp->type ? resp->type : "");
    MHD_add_response_header(m, "X-Content-Type-Options", "nosniff");
    if (strncmp(r->path, "/api/", 5) == 0 || strcmp(r->path, "/metrics") == 0)
        MHD_add_response_header(m, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    if (resp->allow[0]) MHD_add_response_header(m, MHD_HTTP_HEADER_ALLOW, resp->allow);
    if (resp->location[0]) MHD_add_response_header(m, MHD_HTTP_HEADER_LOCATION, resp->location);
    if (resp->disposition[0])
        MHD_add_response_header(m, MHD_HTTP_HEADER_CONTENT_DISPOSITION, resp->disposition);
    if (resp->auth_challenge)
        MHD_add_response_header(m, MHD_HTTP_HEADER_WWW_AUTHENTICATE, "Bearer realm=\"avanet\"");
    enum MHD_Result ret = MHD_queue_response(c, resp->status, m);
    MHD_destroy_response(m);
    r->status = resp->status;
    unsigned cls = resp->status / 100;
    if (cls >= 1 && cls <= 5) atomic_fetch_add(&s->responses[cls], 1);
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
    };
    av_response resp = {.fd = -1};
    if (!av_http_precheck(s, r->method, r->path, &h, &r->hit, &resp)) return 0;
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

static enum MHD_Result on_request(void *cls, struct MHD_Connection *c, const char *url,
                                  const char *method, const char *version, const char *upload_data,
                                  size_t *upload_data_size, void **con_cls) {
    (void)version;
    av_server *s = cls;
    request *r = *con_cls;
    if (!r) {
        r = calloc(1, sizeof *r);
        if (!r) return MHD_NO;
        r->t0 = av_mono_s();
        snprintf(r->method, sizeof r->method, "%s", method);
        r->path = strdup(origin_form(url));
        *con_cls = r;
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
    /* One line per request, written by one call so lines from threads do not interleave. */
    fprintf(stderr, "%s %s %u %.1f ms\n", r->method, r->path ? r->path : "-", r->status,
            1e3 * (av_mono_s() - r->t0));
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
        on_completed, s, MHD_OPTION_UNESCAPE_CALLBACK, unescape, NULL, MHD_OPTION_END);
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
}
