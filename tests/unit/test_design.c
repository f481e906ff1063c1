/*
 * test_design.c — reading and validating designs: every case in cases/ is valid, every
 * malformed design of tests/data/design is refused with the recorded JSON Pointer,
 * presets resolve and yield to overrides, poles are sorted, every error is reported,
 * condition (47) names the layer, the size of its cells and r_e (36), and the row and
 * column rule and the cost model (quadrature and the dynamic integrator's explicit steps
 * included) match hand counts.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <dirent.h>
#include <math.h>
#include <string.h>

#include "avanet/cells.h"
#include "avanet/design.h"
#include "design_testutil.h"

static const char *const k_cases[] = {
    "cases/example.json",
    "cases/reference/column_one_layer.json",
    "cases/reference/column_two_layers.json",
    "cases/reference/glide_unstable.json",
    "cases/reference/poles_only.json",
    "cases/reference/two_span.json",
    "cases/reference/symmetric.json",
};

/* Read a case file into s; fails the test unless it is valid. */
static void load_valid(const char *path, av_scene *s) {
    av_errors e;
    av_errors_init(&e);
    cJSON *root = tu_parse_file(path, &e);
    assert_non_null(root);
    int rc = av_design_from_json(root, s, &e);
    if (rc != AV_OK)
        print_error("%s: %s: %s\n", path, av_errors_first_path(&e), av_errors_first_message(&e));
    assert_int_equal(rc, AV_OK);
    assert_int_equal(e.count, 0);
    cJSON_Delete(root);
    av_errors_free(&e);
}

/* Validate a design text; returns the status and leaves the errors in e. */
static int validate_text(const char *text, av_scene *s, av_errors *e) {
    cJSON *root = tu_parse_text(text, e);
    if (!root) return -1;
    int rc = av_design_from_json(root, s, e);
    cJSON_Delete(root);
    return rc;
}

static void test_cases_validate(void **state) {
    (void)state;
    for (size_t i = 0; i < sizeof k_cases / sizeof *k_cases; i++) {
        av_scene s;
        load_valid(k_cases[i], &s);
        assert_true(s.n_layers >= 1);
        av_scene_release(&s);
    }
}

static void test_example_fields(void **state) {
    (void)state;
    av_scene s;
    load_valid("cases/example.json", &s);
    assert_true(s.slope_deg == 35.0 && s.ground_friction_deg == 28.0);
    assert_int_equal(s.ground_class, 3);
    assert_true(s.length_m == 6.0 && s.width_m == 12.0);
    assert_int_equal(s.sides, AV_SIDES_FREE);
    assert_int_equal(s.n_layers, 1);
    assert_true(s.layers[0].density_kg_m3 == 300 && s.layers[0].ice.young_pa == 9.0e9);
    assert_int_equal(s.n_poles, 3);
    assert_true(s.poles[1].x2_m == 6.0 && s.poles[1].height_m == 2.5);
    assert_true(s.net.present && s.net.layout_row);
    assert_int_equal(s.net.n_panels, 0);
    assert_true(s.net.mesh_m == 0.25 && s.net.sag_m == 0.3 && s.net.contact_size_m == 0.08);
    assert_true(s.net.wire.area_m2 == 2.0e-5 && s.net.perimeter.breaking_load_n == 2.0e5);
    assert_int_equal(s.accuracy, AV_ACCURACY_STANDARD);
    assert_int_equal(s.integrator, AV_INTEGRATOR_QUASI_STATIC);
    assert_true(s.duration_s == 172800 && s.output_every_s == 3600 && s.mass_scaling == 1);
    av_scene_release(&s);
    assert_null(s.layers);
    assert_null(s.poles);
}

/* Every bad_*.json of tests/data/design is listed in expected.txt and gives its pointer
 * as the first error. */
static void test_bad_designs(void **state) {
    (void)state;
    char *table = tu_slurp("tests/data/design/expected.txt", NULL);
    assert_non_null(table);
    int listed = 0;
    for (char *line = strtok(table, "\n"); line; line = strtok(NULL, "\n")) {
        if (line[0] == '#') continue;
        char *tab = strchr(line, '\t');
        assert_non_null(tab);
        *tab = '\0';
        const char *file = line, *pointer = tab + 1;
        char path[512];
        snprintf(path, sizeof path, "tests/data/design/%s", file);
        size_t len = 0;
        char *text = tu_slurp(path, &len);
        assert_non_null(text);
        av_errors e;
        av_errors_init(&e);
        av_scene s;
        cJSON *root = av_json_parse(text, len, &e);
        int rc = root ? av_design_from_json(root, &s, &e) : AV_EINPUT;
        if (rc != AV_EINPUT || strcmp(av_errors_first_path(&e), pointer) != 0)
            print_error("%s: expected %s, got rc %d at \"%s\": %s\n", file, pointer, rc,
                        av_errors_first_path(&e), av_errors_first_message(&e));
        assert_int_equal(rc, AV_EINPUT);
        assert_string_equal(av_errors_first_path(&e), pointer);
        assert_true(strlen(av_errors_first_message(&e)) > 0);
        if (root) assert_null(s.layers); /* released on error */
        cJSON_Delete(root);
        av_errors_free(&e);
        free(text);
        listed++;
    }
    free(table);
    int files = 0;
    DIR *d = opendir("tests/data/design");
    assert_non_null(d);
    for (struct dirent *de; (de = readdir(d));)
        if (strncmp(de->d_name, "bad_", 4) == 0) files++;
    closedir(d);
    assert_int_equal(files, listed);
    assert_true(listed >= 25);
}

/* A small valid design with the layer's grain diameter and the simulation part given. */
static char *design_with_grain(const char *simulation, double grain_m) {
    static const char head[] =
        "{\"slope\": {\"angle_deg\": 30, \"ground_friction_deg\": 35},"
        " \"snowpack\": {\"length_m\": 5, \"width_m\": 1, \"sides\": \"periodic\","
        " \"layers\": [{\"thickness_m\": 1.2, \"density_kg_m3\": 300, \"coordination\": 3.5,"
        " \"grain_diameter_m\": %.17g, \"ice\": {\"young_pa\": 9e9, \"viscosity_pa_s\": 1e11,"
        " \"failure_stress_pa\": null}}]}, \"simulation\": %s}";
    size_t n = sizeof head + strlen(simulation) + 32;
    char *text = malloc(n);
    snprintf(text, n, head, grain_m, simulation);
    return text;
}

/* A small valid design with the simulation part given as text. */
static char *design_with(const char *simulation) {
    return design_with_grain(simulation, 0.002);
}

static void test_presets(void **state) {
    (void)state;
    static const char *const names[] = {"draft", "standard", "fine"};
    static const double cell[] = {0.1, 0.05, 0.0125}, dt[] = {3600, 1800, 900},
                        tol[] = {1e-3, 1e-4, 1e-5};
    /* the design's bonds are linear: the presets' quadrature for linear bonds */
    static const int nt[] = {16, 24, 32}, nm[] = {12, 16, 24};
    for (int a = 0; a < 3; a++) {
        char sim[256];
        snprintf(sim, sizeof sim, "{\"duration_s\": 86400, \"accuracy\": \"%s\", \"cell_m\": null}",
                 names[a]);
        char *text = design_with(sim);
        av_errors e;
        av_errors_init(&e);
        av_scene s;
        assert_int_equal(validate_text(text, &s, &e), AV_OK);
        assert_int_equal(s.accuracy, a);
        assert_true(s.cell_m == cell[a] && s.time_step_s == dt[a] && s.tolerance == tol[a]);
        assert_int_equal(s.n_theta, nt[a]);
        assert_int_equal(s.n_mu, nm[a]);
        assert_true(s.output_every_s == s.time_step_s); /* default: every step */
        const av_preset *p = av_accuracy_preset((av_accuracy)a);
        assert_true(p->cell_m == cell[a] && p->time_step_s == dt[a]);
        /* non-linear bonds in any layer: fewer directions, each costs at every face */
        static const int nt_nl[] = {8, 12, 16}, nm_nl[] = {6, 8, 12};
        int q[2];
        s.layers[0].ice.exponent = 3.0;
        av_preset_quadrature(p, &s, q);
        assert_true(q[0] == nt_nl[a] && q[1] == nm_nl[a]);
        s.layers[0].ice.exponent = 1.0;
        av_preset_quadrature(p, &s, q);
        assert_true(q[0] == nt[a] && q[1] == nm[a]);
        av_scene_release(&s);
        av_errors_free(&e);
        free(text);
    }
    /* every preset value yields to an explicit one */
    char *text = design_with("{\"duration_s\": 86400, \"accuracy\": \"fine\", \"cell_m\": 0.15,"
                             " \"time_step_s\": 900, \"quadrature\": [10, 7],"
                             " \"tolerance\": 1e-5, \"output_every_s\": 7200}");
    av_errors e;
    av_errors_init(&e);
    av_scene s;
    assert_int_equal(validate_text(text, &s, &e), AV_OK);
    assert_true(s.cell_m == 0.15 && s.time_step_s == 900 && s.tolerance == 1e-5);
    assert_true(s.n_theta == 10 && s.n_mu == 7 && s.output_every_s == 7200);
    av_scene_release(&s);
    free(text);
    /* absent accuracy is standard; a preset step longer than the duration is cut to it */
    text = design_with("{\"duration_s\": 600}");
    assert_int_equal(validate_text(text, &s, &e), AV_OK);
    assert_int_equal(s.accuracy, AV_ACCURACY_STANDARD);
    assert_true(s.time_step_s == 600 && s.cell_m == 0.05);
    av_scene_release(&s);
    free(text);
    /* mass scaling with the dynamic integrator */
    text = design_with("{\"duration_s\": 600, \"integrator\": \"dynamic\", \"mass_scaling\": 50}");
    assert_int_equal(validate_text(text, &s, &e), AV_OK);
    assert_true(s.integrator == AV_INTEGRATOR_DYNAMIC && s.mass_scaling == 50);
    av_scene_release(&s);
    free(text);
    assert_int_equal(e.count, 0);
    av_errors_free(&e);
}

static void test_poles_sorted(void **state) {
    (void)state;
    const char *text =
        "{\"slope\": {\"angle_deg\": 35, \"ground_friction_deg\": 28},"
        " \"snowpack\": {\"length_m\": 4, \"width_m\": 6, \"layers\": [{\"thickness_m\": 0.8,"
        " \"density_kg_m3\": 300, \"coordination\": 3.5, \"grain_diameter_m\": 0.002,"
        " \"ice\": {\"young_pa\": 9e9, \"viscosity_pa_s\": 1e11, \"failure_stress_pa\": 2e5}}]},"
        " \"structure\": {\"poles\": [{\"x2_m\": 5, \"width_m\": 0.1, \"height_m\": 1.1},"
        " {\"x2_m\": 1, \"width_m\": 0.2, \"height_m\": 1.2},"
        " {\"x2_m\": 3, \"width_m\": 0.3, \"height_m\": 1.3}]},"
        " \"simulation\": {\"duration_s\": 3600, \"accuracy\": \"draft\"}}";
    av_errors e;
    av_errors_init(&e);
    av_scene s;
    assert_int_equal(validate_text(text, &s, &e), AV_OK);
    assert_int_equal(s.n_poles, 3);
    assert_false(s.net.present);
    assert_true(s.poles[0].x2_m == 1 && s.poles[0].height_m == 1.2 && s.poles[0].width_m == 0.2);
    assert_true(s.poles[1].x2_m == 3 && s.poles[1].height_m == 1.3);
    assert_true(s.poles[2].x2_m == 5 && s.poles[2].height_m == 1.1);
    av_scene_release(&s);
    av_errors_free(&e);
}

/* Independent mistakes in several sections are all reported, each at its pointer. */
static void test_every_error_reported(void **state) {
    (void)state;
    const char *text =
        "{\"slope\": {\"angle_deg\": -5, \"ground_friction_deg\": 28, \"colour\": 1},"
        " \"snowpack\": {\"length_m\": 4, \"width_m\": 0, \"layers\": [{\"thickness_m\": 0.8,"
        " \"density_kg_m3\": 10, \"coordination\": 3.5, \"grain_diameter_m\": 0.002,"
        " \"ice\": {\"young_pa\": 9e9, \"viscosity_pa_s\": 1e11, \"failure_stress_pa\": 2e5}}]},"
        " \"simulation\": {\"duration_s\": 3600, \"stencil\": \"corner\"}}";
    static const char *const paths[] = {"/slope/colour", "/slope/angle_deg", "/snowpack/width_m",
                                        "/snowpack/layers/0/density_kg_m3", "/simulation/stencil"};
    av_errors e;
    av_errors_init(&e);
    av_scene s;
    assert_int_equal(validate_text(text, &s, &e), AV_EINPUT);
    assert_int_equal(e.count, 5);
    for (int i = 0; i < 5; i++) {
        const cJSON *item = cJSON_GetArrayItem(e.list, i);
        assert_string_equal(cJSON_GetObjectItem(item, "path")->valuestring, paths[i]);
    }
    /* the limit is in the message */
    assert_non_null(strstr(cJSON_GetArrayItem(e.list, 1)->child->next->valuestring, "> 0"));
    av_errors_free(&e);
}

/* (36): v_e = (pi d^3 / 6)(N_b^0 / n_c)(rho_ice / rho), r_e = (3 v_e / 4 pi)^(1/3). */
static double rve_radius(double d, double n_c, double rho) {
    const double pi = 3.14159265358979323846;
    double v = pi * d * d * d / 6.0 * (1000.0 / n_c) * (915.0 / rho);
    return cbrt(3.0 * v / (4.0 * pi));
}

static void test_condition_47_message(void **state) {
    (void)state;
    av_errors e;
    av_errors_init(&e);
    cJSON *root = tu_parse_file("tests/data/design/bad_condition_47.json", &e);
    assert_non_null(root);
    av_scene s;
    assert_int_equal(av_design_from_json(root, &s, &e), AV_EINPUT);
    assert_int_equal(e.count, 1);
    assert_string_equal(av_errors_first_path(&e), "/snowpack/layers/0");
    char r_e[32];
    snprintf(r_e, sizeof r_e, "r_e = %g m", rve_radius(0.002, 2, 150));
    const char *msg = av_errors_first_message(&e);
    assert_non_null(strstr(msg, r_e));
    assert_non_null(strstr(msg, "(47)"));
    assert_non_null(strstr(msg, "0.01 m high"));
    /* Table 1 of the paper: 1.45 cm at rho 150, n_c 2, d 2 mm */
    assert_true(fabs(rve_radius(0.002, 2, 150) - 0.0145) < 5e-5);
    cJSON_Delete(root);
    av_errors_free(&e);
}

static void test_rows_and_columns(void **state) {
    (void)state;
    assert_int_equal(av_layer_rows(0.6, 0.2, 0.0095), 3); /* 0.6 / 0.2 exactly */
    assert_int_equal(av_layer_rows(0.6, 0.1, 0.0095), 6);
    assert_int_equal(av_layer_rows(0.65, 0.1, 0.0095), 7); /* rounded up */
    assert_int_equal(av_layer_rows(0.1, 0.2, 0.0095), AV_MIN_ROWS_PER_LAYER);
    /* a thin layer: 3 rows would be 1 cm < r_e 1.45 cm, 2 rows are 1.5 cm > r_e */
    assert_int_equal(av_layer_rows(0.03, 0.2, 0.0145), 2);
    assert_int_equal(av_layer_rows(0.01, 0.2, 0.0145), 1);
    /* an explicit fine cell is never coarsened: (47) then reports it */
    assert_int_equal(av_layer_rows(0.8, 0.01, 0.0145), 80);
    assert_int_equal(av_grid_columns(12, 0.1), 120);
    assert_int_equal(av_grid_columns(1.0, 0.3), 4);
    assert_int_equal(av_grid_columns(0.05, 0.2), 1);
}

/* A preset run unchanged carries its measured error; any override makes it unknown. */
static void test_expected_error(void **state) {
    (void)state;
    av_scene s;
    load_valid("cases/reference/two_span.json", &s); /* draft, nothing overridden */
    const av_preset *p = av_accuracy_preset(AV_ACCURACY_DRAFT);
    assert_true(p->expected_error > 0 && p->expected_error < 1);
    assert_true(av_scene_expected_error(&s) == p->expected_error);
    s.tolerance *= 0.1;
    assert_true(av_scene_expected_error(&s) == -1.0);
    av_scene_release(&s);
    for (int a = 0; a < 3; a++) { /* each a measured relative error */
        const av_preset *q = av_accuracy_preset((av_accuracy)a);
        assert_true(q->expected_error > 0 && q->expected_error < 1);
    }
}

/* The estimate is the sum of its terms weighted by av_cost_coef_s; each term is checked
 * against a hand count. */
static void expect_terms(const av_scene *s, const double want[AV_COST_TERMS]) {
    double t[AV_COST_TERMS], cost = 0.0;
    av_design_cost_terms(s, t);
    for (int i = 0; i < AV_COST_TERMS; i++) {
        assert_true(fabs(t[i] - want[i]) <= 1e-12 * fabs(want[i]));
        cost += av_cost_coef_s[i] * want[i];
    }
    assert_true(fabs(av_design_cost_s(s) - cost) <= 1e-12 * cost);
}

/* Quasi-static terms: the floor, N = cells + net nodes once (and, with a net, N x nodes
 * per metre across the slope), and per step N (and N again with a net, and with bonds
 * that can fail), the nodes, D = faces x directions of the failing layers. The reference
 * scenes' bonds have a finite failure stress. */
static void test_cost_model(void **state) {
    (void)state;
    av_scene s;
    /* one column (periodic, no structure) of 10 rows (1 m / 0.1), 10 faces (one below each
     * cell), 10 steps (36000 / 3600), quadrature [16, 12] (draft, linear bonds) */
    load_valid("cases/reference/column_one_layer.json", &s);
    expect_terms(&s, (double[AV_COST_TERMS]){[AV_COST_T_FLOOR] = 1,
                                             [AV_COST_T_SETUP] = 10,
                                             [AV_COST_T_STEP] = 100,
                                             [AV_COST_T_STEP_FAIL] = 100,
                                             [AV_COST_T_DIR_FAIL] = 10 * 10 * 192});
    av_scene_release(&s);
    /* 60 x 8 cells, 4 steps; 5 row panels of longest edge 2 m at mesh 0.5 m: 4 parts per
     * edge, 15 nodes each, 75 in all; per row 60 faces below and 59 between columns */
    load_valid("cases/reference/two_span.json", &s);
    expect_terms(&s, (double[AV_COST_TERMS]){[AV_COST_T_FLOOR] = 1,
                                             [AV_COST_T_SETUP] = 555,
                                             [AV_COST_T_STEP] = 4 * 555,
                                             [AV_COST_T_STEP_NET] = 4 * 555,
                                             [AV_COST_T_STEP_FAIL] = 4 * 555,
                                             [AV_COST_T_NODE] = 4 * 75,
                                             [AV_COST_T_DIR_FAIL] = 4 * 8 * 119 * 192,
                                             [AV_COST_T_NET_SETTLE] = 555.0 * 75 / 6,
                                             /* sag 0.2 m on a 0.5 m mesh */
                                             [AV_COST_T_NET_SAG] = 555.0 * 75 / 6 * 0.4,
                                             /* 0.8 m at 300 kg/m3 on 35 deg, eta 1e11 Pa s,
                                              * 3600 s steps, the two after the first
                                              * two */
                                             [AV_COST_T_NET_CREEP] =
                                                 2 * 555 * 300 * 0.8 * 9.81 *
                                                 sin(35.0 * 3.14159265358979323846 / 180.0) / 1e11 *
                                                 3600});
    /* more cells cost more */
    double coarse = av_design_cost_s(&s);
    s.cell_m = 0.05;
    assert_true(av_design_cost_s(&s) > coarse);
    av_scene_release(&s);
    /* periodic sides with poles: 40 x 8 cells, 4 steps, per row 40 faces below and 40
     * between columns (one across the sides), no more than free sides otherwise */
    load_valid("cases/reference/poles_only.json", &s);
    expect_terms(&s, (double[AV_COST_TERMS]){[AV_COST_T_FLOOR] = 1,
                                             [AV_COST_T_SETUP] = 320,
                                             [AV_COST_T_STEP] = 4 * 320,
                                             [AV_COST_T_STEP_FAIL] = 4 * 320,
                                             [AV_COST_T_DIR_FAIL] = 4 * 8 * 80 * 192});
    av_scene_release(&s);
}

/* Bonds with a state per direction cost in proportion to the directions: failing linear
 * ones and non-linear ones (elastic ones of any exponent as failing), each by its hand count
 * (two_span at draft: 952 faces, 4 steps, with a net; non-linear bonds also by |n - 1| = 2 times
 * the decades of the Maxwell time eta / E a 3600 s step spans); linear bonds that never fail cost
 * the same at any quadrature. */
static void test_cost_quadrature(void **state) {
    (void)state;
    av_scene s;
    load_valid("cases/reference/two_span.json", &s);
    const double more = 64 * 64 - 8 * 6; /* [64, 64] against [8, 6] */
    const double per_dir[3] = {AV_COST_DIR_FAIL_S, AV_COST_DIR_NL_S + AV_COST_DIR_NL_NET_S, 0};
    for (int kind = 0; kind < 3; kind++) {
        s.layers[0].ice.exponent = kind == 1 ? 3.0 : 1.0;
        s.layers[0].ice.failure_stress_pa = kind == 2 ? INFINITY : 2e3;
        s.n_theta = 8;
        s.n_mu = 6;
        double coarse = av_design_cost_s(&s);
        s.n_theta = s.n_mu = 64;
        double fine = av_design_cost_s(&s), expect = 4 * per_dir[kind] * 952 * more;
        if (kind == 1)
            expect +=
                4 * AV_COST_DIR_NL_STIFF_S * 952 * more * 2.0 *
                log10(1.0 + 3600.0 * s.layers[0].ice.young_pa / s.layers[0].ice.viscosity_pa_s);
        if (kind == 2)
            assert_true(fine == coarse);
        else
            assert_true(fabs(fine - coarse - expect) <= 1e-9 * expect + 1e-15 * coarse);
    }
    /* elastic bonds (no viscosity) of exponent 3 solve no flow rule: their directions are
     * summed as failing bonds' are, not counted as non-linear */
    for (int i = 0; i < s.n_layers; i++) {
        s.layers[i].ice.exponent = 3.0;
        s.layers[i].ice.viscosity_pa_s = INFINITY;
        s.layers[i].ice.failure_stress_pa = INFINITY;
    }
    double t[AV_COST_TERMS];
    av_design_cost_terms(&s, t);
    assert_true(t[AV_COST_T_DIR_NL] == 0.0 && t[AV_COST_T_DIR_NL_STIFF] == 0.0);
    assert_true(t[AV_COST_T_DIR_FAIL] == 4.0 * 952 * 64 * 64);
    assert_true(t[AV_COST_T_STEP_FAIL] == 0.0);
    av_scene_release(&s);
}

/* The dynamic integrator's explicit steps are of its stable step, some 3e-5 s on
 * two_span's 0.1 m cells, not of time_step_s: over the scene's 4 hours its estimate is
 * far above the quasi-static run's, and it is the hand count over av_dynamic_plan()'s
 * steps (555 cells and nodes, 952 faces of failing bonds, 192 directions). */
static void test_cost_dynamic(void **state) {
    (void)state;
    av_scene s;
    load_valid("cases/reference/two_span.json", &s);
    double quasi_static = av_design_cost_s(&s);
    s.integrator = AV_INTEGRATOR_DYNAMIC;
    double dynamic = av_design_cost_s(&s), step, steps;
    assert_int_equal(av_dynamic_plan(&s, &step, &steps), AV_OK);
    assert_true(step > 0 && step < 1e-4);
    assert_true(steps >= s.duration_s / step);
    double expect = AV_COST_FLOOR_S + AV_COST_SETUP_S * 555 +
                    steps * (AV_COST_EXPLICIT_S * 555 + AV_COST_EXPLICIT_DIR_FAIL_S * 952 * 192);
    assert_true(fabs(dynamic - expect) < 1e-12 * expect);
    assert_true(dynamic >= 100 * quasi_static);
    /* two seconds of it are still 100 times the quasi-static step of two seconds */
    s.duration_s = s.time_step_s = s.output_every_s = 2.0;
    dynamic = av_design_cost_s(&s);
    s.integrator = AV_INTEGRATOR_QUASI_STATIC;
    assert_true(dynamic >= 100 * av_design_cost_s(&s));
    av_scene_release(&s);
}

/* A preset's cells are a target: on coarse grains (RVE radius 0.024 m for 5 mm grains) the
 * fine preset's 12.5 mm cells break condition (47), so they are doubled until they hold,
 * and the scene claims no measured error; cells given explicitly are refused instead. */
static void test_preset_cells_respect_condition_47(void **state) {
    (void)state;
    av_errors e;
    av_errors_init(&e);
    av_scene s;
    char *text = design_with_grain("{\"duration_s\": 86400, \"accuracy\": \"fine\"}", 0.005);
    assert_int_equal(validate_text(text, &s, &e), AV_OK);
    assert_true(s.cell_m == 0.025);
    assert_true(av_scene_expected_error(&s) == -1.0);
    av_scene_release(&s);
    free(text);
    text = design_with_grain("{\"duration_s\": 86400, \"accuracy\": \"fine\", \"cell_m\": 0.0125}",
                             0.005);
    assert_int_equal(validate_text(text, &s, &e), AV_EINPUT);
    assert_string_equal(av_errors_first_path(&e), "/snowpack/layers/0");
    assert_non_null(strstr(av_errors_first_message(&e), "condition (47)"));
    free(text);
    av_errors_free(&e);
}

/* av_run_json stops at bad input before any solving, naming the field. */
static void test_run_refuses_bad_input(void **state) {
    (void)state;
    static const char *const texts[] = {"{\"slope\": ", "{\"slope\": {\"angle_deg\": 95}}"};
    static const char *const paths[] = {"", "/slope/angle_deg"};
    for (int i = 0; i < 2; i++) {
        av_errors e;
        av_errors_init(&e);
        cJSON *result = (cJSON *)&e; /* must be reset */
        assert_int_equal(av_run_json(texts[i], strlen(texts[i]), NULL, &result, &e), AV_EINPUT);
        assert_null(result);
        assert_string_equal(av_errors_first_path(&e), paths[i]);
        av_errors_free(&e);
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cases_validate),
        cmocka_unit_test(test_example_fields),
        cmocka_unit_test(test_bad_designs),
        cmocka_unit_test(test_presets),
        cmocka_unit_test(test_poles_sorted),
        cmocka_unit_test(test_every_error_reported),
        cmocka_unit_test(test_condition_47_message),
        cmocka_unit_test(test_rows_and_columns),
        cmocka_unit_test(test_cost_model),
        cmocka_unit_test(test_cost_quadrature),
        cmocka_unit_test(test_cost_dynamic),
        cmocka_unit_test(test_preset_cells_respect_condition_47),
        cmocka_unit_test(test_run_refuses_bad_input),
        cmocka_unit_test(test_expected_error),
    };
    return cmocka_run_group_tests_name("design", tests, NULL, NULL);
}
