/*
 * test_row_unit_cell.c — one span of an endless row (API.md, second round: the "row"
 * layout accepts one pole on periodic sides). A periodic row of n equal spans is n copies
 * of one span, so its force per metre, largest wire tension, pole force and deflection
 * must not depend on n; the single span is the cheapest way to ask for them.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avanet/design.h"

#define SPAN_M 2.0

/* A periodic row of n spans of SPAN_M, one 1.5 m pole in the middle of each, under two
 * layers of snow (0.5 m at 350 kg/m3 on the ground, 0.4 m at 200 above), 2 h at draft. */
static int row_design(int n, const char *sides, char *out, size_t len) {
    char poles[1024] = "";
    size_t at = 0;
    for (int i = 0; i < n; i++)
        at += (size_t)snprintf(poles + at, sizeof poles - at,
                               "%s{\"x2_m\": %g, \"width_m\": 0.15, \"height_m\": 1.5}",
                               i ? ", " : "", SPAN_M * (i + 0.5));
    static const char *const layer =
        "{\"thickness_m\": %g, \"density_kg_m3\": %g, \"coordination\": 3.5, "
        "\"grain_diameter_m\": 0.002, \"ice\": {\"young_pa\": 9e9, \"viscosity_pa_s\": 1e11, "
        "\"exponent\": 1.0, \"failure_stress_pa\": 2e5}, \"fabric\": {\"phi_density\": "
        "\"uniform\"}}";
    char l0[512], l1[512];
    snprintf(l0, sizeof l0, layer, 0.5, 350.0);
    snprintf(l1, sizeof l1, layer, 0.4, 200.0);
    int k = snprintf(
        out, len,
        "{\"slope\": {\"angle_deg\": 38, \"ground_friction_deg\": 28},"
        " \"snowpack\": {\"length_m\": 3, \"width_m\": %g, \"sides\": \"%s\","
        " \"layers\": [%s, %s]},"
        " \"structure\": {\"poles\": [%s], \"net\": {\"layout\": \"row\", \"mesh_m\": 0.25,"
        " \"sag_m\": 0.2, \"contact_size_m\": 0.15,"
        " \"wire\": {\"young_pa\": 1.6e11, \"area_m2\": 2e-5},"
        " \"perimeter\": {\"young_pa\": 1.6e11, \"area_m2\": 1.2e-4}}},"
        " \"simulation\": {\"duration_s\": 7200, \"accuracy\": \"draft\"}}",
        SPAN_M * n, sides, l0, l1, poles);
    return k > 0 && (size_t)k < len;
}

static int parse(int n, const char *sides, av_scene *s, av_errors *e) {
    static char text[8192];
    assert_true(row_design(n, sides, text, sizeof text));
    cJSON *root = av_json_parse(text, strlen(text), e);
    assert_non_null(root);
    int rc = av_design_from_json(root, s, e);
    cJSON_Delete(root);
    return rc;
}

/* One pole is enough on periodic sides; on free sides the parser still asks for two and
 * names the field. */
static void test_one_pole_accepted_only_on_periodic_sides(void **state) {
    (void)state;
    av_scene s = {0};
    av_errors e;
    av_errors_init(&e);
    assert_int_equal(parse(1, "periodic", &s, &e), AV_OK);
    assert_int_equal(s.n_poles, 1);
    av_scene_release(&s);
    av_errors_free(&e);

    av_errors_init(&e);
    assert_int_equal(parse(1, "free", &s, &e), AV_EINPUT);
    assert_int_equal(e.count, 1);
    assert_string_equal(av_errors_first_path(&e), "/structure/net/layout");
    assert_non_null(strstr(av_errors_first_message(&e), "at least 2 poles"));
    av_errors_free(&e);
}

typedef struct figures {
    double per_metre, tension, pole, deflection;
    int nodes, wires;
} figures;

static figures solve_row(int n) {
    av_scene s = {0};
    av_errors e;
    av_errors_init(&e);
    assert_int_equal(parse(n, "periodic", &s, &e), AV_OK);
    av_errors_free(&e);
    av_result r = {0};
    assert_int_equal(av_solve(&s, NULL, &r), AV_OK);
    assert_int_equal(r.status, AV_STATUS_OK);
    assert_int_equal(r.n_poles, n);
    figures f = {r.summary.force_per_metre_n_m,
                 r.summary.max_wire_tension_n,
                 0.0,
                 r.summary.max_deflection_m,
                 r.net.n_nodes,
                 r.net.n_wires};
    for (int i = 0; i < r.n_poles; i++)
        f.pole = fmax(f.pole, r.poles[i].force_n);
    av_result_release(&r);
    av_scene_release(&s);
    return f;
}

static double rel(double a, double b) {
    return fabs(a - b) / fmax(fabs(b), 1e-300);
}

/* One, two and three spans: the same problem repeated, so the figures agree to the
 * rounding of the solves (measured: 2e-11 relative on the largest tension, 1e-14 on the
 * force per metre). The bound, 1e-6, sits far above that and far below any error of
 * the discretisation (1 % at draft), so a span whose net or snow differed from its
 * neighbours' (a seam rope doubled, a panel missing) would fail it. The one-span net is
 * the unit cell of the others: n times fewer nodes and wires. */
static void test_one_span_is_the_unit_cell(void **state) {
    (void)state;
    figures one = solve_row(1);
    assert_true(one.per_metre > 0 && one.tension > 0 && one.pole > 0 && one.deflection > 0);
    for (int n = 2; n <= 3; n++) {
        figures f = solve_row(n);
        fprintf(stderr,
                "# %d spans: per metre %.10g (1 span %.10g), tension %.10g (%.10g), pole "
                "%.10g (%.10g)\n",
                n, f.per_metre, one.per_metre, f.tension, one.tension, f.pole, one.pole);
        assert_true(rel(f.per_metre, one.per_metre) < 1e-6);
        assert_true(rel(f.tension, one.tension) < 1e-6);
        assert_true(rel(f.pole, one.pole) < 1e-6);
        assert_true(rel(f.deflection, one.deflection) < 1e-6);
        assert_int_equal(f.nodes, n * one.nodes);
        assert_int_equal(f.wires, n * one.wires);
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_one_pole_accepted_only_on_periodic_sides),
        cmocka_unit_test(test_one_span_is_the_unit_cell),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
