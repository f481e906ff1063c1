/*
 * test_design_canonical.c — the canonical form of a design and its cache key: the same
 * design in any key order, number spelling or with its defaults left out gives the same
 * text and key; a different design gives a different one; the text is a valid design
 * that maps to itself; the key is SHA-256 of canonical text + "\n" + solver version.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <string.h>

#include "avanet/design.h"
#include "design_testutil.h"

/* The same design three ways: keys in another order, numbers spelled otherwise
 * (1e3 / 1000, 0.60 / 6e-1, -0 / 0), defaults written out or left out. */
static const char k_plain[] =
    "{\"slope\": {\"angle_deg\": 35, \"ground_friction_deg\": 0},"
    " \"snowpack\": {\"length_m\": 6, \"width_m\": 12, \"layers\": [{\"thickness_m\": 0.6,"
    " \"density_kg_m3\": 300, \"coordination\": 3.5, \"grain_diameter_m\": 0.002,"
    " \"ice\": {\"young_pa\": 9e9, \"viscosity_pa_s\": 1e11, \"failure_stress_pa\": 2e5}}]},"
    " \"structure\": {\"poles\": [{\"x2_m\": 10, \"width_m\": 0.15, \"height_m\": 2.5},"
    " {\"x2_m\": 2, \"width_m\": 0.15, \"height_m\": 2.5},"
    " {\"x2_m\": 6, \"width_m\": 0.15, \"height_m\": 2.5}],"
    " \"net\": {\"layout\": \"row\", \"mesh_m\": 0.25, \"sag_m\": 0.3, \"contact_size_m\": 0.08,"
    " \"wire\": {\"young_pa\": 1.6e11, \"area_m2\": 2e-5},"
    " \"perimeter\": {\"young_pa\": 1.6e11, \"area_m2\": 1.2e-4, \"breaking_load_n\": 2e5}}},"
    " \"simulation\": {\"duration_s\": 1000}}";
static const char k_reordered[] =
    "{\"simulation\": {\"cell_m\": null, \"duration_s\": 1e3, \"accuracy\": \"standard\","
    " \"integrator\": \"quasi-static\", \"stencil\": \"compact\", \"quadrature\": null,"
    " \"time_step_s\": null, \"tolerance\": null},"
    " \"structure\": {\"net\": {\"perimeter\": {\"breaking_load_n\": 200000.0,"
    " \"area_m2\": 0.00012, \"young_pa\": 160000000000},"
    " \"wire\": {\"area_m2\": 0.00002, \"young_pa\": 1.6E+11, \"breaking_load_n\": null},"
    " \"contact_size_m\": 8e-2, \"sag_m\": 0.30, \"mesh_m\": 0.250, \"layout\": \"row\"},"
    " \"poles\": [{\"height_m\": 2.5, \"x2_m\": 2.0, \"width_m\": 0.15},"
    " {\"height_m\": 2.5, \"width_m\": 0.15, \"x2_m\": 6e0},"
    " {\"width_m\": 0.15, \"x2_m\": 10, \"height_m\": 25e-1}]},"
    " \"snowpack\": {\"sides\": \"free\", \"layers\": [{\"fabric\": {\"phi_density\": \"uniform\"},"
    " \"ice\": {\"failure_stress_pa\": 2e5, \"exponent\": 1, \"viscosity_pa_s\": 1e11,"
    " \"young_pa\": 9000000000}, \"grain_diameter_m\": 2e-3, \"coordination\": 3.50,"
    " \"density_kg_m3\": 3e2, \"thickness_m\": 6e-1}], \"width_m\": 12, \"length_m\": 6},"
    " \"slope\": {\"ground_class\": \"III\", \"ground_friction_deg\": -0, \"angle_deg\": 35.0}}";

static char *canonical_of(const char *text) {
    av_errors e;
    av_errors_init(&e);
    cJSON *root = tu_parse_text(text, &e);
    assert_non_null(root);
    char *c = av_design_canonical(root, &e);
    if (!c) print_error("%s: %s\n", av_errors_first_path(&e), av_errors_first_message(&e));
    assert_non_null(c);
    cJSON_Delete(root);
    av_errors_free(&e);
    return c;
}

static void test_order_and_spelling(void **state) {
    (void)state;
    char *a = canonical_of(k_plain), *b = canonical_of(k_reordered);
    assert_string_equal(a, b);
    char ka[65], kb[65];
    av_design_key(a, ka);
    av_design_key(b, kb);
    assert_string_equal(ka, kb);
    assert_int_equal(strlen(ka), 64);
    /* one form per number, defaults and presets filled in, poles sorted */
    assert_non_null(strstr(a, "\"duration_s\":1000,"));
    assert_non_null(strstr(a, "\"ground_friction_deg\":0}"));
    assert_non_null(strstr(a, "\"cell_m\":0.05,"));
    assert_non_null(strstr(a, "\"quadrature\":[24,16]")); /* standard, linear bonds */
    assert_non_null(strstr(a, "\"ground_class\":\"III\""));
    assert_non_null(strstr(a, "\"breaking_load_n\":null"));
    assert_non_null(strstr(a, "\"x2_m\":2}"));
    assert_true(strstr(a, "\"x2_m\":2}") < strstr(a, "\"x2_m\":6}"));
    assert_true(strstr(a, "\"x2_m\":6}") < strstr(a, "\"x2_m\":10}"));
    assert_null(strchr(a, ' '));
    assert_null(strstr(a, "mass_scaling")); /* quasi-static */
    free(a);
    free(b);
}

static void test_keys_sorted(void **state) {
    (void)state;
    char *a = canonical_of(k_plain);
    const char *order[] = {"\"simulation\"", "\"slope\"", "\"snowpack\"", "\"structure\""};
    for (int i = 0; i + 1 < 4; i++)
        assert_true(strstr(a, order[i]) < strstr(a, order[i + 1]));
    assert_true(strstr(a, "\"accuracy\"") < strstr(a, "\"cell_m\""));
    assert_true(strstr(a, "\"cell_m\"") < strstr(a, "\"duration_s\""));
    free(a);
}

static void test_different_designs_differ(void **state) {
    (void)state;
    char *a = canonical_of(k_plain);
    char *text = strdup(k_plain);
    char *p = strstr(text, "\"density_kg_m3\": 300");
    assert_non_null(p);
    memcpy(p, "\"density_kg_m3\": 301", 20);
    char *b = canonical_of(text);
    assert_string_not_equal(a, b);
    char ka[65], kb[65];
    av_design_key(a, ka);
    av_design_key(b, kb);
    assert_string_not_equal(ka, kb);
    free(a);
    free(b);
    free(text);
}

/* The canonical text is a valid design whose canonical text is itself, for every case. */
static void test_round_trip(void **state) {
    (void)state;
    static const char *const files[] = {
        "cases/example.json", "cases/reference/column_two_layers.json",
        "cases/reference/poles_only.json", "cases/reference/symmetric.json"};
    for (int i = 0; i < 4; i++) {
        char *text = tu_slurp(files[i], NULL);
        assert_non_null(text);
        char *a = canonical_of(text);
        char *b = canonical_of(a);
        assert_string_equal(a, b);
        free(a);
        free(b);
        free(text);
    }
    /* explicit panels, an anisotropic fabric, infinite viscosity, dynamic integrator */
    const char *extra =
        "{\"name\": \"panels \\\"quoted\\\"\", \"slope\": {\"angle_deg\": 30,"
        " \"ground_friction_deg\": 20, \"ground_class\": \"I\"},"
        " \"snowpack\": {\"length_m\": 3, \"width_m\": 4, \"sides\": \"blocked\","
        " \"layers\": [{\"thickness_m\": 0.5, \"density_kg_m3\": 250, \"coordination\": 3,"
        " \"grain_diameter_m\": 0.002, \"ice\": {\"young_pa\": 9e9, \"viscosity_pa_s\": null,"
        " \"exponent\": 1.5, \"failure_stress_pa\": null},"
        " \"fabric\": {\"phi_density\": {\"cos2_anisotropy\": 0.3}}}]},"
        " \"structure\": {\"net\": {\"panels\": [{\"vertices\": [[0, 0], [4, 0], [2, 1.5]]}],"
        " \"mesh_m\": 0.5, \"sag_m\": 0.1, \"contact_size_m\": 0.1,"
        " \"wire\": {\"young_pa\": 1.6e11, \"area_m2\": 2e-5, \"breaking_load_n\": 3e4},"
        " \"perimeter\": {\"young_pa\": 1.6e11, \"area_m2\": 1e-4}}},"
        " \"simulation\": {\"duration_s\": 600, \"integrator\": \"dynamic\","
        " \"mass_scaling\": 4, \"accuracy\": \"draft\"}}";
    char *a = canonical_of(extra);
    char *b = canonical_of(a);
    assert_string_equal(a, b);
    assert_non_null(strstr(a, "\"cos2_anisotropy\":0.3"));
    assert_non_null(strstr(a, "\"viscosity_pa_s\":null"));
    assert_non_null(strstr(a, "\"mass_scaling\":4"));
    assert_non_null(strstr(a, "\"name\":\"panels \\\"quoted\\\"\""));
    assert_non_null(strstr(a, "\"vertices\":[[0,0],[4,0],[2,1.5]]"));
    free(a);
    free(b);
}

static void test_invalid_has_no_canonical(void **state) {
    (void)state;
    av_errors e;
    av_errors_init(&e);
    cJSON *root = tu_parse_text("{\"slope\": {}}", &e);
    assert_null(av_design_canonical(root, &e));
    assert_true(e.count > 0);
    cJSON_Delete(root);
    av_errors_free(&e);
}

/* sha256("abc\navanet 0.4.0"), computed independently (Python hashlib). */
static void test_key_vector(void **state) {
    (void)state;
    char key[65];
    assert_string_equal(AV_SOLVER_NAME, "avanet 0.4.0");
    av_design_key("abc", key);
    assert_string_equal(key, "994c06b3606073486238d2dfede799da7bfd1dcc9a465b6ad3e429d1adf908eb");
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_order_and_spelling),       cmocka_unit_test(test_keys_sorted),
        cmocka_unit_test(test_different_designs_differ), cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_invalid_has_no_canonical), cmocka_unit_test(test_key_vector),
    };
    return cmocka_run_group_tests_name("design_canonical", tests, NULL, NULL);
}
