/*
 * test_rve.c — RVE size (36) against Table 1 of the paper, and the layer parser.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>

#include "avanet/design.h"
#include "avanet/law.h"

static av_layer layer_of(double rho, double nc) {
    av_layer l;
    memset(&l, 0, sizeof l);
    l.density_kg_m3 = rho;
    l.coordination = nc;
    l.grain_diameter_m = 0.002;
    return l;
}

/* Table 1 (d = 2 mm): radii 0.69, 0.91, 1.45 cm, printed to 2-3 digits: 1 %. */
static void test_table1_radii(void **state) {
    (void)state;
    const double rho[3] = {550, 350, 150}, nc[3] = {5, 3.5, 2}, r_cm[3] = {0.69, 0.91, 1.45};
    for (int i = 0; i < 3; i++) {
        av_layer l = layer_of(rho[i], nc[i]);
        double r = av_rve_radius_m(&l) * 100.0;
        assert_true(fabs(r - r_cm[i]) <= 0.01 * r_cm[i]);
    }
}

static void test_volume_radius_consistent(void **state) {
    (void)state;
    av_layer l = layer_of(300, 3.5);
    double v = av_rve_volume_m3(&l), r = av_rve_radius_m(&l);
    assert_true(fabs(4.0 / 3.0 * 3.14159265358979323846 * r * r * r - v) <= 1e-14 * v);
    /* volume scales as d^3 / (n_c rho) */
    av_layer l2 = l;
    l2.grain_diameter_m *= 2;
    l2.coordination *= 2;
    assert_true(fabs(av_rve_volume_m3(&l2) - 4.0 * v) <= 1e-14 * v);
}

static int parse_layer(const char *text, av_layer *l, av_errors *e) {
    cJSON *o = av_json_parse(text, strlen(text), e);
    assert_non_null(o);
    int ok = av_layer_from_json(o, "/layer", l, e);
    cJSON_Delete(o);
    return ok;
}

static void test_layer_valid_and_defaults(void **state) {
    (void)state;
    av_errors e;
    av_errors_init(&e);
    av_layer l;
    assert_int_equal(parse_layer("{\"thickness_m\": 0.6, \"density_kg_m3\": 300, "
                                 "\"coordination\": 3.5, \"grain_diameter_m\": 0.002, "
                                 "\"ice\": {\"young_pa\": 9e9, \"viscosity_pa_s\": null, "
                                 "\"failure_stress_pa\": null}}",
                                 &l, &e),
                     1);
    assert_int_equal(e.count, 0);
    assert_true(l.thickness_m == 0.6 && l.density_kg_m3 == 300 && l.coordination == 3.5);
    assert_true(l.ice.young_pa == 9e9 && l.ice.exponent == 1.0);
    assert_true(isinf(l.ice.viscosity_pa_s) && isinf(l.ice.failure_stress_pa));
    assert_true(l.fabric_a == 0.0);
    assert_int_equal(parse_layer("{\"thickness_m\": 1, \"density_kg_m3\": 150, "
                                 "\"coordination\": 2, \"grain_diameter_m\": 0.001, "
                                 "\"ice\": {\"young_pa\": 1e9, \"viscosity_pa_s\": 1e11, "
                                 "\"exponent\": 3, \"failure_stress_pa\": 2e5}, "
                                 "\"fabric\": {\"phi_density\": {\"cos2_anisotropy\": -0.4}}}",
                                 &l, &e),
                     1);
    assert_true(l.ice.exponent == 3 && l.ice.viscosity_pa_s == 1e11 && l.fabric_a == -0.4);
    av_errors_free(&e);
}

static void expect_error(const char *text, const char *path, const char *in_message) {
    av_errors e;
    av_errors_init(&e);
    av_layer l;
    assert_int_equal(parse_layer(text, &l, &e), 0);
    assert_string_equal(av_errors_first_path(&e), path);
    assert_non_null(strstr(av_errors_first_message(&e), in_message));
    av_errors_free(&e);
}

#define ICE "\"ice\": {\"young_pa\": 9e9, \"viscosity_pa_s\": null, \"failure_stress_pa\": null}"
#define BASE "\"thickness_m\": 0.6, \"coordination\": 3.5, \"grain_diameter_m\": 0.002, "

static void test_layer_errors(void **state) {
    (void)state;
    expect_error("{" BASE "\"density_kg_m3\": 1000, " ICE "}", "/layer/density_kg_m3", "915");
    expect_error("{" BASE ICE "}", "/layer/density_kg_m3", "required");
    expect_error("{" BASE "\"density_kg_m3\": 300, " ICE ", \"colour\": 1}", "/layer/colour",
                 "unknown");
    expect_error("{" BASE "\"density_kg_m3\": 300}", "/layer/ice", "required");
    expect_error("{" BASE "\"density_kg_m3\": 300, \"ice\": {\"young_pa\": 9e9, "
                 "\"viscosity_pa_s\": 1e11, \"exponent\": 20, \"failure_stress_pa\": null}}",
                 "/layer/ice/exponent", "10");
    expect_error("{" BASE "\"density_kg_m3\": 300, \"ice\": {\"young_pa\": 9e9, "
                 "\"failure_stress_pa\": null}}",
                 "/layer/ice/viscosity_pa_s", "required");
    expect_error("{" BASE "\"density_kg_m3\": 300, " ICE
                 ", \"fabric\": {\"phi_density\": {\"cos2_anisotropy\": 1}}}",
                 "/layer/fabric/phi_density/cos2_anisotropy", "< 1");
    expect_error("{" BASE "\"density_kg_m3\": 300, " ICE
                 ", \"fabric\": {\"phi_density\": \"random\"}}",
                 "/layer/fabric/phi_density", "uniform");
    expect_error("{\"thickness_m\": 0.6, \"density_kg_m3\": 300, \"coordination\": 0, "
                 "\"grain_diameter_m\": 0.002, " ICE "}",
                 "/layer/coordination", "> 0");
    expect_error("[1]", "/layer", "object");
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_table1_radii),
        cmocka_unit_test(test_volume_radius_consistent),
        cmocka_unit_test(test_layer_valid_and_defaults),
        cmocka_unit_test(test_layer_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
