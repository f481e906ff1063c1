/*
 * test_sweep.c — parameter studies (avanet/sweep.h) and the JSON Pointers they set
 * (avanet/pointer.h): pointer rules, variant order under product and zip, every limit and
 * malformed request, variant validation naming the variant and the field, and the table.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <string.h>

#include "avanet/design.h"
#include "avanet/pointer.h"
#include "avanet/sweep.h"
#include "design_testutil.h"

#define BASE "tests/data/designs/column.json"

static cJSON *parse(const char *text) {
    cJSON *j = cJSON_Parse(text);
    assert_non_null(j);
    return j;
}

static char *print(const cJSON *j) {
    char *t = cJSON_PrintUnformatted(j);
    assert_non_null(t);
    return t;
}

/* ---- pointers ----------------------------------------------------------------------- */

static void test_pointer_set_replaces_and_adds(void **state) {
    (void)state;
    char why[256];
    cJSON *d = parse("{\"a\":{\"b\":1,\"c\":[10,20]},\"x/y\":{\"m~n\":0}}");
    assert_int_equal(av_pointer_set(d, "/a/b", cJSON_CreateNumber(2), why, sizeof why), 0);
    assert_int_equal(av_pointer_set(d, "/a/c/1", cJSON_CreateString("t"), why, sizeof why), 0);
    assert_int_equal(av_pointer_set(d, "/a/new", cJSON_CreateNull(), why, sizeof why), 0);
    assert_int_equal(av_pointer_set(d, "/x~1y/m~0n", cJSON_CreateTrue(), why, sizeof why), 0);
    char *t = print(d);
    assert_string_equal(t,
                        "{\"a\":{\"b\":2,\"c\":[10,\"t\"],\"new\":null},\"x/y\":{\"m~n\":true}}");
    free(t);
    assert_true(cJSON_IsTrue(av_pointer_get(d, "/x~1y/m~0n")));
    assert_ptr_equal(av_pointer_get(d, ""), d);
    assert_null(av_pointer_get(d, "/a/c/2"));
    assert_null(av_pointer_get(d, "/a/zz"));
    cJSON_Delete(d);
}

/* Each bad pointer fails with a reason containing the expected words, and leaves the
 * document as it was. */
static void test_pointer_errors(void **state) {
    (void)state;
    static const char *const cases[][2] = {
        {"/a/c/2", "has 2 elements: there is no element 2"},
        {"/a/c/-", "is not an index"},
        {"/a/c/01", "is not an index"},
        {"/a/c/x", "is not an index"},
        {"/a/zz/q", "has no member \"zz\""},
        {"/a/b/q", "neither an object nor an array"},
        {"", "must start with \"/\""},
        {"a/b", "must start with \"/\""},
        {"/a/~2", "followed by 0 or 1"},
        {"/a/c/0/x", "neither an object nor an array"},
    };
    cJSON *d = parse("{\"a\":{\"b\":1,\"c\":[10,20]}}");
    char *before = print(d);
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char why[256] = "";
        cJSON *v = cJSON_CreateNumber(5);
        assert_int_equal(av_pointer_check(d, cases[i][0], why, sizeof why), -1);
        assert_int_equal(av_pointer_set(d, cases[i][0], v, why, sizeof why), -1);
        if (!strstr(why, cases[i][1]))
            fail_msg("%s: \"%s\" lacks \"%s\"", cases[i][0], why, cases[i][1]);
        cJSON_Delete(v);
    }
    char *after = print(d);
    assert_string_equal(before, after);
    free(before);
    free(after);
    cJSON_Delete(d);
}

/* ---- reading a study ---------------------------------------------------------------- */

/* A study over the column design with the given "vary" (and "combine" when not NULL). */
static cJSON *study(const char *vary, const char *combine) {
    av_errors e;
    av_errors_init(&e);
    cJSON *base = tu_parse_file(BASE, &e);
    assert_non_null(base);
    av_errors_free(&e);
    cJSON *s = cJSON_CreateObject();
    cJSON_AddStringToObject(s, "name", "test study");
    cJSON_AddItemToObject(s, "base", base);
    cJSON_AddItemToObject(s, "vary", parse(vary));
    if (combine) cJSON_AddStringToObject(s, "combine", combine);
    return s;
}

/* Read a study; returns the av_sweep_from_json code, first error path into path. */
static int read_study(const char *vary, const char *combine, av_sweep *sw, char *path,
                      char *message) {
    av_errors e;
    av_errors_init(&e);
    cJSON *s = study(vary, combine);
    int rc = av_sweep_from_json(s, sw, &e);
    strcpy(path, av_errors_first_path(&e));
    strcpy(message, av_errors_first_message(&e));
    cJSON_Delete(s);
    av_errors_free(&e);
    return rc;
}

static double value_at(const av_sweep *sw, int i, int k) {
    const cJSON *v = av_sweep_value(sw, i, k);
    assert_true(cJSON_IsNumber(v));
    return v->valuedouble;
}

static void test_product_order_last_path_fastest(void **state) {
    (void)state;
    av_sweep sw;
    char path[256], msg[512];
    assert_int_equal(read_study("[{\"path\":\"/snowpack/layers/0/thickness_m\",\"values\":[1,2]},"
                                "{\"path\":\"/snowpack/layers/0/density_kg_m3\","
                                "\"values\":[200,300,400]}]",
                                NULL, &sw, path, msg),
                     AV_OK);
    assert_int_equal(sw.n_variants, 6);
    assert_int_equal(sw.combine, AV_COMBINE_PRODUCT);
    assert_string_equal(sw.name, "test study");
    static const double expect[6][2] = {{1, 200}, {1, 300}, {1, 400}, {2, 200}, {2, 300}, {2, 400}};
    for (int i = 0; i < 6; i++) {
        assert_true(value_at(&sw, i, 0) == expect[i][0]);
        assert_true(value_at(&sw, i, 1) == expect[i][1]);
    }
    av_errors e;
    av_errors_init(&e);
    cJSON *d = av_sweep_variant(&sw, 4, &e);
    assert_non_null(d);
    assert_true(av_pointer_get(d, "/snowpack/layers/0/thickness_m")->valuedouble == 2);
    assert_true(av_pointer_get(d, "/snowpack/layers/0/density_kg_m3")->valuedouble == 300);
    /* The base is untouched, and keeps its name in every variant. */
    assert_true(av_pointer_get(sw.base, "/snowpack/layers/0/thickness_m")->valuedouble == 1);
    assert_string_equal(av_pointer_get(d, "/name")->valuestring,
                        av_pointer_get(sw.base, "/name")->valuestring);
    cJSON *vals = av_sweep_values(&sw, 4);
    char *t = print(vals);
    assert_string_equal(t, "[2,300]");
    free(t);
    cJSON_Delete(vals);
    cJSON_Delete(d);
    av_errors_free(&e);
    av_sweep_release(&sw);
}

static void test_zip_pairs_values(void **state) {
    (void)state;
    av_sweep sw;
    char path[256], msg[512];
    assert_int_equal(read_study("[{\"path\":\"/snowpack/layers/0/thickness_m\",\"values\":[1,2,3]},"
                                "{\"path\":\"/simulation/duration_s\",\"values\":[10,20,30]}]",
                                "zip", &sw, path, msg),
                     AV_OK);
    assert_int_equal(sw.n_variants, 3);
    for (int i = 0; i < 3; i++) {
        assert_true(value_at(&sw, i, 0) == i + 1);
        assert_true(value_at(&sw, i, 1) == 10 * (i + 1));
    }
    av_sweep_release(&sw);
}

/* Each malformed study is refused at the right path with a message naming the limit. */
static void test_bad_studies(void **state) {
    (void)state;
    static const char *const cases[][4] = {
        /* vary, combine, path, words of the message */
        {"[{\"path\":\"/snowpack/layers/1/thickness_m\",\"values\":[1]}]", NULL, "/vary/0/path",
         "/snowpack/layers has 1 element: there is no element 1"},
        {"[{\"path\":\"/snowpack/layers/-\",\"values\":[1]}]", NULL, "/vary/0/path",
         "not an index"},
        {"[{\"path\":\"/structure/poles/0/x2_m\",\"values\":[1]}]", NULL, "/vary/0/path",
         "has no member \"structure\""},
        {"[{\"path\":\"\",\"values\":[1]}]", NULL, "/vary/0/path", "must start with"},
        {"[{\"path\":3,\"values\":[1]}]", NULL, "/vary/0/path", "JSON Pointer string"},
        {"[{\"path\":\"/name\",\"values\":[]}]", NULL, "/vary/0/values", "non-empty"},
        {"[{\"path\":\"/name\",\"values\":[\"a\"],\"step\":1}]", NULL, "/vary/0/step",
         "unknown key"},
        {"[]", NULL, "/vary", "1 to 16"},
        {"[{\"path\":\"/name\",\"values\":[\"a\"]}]", "cartesian", "/combine", "product"},
        {"[{\"path\":\"/name\",\"values\":[\"a\"]},{\"path\":\"/name\",\"values\":[\"b\"]}]", NULL,
         "/vary/1/path", "repeats /vary/0/path"},
        {"[{\"path\":\"/snowpack/layers/0\",\"values\":[{}]},"
         "{\"path\":\"/snowpack/layers/0/thickness_m\",\"values\":[1]}]",
         NULL, "/vary/1/path", "overlap"},
        {"[{\"path\":\"/name\",\"values\":[\"a\",\"b\"]},"
         "{\"path\":\"/simulation/duration_s\",\"values\":[1,2,3]}]",
         "zip", "/vary/1/values", "has 3 values where /vary/0/values has 2"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        av_sweep sw;
        char path[256], msg[512];
        assert_int_equal(read_study(cases[i][0], cases[i][1], &sw, path, msg), AV_EINPUT);
        if (strcmp(path, cases[i][2]) != 0 || !strstr(msg, cases[i][3]))
            fail_msg("case %zu: %s: %s (wanted %s: ...%s...)", i, path, msg, cases[i][2],
                     cases[i][3]);
        assert_null(sw.spec);
    }
}

/* 1 000 variants are accepted, 1 001 (7 x 11 x 13) are not; the message gives the count. */
static void test_variant_limit(void **state) {
    (void)state;
    char vary[4096], path[256], msg[512];
    static const int lens[2][3] = {{10, 10, 10}, {7, 11, 13}};
    static const char *const paths[3] = {"/snowpack/layers/0/thickness_m", "/simulation/duration_s",
                                         "/slope/angle_deg"};
    for (int c = 0; c < 2; c++) {
        size_t n = (size_t)snprintf(vary, sizeof vary, "[");
        for (int k = 0; k < 3; k++) {
            n += (size_t)snprintf(vary + n, sizeof vary - n, "%s{\"path\":\"%s\",\"values\":[",
                                  k ? "," : "", paths[k]);
            for (int v = 0; v < lens[c][k]; v++)
                n += (size_t)snprintf(vary + n, sizeof vary - n, "%s%d", v ? "," : "", v + 1);
            n += (size_t)snprintf(vary + n, sizeof vary - n, "]}");
        }
        snprintf(vary + n, sizeof vary - n, "]");
        av_sweep sw;
        int rc = read_study(vary, NULL, &sw, path, msg);
        if (c == 0) {
            assert_int_equal(rc, AV_OK);
            assert_int_equal(sw.n_variants, 1000);
            assert_true(value_at(&sw, 999, 0) == 10 && value_at(&sw, 999, 2) == 10);
            av_sweep_release(&sw);
        } else {
            assert_int_equal(rc, AV_EINPUT);
            assert_string_equal(path, "/vary");
            assert_non_null(strstr(msg, "1001 variants; at most 1000"));
        }
    }
}

/* ---- checking variants -------------------------------------------------------------- */

static void test_variant_check_names_variant_and_field(void **state) {
    (void)state;
    av_sweep sw;
    char path[256], msg[512], key[65], base_key[65];
    assert_int_equal(read_study("[{\"path\":\"/snowpack/layers/0/thickness_m\","
                                "\"values\":[1.0, 2.0, -0.5, \"thick\"]}]",
                                NULL, &sw, path, msg),
                     AV_OK);
    av_errors e;
    av_errors_init(&e);
    cJSON *d = NULL;
    double cost = -1, cost2 = -1;
    /* Variant 0 is the base itself: the same cache key as the base submitted alone. */
    assert_int_equal(av_sweep_variant_check(&sw, 0, &d, key, &cost, &e), AV_OK);
    char *canon = av_design_canonical(sw.base, &e);
    assert_non_null(canon);
    av_design_key(canon, base_key);
    free(canon);
    assert_string_equal(key, base_key);
    assert_true(cost > 0);
    cJSON_Delete(d);
    /* Twice as thick: another key, and a higher cost estimate (more cells). */
    assert_int_equal(av_sweep_variant_check(&sw, 1, &d, key, &cost2, &e), AV_OK);
    assert_string_not_equal(key, base_key);
    assert_true(cost2 > cost);
    cJSON_Delete(d);
    assert_int_equal(e.count, 0);
    /* Out of range and of the wrong type: the design field's path, the variant in words. */
    for (int i = 2; i < 4; i++) {
        assert_int_equal(av_sweep_variant_check(&sw, i, &d, key, &cost, &e), AV_EINPUT);
        assert_null(d);
        assert_string_equal(av_errors_first_path(&e), "/snowpack/layers/0/thickness_m");
        char want[64];
        snprintf(want, sizeof want, "variant %d (/snowpack/layers/0/thickness_m = ", i);
        assert_non_null(strstr(av_errors_first_message(&e), want));
        av_errors_free(&e);
        av_errors_init(&e);
    }
    av_errors_free(&e);
    av_sweep_release(&sw);
}

/* A new member is added where the base has none; the design reader then judges it. */
static void test_variant_unknown_key_is_the_designs_error(void **state) {
    (void)state;
    av_sweep sw;
    char path[256], msg[512], key[65];
    assert_int_equal(
        read_study("[{\"path\":\"/simulation/speed\",\"values\":[1]}]", NULL, &sw, path, msg),
        AV_OK);
    av_errors e;
    av_errors_init(&e);
    cJSON *d = NULL;
    double cost;
    assert_int_equal(av_sweep_variant_check(&sw, 0, &d, key, &cost, &e), AV_EINPUT);
    assert_string_equal(av_errors_first_path(&e), "/simulation/speed");
    assert_non_null(strstr(av_errors_first_message(&e), "unknown key"));
    av_errors_free(&e);
    av_sweep_release(&sw);
}

/* ---- the table ---------------------------------------------------------------------- */

static void test_table_csv_and_json(void **state) {
    (void)state;
    cJSON *paths = parse("[\"/snowpack/layers/0/thickness_m\",\"/name\"]");
    cJSON *v0 = parse("[1.5,\"a, \\\"b\\\"\"]"), *v1 = parse("[0.1,{\"k\":1}]");
    cJSON *sum = parse("{\"structure_force_n\":1234.5,\"max_wire_tension_n\":null,"
                       "\"classic\":{\"force_per_metre_n_m\":2000,\"ratio\":0.25}}");
    av_sweep_row rows[2] = {{0, v0, "ok", sum, 7}, {1, v1, "queued", NULL, 8}};
    av_sweep_table t = {paths, rows, 2, 1};
    char *csv = av_sweep_table_csv(&t);
    assert_non_null(csv);
    const char *want =
        "index,/snowpack/layers/0/thickness_m,/name,job,status,structure_force_n,"
        "force_per_metre_n_m,classic_force_per_metre_n_m,classic_ratio,max_wire_tension_n,"
        "max_utilisation,max_anchor_force_n,max_pole_force_n,max_deflection_m,min_bond_fraction\n"
        "0,1.5,\"a, \"\"b\"\"\",7,ok,1234.5,,2000,0.25,,,,,,\n"
        "1,0.1,\"{\"\"k\"\":1}\",8,queued,,,,,,,,,,\n";
    assert_string_equal(csv, want);
    free(csv);
    t.with_job = 0;
    csv = av_sweep_table_csv(&t);
    assert_non_null(strstr(csv, "index,/snowpack/layers/0/thickness_m,/name,status,"));
    assert_non_null(strstr(csv, "\n0,1.5,\"a, \"\"b\"\"\",ok,1234.5,"));
    free(csv);

    cJSON *j = av_sweep_table_json(&t);
    assert_non_null(j);
    const cJSON *cols = cJSON_GetObjectItem(j, "columns");
    assert_int_equal(cJSON_GetArraySize(cols), 4 + 10);
    assert_string_equal(cJSON_GetObjectItem(cJSON_GetArrayItem(cols, 1), "unit")->valuestring, "m");
    assert_string_equal(cJSON_GetObjectItem(cJSON_GetArrayItem(cols, 2), "unit")->valuestring, "");
    assert_string_equal(cJSON_GetObjectItem(cJSON_GetArrayItem(cols, 4), "name")->valuestring,
                        "structure_force_n");
    assert_string_equal(cJSON_GetObjectItem(cJSON_GetArrayItem(cols, 4), "unit")->valuestring, "N");
    char *row0 = print(cJSON_GetArrayItem(cJSON_GetObjectItem(j, "rows"), 0));
    assert_string_equal(row0, "[0,1.5,\"a, \\\"b\\\"\",\"ok\",1234.5,null,2000,0.25,null,null,null,"
                              "null,null,null]");
    free(row0);
    cJSON_Delete(j);
    cJSON_Delete(paths);
    cJSON_Delete(v0);
    cJSON_Delete(v1);
    cJSON_Delete(sum);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pointer_set_replaces_and_adds),
        cmocka_unit_test(test_pointer_errors),
        cmocka_unit_test(test_product_order_last_path_fastest),
        cmocka_unit_test(test_zip_pairs_values),
        cmocka_unit_test(test_bad_studies),
        cmocka_unit_test(test_variant_limit),
        cmocka_unit_test(test_variant_check_names_variant_and_field),
        cmocka_unit_test(test_variant_unknown_key_is_the_designs_error),
        cmocka_unit_test(test_table_csv_and_json),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
