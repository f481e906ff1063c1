/*
 * test_request.c — what the transport decides from the request line and headers alone
 * (av_http_precheck): while the service shuts down every routed request is answered 503
 * "shutting_down" (unknown paths and wrong methods keep their 404 and 405), and before
 * it the same requests go on to their handlers. The integration suite cannot hold the
 * daemon in its shutdown long enough to see this reliably: a solve stops within one
 * Newton iteration, well under a millisecond on the examples. Also: the 503 carries
 * Retry-After; a body framed other than by chunks or Content-Length (501) or by two
 * disagreeing lengths (400) is refused; conditional requests (av_http_fresh) and
 * Accept-Encoding (av_accepts_gzip).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "../../src/app/request.h"
#include "../../src/app/route.h"

/* A concrete path for a route's template: "{id}" -> 1, "{file}" -> index.html. */
static const char *concrete(const char *pattern, char *buf, size_t n) {
    size_t k = 0;
    for (const char *p = pattern; *p && k + 12 < n; p++) {
        if (strncmp(p, "{id}", 4) == 0) {
            k += (size_t)snprintf(buf + k, n - k, "1"), p += 3;
        } else if (strncmp(p, "{file}", 6) == 0) {
            k += (size_t)snprintf(buf + k, n - k, "index.html"), p += 5;
        } else {
            buf[k++] = *p;
        }
    }
    buf[k] = '\0';
    return buf;
}

static const av_http_headers k_json = {"application/json", NULL, "2", NULL, 0};

static int precheck(av_server *s, const char *method, const char *path, av_response *resp) {
    av_route_hit hit;
    memset(resp, 0, sizeof *resp);
    resp->fd = -1;
    return av_http_precheck(s, method, path, &k_json, &hit, resp);
}

static const char *error_code(const av_response *resp, char *buf, size_t n) {
    cJSON *doc = cJSON_ParseWithLength(resp->body, resp->len);
    const cJSON *code = cJSON_GetObjectItem(cJSON_GetObjectItem(doc, "error"), "code");
    snprintf(buf, n, "%s", cJSON_IsString(code) ? code->valuestring : "(none)");
    cJSON_Delete(doc);
    return buf;
}

static void test_requests_go_on_while_running(void **state) {
    (void)state;
    av_server s = {0};
    av_response resp;
    char path[128];
    for (int i = 0; i < av_n_routes; i++) {
        concrete(av_routes[i].pattern, path, sizeof path);
        if (precheck(&s, av_routes[i].method, path, &resp))
            fail_msg("%s %s answered %u", av_routes[i].method, path, resp.status);
    }
}

static void test_every_routed_request_is_503_while_stopping(void **state) {
    (void)state;
    av_server s = {0};
    atomic_store(&s.stopping, 1);
    av_response resp;
    char code[64], path[128];
    for (int i = 0; i < av_n_routes; i++) {
        concrete(av_routes[i].pattern, path, sizeof path);
        assert_int_equal(precheck(&s, av_routes[i].method, path, &resp), 1);
        assert_int_equal(resp.status, 503);
        assert_string_equal(error_code(&resp, code, sizeof code), "shutting_down");
        assert_true(resp.retry_after_s > 0);
        free(resp.body);
    }
    /* The route's own answer comes first: the request would fail the same way later. */
    assert_int_equal(precheck(&s, "GET", "/api/v1/nothing", &resp), 1);
    assert_int_equal(resp.status, 404);
    free(resp.body);
    assert_int_equal(precheck(&s, "PUT", "/api/v1/designs", &resp), 1);
    assert_int_equal(resp.status, 405);
    free(resp.body);
}

static void test_framing(void **state) {
    (void)state;
    av_server s = {0};
    av_route_hit hit;
    av_response resp = {.fd = -1};
    char code[64];
    av_http_headers h = {"application/json", NULL, NULL, "gzip", 0};
    assert_int_equal(av_http_precheck(&s, "POST", "/api/v1/designs", &h, &hit, &resp), 1);
    assert_int_equal(resp.status, 501);
    assert_string_equal(error_code(&resp, code, sizeof code), "not_implemented");
    free(resp.body);
    resp.body = NULL;
    h.transfer_encoding = "Chunked";
    assert_int_equal(av_http_precheck(&s, "POST", "/api/v1/designs", &h, &hit, &resp), 0);
    h.transfer_encoding = NULL;
    h.content_length = "10";
    h.content_lengths_differ = 1;
    assert_int_equal(av_http_precheck(&s, "POST", "/api/v1/designs", &h, &hit, &resp), 1);
    assert_int_equal(resp.status, 400);
    free(resp.body);
}

static void test_conditional_requests(void **state) {
    (void)state;
    const char *tag = "\"abc\"";
    assert_true(av_http_fresh("\"abc\"", NULL, tag, 0));
    assert_true(av_http_fresh("\"x\", W/\"abc\"", NULL, tag, 0));
    assert_true(av_http_fresh("\"abc-gzip\"", NULL, tag, 0)); /* our gzip variant */
    assert_true(av_http_fresh("*", NULL, tag, 0));
    assert_false(av_http_fresh("\"abd\"", NULL, tag, 0));
    assert_false(av_http_fresh("\"abc\"", NULL, "", 0));
    /* If-None-Match wins over If-Modified-Since */
    assert_false(av_http_fresh("\"x\"", "Sun, 06 Nov 1994 08:49:37 GMT", tag, 784111777));
    assert_true(av_http_fresh(NULL, "Sun, 06 Nov 1994 08:49:37 GMT", tag, 784111777));
    assert_false(av_http_fresh(NULL, "Sun, 06 Nov 1994 08:49:36 GMT", tag, 784111777));
    assert_false(av_http_fresh(NULL, "yesterday", tag, 784111777));
    char date[40];
    av_http_date(784111777, date, sizeof date);
    assert_string_equal(date, "Sun, 06 Nov 1994 08:49:37 GMT");
}

static void test_accept_encoding(void **state) {
    (void)state;
    assert_true(av_accepts_gzip("gzip, deflate, br"));
    assert_true(av_accepts_gzip("br;q=1.0, GZIP;q=0.5"));
    assert_true(av_accepts_gzip("*"));
    assert_false(av_accepts_gzip("gzip;q=0"));
    assert_false(av_accepts_gzip("identity"));
    assert_false(av_accepts_gzip("x-gzip2"));
    assert_false(av_accepts_gzip(NULL));
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_framing),
        cmocka_unit_test(test_conditional_requests),
        cmocka_unit_test(test_accept_encoding),
        cmocka_unit_test(test_requests_go_on_while_running),
        cmocka_unit_test(test_every_routed_request_is_503_while_stopping),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
