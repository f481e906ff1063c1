/*
 * request.c — checks of a request from its line and headers alone (see request.h),
 * moved out of the transport so that they can be exercised without a socket.
 */
#define _DEFAULT_SOURCE /* timegm */
#include "request.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <time.h>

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
    if (h->transfer_encoding && strcasecmp(h->transfer_encoding, "chunked") != 0) {
        status = 501, code = "not_implemented",
        msg = "Transfer-Encoding other than chunked is not implemented";
    } else if (h->content_lengths_differ) {
        status = 400, code = "bad_request", msg = "Content-Length headers disagree";
    } else if (route == 404) {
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
    if (status == 503) resp->retry_after_s = AV_RETRY_STOPPING_S;
    return 1;
}

/* The next comma-separated element of a header list into out, spaces trimmed; returns the
 * rest, or NULL at the end. */
static const char *list_next(const char *s, char *out, size_t n) {
    while (*s == ' ' || *s == '\t' || *s == ',')
        s++;
    if (!*s) return NULL;
    size_t len = strcspn(s, ",");
    const char *rest = s + len;
    while (len && (s[len - 1] == ' ' || s[len - 1] == '\t'))
        len--;
    snprintf(out, n, "%.*s", (int)(len < n ? len : n - 1), s);
    return rest;
}

/* The opaque tag of an entity tag: without W/, quotes and our "-gzip" variant suffix. */
static void opaque_tag(const char *tag, char *out, size_t n) {
    if (strncmp(tag, "W/", 2) == 0) tag += 2;
    size_t len = strlen(tag);
    if (len >= 2 && tag[0] == '"' && tag[len - 1] == '"') tag++, len -= 2;
    if (len >= 5 && strncmp(tag + len - 5, "-gzip", 5) == 0) len -= 5;
    snprintf(out, n, "%.*s", (int)(len < n ? len : n - 1), tag);
}

static const char *const months[12] = {"Jan", "Feb", "Mar", "Apr", "May", "Jun",
                                       "Jul", "Aug", "Sep", "Oct", "Nov", "Dec"};

/* An IMF-fixdate ("Sun, 06 Nov 1994 08:49:37 GMT") as Unix time, or -1. */
static int64_t parse_http_date(const char *s) {
    char wday[4], mon[4];
    int d, y, hh, mm, ss;
    if (sscanf(s, "%3s, %d %3s %d %d:%d:%d GMT", wday, &d, mon, &y, &hh, &mm, &ss) != 7) return -1;
    int m = -1;
    for (int i = 0; i < 12; i++)
        if (strcmp(mon, months[i]) == 0) m = i;
    if (m < 0 || d < 1 || d > 31 || y < 1970 || hh > 23 || mm > 59 || ss > 60) return -1;
    struct tm tm = {
        .tm_year = y - 1900, .tm_mon = m, .tm_mday = d, .tm_hour = hh, .tm_min = mm, .tm_sec = ss};
    return (int64_t)timegm(&tm);
}

void av_http_date(int64_t t, char *out, size_t n) {
    static const char *const days[7] = {"Sun", "Mon", "Tue", "Wed", "Thu", "Fri", "Sat"};
    time_t tt = (time_t)t;
    struct tm tm;
    gmtime_r(&tt, &tm);
    snprintf(out, n, "%s, %02d %s %04d %02d:%02d:%02d GMT", days[tm.tm_wday], tm.tm_mday,
             months[tm.tm_mon], tm.tm_year + 1900, tm.tm_hour, tm.tm_min, tm.tm_sec);
}

int av_http_fresh(const char *inm, const char *ims, const char *etag, int64_t last_modified) {
    if (inm) {
        char want[128], item[128], got[128];
        if (!etag || !etag[0]) return 0;
        opaque_tag(etag, want, sizeof want);
        for (const char *p = list_next(inm, item, sizeof item); p;
             p = list_next(p, item, sizeof item)) {
            if (strcmp(item, "*") == 0) return 1;
            opaque_tag(item, got, sizeof got);
            if (strcmp(got, want) == 0) return 1;
        }
        return 0;
    }
    if (!ims || last_modified <= 0) return 0;
    int64_t since = parse_http_date(ims);
    return since >= 0 && last_modified <= since;
}

int av_accepts_gzip(const char *accept_encoding) {
    char item[64];
    if (!accept_encoding) return 0;
    for (const char *p = list_next(accept_encoding, item, sizeof item); p;
         p = list_next(p, item, sizeof item)) {
        size_t name = strcspn(item, "; ");
        if (!((name == 4 && strncasecmp(item, "gzip", 4) == 0) || (name == 1 && item[0] == '*')))
            continue;
        const char *q = strstr(item + name, "q=");
        if (!q || strtod(q + 2, NULL) > 0) return 1;
    }
    return 0;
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
