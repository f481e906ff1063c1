/*
 * request.h — the decisions the HTTP transport takes from a request line and headers
 * alone, without a socket: routing, shutdown, authentication, content type, declared
 * body size, and the percent-decoding of URLs. server.c calls them from libmicrohttpd's
 * callbacks; the request fuzz target (tests/fuzz/) calls them directly.
 */
#ifndef AVANET_REQUEST_H
#define AVANET_REQUEST_H

#include <stddef.h>

#include "serve.h"

/** The request headers the checks look at; each NULL when absent. Borrowed. */
typedef struct av_http_headers {
    const char *content_type, *authorization, *content_length;
} av_http_headers;

/**
 * Route method + path (decoded, without its query) into *hit and check what needs no
 * body: unknown path (404), method (405 with Allow), shutdown (503), bearer token for
 * POST and DELETE when s->token is set (401), JSON content type for POST (415) and a
 * declared Content-Length above AV_BODY_LIMIT (413). Returns 0 when the request goes on
 * to its handler, or 1 after filling resp with the error answer (the caller sends it).
 */
int av_http_precheck(av_server *s, const char *method, const char *path, const av_http_headers *h,
                     av_route_hit *hit, av_response *resp);

/**
 * Percent-decode s in place and return its new length. "%00" is kept as it is: decoded
 * it would cut the path short ("/%00/../x" read as "/"); kept, the '%' makes the web path
 * sanitiser refuse it.
 */
size_t av_url_unescape(char *s);

#endif
