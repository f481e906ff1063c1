/*
 * test_export.c — CSV and legacy VTK exports of a hand-made result JSON read back:
 * line and item counts, every value where it belongs, nulls handled, malformed
 * results refused.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdlib.h>
#include <string.h>

#include "avanet/export.h"
#include "design_testutil.h"

/* 3 nodes, 2 wires (the second without a breaking load), 2 fixed points, 2 poles (one
 * with a 3-row profile, one without), a 2 x 3 snow grid. */
static const char k_result[] =
    "{\"schema\": \"avanet.result/1\", \"status\": \"ok\","
    " \"net\": {\"nodes_m\": [[4, 0, 0], [4.25, 1, 0.5], [4, 2, 0]],"
    " \"initial_nodes_m\": [[4, 0, 0], [4, 1, 0.5], [4, 2, 0]], \"fixed\": [0, 2],"
    " \"wires\": [[0, 1], [1, 2]], \"wire_kind\": [\"mesh\", \"perimeter\"],"
    " \"tension_n\": [1500.5, 20], \"utilisation\": [0.05, null]},"
    " \"fixed_points\": [{\"node\": 0, \"position_m\": [4, 0, 0], \"force_n\": [10, -1, 2.5]},"
    " {\"node\": 2, \"position_m\": [4, 2, 0], \"force_n\": [20, 1, -2.5]}],"
    " \"poles\": [{\"x2_m\": 1, \"force_n\": 600, \"line_of_action_m\": 0.3,"
    " \"profile_n\": [300, 200, 100]},"
    " {\"x2_m\": 3, \"force_n\": 0, \"line_of_action_m\": 0, \"profile_n\": []}],"
    " \"snow\": {\"x2_m\": [0.5, 1.5], \"x3_m\": [0.1, 0.3, 0.5],"
    " \"displacement_m\": [[0.01, 0.02, 0.03], [0.11, 0.12, 0.13]],"
    " \"velocity_m_s\": [[1, 2, 3], [4, 5, 6]],"
    " \"bond_fraction\": [[1, 1, 0.9], [1, 0.95, 1]]}}";

static cJSON *result(void) {
    av_errors e;
    av_errors_init(&e);
    cJSON *r = tu_parse_text(k_result, &e);
    assert_non_null(r);
    av_errors_free(&e);
    return r;
}

/* Split text into lines (in place); returns the count. */
static int lines_of(char *text, char **lines, int max) {
    int n = 0;
    for (char *p = text; *p && n < max;) {
        lines[n++] = p;
        char *nl = strchr(p, '\n');
        if (!nl) break;
        *nl = '\0';
        p = nl + 1;
    }
    return n;
}

/* Split a CSV line into fields (in place); returns the count. */
static int fields_of(char *line, char **f, int max) {
    int n = 0;
    f[n++] = line;
    for (char *p = line; *p && n < max; p++) {
        if (*p == ',') {
            *p = '\0';
            f[n++] = p + 1;
        }
    }
    return n;
}

static void test_csv_wires(void **state) {
    (void)state;
    cJSON *r = result();
    char *csv = av_csv_wires(r);
    assert_non_null(csv);
    char *lines[8], *f[8];
    assert_int_equal(lines_of(csv, lines, 8), 3);
    assert_string_equal(lines[0], "index,a,b,kind,tension_n,utilisation");
    assert_int_equal(fields_of(lines[1], f, 8), 6);
    assert_true(atoi(f[0]) == 0 && atoi(f[1]) == 0 && atoi(f[2]) == 1);
    assert_string_equal(f[3], "mesh");
    assert_true(strtod(f[4], NULL) == 1500.5 && strtod(f[5], NULL) == 0.05);
    assert_int_equal(fields_of(lines[2], f, 8), 6);
    assert_string_equal(f[3], "perimeter");
    assert_true(strtod(f[4], NULL) == 20);
    assert_string_equal(f[5], ""); /* no breaking load */
    free(csv);
    cJSON_Delete(r);
}

static void test_csv_fixed_points_and_poles(void **state) {
    (void)state;
    cJSON *r = result();
    char *csv = av_csv_fixed_points(r);
    assert_non_null(csv);
    char *lines[8], *f[8];
    assert_int_equal(lines_of(csv, lines, 8), 3);
    assert_string_equal(lines[0], "node,x1_m,x2_m,x3_m,f1_n,f2_n,f3_n");
    assert_int_equal(fields_of(lines[2], f, 8), 7);
    assert_true(atoi(f[0]) == 2 && strtod(f[2], NULL) == 2 && strtod(f[6], NULL) == -2.5);
    free(csv);
    csv = av_csv_poles(r);
    assert_non_null(csv);
    /* header + 3 profile rows of pole 0 + one line for pole 1 */
    assert_int_equal(lines_of(csv, lines, 8), 5);
    assert_string_equal(lines[0], "pole,x2_m,force_n,line_of_action_m,row,profile_n");
    assert_int_equal(fields_of(lines[3], f, 8), 6);
    assert_true(atoi(f[0]) == 0 && strtod(f[2], NULL) == 600 && atoi(f[4]) == 2);
    assert_true(strtod(f[5], NULL) == 100);
    assert_int_equal(fields_of(lines[4], f, 8), 6);
    assert_true(atoi(f[0]) == 1 && strtod(f[1], NULL) == 3);
    assert_string_equal(f[4], "");
    free(csv);
    csv = av_csv_all(r);
    assert_non_null(csv);
    const char *w = strstr(csv, "# wires\n"), *fp = strstr(csv, "# fixed_points\n"),
               *p = strstr(csv, "# poles\n");
    assert_true(w == csv && fp > w && p > fp);
    free(csv);
    cJSON_Delete(r);
}

/* Reads whitespace-separated tokens of a VTK text. */
typedef struct tokens {
    char *save;
    char *next;
} tokens;

static const char *tok(tokens *t) {
    const char *s = strtok_r(t->next, " \n", &t->save);
    t->next = NULL;
    assert_non_null(s);
    return s;
}

static void expect(tokens *t, const char *word) {
    assert_string_equal(tok(t), word);
}

static double tok_num(tokens *t) {
    return strtod(tok(t), NULL);
}

/* POINTS of np nodes (xyz each), then the LINES of two 2-point wires (their ends in ends). */
static void expect_points_and_lines(tokens *t, int np, const double *xyz, const int ends[4]) {
    expect(t, "POINTS");
    assert_true(tok_num(t) == np);
    expect(t, "double");
    for (int i = 0; i < 3 * np; i++)
        assert_true(tok_num(t) == xyz[i]);
    expect(t, "LINES");
    assert_true(tok_num(t) == 2 && tok_num(t) == 6);
    for (int w = 0; w < 2; w++)
        assert_true(tok_num(t) == 2 && tok_num(t) == ends[2 * w] && tok_num(t) == ends[2 * w + 1]);
}

/* Skip the four header lines; the dataset type must follow. */
static char *after_header(char *text, const char *dataset) {
    char *lines[4];
    char *p = text;
    for (int i = 0; i < 4; i++) {
        lines[i] = p;
        p = strchr(p, '\n');
        assert_non_null(p);
        *p++ = '\0';
    }
    assert_string_equal(lines[0], "# vtk DataFile Version 3.0");
    assert_string_equal(lines[2], "ASCII");
    char want[64];
    snprintf(want, sizeof want, "DATASET %s", dataset);
    assert_string_equal(lines[3], want);
    return p;
}

static void test_vtk_net(void **state) {
    (void)state;
    cJSON *r = result();
    char *vtk = av_vtk_net(r);
    assert_non_null(vtk);
    tokens t = {NULL, after_header(vtk, "POLYDATA")};
    static const double nodes[9] = {4, 0, 0, 4.25, 1, 0.5, 4, 2, 0};
    static const int ends[4] = {0, 1, 1, 2};
    expect_points_and_lines(&t, 3, nodes, ends);
    expect(&t, "CELL_DATA");
    assert_true(tok_num(&t) == 2);
    expect(&t, "SCALARS");
    expect(&t, "tension_n");
    expect(&t, "double");
    expect(&t, "1");
    expect(&t, "LOOKUP_TABLE");
    expect(&t, "default");
    assert_true(tok_num(&t) == 1500.5 && tok_num(&t) == 20);
    expect(&t, "SCALARS");
    expect(&t, "utilisation");
    expect(&t, "double");
    expect(&t, "1");
    expect(&t, "LOOKUP_TABLE");
    expect(&t, "default");
    assert_true(tok_num(&t) == 0.05 && tok_num(&t) == -1); /* -1: no breaking load */
    expect(&t, "SCALARS");
    expect(&t, "kind");
    expect(&t, "int");
    expect(&t, "1");
    expect(&t, "LOOKUP_TABLE");
    expect(&t, "default");
    assert_true(tok_num(&t) == 0 && tok_num(&t) == 1);
    expect(&t, "POINT_DATA");
    assert_true(tok_num(&t) == 3);
    expect(&t, "VECTORS");
    expect(&t, "displacement_m");
    expect(&t, "double");
    static const double disp[9] = {0, 0, 0, 0.25, 0, 0, 0, 0, 0};
    for (int i = 0; i < 9; i++)
        assert_true(tok_num(&t) == disp[i]);
    assert_null(strtok_r(NULL, " \n", &t.save));
    free(vtk);
    cJSON_Delete(r);
}

/* A periodic row (period 2.5 m): the second wire crosses the seam, its end 1 being node 2's
 * image one period on, which becomes an extra point moving with node 2. A wire_wrap
 * without period_m, or of the wrong length, is malformed. */
static void test_vtk_net_periodic(void **state) {
    (void)state;
    cJSON *r = result();
    cJSON *net = cJSON_GetObjectItem(r, "net");
    cJSON_AddItemToObject(net, "period_m", cJSON_CreateNumber(2.5));
    const int wrap[2] = {0, 1};
    cJSON_AddItemToObject(net, "wire_wrap", cJSON_CreateIntArray(wrap, 2));
    char *vtk = av_vtk_net(r);
    assert_non_null(vtk);
    tokens t = {NULL, after_header(vtk, "POLYDATA")};
    static const double nodes[12] = {4, 0, 0, 4.25, 1, 0.5, 4, 2, 0, 4, 4.5, 0};
    static const int ends[4] = {0, 1, 1, 3}; /* point 3: node 2's image */
    expect_points_and_lines(&t, 4, nodes, ends);
    char *at = strstr(t.save, "POINT_DATA");
    assert_non_null(at);
    t.save = at;
    expect(&t, "POINT_DATA");
    assert_true(tok_num(&t) == 4);
    free(vtk);
    cJSON_DeleteItemFromObject(net, "period_m");
    assert_null(av_vtk_net(r));
    cJSON_AddItemToObject(net, "period_m", cJSON_CreateNumber(2.5));
    cJSON_DeleteItemFromArray(cJSON_GetObjectItem(net, "wire_wrap"), 1);
    assert_null(av_vtk_net(r));
    cJSON_Delete(r);
}

static void test_vtk_snow(void **state) {
    (void)state;
    cJSON *r = result();
    char *vtk = av_vtk_snow(r);
    assert_non_null(vtk);
    tokens t = {NULL, after_header(vtk, "STRUCTURED_GRID")};
    expect(&t, "DIMENSIONS");
    assert_true(tok_num(&t) == 1 && tok_num(&t) == 2 && tok_num(&t) == 3);
    expect(&t, "POINTS");
    assert_true(tok_num(&t) == 6);
    expect(&t, "double");
    /* x2 varies fastest: (0, 0.5, 0.1), (0, 1.5, 0.1), (0, 0.5, 0.3), ... */
    static const double x2[2] = {0.5, 1.5}, x3[3] = {0.1, 0.3, 0.5};
    for (int i3 = 0; i3 < 3; i3++) {
        for (int i2 = 0; i2 < 2; i2++) {
            assert_true(tok_num(&t) == 0);
            assert_true(tok_num(&t) == x2[i2]);
            assert_true(tok_num(&t) == x3[i3]);
        }
    }
    expect(&t, "POINT_DATA");
    assert_true(tok_num(&t) == 6);
    static const char *const names[3] = {"displacement_m", "velocity_m_s", "bond_fraction"};
    static const double values[3][2][3] = {{{0.01, 0.02, 0.03}, {0.11, 0.12, 0.13}},
                                           {{1, 2, 3}, {4, 5, 6}},
                                           {{1, 1, 0.9}, {1, 0.95, 1}}};
    for (int f = 0; f < 3; f++) {
        expect(&t, "SCALARS");
        expect(&t, names[f]);
        expect(&t, "double");
        expect(&t, "1");
        expect(&t, "LOOKUP_TABLE");
        expect(&t, "default");
        for (int i3 = 0; i3 < 3; i3++)
            for (int i2 = 0; i2 < 2; i2++)
                assert_true(tok_num(&t) == values[f][i2][i3]);
    }
    assert_null(strtok_r(NULL, " \n", &t.save));
    free(vtk);
    cJSON_Delete(r);
}

static void test_malformed(void **state) {
    (void)state;
    cJSON *r = result();
    cJSON *net = cJSON_GetObjectItem(r, "net");
    /* one tension short of the wires */
    cJSON_DeleteItemFromArray(cJSON_GetObjectItem(net, "tension_n"), 1);
    assert_null(av_csv_wires(r));
    assert_null(av_vtk_net(r));
    assert_null(av_csv_all(r));
    assert_non_null(cJSON_GetObjectItem(r, "fixed_points"));
    char *ok = av_csv_fixed_points(r);
    assert_non_null(ok);
    free(ok);
    /* a snow row of the wrong length */
    cJSON *d = cJSON_GetObjectItem(cJSON_GetObjectItem(r, "snow"), "bond_fraction");
    cJSON_DeleteItemFromArray(cJSON_GetArrayItem(d, 1), 0);
    assert_null(av_vtk_snow(r));
    /* a wire to a node that does not exist */
    cJSON_AddItemToArray(cJSON_GetObjectItem(net, "tension_n"), cJSON_CreateNumber(1));
    cJSON_ReplaceItemInArray(cJSON_GetArrayItem(cJSON_GetObjectItem(net, "wires"), 1), 1,
                             cJSON_CreateNumber(7));
    assert_null(av_vtk_net(r));
    cJSON_Delete(r);
    assert_null(av_csv_poles(NULL));
    assert_null(av_vtk_snow(NULL));
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_csv_wires), cmocka_unit_test(test_csv_fixed_points_and_poles),
        cmocka_unit_test(test_vtk_net),   cmocka_unit_test(test_vtk_net_periodic),
        cmocka_unit_test(test_vtk_snow),  cmocka_unit_test(test_malformed),
    };
    return cmocka_run_group_tests_name("export", tests, NULL, NULL);
}
