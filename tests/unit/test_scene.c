/*
 * test_scene.c — the coupled scene solver against closed forms and balances
 * (DESIGN.md sections 3-8): creep of an unobstructed column against the analytic viscous
 * profile, glide, global balance, symmetry, the effects a scene runs, the quasi-static
 * and dynamic integrators reaching the same static state, and the progress hook called
 * within steps.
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
#include "../../src/core/model.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static cJSON *load(const char *path) {
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static char buf[1 << 16];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    cJSON *j = cJSON_Parse(buf);
    assert_non_null(j);
    return j;
}

static cJSON *section(cJSON *j, const char *key) {
    cJSON *s = cJSON_GetObjectItemCaseSensitive(j, key);
    assert_non_null(s);
    return s;
}

static void set_number(cJSON *obj, const char *key, double v) {
    cJSON_DeleteItemFromObjectCaseSensitive(obj, key);
    cJSON_AddNumberToObject(obj, key, v);
}

static void set_string(cJSON *obj, const char *key, const char *v) {
    cJSON_DeleteItemFromObjectCaseSensitive(obj, key);
    cJSON_AddStringToObject(obj, key, v);
}

/* Parse and solve a design with hooks (may be NULL); the scene and result are the caller's
 * to release. Returns av_solve()'s code. */
static int solve_hooked(const cJSON *design, const av_hooks *hooks, av_scene *s, av_result *r) {
    av_errors e;
    av_errors_init(&e);
    int rc = av_design_from_json(design, s, &e);
    if (rc != AV_OK)
        fprintf(stderr, "design: %s %s\n", av_errors_first_path(&e), av_errors_first_message(&e));
    av_errors_free(&e);
    assert_int_equal(rc, AV_OK);
    return av_solve(s, hooks, r);
}

static void solve(const cJSON *design, av_scene *s, av_result *r) {
    assert_int_equal(solve_hooked(design, NULL, s, r), AV_OK);
}

static void assert_finite_result(const av_result *r) {
    int nc = r->snow.n2 * r->snow.n3;
    for (int c = 0; c < nc; c++) {
        assert_true(isfinite(r->snow.displacement_m[c]));
        assert_true(isfinite(r->snow.velocity_m_s[c]));
        assert_true(isfinite(r->snow.bond_fraction[c]));
    }
    for (int w = 0; w < r->net.n_wires; w++)
        assert_true(isfinite(r->net.tension_n[w]));
    assert_true(isfinite(r->balance.relative_error));
}

/* Analytic steady creep velocity of a layered column at height z: the shear stress is
 * statically determined, tau(z) = g sin psi * (mass above z per area), and dv/dz = tau/mu_v
 * with mu_v = C_h eta / 15, C_h = beta0^2, beta0 = n_c rho / rho_ice. */
static double column_velocity(const av_scene *s, double z) {
    double g1 = 9.81 * sin(s->slope_deg * M_PI / 180.0), v = 0.0, z0 = 0.0;
    for (int l = 0; l < s->n_layers; l++) {
        const av_layer *ly = &s->layers[l];
        double above = 0.0;
        for (int k = l + 1; k < s->n_layers; k++)
            above += s->layers[k].density_kg_m3 * s->layers[k].thickness_m;
        double beta0 = ly->coordination * ly->density_kg_m3 / AV_RHO_ICE_KG_M3;
        double mu = beta0 * beta0 * ly->ice.viscosity_pa_s / 15.0;
        double top = z0 + ly->thickness_m, zz = z < top ? z : top, d = zz - z0;
        /* tau = g1 (above + rho (top - z)) integrated from z0 to zz */
        v += g1 / mu * (above * d + ly->density_kg_m3 * (top * d - 0.5 * (zz * zz - z0 * z0)));
        if (z <= top) break;
        z0 = top;
    }
    return v;
}

/* Largest deviation from the analytic profile, relative to the largest velocity. */
static double column_error(const char *path, const char *accuracy, double cell_m) {
    cJSON *d = load(path);
    cJSON *sim = section(d, "simulation");
    set_string(sim, "accuracy", accuracy);
    if (cell_m > 0) set_number(sim, "cell_m", cell_m);
    av_scene s;
    av_result r;
    solve(d, &s, &r);
    assert_int_equal(r.status, AV_STATUS_OK);
    assert_int_equal(r.snow.n2, 1);
    double err = 0.0, vmax = 0.0;
    for (int k = 0; k < r.snow.n3; k++) {
        double va = column_velocity(&s, r.snow.x3_m[k]);
        err = fmax(err, fabs(r.snow.velocity_m_s[k] - va));
        vmax = fmax(vmax, va);
    }
    assert_true(r.balance.relative_error < 1e-6);
    av_result_release(&r);
    av_scene_release(&s);
    cJSON_Delete(d);
    return err / vmax;
}

static void test_column_creep_one_layer(void **state) {
    (void)state;
    const char *p = "cases/reference/column_one_layer.json";
    double e_std = column_error(p, "standard", 0);
    assert_true(e_std < 0.01);
    double e1 = column_error(p, "standard", 0.2), e2 = column_error(p, "standard", 0.1),
           e3 = column_error(p, "standard", 0.05);
    assert_true(e2 < e1 && e3 < e2);
    /* the scheme is second order: halving the cells divides the error by about four */
    assert_true(e1 / e2 > 3.0 && e2 / e3 > 3.0);
}

static void test_column_creep_two_layers(void **state) {
    (void)state;
    const char *p = "cases/reference/column_two_layers.json";
    assert_true(column_error(p, "standard", 0) < 0.01);
    double e1 = column_error(p, "standard", 0.2), e2 = column_error(p, "standard", 0.1);
    assert_true(e2 < e1);
}

/* The time an effect took, or -1 when the result does not list it. */
static double effect_time(const av_result *r, const char *name) {
    for (int i = 0; i < r->n_effects; i++)
        if (strcmp(r->effects[i].name, name) == 0) return r->effects[i].time_s;
    return -1.0;
}

static int has_effect(const av_result *r, const char *name) {
    return effect_time(r, name) >= 0.0;
}

static void test_glide_unstable(void **state) {
    (void)state;
    cJSON *d = load("cases/reference/glide_unstable.json");
    av_scene s;
    av_result r;
    solve(d, &s, &r);
    assert_int_equal(r.status, AV_STATUS_UNSTABLE);
    assert_true(r.n_messages >= 1);
    assert_non_null(strstr(r.messages[0], "glide"));
    assert_finite_result(&r);
    /* found unstable before the first step: no effect ran, none is listed */
    assert_int_equal(r.numerics.steps, 0);
    assert_int_equal(r.n_effects, 0);
    av_result_release(&r);
    av_scene_release(&s);
    cJSON_Delete(d);
}

static void test_no_structure_one_column(void **state) {
    (void)state;
    cJSON *d = load("cases/reference/column_one_layer.json");
    set_string(section(d, "snowpack"), "sides", "free");
    av_scene s;
    av_result r;
    solve(d, &s, &r);
    assert_int_equal(r.numerics.n2, 1);
    assert_true(has_effect(&r, "snow_creep"));
    assert_false(has_effect(&r, "net"));
    assert_false(has_effect(&r, "poles"));
    assert_false(has_effect(&r, "contact"));
    av_result_release(&r);
    av_scene_release(&s);
    cJSON_Delete(d);
}

/* Every reference scene: finite, balanced along k1, effects as the scene calls for. */
static void test_reference_balance(void **state) {
    (void)state;
    const char *cases[] = {"cases/reference/column_one_layer.json",
                           "cases/reference/column_two_layers.json",
                           "cases/reference/poles_only.json", "cases/reference/two_span.json",
                           "cases/reference/symmetric.json"};
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        cJSON *d = load(cases[i]);
        av_scene s;
        av_result r;
        solve(d, &s, &r);
        assert_int_equal(r.status, AV_STATUS_OK);
        assert_finite_result(&r);
        if (r.balance.relative_error >= 1e-6)
            fprintf(stderr, "%s: balance %g\n", cases[i], r.balance.relative_error);
        assert_true(r.balance.relative_error < 1e-6);
        assert_int_equal(has_effect(&r, "net"), s.net.present);
        assert_int_equal(has_effect(&r, "poles"), s.n_poles > 0);
        /* blocking the cells of a pole takes time too */
        if (s.n_poles > 0) assert_true(effect_time(&r, "poles") > 0.0);
        av_result_release(&r);
        av_scene_release(&s);
        cJSON_Delete(d);
    }
}

/* A design symmetric about x2 = w/2 gives mirrored pole forces and wire tensions. */
static void test_symmetry(void **state) {
    (void)state;
    cJSON *d = load("cases/reference/symmetric.json");
    /* mirror images agree to the equilibrium tolerance: make it tight (on 0.2 m cells,
     * where round-off still lets the equilibrium reach it) */
    set_number(section(d, "simulation"), "tolerance", 1e-10);
    set_number(section(d, "simulation"), "cell_m", 0.2);
    av_scene s;
    av_result r;
    solve(d, &s, &r);
    assert_int_equal(r.status, AV_STATUS_OK);
    assert_true(r.balance.relative_error < 1e-6);
    assert_int_equal(r.n_poles, 2);
    double f0 = r.poles[0].force_n, f1 = r.poles[1].force_n;
    assert_true(f0 > 0.0);
    assert_true(fabs(f0 - f1) <= 1e-9 * fabs(f0));
    double w = s.width_m, tmax = r.summary.max_wire_tension_n;
    assert_true(tmax > 0.0);
    /* each wire has a mirror image: same tension */
    for (int a = 0; a < r.net.n_wires; a++) {
        const double *pa = r.net.initial_nodes_m[r.net.wires[a][0]];
        const double *pb = r.net.initial_nodes_m[r.net.wires[a][1]];
        int found = 0;
        for (int b = 0; b < r.net.n_wires && !found; b++) {
            const double *qa = r.net.initial_nodes_m[r.net.wires[b][0]];
            const double *qb = r.net.initial_nodes_m[r.net.wires[b][1]];
            int m1 = fabs(w - pa[1] - qa[1]) < 1e-9 && fabs(pa[2] - qa[2]) < 1e-9 &&
                     fabs(w - pb[1] - qb[1]) < 1e-9 && fabs(pb[2] - qb[2]) < 1e-9;
            int m2 = fabs(w - pa[1] - qb[1]) < 1e-9 && fabs(pa[2] - qb[2]) < 1e-9 &&
                     fabs(w - pb[1] - qa[1]) < 1e-9 && fabs(pb[2] - qa[2]) < 1e-9;
            if (m1 || m2) {
                found = 1;
                assert_true(fabs(r.net.tension_n[a] - r.net.tension_n[b]) <= 1e-9 * tmax);
            }
        }
        assert_true(found);
    }
    av_result_release(&r);
    av_scene_release(&s);
    cJSON_Delete(d);
}

/* Elastic bonds, a small net scene: the damped dynamic integrator settles on the static
 * state the quasi-static one finds in one step. */
static void test_dynamic_matches_quasistatic(void **state) {
    (void)state;
    av_result r[2];
    av_scene s[2];
    for (int k = 0; k < 2; k++) {
        cJSON *d = load("cases/reference/symmetric.json");
        cJSON *layers = section(section(d, "snowpack"), "layers"), *ly;
        cJSON_ArrayForEach(ly, layers) {
            cJSON *ice = section(ly, "ice");
            cJSON_DeleteItemFromObjectCaseSensitive(ice, "viscosity_pa_s");
            cJSON_AddNullToObject(ice, "viscosity_pa_s");
        }
        cJSON *sim = section(d, "simulation");
        set_string(sim, "integrator", k ? "dynamic" : "quasi-static");
        set_number(sim, "duration_s", 1.0);
        set_number(sim, "time_step_s", k ? 0.1 : 1.0);
        set_number(sim, "output_every_s", k ? 0.1 : 1.0);
        set_number(sim, "tolerance", 1e-8);
        solve(d, &s[k], &r[k]);
        assert_int_equal(r[k].status, AV_STATUS_OK);
        /* both integrators end in equilibrium along k1, not just near each other */
        if (r[k].balance.relative_error >= 1e-6)
            fprintf(stderr, "%s: balance %g\n", k ? "dynamic" : "quasi-static",
                    r[k].balance.relative_error);
        assert_true(r[k].balance.relative_error < 1e-6);
        cJSON_Delete(d);
    }
    assert_true(r[1].numerics.steps > 0 && r[1].numerics.iterations > 1000);
    assert_true(r[1].numerics.time_step_s < 1e-3);
    double figures[2][4];
    for (int k = 0; k < 2; k++) {
        figures[k][0] = r[k].summary.structure_force_n;
        figures[k][1] = r[k].summary.max_wire_tension_n;
        figures[k][2] = r[k].summary.max_deflection_m;
        figures[k][3] = r[k].poles[0].force_n;
    }
    for (int i = 0; i < 4; i++) {
        assert_true(figures[0][i] > 0.0);
        assert_true(fabs(figures[1][i] - figures[0][i]) <= 0.01 * figures[0][i]);
    }
    for (int k = 0; k < 2; k++) {
        av_result_release(&r[k]);
        av_scene_release(&s[k]);
    }
}

/* Parse a design and build its model (no solve); both are the caller's to release. */
static void build_model(const cJSON *design, av_scene *s, av_model *m) {
    av_errors e;
    av_errors_init(&e);
    assert_int_equal(av_design_from_json(design, s, &e), AV_OK);
    av_errors_free(&e);
    char msg[256];
    assert_int_equal(av_model_build(m, s, msg, sizeof msg), AV_OK);
}

/* The model of a case file on cells of cell_m (no solve); scene and model are the caller's. */
static void build_model_at(const char *path, double cell_m, av_scene *s, av_model *m) {
    cJSON *d = load(path);
    set_number(section(d, "simulation"), "cell_m", cell_m);
    build_model(d, s, m);
    cJSON_Delete(d);
}

/* The Coulomb return mapping of the ground, both signs: a column of column_one_layer.json
 * (one cell wide) whose base cell moves by du in a step of dt = 3600 s (3e4 Maxwell times, so
 * the ground face's stress is viscous, tau = mu_v du / (d dt), d half the base cell, mu_v =
 * beta0^2 eta / 15) sticks while |tau| A < tan(phi) N and carries exactly tan(phi) N against
 * the motion once it slips, N = the column's weight times cos psi. */
static void test_coulomb_return_mapping_both_signs(void **state) {
    (void)state;
    av_scene s;
    av_model m;
    build_model_at("cases/reference/column_one_layer.json", 0.05, &s, &m);
    m.dt = 3600.0;
    const av_layer *ly = &s.layers[0];
    double beta0 = ly->coordination * ly->density_kg_m3 / AV_RHO_ICE_KG_M3;
    double mu_v = beta0 * beta0 * ly->ice.viscosity_pa_s / 15.0;
    double d = 0.5 * m.row_h[0], area = s.length_m * m.w_e;
    double weight = 0.0;
    for (int l = 0; l < s.n_layers; l++)
        weight += s.layers[l].density_kg_m3 * s.layers[l].thickness_m * area * AV_G_M_S2;
    double cap =
        tan(s.ground_friction_deg * M_PI / 180.0) * weight * cos(s.slope_deg * M_PI / 180.0);
    double stiff = area * mu_v / (d * m.dt); /* N per m of du */
    double *f = calloc((size_t)m.n_cells, sizeof(double));
    assert_non_null(f);
    const double shares[] = {0.5, -0.5, 3.0, -3.0}; /* of the du that reaches the cap */
    for (int k = 0; k < 4; k++) {
        memset(f, 0, sizeof(double) * (size_t)m.n_cells);
        memset(m.du, 0, sizeof(double) * (size_t)m.n_cells);
        m.du[0] = shares[k] * cap / stiff;
        av_friction_forces(&m, f);
        double want = fabs(shares[k]) < 1.0 ? -stiff * m.du[0] : (m.du[0] > 0 ? -cap : cap);
        if (!(fabs(f[0] - want) <= 1e-9 * cap))
            fprintf(stderr, "du %.3g m: ground force %.9g N, closed form %.9g N (cap %.6g N)\n",
                    m.du[0], f[0], want, cap);
        assert_true(fabs(f[0] - want) <= 1e-9 * cap);
    }
    free(f);
    av_model_release(&m);
    av_scene_release(&s);
}

/* Net shear force on every interior cell of a checkerboard displacement (+s, -s, ...). */
static double checkerboard_force(const char *stencil, double *sign_ok) {
    cJSON *d = load("cases/reference/poles_only.json");
    set_string(section(d, "simulation"), "stencil", stencil);
    av_scene s;
    av_model m;
    build_model(d, &s, &m);
    m.dt = 3600.0;
    double *f = calloc((size_t)m.n_cells, sizeof(double));
    for (int c = 0; c < m.n_cells; c++)
        m.du[c] = ((c / m.n3 + c % m.n3) % 2 ? -1e-4 : 1e-4);
    av_snow_forces(&m, f);
    double worst = 0.0;
    *sign_ok = 1.0;
    for (int c = 0; c < m.n_cells; c++) {
        int j = c / m.n3, r = c % m.n3;
        if (j < 1 || j > m.n2 - 2 || r < 1 || r > m.n3 - 2) continue;
        worst = fmax(worst, fabs(f[c]));
        if (f[c] * m.du[c] >= 0.0) *sign_ok = 0.0;
    }
    free(f);
    av_model_release(&m);
    av_scene_release(&s);
    cJSON_Delete(d);
    return worst;
}

static void test_paper_stencil_checkerboard(void **state) {
    (void)state;
    double compact_ok, paper_ok;
    double compact = checkerboard_force("compact", &compact_ok);
    double paper = checkerboard_force("paper", &paper_ok);
    /* compact: every interior cell is pushed back towards the others */
    assert_true(compact > 0.0);
    assert_true(compact_ok == 1.0);
    /* paper: the corner stencil does not see the mode at all */
    assert_true(paper <= 1e-9 * compact);
}

/* Face of the given kind between cells a and b, or NULL. */
static const av_face *face_between(const av_model *m, av_face_kind kind, int a, int b) {
    for (int i = 0; i < m->n_faces; i++)
        if (m->faces[i].kind == kind && m->faces[i].a == a && m->faces[i].b == b)
            return &m->faces[i];
    return NULL;
}

/* The snow held under a fixed anchor shears against the free snow at the edge of the
 * anchor's section, over the part of the held cells' sides the section covers. two_span with 4 cm
 * cells: the anchor at x2 = 2 m on the ground owns the section [1.925, 2.075] x [-0.075, 0.075] m;
 * the columns centred at 1.94 ... 2.06 m and the rows centred at 0.02 and 0.06 m are held, so the
 * free cells centred at x2 = 1.90 m and x3 = 0.10 m lie 2.5 cm from the edges, not the 4 cm between
 * centres. */
static void test_section_edge_distance(void **state) {
    (void)state;
    av_scene s;
    av_model m;
    build_model_at("cases/reference/two_span.json", 0.04, &s, &m);
    assert_int_equal(m.n2, 150);
    assert_int_equal(m.n3, 20);
    av_contact_refresh(&m);
    int n3 = m.n3, left = 47, held = 48;
    assert_int_equal(m.blocked[held * n3], 2);
    assert_int_equal(m.blocked[held * n3 + 1], 2);
    assert_int_equal(m.blocked[held * n3 + 2], 0);
    assert_int_equal(m.blocked[left * n3], 0);
    const av_face *side = face_between(&m, AV_FACE_SIDE, left * n3, held * n3);
    const av_face *up = face_between(&m, AV_FACE_UP, held * n3 + 1, held * n3 + 2);
    const av_face *free_side = face_between(&m, AV_FACE_SIDE, (left - 1) * n3, left * n3);
    assert_non_null(side);
    assert_non_null(up);
    assert_non_null(free_side);
    assert_true(fabs(side->dist_m - 0.025) < 1e-12);
    assert_true(fabs(up->dist_m - 0.025) < 1e-12);
    assert_true(fabs(free_side->dist_m - 0.04) < 1e-12);
    /* apertures: the held column [1.92, 1.96] m is 7/8 inside the section, and so is the
     * held row [0.04, 0.08] m; faces 4 m long (L) */
    const av_face *side1 = face_between(&m, AV_FACE_SIDE, left * n3 + 1, held * n3 + 1);
    assert_non_null(side1);
    assert_true(fabs(side->area_m2 - 4.0 * 0.04) < 1e-12);
    assert_true(fabs(side1->area_m2 - 4.0 * 0.04 * 0.875) < 1e-12);
    assert_true(fabs(up->area_m2 - 4.0 * 0.04 * 0.875) < 1e-12);
    assert_true(fabs(free_side->area_m2 - 4.0 * 0.04) < 1e-12);
    av_model_release(&m);
    av_scene_release(&s);
}

/* (55): a cell in contact moves with its node, so at the end of every step its front
 * L + u sits on the node's X1, however many steps it has stayed there. Short steps on the
 * slack net give many steps of contact (a gap kept from the step the contact was made
 * once dragged such cells upslope again in every later step). And the release rule: a
 * cell that would pull its node upslope leaves it, so every cell still in contact at the
 * end of a step pushes (its reaction R >= 0, to 1e-12 of the largest cell weight). The
 * 5 cm steel mesh on 2.5 cm cells and day steps has cells that straddle sections and push
 * weakly: kept until R < -1 N, one pulls its node by 0.37 N in the first step. (There a held
 * cell whose nearest node changes moves on with its new nodes from where it is, so its front
 * need not sit on their X1: front_on_node is 0.) */
static void check_contacts(const char *path, double cell_m, double dt, int steps,
                           int front_on_node) {
    av_scene s;
    av_model m;
    build_model_at(path, cell_m, &s, &m);
    av_work w;
    assert_int_equal(av_work_init(&w, &m), AV_OK);
    int touching = 0;
    for (int k = 0; k < steps; k++) {
        av_step_stats st;
        char msg[256];
        assert_int_equal(av_quasistatic_step(&m, &w, dt, &st, msg, sizeof msg), AV_OK);
        for (int c = 0; c < m.n_cells; c++) {
            if (m.blocked[c] || m.contact[c] != AV_CELL_TOUCH) continue;
            double front = s.length_m + m.u[c];
            double node = av_contact_x1(&m, c, (const double(*)[3])m.x);
            if (front_on_node && !(fabs(front - node) < 1e-9))
                fprintf(stderr, "step %d cell %d: front %.12g, node %.12g\n", k, c, front, node);
            assert_true(!front_on_node || fabs(front - node) < 1e-9);
            if (!(m.reaction[c] >= -1e-12 * m.force_scale))
                fprintf(stderr, "%s step %d cell %d in contact pulls its node: R = %.6g N\n", path,
                        k, c, m.reaction[c]);
            assert_true(m.reaction[c] >= -1e-12 * m.force_scale);
            touching += k > 0;
        }
    }
    assert_true(touching > 0);
    av_work_release(&w);
    av_model_release(&m);
    av_scene_release(&s);
}

static void test_contact_front_on_node(void **state) {
    (void)state;
    check_contacts("cases/hard/slack_net_sag_1m.json", 0.05, 900.0, 24, 1);
    check_contacts("cases/hard/stiff_net_5cm_mesh.json", 0.025, 86400.0, 3, 0);
}

/* Area of node j's part of the snow, by brute force on points dx apart: the points of its
 * section (half side `half`) inside the snow (0 <= x3 <= depth) that no other node whose
 * section holds them is nearer to (the definition of DESIGN.md section 5, with overlapping
 * sections split between their nodes). */
static double node_area(const av_model *m, int j, double half, double depth, double dx) {
    const double(*x)[3] = (const double(*)[3])m->x;
    double area = 0.0;
    for (double p2 = x[j][1] - half + 0.5 * dx; p2 < x[j][1] + half; p2 += dx)
        for (double p3 = x[j][2] - half + 0.5 * dx; p3 < x[j][2] + half; p3 += dx) {
            if (p3 < 0.0 || p3 > depth) continue;
            double dj = hypot(p2 - x[j][1], p3 - x[j][2]);
            int nearest = 1;
            for (int k = 0; k < m->net.n_nodes && nearest; k++) {
                double xk = x[k][1]; /* on periodic sides, node k's image nearest the point */
                if (m->scene->sides == AV_SIDES_PERIODIC)
                    xk += m->scene->width_m * round((p2 - xk) / m->scene->width_m);
                if (k != j && fabs(p2 - xk) <= half && fabs(p3 - x[k][2]) <= half &&
                    hypot(p2 - xk, p3 - x[k][2]) < dj - 1e-12)
                    nearest = 0;
            }
            area += nearest ? dx * dx : 0.0;
        }
    return area;
}

/* A cell that straddles the sections of neighbouring nodes moves with each by its share,
 * so a node is loaded by the snow of its part of the section, whatever the grid: on the
 * 5 cm steel mesh (sections overlapping, node spacing 4.2 cm) every node away from the
 * poles, the anchors and the snow's surface gets the area of its part, counted by brute
 * force, to 1 % on 2.5 cm and on 1.25 cm cells (whole cells, each given to the node
 * holding its centre, are up to 45 % off on 2.5 cm cells). Every cell's shares add up to 1
 * and include the node holding its centre. */
static void test_contact_shares_are_section_areas(void **state) {
    (void)state;
    const double cells[2] = {0.025, 0.0125};
    for (int g = 0; g < 2; g++) {
        cJSON *d = load("cases/hard/stiff_net_5cm_mesh.json");
        set_number(section(d, "simulation"), "cell_m", cells[g]);
        cJSON *layer = cJSON_GetArrayItem(cJSON_GetObjectItem(section(d, "snowpack"), "layers"), 0);
        set_number(layer, "grain_diameter_m", 0.001); /* condition (47) for 1.25 cm cells */
        av_scene s;
        av_model m;
        build_model(d, &s, &m);
        cJSON_Delete(d);
        av_contact_refresh(&m);
        int nn = m.net.n_nodes;
        double *held = calloc((size_t)nn, sizeof(double));
        assert_non_null(held);
        for (int c = 0; c < m.n_cells; c++) {
            int j = m.cell_node[c];
            if (m.blocked[c] || j < 0) continue;
            const av_tie *t = &m.tie[c];
            double sum = 0.0;
            int has_j = 0;
            for (int i = 0; i < t->n; i++) {
                sum += t->w[i];
                has_j |= t->node[i] == j;
                held[t->node[i]] += t->w[i] * m.w_e * m.row_h[c % m.n3];
            }
            assert_true(t->n >= 1 && has_j && fabs(sum - 1.0) < 1e-12);
        }
        double half = 0.5 * s.net.contact_size_m, depth = s.layers[0].thickness_m;
        int checked = 0, *degree = calloc((size_t)nn, sizeof(int));
        assert_non_null(degree);
        for (int w = 0; w < m.net.n_wires; w++)
            degree[m.net.wire[w][0]]++, degree[m.net.wire[w][1]]++;
        double worst = 0.0;
        for (int j = 0; j < nn; j++) {
            const double *xj = m.x[j];
            /* and clear of the period's ends, where the brute force would need the images */
            int clear = degree[j] == 6 && !m.net.fixed[j] && xj[2] - 2.0 * half > 0.0 &&
                        xj[2] + 2.0 * half < depth && xj[1] - 2.0 * half > 0.0 &&
                        xj[1] + 2.0 * half < s.width_m;
            for (int k = 0; k < nn && clear; k++) /* no anchor near: its cells are blocked */
                if (m.net.fixed[k] && fabs(m.x[k][1] - xj[1]) < 4.0 * half &&
                    fabs(m.x[k][2] - xj[2]) < 4.0 * half)
                    clear = 0;
            for (int p = 0; p < s.n_poles && clear; p++) /* nor a pole */
                if (fabs(s.poles[p].x2_m - xj[1]) < 0.5 * s.poles[p].width_m + 2.0 * half)
                    clear = 0;
            if (!clear) continue;
            double exact = node_area(&m, j, half, depth, 2e-4);
            worst = fmax(worst, fabs(held[j] - exact) / exact);
            checked++;
        }
        if (!(worst <= 0.01))
            fprintf(stderr, "cells %g: %d nodes, worst share error %.3g\n", cells[g], checked,
                    worst);
        assert_true(checked >= 20);
        assert_true(worst <= 0.01);
        free(held);
        free(degree);
        av_model_release(&m);
        av_scene_release(&s);
    }
}

/* On periodic sides the row layout is an endless row: with sections as wide as the 5 cm
 * mesh every cell of the pack (0.4 m, below the 0.5 m heads) is under a node, across the
 * seam too, where the row closes on the first pole's image. A gap there would let the
 * snow flow past the net (a fifth of the cells did before the row closed). */
static void test_periodic_row_holds_the_whole_pack(void **state) {
    (void)state;
    av_scene s;
    av_model m;
    build_model_at("cases/hard/stiff_net_5cm_mesh.json", 0.05, &s, &m);
    av_contact_refresh(&m);
    int under = 0, free_cells = 0;
    for (int c = 0; c < m.n_cells; c++) {
        if (m.blocked[c] == 1) continue; /* upstream of a pole */
        if (m.cell_node[c] >= 0)
            under++;
        else
            free_cells++;
    }
    assert_true(under > 0);
    assert_int_equal(free_cells, 0);
    av_model_release(&m);
    av_scene_release(&s);
}

/* A node whose section holds no cell centre holds the cell with the largest part of its
 * area in the section (contact.c, owners): on cells wider than the sections
 * (net_between_cell_centres: 0.38 m cells, 0.35 m sections, every centre between them)
 * every node in the snow and clear of the poles holds only such cells, and one of them is
 * held (by it, or by a nearer node that wants it too), where the closed sections alone
 * held none and the pack glided past the net. On 0.1 m cells, where the sections hold
 * centres, every held cell has its centre in its node's section. The overlaps are
 * recounted here by sampling the section on a fine lattice. */
static void test_sections_narrower_than_cells_hold_their_cell(void **state) {
    (void)state;
    const double cells[2] = {0.3767, 0.1};
    for (int g = 0; g < 2; g++) {
        av_scene s;
        av_model m;
        build_model_at("cases/hard/net_between_cell_centres.json", cells[g], &s, &m);
        av_contact_refresh(&m);
        double half = 0.5 * s.net.contact_size_m, depth = 0.0;
        for (int r = 0; r < m.n3; r++)
            depth += m.row_h[r];
        int checked = 0;
        for (int j = 0; j < m.net.n_nodes; j++) {
            double x2 = m.x[j][1] - s.width_m * floor(m.x[j][1] / s.width_m), z = m.x[j][2];
            if (z <= 0.0 || z >= depth) continue;
            int near_pole = 0;
            for (int p = 0; p < s.n_poles; p++)
                near_pole |= fabs(s.poles[p].x2_m - x2) < 0.5 * s.poles[p].width_m + m.w_e;
            if (near_pole) continue;
            double *area = calloc((size_t)m.n_cells, sizeof(double)), best = 0.0, dp = 1e-3;
            assert_non_null(area);
            for (double p2 = -half + 0.5 * dp; p2 < half; p2 += dp)
                for (double p3 = -half + 0.5 * dp; p3 < half; p3 += dp) {
                    double q2 = x2 + p2, q3 = z + p3;
                    if (q3 < 0.0 || q3 >= depth) continue;
                    q2 -= s.width_m * floor(q2 / s.width_m);
                    int col = (int)(q2 / m.w_e), row = 0;
                    while (row < m.n3 - 1 && q3 >= m.row_z[row] + 0.5 * m.row_h[row])
                        row++;
                    int c = col * m.n3 + row;
                    if (m.blocked[c] != 1) best = fmax(best, area[c] += dp * dp);
                }
            int held = 0;
            for (int c = 0; c < m.n_cells; c++) {
                double d2 = fabs(remainder(x2 - av_cell_x2(&m, c), s.width_m));
                int centre_in = d2 <= half + 1e-9 && fabs(z - av_cell_x3(&m, c)) <= half + 1e-9;
                int largest = area[c] >= best * (1.0 - 0.02);
                if (m.cell_node[c] == j) assert_true(g == 0 ? largest : centre_in);
                held |= largest && m.cell_node[c] >= 0;
            }
            assert_true(held);
            free(area);
            checked++;
        }
        assert_true(checked >= 3);
        av_model_release(&m);
        av_scene_release(&s);
    }
}

/* A pole's force grows with its width without a jump where its side crosses a row of cell
 * centres (poles.c): poles_only at 0.05 m cells, whose 1 m axis puts the side of a 0.15 m
 * pole on the centres at 0.925 and 1.075 m. With the face distance floored at a quarter of
 * a cell and only the centres within the width blocked, 0.1499 m held 2.8 % less than
 * 0.1501 m, and from 0.2251 to 0.2499 m the force did not grow at all. */
static void test_pole_force_grows_with_its_width(void **state) {
    (void)state;
    const double widths[] = {0.148, 0.1499, 0.1501, 0.152, 0.2249, 0.2251, 0.2375, 0.2499};
    double f[8];
    for (int i = 0; i < 8; i++) {
        cJSON *d = load("cases/reference/poles_only.json");
        cJSON *poles = cJSON_GetObjectItem(section(d, "structure"), "poles");
        for (int p = 0; p < cJSON_GetArraySize(poles); p++)
            set_number(cJSON_GetArrayItem(poles, p), "width_m", widths[i]);
        set_number(section(d, "simulation"), "cell_m", 0.05);
        av_scene s;
        av_result r;
        solve(d, &s, &r);
        assert_int_equal(r.status, AV_STATUS_OK);
        f[i] = r.summary.structure_force_n;
        av_result_release(&r);
        av_scene_release(&s);
        cJSON_Delete(d);
    }
    for (int i = 1; i < 8; i++)
        assert_true(f[i] > f[i - 1]);
    assert_true(f[2] / f[1] - 1.0 < 1e-3); /* across the row of centres */
    assert_true(f[7] / f[5] - 1.0 > 1e-3); /* 0.2251 to 0.2499 m still grows */
}

/* The node nearest a cell is found again each step, at the nodes' present positions. When
 * the net's deflection makes that another node, one that lies upstream of the cell's front,
 * a cell the net holds stays held, by its new node (it flowed on through the mesh before);
 * only a cell not yet in contact is taken to have passed. Here the cell's node is moved
 * away across the slope, so that its centre falls in a neighbour's section, and its front
 * is put past every node. */
static void test_held_cell_stays_held_when_its_node_changes(void **state) {
    (void)state;
    for (int touching = 0; touching <= 1; touching++) {
        int checked = 0;
        for (int c = 0; c < 400 && !checked; c++) {
            av_scene s;
            av_model m;
            build_model_at("cases/hard/stiff_net_5cm_mesh.json", 0.05, &s, &m);
            av_contact_refresh(&m);
            int j = c < m.n_cells ? m.cell_node[c] : -1;
            if (j >= 0 && !m.blocked[c] && !m.net.fixed[j]) {
                double ahead = -INFINITY;
                for (int k = 0; k < m.net.n_nodes; k++)
                    ahead = fmax(ahead, m.x[k][0]);
                m.contact[c] = touching ? AV_CELL_TOUCH : AV_CELL_UNDER;
                m.u[c] = ahead + 0.01 - s.length_m;
                m.x[j][1] += 4.0 * s.net.contact_size_m;
                av_contact_refresh(&m);
                int k = m.cell_node[c];
                if (k >= 0 && k != j && !m.net.fixed[k]) {
                    assert_int_equal(m.contact[c], touching ? AV_CELL_TOUCH : AV_CELL_PASSED);
                    checked = 1;
                }
            }
            av_model_release(&m);
            av_scene_release(&s);
        }
        assert_true(checked);
    }
}

/* Midpoint (x2 mod the period, x3) of wire k as drawn: end 1 at its node's image. */
static void wire_middle(const av_result *r, int k, double mid[2]) {
    const double *a = r->net.initial_nodes_m[r->net.wires[k][0]];
    const double *b = r->net.initial_nodes_m[r->net.wires[k][1]];
    double x2 = 0.5 * (a[1] + b[1] + r->net.wire_wrap[k] * r->net.period_m);
    mid[0] = fmod(x2 + 2.0 * r->net.period_m, r->net.period_m);
    mid[1] = 0.5 * (a[2] + b[2]);
}

/* A periodic row is endless, so its spans are alike: on slack_net_sag_1m (poles at 0.5 and
 * 1.5 m in a 2 m period, 0.05 m cells, the grid the same in both spans) every wire has a
 * partner one pole spacing on, and it carries what the wire does (to 1 % of the largest
 * tension: the cells' ties to the nodes break ties towards the pack's middle). The row
 * closes across the seam on one rope, the first pole's edge, shared by the two panels
 * there as inside the row; with a rope of each panel's own the seam's pair of ropes split
 * the load, and a wire and its partner differed by 46 % of the largest tension. */
static void test_periodic_row_spans_alike(void **state) {
    (void)state;
    cJSON *d = load("cases/hard/slack_net_sag_1m.json");
    set_number(section(d, "simulation"), "cell_m", 0.05);
    av_scene s;
    av_result r;
    solve(d, &s, &r);
    cJSON_Delete(d);
    assert_int_equal(r.status, AV_STATUS_OK);
    assert_true(r.net.period_m == s.width_m && r.net.wire_wrap);
    double spacing = s.poles[1].x2_m - s.poles[0].x2_m, tmax = r.summary.max_wire_tension_n;
    double worst = 0.0;
    for (int k = 0; k < r.net.n_wires; k++) {
        double mk[2], best = INFINITY;
        wire_middle(&r, k, mk);
        for (int j = 0; j < r.net.n_wires; j++) {
            double mj[2];
            wire_middle(&r, j, mj);
            double off =
                fmod(mj[0] - mk[0] - spacing + 2.5 * s.width_m, s.width_m) - 0.5 * s.width_m;
            if (fabs(off) < 1e-6 && fabs(mj[1] - mk[1]) < 1e-6)
                best = fmin(best, fabs(r.net.tension_n[j] - r.net.tension_n[k]));
        }
        assert_true(isfinite(best)); /* a partner exists */
        worst = fmax(worst, best);
    }
    fprintf(stderr,
            "# periodic row: wires and their partners a span on differ by %.3g N of "
            "%.4g N at most\n",
            worst, tmax);
    assert_true(worst <= 0.01 * tmax);
    av_result_release(&r);
    av_scene_release(&s);
}

/* What a progress hook was told. stop_at: the call that asks the solver to stop (0: none). */
typedef struct hook_log {
    long calls, stop_at;
    double step; /* fraction of the duration one step adds */
    double first_fraction, first_eta, last_fraction, last_eta;
    int early_estimate; /* an estimate came before the second step was done */
} hook_log;

static int log_progress(void *ctx, double fraction, double eta_s) {
    hook_log *h = ctx;
    if (h->calls++ == 0) {
        h->first_fraction = fraction;
        h->first_eta = eta_s;
    }
    if (fraction < 2.0 * h->step * (1.0 - 1e-9) && eta_s >= 0.0) h->early_estimate = 1;
    h->last_fraction = fraction;
    h->last_eta = eta_s;
    return h->stop_at > 0 && h->calls >= h->stop_at;
}

/* The hook is called within the first step too (before any step is done, at fraction 0),
 * with no estimate until two steps are done; stopping there cancels the run at once. */
static void test_progress_hook(void **state) {
    (void)state;
    cJSON *d = load("cases/reference/two_span.json");
    av_scene s;
    av_result r;
    hook_log h = {0};
    av_hooks hooks = {log_progress, &h};
    h.step = 1.0 / 4.0; /* 14400 s in draft steps of 3600 s */
    assert_int_equal(solve_hooked(d, &hooks, &s, &r), AV_OK);
    assert_int_equal(r.numerics.steps, 4);
    assert_true(h.calls > r.numerics.steps);
    assert_true(h.first_fraction == 0.0 && h.first_eta < 0.0);
    assert_false(h.early_estimate);
    assert_true(h.last_fraction == 1.0 && h.last_eta == 0.0);
    av_result_release(&r);
    av_scene_release(&s);

    for (int dynamic = 0; dynamic < 2; dynamic++) {
        cJSON *sim = section(d, "simulation");
        if (dynamic) {
            set_string(sim, "integrator", "dynamic");
            set_number(sim, "duration_s", 1.0);
            set_number(sim, "time_step_s", 0.5);
            set_number(sim, "output_every_s", 0.5);
        }
        h = (hook_log){.stop_at = 1};
        assert_int_equal(solve_hooked(d, &hooks, &s, &r), AV_ECANCEL);
        assert_int_equal(h.calls, 1);
        assert_int_equal(r.numerics.steps, 0);
        av_result_release(&r);
        av_scene_release(&s);
    }
    cJSON_Delete(d);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_column_creep_one_layer),
        cmocka_unit_test(test_column_creep_two_layers),
        cmocka_unit_test(test_glide_unstable),
        cmocka_unit_test(test_coulomb_return_mapping_both_signs),
        cmocka_unit_test(test_no_structure_one_column),
        cmocka_unit_test(test_reference_balance),
        cmocka_unit_test(test_symmetry),
        cmocka_unit_test(test_dynamic_matches_quasistatic),
        cmocka_unit_test(test_paper_stencil_checkerboard),
        cmocka_unit_test(test_section_edge_distance),
        cmocka_unit_test(test_contact_front_on_node),
        cmocka_unit_test(test_contact_shares_are_section_areas),
        cmocka_unit_test(test_sections_narrower_than_cells_hold_their_cell),
        cmocka_unit_test(test_pole_force_grows_with_its_width),
        cmocka_unit_test(test_periodic_row_holds_the_whole_pack),
        cmocka_unit_test(test_periodic_row_spans_alike),
        cmocka_unit_test(test_held_cell_stays_held_when_its_node_changes),
        cmocka_unit_test(test_progress_hook),
    };
    return cmocka_run_group_tests_name("scene", tests, NULL, NULL);
}
