/*
 * test_route.c — the routing table: paths, ids, 404 against 405, and the OpenAPI document
 * built into the binary lists exactly the routed paths and methods.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <ctype.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "../../src/app/route.h"
#include "../../src/app/serve.h"

static int route(const char *method, const char *path, av_route_hit *hit) {
    return av_route_match(method, path, hit);
}

static void test_api_paths(void **state) {
    (void)state;
    av_route_hit h;
    assert_int_equal(route("POST", "/api/v1/designs", &h), 200);
    assert_int_equal(h.id, AV_R_DESIGNS);
    assert_int_equal(route("GET", "/api/v1/jobs/42", &h), 200);
    assert_int_equal(h.id, AV_R_JOB);
    assert_true(h.job == 42);
    assert_int_equal(route("DELETE", "/api/v1/jobs/7", &h), 200);
    assert_int_equal(h.id, AV_R_JOB_CANCEL);
    assert_true(h.job == 7);
    assert_int_equal(route("GET", "/api/v1/jobs/123456789012345678/result", &h), 200);
    assert_int_equal(h.id, AV_R_JOB_RESULT);
    assert_true(h.job == 123456789012345678LL);
    assert_int_equal(route("HEAD", "/api/v1/health", &h), 200);
    assert_int_equal(h.id, AV_R_HEALTH);
    assert_int_equal(route("GET", "/metrics", &h), 200);
    assert_int_equal(h.id, AV_R_METRICS);
    /* parameter studies: {id} is a sweep id */
    static const struct {
        const char *method, *path;
        av_route_id id;
        int64_t sweep;
    } sweeps[] = {
        {"POST", "/api/v1/sweeps", AV_R_SWEEPS_SUBMIT, 0},
        {"GET", "/api/v1/sweeps", AV_R_SWEEPS, 0},
        {"GET", "/api/v1/sweeps/12", AV_R_SWEEP, 12},
        {"DELETE", "/api/v1/sweeps/3", AV_R_SWEEP_CANCEL, 3},
        {"GET", "/api/v1/sweeps/3/table", AV_R_SWEEP_TABLE, 3},
    };
    for (size_t i = 0; i < sizeof sweeps / sizeof sweeps[0]; i++) {
        assert_int_equal(route(sweeps[i].method, sweeps[i].path, &h), 200);
        assert_int_equal(h.id, sweeps[i].id);
        assert_true(h.job == sweeps[i].sweep);
    }
    assert_int_equal(route("GET", "/api/v1/sweeps/0", &h), 404);
    assert_int_equal(route("PUT", "/api/v1/sweeps/3", &h), 405);
    assert_string_equal(h.allow, "GET, HEAD, DELETE");
    assert_int_equal(route("DELETE", "/api/v1/sweeps", &h), 405);
    assert_string_equal(h.allow, "POST, GET, HEAD");
}

static void test_bad_ids_are_not_found(void **state) {
    (void)state;
    av_route_hit h;
    assert_int_equal(route("GET", "/api/v1/jobs/0", &h), 404);
    assert_int_equal(route("GET", "/api/v1/jobs/-1", &h), 404);
    assert_int_equal(route("GET", "/api/v1/jobs/1x", &h), 404);
    assert_int_equal(route("GET", "/api/v1/jobs/1234567890123456789", &h), 404);
    assert_int_equal(route("GET", "/api/v1/jobs//result", &h), 404);
    assert_int_equal(route("GET", "/api/v1/jobs/", &h), 404);
    assert_int_equal(route("GET", "/api/v1/designs/1", &h), 404);
    assert_int_equal(route("GET", "/api/v2/health", &h), 404);
    assert_int_equal(route("GET", "/api", &h), 404);
}

static void test_method_not_allowed(void **state) {
    (void)state;
    av_route_hit h;
    assert_int_equal(route("GET", "/api/v1/designs", &h), 405);
    assert_string_equal(h.allow, "POST");
    assert_int_equal(route("PUT", "/api/v1/jobs/3", &h), 405);
    assert_string_equal(h.allow, "GET, HEAD, DELETE");
    assert_int_equal(route("POST", "/metrics", &h), 405);
    assert_int_equal(route("DELETE", "/index.html", &h), 405);
    assert_string_equal(h.allow, "GET, HEAD");
}

static void test_web_paths(void **state) {
    (void)state;
    av_route_hit h;
    assert_int_equal(route("GET", "/", &h), 200);
    assert_int_equal(h.id, AV_R_INDEX);
    assert_int_equal(route("GET", "/js/app.js", &h), 200);
    assert_int_equal(h.id, AV_R_STATIC);
    /* The API namespace never falls through to files. */
    assert_int_equal(route("GET", "/api/v1/nothing", &h), 404);
    assert_int_equal(route("GET", "/api/", &h), 404);
}

/* "get" -> "GET" */
static void upper(char *out, const char *in, size_t n) {
    size_t i = 0;
    for (; in[i] && i + 1 < n; i++)
        out[i] = (char)toupper((unsigned char)in[i]);
    out[i] = '\0';
}

static int routed(const char *method, const char *pattern) {
    for (int i = 0; i < av_n_routes; i++)
        if (strcmp(av_routes[i].method, method) == 0 && strcmp(av_routes[i].pattern, pattern) == 0)
            return 1;
    return 0;
}

static void test_openapi_matches_routes(void **state) {
    (void)state;
    static const char *const verbs[] = {"get", "put", "post", "delete", "patch", "head", "options"};
    cJSON *doc = cJSON_Parse(av_openapi_text());
    assert_non_null(doc);
    assert_string_equal(cJSON_GetObjectItem(doc, "openapi")->valuestring, "3.0.3");
    const cJSON *paths = cJSON_GetObjectItem(doc, "paths");
    assert_true(cJSON_IsObject(paths));
    int documented = 0;
    for (const cJSON *p = paths->child; p; p = p->next) {
        for (size_t v = 0; v < sizeof verbs / sizeof verbs[0]; v++) {
            if (!cJSON_GetObjectItem(p, verbs[v])) continue;
            char m[16];
            upper(m, verbs[v], sizeof m);
            if (!routed(m, p->string)) fail_msg("documented but not routed: %s %s", m, p->string);
            documented++;
        }
    }
    for (int i = 0; i < av_n_routes; i++) {
        char lower[16];
        size_t k = 0;
        for (; av_routes[i].method[k] && k + 1 < sizeof lower; k++)
            lower[k] = (char)tolower((unsigned char)av_routes[i].method[k]);
        lower[k] = '\0';
        const cJSON *p = cJSON_GetObjectItem(paths, av_routes[i].pattern);
        if (!p || !cJSON_GetObjectItem(p, lower))
            fail_msg("routed but not documented: %s %s", av_routes[i].method, av_routes[i].pattern);
    }
    assert_int_equal(documented, av_n_routes);
    cJSON_Delete(doc);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_api_paths),
        cmocka_unit_test(test_bad_ids_are_not_found),
        cmocka_unit_test(test_method_not_allowed),
        cmocka_unit_test(test_web_paths),
        cmocka_unit_test(test_openapi_matches_routes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
