/*
 * test_jsonv.c — strict JSON reading: pointers, ranges, unknown keys, hostile text.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>

#include "avanet/jsonv.h"

static cJSON *parse(const char *text, av_errors *e) {
    return av_json_parse(text, strlen(text), e);
}

static void test_pointer_escaping(void **state) {
    (void)state;
    char p[AV_PATH_MAX];
    av_path_key(p, "/a", "b/c~d");
    assert_string_equal(p, "/a/b~1c~0d");
    av_path_index(p, "/layers", 3);
    assert_string_equal(p, "/layers/3");
}

static void test_number_ranges(void **state) {
    (void)state;
    av_errors e;
    av_errors_init(&e);
    cJSON *o = parse("{\"x\": 5, \"y\": -1, \"z\": null, \"s\": \"a\"}", &e);
    assert_non_null(o);
    double v = 0;
    av_jv_range pos = {0, INFINITY, AV_JV_REQUIRED | AV_JV_MIN_EXCL, 0, 0};
    assert_int_equal(av_jv_number(&e, o, "/p", "x", &pos, &v), 1);
    assert_true(v == 5);
    assert_int_equal(av_jv_number(&e, o, "/p", "y", &pos, &v), 0);
    assert_string_equal(av_errors_first_path(&e), "/p/y");
    assert_non_null(strstr(av_errors_first_message(&e), "> 0"));
    assert_int_equal(av_jv_number(&e, o, "/p", "z", &pos, &v), 0);
    av_jv_range nullable = {0, 1, AV_JV_NULLABLE, 0.5, INFINITY};
    assert_int_equal(av_jv_number(&e, o, "/p", "z", &nullable, &v), 1);
    assert_true(isinf(v));
    assert_int_equal(av_jv_number(&e, o, "/p", "missing", &nullable, &v), 1);
    assert_true(v == 0.5);
    assert_int_equal(av_jv_number(&e, o, "/p", "s", &pos, &v), 0);
    assert_int_equal(e.count, 3);
    cJSON_Delete(o);
    av_errors_free(&e);
}

static void test_unknown_and_duplicate_keys(void **state) {
    (void)state;
    av_errors e;
    av_errors_init(&e);
    cJSON *o = parse("{\"a\": 1, \"typo\": 2, \"a\": 3}", &e);
    static const char *const allowed[] = {"a", NULL};
    assert_int_equal(av_jv_object(&e, o, "", allowed), 1);
    assert_int_equal(e.count, 2);
    assert_string_equal(av_errors_first_path(&e), "/typo");
    cJSON_Delete(o);
    av_errors_free(&e);
}

static void test_enum(void **state) {
    (void)state;
    av_errors e;
    av_errors_init(&e);
    cJSON *o = parse("{\"sides\": \"periodic\", \"bad\": \"round\"}", &e);
    static const char *const sides[] = {"free", "blocked", "periodic", NULL};
    int k = -1;
    assert_int_equal(av_jv_enum(&e, o, "", "sides", sides, 0, &k), 1);
    assert_int_equal(k, 2);
    assert_int_equal(av_jv_enum(&e, o, "", "bad", sides, 0, &k), 0);
    assert_string_equal(av_errors_first_path(&e), "/bad");
    assert_int_equal(av_jv_enum(&e, o, "", "absent", sides, -1, &k), 0);
    cJSON_Delete(o);
    av_errors_free(&e);
}

static void test_hostile_text(void **state) {
    (void)state;
    const char *bad[] = {"{\"a\": }", "{\"a\": \"\xff\"}", "[1, 2", "", "{\"a\": 1} x"};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        av_errors e;
        av_errors_init(&e);
        assert_null(parse(bad[i], &e));
        assert_int_equal(e.count, 1);
        av_errors_free(&e);
    }
    char deep[200];
    memset(deep, '[', sizeof deep);
    av_errors e;
    av_errors_init(&e);
    assert_null(av_json_parse(deep, sizeof deep, &e));
    assert_non_null(strstr(av_errors_first_message(&e), "nesting"));
    av_errors_free(&e);
    const char nul[] = "{\"a\":\0 1}";
    av_errors_init(&e);
    assert_null(av_json_parse(nul, sizeof nul - 1, &e));
    av_errors_free(&e);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pointer_escaping),
        cmocka_unit_test(test_number_ranges),
        cmocka_unit_test(test_unknown_and_duplicate_keys),
        cmocka_unit_test(test_enum),
        cmocka_unit_test(test_hostile_text),
    };
    return cmocka_run_group_tests_name("jsonv", tests, NULL, NULL);
}
