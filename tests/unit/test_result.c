/*
 * test_result.c — the result JSON of a hand-filled av_result: exactly the keys of
 * API.md "Result", values where they belong ([i2][i3] order of the snow fields), no
 * NaN or infinity ever printed, nulls where no breaking load is given.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "avanet/design.h"
#include "design_testutil.h"

static void *dup_of(const void *src, size_t n) {
    void *p = malloc(n);
    assert_non_null(p);
    memcpy(p, src, n);
    return p;
}

/* A small result: 4 net nodes, 3 wires, 2 fixed points, 1 pole, a 2 x 3 snow grid. */
static void make_result(av_result *r) {
    memset(r, 0, sizeof *r);
    r->status = AV_STATUS_OK;
    r->n_messages = 1;
    snprintf(r->messages[0], AV_MESSAGE_LEN, "converged");
    r->n_effects = 2;
    r->effects[0] = (av_effect_time){"net", 0.41};
    r->effects[1] = (av_effect_time){"base friction", 0.02};
    r->numerics.n2 = 2;
    r->numerics.n3 = 3;
    r->numerics.faces = 7;
    r->numerics.n_theta = 8;
    r->numerics.n_mu = 6;
    r->numerics.time_step_s = 3600;
    r->numerics.steps = 4;
    r->numerics.iterations = 1234;
    r->numerics.max_residual = 1e-7;
    r->numerics.wall_s = 0.5;
    r->numerics.mass_scaling = 1;
    r->summary.structure_force_n = 5000;
    r->summary.force_per_metre_n_m = 1000;
    r->summary.max_wire_tension_n = 900;
    r->summary.max_utilisation = 0.03;
    r->summary.max_deflection_m = 0.12;
    r->summary.min_bond_fraction = 0.97;
    r->summary.classic = (av_classic){0.71, 2.0, 7000, 1000.0 / 7000};
    static const double nodes[4][3] = {{4, 0, 0}, {4.1, 1, 0.5}, {4.2, 2, 0.5}, {4, 3, 0}};
    static const double initial[4][3] = {{4, 0, 0}, {4, 1, 0.5}, {4, 2, 0.5}, {4, 3, 0}};
    static const int fixed[2] = {0, 3}, wires[3][2] = {{0, 1}, {1, 2}, {2, 3}};
    static const av_wire_kind kind[3] = {AV_WIRE_MESH, AV_WIRE_PERIMETER, AV_WIRE_MESH};
    static const double tension[3] = {100, 900, 200}, util[3] = {100 / 3e4, 900 / 2e5, 200 / 3e4};
    r->net.n_nodes = 4;
    r->net.n_wires = 3;
    r->net.n_fixed = 2;
    r->net.nodes_m = dup_of(nodes, sizeof nodes);
    r->net.initial_nodes_m = dup_of(initial, sizeof initial);
    r->net.fixed = dup_of(fixed, sizeof fixed);
    r->net.wires = dup_of(wires, sizeof wires);
    r->net.wire_kind = dup_of(kind, sizeof kind);
    r->net.tension_n = dup_of(tension, sizeof tension);
    r->net.utilisation = dup_of(util, sizeof util);
    r->n_fixed_points = 2;
    r->fixed_points = calloc(2, sizeof *r->fixed_points);
    r->fixed_points[0] = (av_fixed_point){0, {4, 0, 0}, {10, -1, 2}};
    r->fixed_points[1] = (av_fixed_point){3, {4, 3, 0}, {20, 1, -2}};
    r->n_poles = 1;
    r->poles = calloc(1, sizeof *r->poles);
    static const double profile[3] = {300, 200, 100};
    r->poles[0] = (av_pole_result){1.0, 600, 0.3, 3, dup_of(profile, sizeof profile)};
    r->snow.n2 = 2;
    r->snow.n3 = 3;
    static const double x2[2] = {0.5, 1.5}, x3[3] = {0.1, 0.3, 0.5};
    static const double disp[6] = {0.01, 0.02, 0.03, 0.11, 0.12, 0.13};
    static const double vel[6] = {1e-7, 2e-7, 3e-7, 4e-7, 5e-7, 6e-7};
    static const double bonds[6] = {1, 1, 0.9, 1, 0.95, 1};
    r->snow.x2_m = dup_of(x2, sizeof x2);
    r->snow.x3_m = dup_of(x3, sizeof x3);
    r->snow.displacement_m = dup_of(disp, sizeof disp);
    r->snow.velocity_m_s = dup_of(vel, sizeof vel);
    r->snow.bond_fraction = dup_of(bonds, sizeof bonds);
    static const double ht[2] = {0, 3600}, hf[2] = {0, 5000}, hd[2] = {0, 0.12}, hb[2] = {0, 10};
    r->history.n = 2;
    r->history.time_s = dup_of(ht, sizeof ht);
    r->history.structure_force_n = dup_of(hf, sizeof hf);
    r->history.max_deflection_m = dup_of(hd, sizeof hd);
    r->history.base_friction_n = dup_of(hb, sizeof hb);
    r->balance.driving_n = 5010;
    r->balance.held_n = 5009;
    r->balance.relative_error = 1.0 / 5010;
}

static void assert_keys(const cJSON *o, const char *const *keys, int n) {
    assert_true(cJSON_IsObject(o));
    int count = cJSON_GetArraySize(o);
    if (count != n) print_error("object has %d keys, expected %d\n", count, n);
    assert_int_equal(count, n);
    for (int i = 0; i < n; i++) {
        if (!cJSON_GetObjectItemCaseSensitive(o, keys[i])) print_error("missing %s\n", keys[i]);
        assert_non_null(cJSON_GetObjectItemCaseSensitive(o, keys[i]));
    }
}

#define KEYS(o, ...)                                                                               \
    do {                                                                                           \
        static const char *const k_[] = {__VA_ARGS__};                                             \
        assert_keys((o), k_, (int)(sizeof k_ / sizeof *k_));                                       \
    } while (0)

static double num_at(const cJSON *o, const char *key) {
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    assert_true(cJSON_IsNumber(v));
    return v->valuedouble;
}

static const char *str_at(const cJSON *o, const char *key) {
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    assert_true(cJSON_IsString(v));
    return v->valuestring;
}

static void load_scene(const char *path, av_scene *s) {
    av_errors e;
    av_errors_init(&e);
    assert_int_equal(tu_load_scene(path, s, &e), AV_OK);
    av_errors_free(&e);
}

static void test_exact_keys(void **state) {
    (void)state;
    av_scene s;
    load_scene("cases/reference/two_span.json", &s);
    av_result r;
    make_result(&r);
    const char *sha = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";
    cJSON *j = av_result_to_json(&s, &r, sha);
    assert_non_null(j);
    KEYS(j, "schema", "solver", "design_sha256", "status", "messages", "effects", "numerics",
         "summary", "net", "fixed_points", "poles", "snow", "history", "balance");
    assert_string_equal(cJSON_GetObjectItem(j, "schema")->valuestring, "avanet.result/1");
    assert_string_equal(cJSON_GetObjectItem(j, "solver")->valuestring, AV_SOLVER_NAME);
    assert_string_equal(cJSON_GetObjectItem(j, "design_sha256")->valuestring, sha);
    assert_string_equal(cJSON_GetObjectItem(j, "status")->valuestring, "ok");
    const cJSON *msgs = cJSON_GetObjectItem(j, "messages");
    assert_int_equal(cJSON_GetArraySize(msgs), 1);
    assert_string_equal(cJSON_GetArrayItem(msgs, 0)->valuestring, "converged");
    const cJSON *eff = cJSON_GetArrayItem(cJSON_GetObjectItem(j, "effects"), 0);
    KEYS(eff, "name", "time_s");
    assert_string_equal(cJSON_GetObjectItem(eff, "name")->valuestring, "net");
    const cJSON *num = cJSON_GetObjectItem(j, "numerics");
    KEYS(num, "cells", "faces", "quadrature", "time_step_s", "steps", "iterations", "max_residual",
         "wall_s", "accuracy", "cell_m", "tolerance", "expected_error", "expected_error_worst",
         "error_estimate");
    assert_string_equal(str_at(num, "accuracy"), "draft"); /* as the design names it */
    /* the scene runs its preset unchanged: the preset's measured error, the worst and per
     * figure (null where unmeasured); no estimate was made */
    const av_preset *pre = av_accuracy_preset(s.accuracy);
    assert_true(num_at(num, "expected_error_worst") == pre->expected_error);
    const cJSON *per = cJSON_GetObjectItem(num, "expected_error");
    for (int i = 0; i < AV_HEADLINES; i++) {
        const cJSON *x = cJSON_GetObjectItem(per, av_headline_names[i]);
        assert_true(isnan(pre->figure_error[i]) ? cJSON_IsNull(x)
                                                : x->valuedouble == pre->figure_error[i]);
    }
    assert_true(num_at(per, "structure_force_n") <= pre->expected_error);
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(num, "error_estimate")));
    assert_true(num_at(num, "tolerance") == s.tolerance && num_at(num, "cell_m") == s.cell_m);
    assert_int_equal(cJSON_GetArrayItem(cJSON_GetObjectItem(num, "cells"), 1)->valueint, 3);
    assert_int_equal(cJSON_GetArrayItem(cJSON_GetObjectItem(num, "quadrature"), 0)->valueint, 8);
    assert_true(num_at(num, "iterations") == 1234);
    const cJSON *sum = cJSON_GetObjectItem(j, "summary");
    KEYS(sum, "structure_force_n", "force_per_metre_n_m", "max_wire_tension_n", "max_utilisation",
         "max_deflection_m", "max_anchor_force_n", "max_pole_force_n", "min_bond_fraction",
         "classic");
    /* the largest resultant over the fixed points, |(20, 1, -2)|, and the one pole's force */
    assert_true(fabs(num_at(sum, "max_anchor_force_n") - sqrt(405.0)) < 1e-12);
    assert_true(num_at(sum, "max_pole_force_n") == 600);
    const cJSON *cl = cJSON_GetObjectItem(sum, "classic");
    KEYS(cl, "method", "creep_factor_k", "glide_factor_n", "force_per_metre_n_m", "ratio");
    assert_string_equal(cJSON_GetObjectItem(cl, "method")->valuestring, "Swiss guideline S'_N");
    assert_true(num_at(cl, "force_per_metre_n_m") == 7000);
    const cJSON *net = cJSON_GetObjectItem(j, "net");
    KEYS(net, "nodes_m", "initial_nodes_m", "fixed", "wires", "wire_kind", "tension_n",
         "utilisation");
    const cJSON *n1 = cJSON_GetArrayItem(cJSON_GetObjectItem(net, "nodes_m"), 1);
    assert_true(cJSON_GetArrayItem(n1, 0)->valuedouble == 4.1);
    assert_int_equal(cJSON_GetArrayItem(cJSON_GetObjectItem(net, "fixed"), 1)->valueint, 3);
    const cJSON *w2 = cJSON_GetArrayItem(cJSON_GetObjectItem(net, "wires"), 2);
    assert_int_equal(cJSON_GetArrayItem(w2, 0)->valueint, 2);
    assert_int_equal(cJSON_GetArrayItem(w2, 1)->valueint, 3);
    assert_string_equal(cJSON_GetArrayItem(cJSON_GetObjectItem(net, "wire_kind"), 1)->valuestring,
                        "perimeter");
    const cJSON *fp = cJSON_GetArrayItem(cJSON_GetObjectItem(j, "fixed_points"), 1);
    KEYS(fp, "node", "position_m", "force_n");
    assert_true(cJSON_GetArrayItem(cJSON_GetObjectItem(fp, "force_n"), 2)->valuedouble == -2);
    const cJSON *pole = cJSON_GetArrayItem(cJSON_GetObjectItem(j, "poles"), 0);
    KEYS(pole, "x2_m", "force_n", "line_of_action_m", "profile_n");
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(pole, "profile_n")), 3);
    const cJSON *snow = cJSON_GetObjectItem(j, "snow");
    KEYS(snow, "x2_m", "x3_m", "displacement_m", "velocity_m_s", "bond_fraction");
    /* [i2][i3]: x2 outer (2 columns), x3 inner (3 rows), value at i2 * n3 + i3 */
    const cJSON *d = cJSON_GetObjectItem(snow, "displacement_m");
    assert_int_equal(cJSON_GetArraySize(d), 2);
    assert_int_equal(cJSON_GetArraySize(cJSON_GetArrayItem(d, 0)), 3);
    assert_true(cJSON_GetArrayItem(cJSON_GetArrayItem(d, 1), 2)->valuedouble == 0.13);
    assert_true(cJSON_GetArrayItem(cJSON_GetArrayItem(d, 0), 1)->valuedouble == 0.02);
    const cJSON *bf = cJSON_GetArrayItem(cJSON_GetObjectItem(snow, "bond_fraction"), 1);
    assert_true(cJSON_GetArrayItem(bf, 1)->valuedouble == 0.95);
    KEYS(cJSON_GetObjectItem(j, "history"), "time_s", "structure_force_n", "max_deflection_m",
         "base_friction_n");
    const cJSON *bal = cJSON_GetObjectItem(j, "balance");
    KEYS(bal, "driving_n", "held_n", "relative_error");
    assert_true(num_at(bal, "held_n") == 5009);
    cJSON_Delete(j);
    av_result_release(&r);
    assert_null(r.net.nodes_m);
    av_scene_release(&s);
}

static void test_dynamic_has_mass_scaling(void **state) {
    (void)state;
    av_scene s;
    load_scene("cases/reference/column_one_layer.json", &s);
    s.integrator = AV_INTEGRATOR_DYNAMIC;
    s.tolerance = 1e-9; /* overridden: the preset's measured error does not apply */
    av_result r;
    make_result(&r);
    r.numerics.mass_scaling = 25;
    cJSON *j = av_result_to_json(&s, &r, NULL);
    assert_non_null(j);
    const cJSON *num = cJSON_GetObjectItem(j, "numerics");
    assert_int_equal(cJSON_GetArraySize(num), 15);
    assert_true(num_at(num, "mass_scaling") == 25);
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(num, "expected_error")));
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(num, "expected_error_worst")));
    /* a knob overridden: still the preset the design named */
    assert_string_equal(str_at(num, "accuracy"), "draft");
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(j, "design_sha256")));
    /* no net in this scene: no breaking load, so no utilisation at all */
    assert_true(
        cJSON_IsNull(cJSON_GetObjectItem(cJSON_GetObjectItem(j, "summary"), "max_utilisation")));
    cJSON_Delete(j);
    av_result_release(&r);
    av_scene_release(&s);
}

/* A standard design: the name and the knobs of the standard preset (API.md "accuracy"). */
static void test_standard_accuracy(void **state) {
    (void)state;
    av_scene s;
    load_scene("cases/example.json", &s);
    av_result r;
    make_result(&r);
    cJSON *j = av_result_to_json(&s, &r, NULL);
    assert_non_null(j);
    const cJSON *num = cJSON_GetObjectItem(j, "numerics");
    assert_string_equal(str_at(num, "accuracy"), "standard");
    const av_preset *p = av_accuracy_preset(AV_ACCURACY_STANDARD);
    assert_true(num_at(num, "cell_m") == p->cell_m && num_at(num, "tolerance") == p->tolerance);
    assert_true(num_at(num, "expected_error_worst") == p->expected_error);
    cJSON_Delete(j);
    av_result_release(&r);
    av_scene_release(&s);
}

static void test_utilisation_null_without_breaking_load(void **state) {
    (void)state;
    av_scene s;
    load_scene("cases/reference/two_span.json", &s);
    s.net.wire.breaking_load_n = 0; /* mesh wires: not given */
    av_result r;
    make_result(&r);
    cJSON *j = av_result_to_json(&s, &r, NULL);
    const cJSON *u = cJSON_GetObjectItem(cJSON_GetObjectItem(j, "net"), "utilisation");
    assert_true(cJSON_IsNull(cJSON_GetArrayItem(u, 0)));
    assert_true(fabs(cJSON_GetArrayItem(u, 1)->valuedouble - 900 / 2e5) < 1e-15);
    assert_true(cJSON_IsNull(cJSON_GetArrayItem(u, 2)));
    assert_string_equal(cJSON_GetObjectItem(j, "status")->valuestring, "ok");
    cJSON_Delete(j);
    av_result_release(&r);
    av_scene_release(&s);
}

static void test_never_nan(void **state) {
    (void)state;
    av_scene s;
    load_scene("cases/reference/two_span.json", &s);
    av_result r;
    make_result(&r);
    r.numerics.max_residual = NAN;
    r.snow.velocity_m_s[4] = INFINITY;
    r.history.base_friction_n[1] = -INFINITY;
    cJSON *j = av_result_to_json(&s, &r, NULL);
    assert_non_null(j);
    char *text = cJSON_PrintUnformatted(j);
    assert_null(strstr(text, "nan"));
    assert_null(strstr(text, "inf"));
    assert_true(
        cJSON_IsNull(cJSON_GetObjectItem(cJSON_GetObjectItem(j, "numerics"), "max_residual")));
    const cJSON *v = cJSON_GetObjectItem(cJSON_GetObjectItem(j, "snow"), "velocity_m_s");
    assert_true(cJSON_IsNull(cJSON_GetArrayItem(cJSON_GetArrayItem(v, 1), 1)));
    assert_string_equal(cJSON_GetObjectItem(j, "status")->valuestring, "failed");
    const cJSON *msgs = cJSON_GetObjectItem(j, "messages");
    assert_int_equal(cJSON_GetArraySize(msgs), 2);
    const char *m = cJSON_GetArrayItem(msgs, 1)->valuestring;
    assert_non_null(strstr(m, "3 non-finite"));
    assert_non_null(strstr(m, "/numerics/max_residual"));
    free(text);
    cJSON_Delete(j);
    /* the first inside an array is named by its indices */
    r.numerics.max_residual = 0.0;
    j = av_result_to_json(&s, &r, NULL);
    m = cJSON_GetArrayItem(cJSON_GetObjectItem(j, "messages"), 1)->valuestring;
    assert_non_null(strstr(m, "2 non-finite"));
    assert_non_null(strstr(m, "/snow/velocity_m_s/1/1)"));
    cJSON_Delete(j);
    av_result_release(&r);
    av_scene_release(&s);
}

static void test_unstable_status_and_empty_result(void **state) {
    (void)state;
    av_scene s;
    load_scene("cases/reference/glide_unstable.json", &s);
    av_result r;
    memset(&r, 0, sizeof r);
    r.status = AV_STATUS_UNSTABLE;
    r.n_messages = 1;
    snprintf(r.messages[0], AV_MESSAGE_LEN, "glide: the slope is steeper than ground friction");
    cJSON *j = av_result_to_json(&s, &r, NULL);
    assert_non_null(j);
    assert_string_equal(cJSON_GetObjectItem(j, "status")->valuestring, "unstable");
    /* every section is there even when empty */
    assert_int_equal(cJSON_GetArraySize(j), 14);
    assert_int_equal(
        cJSON_GetArraySize(cJSON_GetObjectItem(cJSON_GetObjectItem(j, "net"), "nodes_m")), 0);
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(j, "poles")), 0);
    cJSON_Delete(j);
    av_result_release(&r);
    av_scene_release(&s);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exact_keys),
        cmocka_unit_test(test_dynamic_has_mass_scaling),
        cmocka_unit_test(test_standard_accuracy),
        cmocka_unit_test(test_utilisation_null_without_breaking_load),
        cmocka_unit_test(test_never_nan),
        cmocka_unit_test(test_unstable_status_and_empty_result),
    };
    return cmocka_run_group_tests_name("result", tests, NULL, NULL);
}
