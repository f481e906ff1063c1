/*
 * request.h — the decisions the HTTP transport takes from a request line and headers
 * alone, without a socket: routing, shutdown, authentication, content type, declared
 * body size, and the percent-decoding of URLs. server.c calls them from libmicrohttpd's
 * callbacks; the request fuzz target (tests/fuzz/) calls them directly.
 */
#ifndef AVANET_REQUEST_H
#define AVANET_REQUEST_H

#include <stddef.h>
#include <stdint.h>

#include "serve.h"

/** The request headers the checks look at; each NULL when absent. Borrowed. */
typedef struct av_http_headers {
    const char *content_type, *authorization, *content_length;
    const char *transfer_encoding;
    int content_lengths_differ; /**< two Content-Length headers with different values */
} av_http_headers;

/**
 * Route method + path (decoded, without its query) into *hit and check what needs no
 * body: the body's framing (a Transfer-Encoding other than chunked: 501; Content-Length
 * headers that disagree: 400, RFC 9112 6.3), unknown path (404), method (405 with Allow),
 * shutdown (503 with Retry-After), bearer token for POST and DELETE when s->token is set
 * (401), JSON content type for POST (415) and a declared Content-Length above
 * AV_BODY_LIMIT (413). Returns 0 when the request goes on to its handler, or 1 after
 * filling resp with the error answer (the caller sends it).
 */
int av_http_precheck(av_server *s, const char *method, const char *path, const av_http_headers *h,
                     av_route_hit *hit, av_response *resp);

/**
 * Whether a response with validators etag (quoted, "" when none) and last_modified (Unix
 * s, 0 when none) is fresh for a request carrying If-None-Match inm and If-Modified-Since
 * ims (each NULL when absent), so that 304 answers it (RFC 9110 13.1.2, 13.1.3):
 * If-None-Match decides when present ("*", or any listed tag equal by the weak comparison,
 * a "-gzip" suffix of our compressed variant ignored); otherwise If-Modified-Since, an
 * HTTP date not older than last_modified.
 */
int av_http_fresh(const char *inm, const char *ims, const char *etag, int64_t last_modified);

/** Whether an Accept-Encoding header value accepts gzip (listed, or "*", with q > 0). */
int av_accepts_gzip(const char *accept_encoding);

/** Unix time t as an HTTP date ("Sun, 06 Nov 1994 08:49:37 GMT") into out (>= 30 bytes). */
void av_http_date(int64_t t, char *out, size_t n);

/**
 * Percent-decode s in place and return its new length. "%00" is kept as it is: decoded
 * it would cut the path short ("/%00/../x" read as "/"); kept, the '%' makes the web path
 * sanitiser refuse it.
 */
size_t av_url_unescape(char *s);

#endif
