/*
 * test_service_edges.c — the small pieces at the service's edges: the per-client token
 * bucket (a burst of per_min, then one every 60 / per_min s, clients apart, the table
 * bounded), the escaping of log fields (no control byte, space or backslash passes, so no
 * request can forge a line) and their timestamps, gzip bodies that inflate back, and a
 * job's progress as a fraction of its wall time (from the cost estimate, then from the
 * solver's own estimate; never back, and the ETA it implies), and the LRU of static
 * files' gzip bodies (by ETag, bounded in entries and bytes).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "../../src/app/compress.h"
#include "../../src/app/gzcache.h"
#include "../../src/app/logline.h"
#include "../../src/app/progress.h"
#include "../../src/app/ratelimit.h"

static void test_token_bucket(void **state) {
    (void)state;
    av_ratelimit *r = av_ratelimit_new(6, 2); /* 6 a minute: one every 10 s */
    assert_non_null(r);
    for (int i = 0; i < 6; i++)
        assert_true(av_ratelimit_take(r, "10.0.0.1", 100.0) == 0);
    double wait = av_ratelimit_take(r, "10.0.0.1", 100.0);
    assert_true(wait > 9.99 && wait <= 10.0);
    assert_true(av_ratelimit_take(r, "10.0.0.2", 100.0) == 0);   /* another client */
    assert_true(av_ratelimit_take(r, "10.0.0.1", 105.0) > 4.99); /* half a token */
    assert_true(av_ratelimit_take(r, "10.0.0.1", 110.0) == 0);
    /* a third client takes the slot of the one seen longest ago, which starts full again */
    assert_true(av_ratelimit_take(r, "10.0.0.3", 111.0) == 0);
    for (int i = 0; i < 6; i++)
        assert_true(av_ratelimit_take(r, "10.0.0.2", 112.0) == 0);
    av_ratelimit_free(r);
}

static void test_log_escape(void **state) {
    (void)state;
    char out[64];
    av_log_escape("/x\nPOST /api 202\r\\ \x7f\xc3\xa9", out, sizeof out, AV_LOG_FIELD);
    assert_string_equal(out, "/x\\x0aPOST\\x20/api\\x20202\\x0d\\x5c\\x20\\x7f\\xc3\\xa9");
    assert_null(strpbrk(out, " \n\r"));
    av_log_escape("a b\nc", out, sizeof out, AV_LOG_TEXT);
    assert_string_equal(out, "a b\\x0ac");
    char small[12];
    av_log_escape("/abcdefghijklmnop", small, sizeof small, AV_LOG_FIELD);
    assert_string_equal(small, "/abcdefg...");
    av_log_escape("\n\n\n", small, sizeof small, AV_LOG_FIELD);
    assert_string_equal(small, "\\x0a\\x0a...");
    char when[32];
    av_log_time(1797875953.123, when, sizeof when);
    assert_string_equal(when, "2026-12-21T17:59:13.123Z");
}

static void test_gzip_round_trip(void **state) {
    (void)state;
    size_t n = 100000, zlen = 0;
    char *text = malloc(n), *z = NULL;
    assert_non_null(text);
    for (size_t i = 0; i < n; i++)
        text[i] = "{\"tension_n\": [1.5, 2.25, 3.125]}"[i % 33];
    assert_int_equal(av_gzip(text, n, &z, &zlen), 0);
    assert_true(zlen < n / 20);
    assert_true((unsigned char)z[0] == 0x1f && (unsigned char)z[1] == 0x8b); /* gzip magic */
    char *back = malloc(n);
    z_stream s = {0};
    assert_int_equal(inflateInit2(&s, 15 + 16), Z_OK);
    s.next_in = (Bytef *)z;
    s.avail_in = (uInt)zlen;
    s.next_out = (Bytef *)back;
    s.avail_out = (uInt)n;
    assert_int_equal(inflate(&s, Z_FINISH), Z_STREAM_END);
    assert_true(s.total_out == n);
    inflateEnd(&s);
    assert_memory_equal(back, text, n);
    assert_true(av_gzip_worth("application/json"));
    assert_true(av_gzip_worth("text/css; charset=utf-8"));
    assert_false(av_gzip_worth("image/png"));
    assert_false(av_gzip_worth(NULL));
    free(back);
    free(z);
    free(text);
}

static void test_progress_from_wall_time(void **state) {
    (void)state;
    double shown = 0.0;
    /* nothing known yet */
    av_progress_in in = {0.0, -1.0, 0.0, -1.0};
    assert_true(av_progress_update(&in, &shown) < 0 && shown == 0.0);
    /* in the first step: the cost estimate (10 s) says how far 4 s are */
    in = (av_progress_in){4.0, 10.0, 0.0, -1.0};
    double eta = av_progress_update(&in, &shown);
    assert_float_equal(shown, 0.4, 1e-12);
    assert_float_equal(eta, 6.0, 1e-9);
    /* past the estimate the run is late: at least a quarter of the time spent is left */
    in.elapsed_s = 12.0;
    av_progress_update(&in, &shown);
    assert_float_equal(shown, 0.8, 1e-12);
    /* the solver's estimate, once it has one, wins; a smaller figure never shows */
    in = (av_progress_in){13.0, 10.0, 0.05, 39.0};
    eta = av_progress_update(&in, &shown);
    assert_float_equal(shown, 0.8, 1e-12);
    assert_float_equal(eta, 13.0 * 0.2 / 0.8, 1e-9); /* the ETA the progress implies */
    in = (av_progress_in){18.0, 10.0, 0.9, 2.0};
    av_progress_update(&in, &shown);
    assert_float_equal(shown, 0.9, 1e-12);
    /* below 1 until the solver says it is done */
    in = (av_progress_in){20.0, 10.0, 0.99, 0.0};
    av_progress_update(&in, &shown);
    assert_true(shown < 1.0);
    in.solver_fraction = 1.0;
    assert_true(av_progress_update(&in, &shown) == 0.0 && shown == 1.0);
}

static void test_gzip_cache(void **state) {
    (void)state;
    char *out = NULL, tag[32];
    size_t len = 0;
    av_gzcache_clear();
    assert_int_equal(av_gzcache_get("\"a\"", &out, &len), 0);
    av_gzcache_put("\"a\"", "zzz", 3);
    assert_int_equal(av_gzcache_get("\"a\"", &out, &len), 1);
    assert_true(len == 3 && memcmp(out, "zzz", 3) == 0);
    free(out);
    av_gzcache_put("\"a\"", "yy", 2); /* replaced */
    assert_int_equal(av_gzcache_get("\"a\"", &out, &len), 1);
    assert_true(len == 2);
    free(out);
    /* more entries than the table holds: the one used longest ago goes; "a" was just used */
    for (int i = 0; i < AV_GZCACHE_ENTRIES; i++) {
        snprintf(tag, sizeof tag, "\"t%d\"", i);
        av_gzcache_put(tag, "x", 1);
        if (i == 0) assert_int_equal(av_gzcache_get("\"a\"", &out, &len), 1), free(out);
    }
    assert_int_equal(av_gzcache_get("\"a\"", &out, &len), 1);
    free(out);
    assert_int_equal(av_gzcache_get("\"t0\"", &out, &len), 0);
    assert_int_equal(av_gzcache_get("\"t1\"", &out, &len), 1);
    free(out);
    /* bytes: a body as large as the bound pushes every other out */
    char *big = calloc(AV_GZCACHE_BYTES, 1);
    assert_non_null(big);
    av_gzcache_put("\"big\"", big, AV_GZCACHE_BYTES);
    assert_int_equal(av_gzcache_get("\"a\"", &out, &len), 0);
    assert_int_equal(av_gzcache_get("\"big\"", &out, &len), 1);
    assert_true(len == AV_GZCACHE_BYTES);
    free(out);
    free(big);
    av_gzcache_clear();
    assert_int_equal(av_gzcache_get("\"big\"", &out, &len), 0);
}

/* The cost estimate scaled by what solves took against their estimates here. */
static void test_cost_calibration(void **state) {
    (void)state;
    av_calibration c = {0, 0};
    assert_true(av_calibration_apply(&c, 10.0) == 10.0); /* nothing known: as it is */
    av_calibration_add(&c, 0.01, 5.0);                   /* too short to say anything */
    assert_true(av_calibration_apply(&c, 10.0) == 10.0);
    av_calibration_add(&c, 10.0, 4.0); /* this machine runs 2.5 times faster */
    assert_float_equal(av_calibration_apply(&c, 20.0), 8.0, 1e-12);
    assert_true(av_calibration_apply(&c, -1.0) == -1.0); /* no estimate stays none */
    for (int i = 0; i < 60; i++)                         /* then slower: the recent count */
        av_calibration_add(&c, 10.0, 10.0);
    assert_float_equal(av_calibration_apply(&c, 20.0), 20.0, 0.05);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cost_calibration),
        cmocka_unit_test(test_gzip_cache),
        cmocka_unit_test(test_progress_from_wall_time),
        cmocka_unit_test(test_token_bucket),
        cmocka_unit_test(test_log_escape),
        cmocka_unit_test(test_gzip_round_trip),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
