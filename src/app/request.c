/*
 * request.c — checks of a request from its line and headers alone (see request.h),
 * moved out of the transport so that they can be exercised without a socket.
 */
#include "request.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static int header_is_json(const char *ct) {
    if (!ct) return 0;
    while (*ct == ' ')
        ct++;
    size_t n = strlen("application/json");
    return strncasecmp(ct, "application/json", n) == 0 &&
           (ct[n] == '\0' || ct[n] == ';' || ct[n] == ' ');
}

/* Compare without an early exit, so the time taken says nothing about the token. */
static int token_ok(const char *expected, const char *header) {
    const char *prefix = "Bearer ";
    if (!header || strncasecmp(header, prefix, strlen(prefix)) != 0) return 0;
    const char *given = header + strlen(prefix);
    size_t a = strlen(expected), b = strlen(given);
    unsigned char diff = a != b;
    for (size_t i = 0; i < a; i++)
        diff |= (unsigned char)(expected[i] ^ given[i < b ? i : 0]);
    return diff == 0;
}

int av_http_precheck(av_server *s, const char *method, const char *path, const av_http_headers *h,
                     av_route_hit *hit, av_response *resp) {
    int route = av_route_match(method, path, hit);
    const char *msg = NULL, *code = NULL;
    unsigned status = 0;
    int has_body = strcmp(method, "POST") == 0;
    if (route == 404) {
        status = 404, code = "not_found", msg = "not found";
    } else if (route == 405) {
        status = 405, code = "method_not_allowed", msg = "method not allowed on this path";
    } else if (atomic_load(&s->stopping)) {
        status = 503, code = "shutting_down", msg = "the service is shutting down";
    } else if (s->token && (has_body || strcmp(method, "DELETE") == 0) &&
               !token_ok(s->token, h->authorization)) {
        status = 401, code = "unauthorized", msg = "this request needs Authorization: Bearer";
    } else if (has_body && !header_is_json(h->content_type)) {
        status = 415, code = "unsupported_media_type", msg = "the body must be application/json";
    } else if (has_body && h->content_length &&
               strtoull(h->content_length, NULL, 10) > AV_BODY_LIMIT) {
        status = 413, code = "body_too_large", msg = "the body exceeds 1 MiB";
    }
    if (!status) return 0;
    av_api_error(resp, status, code, "", "%s", msg);
    if (status == 401) resp->auth_challenge = 1;
    if (status == 405) snprintf(resp->allow, sizeof resp->allow, "%s", hit->allow);
    return 1;
}

static int hex_value(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

size_t av_url_unescape(char *s) {
    char *w = s;
    for (const char *r = s; *r; r++) {
        int hi = r[1] ? hex_value(r[1]) : -1, lo = hi >= 0 && r[2] ? hex_value(r[2]) : -1;
        if (*r == '%' && hi >= 0 && lo >= 0 && (hi | lo) != 0) {
            *w++ = (char)(hi * 16 + lo);
            r += 2;
        } else {
            *w++ = *r;
        }
    }
    *w = '\0';
    return (size_t)(w - s);
}
