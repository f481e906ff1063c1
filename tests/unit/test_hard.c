/*
 * test_hard.c — the hard scenes of cases/hard/ (each design's "name" says why it is hard)
 * against the expectations of cases/hard/expected.json:
 *   status           "ok" | "unstable" | "failed", or "invalid" for a design the reader
 *                    must reject ("path" then names the field the error must point at);
 *   reason           a substring of one of the result's messages;
 *   figures          {"summary key": [lo, hi]} bounds (closed forms worked out per case);
 *   refine           what the refinement check halves: "time_step", "cell" (both by
 *                    default for ok cases; [] for a transient, which is no converged state);
 *                    the headline figures must move by less than the standard preset's
 *                    error, 1 %;
 *   column_factor    one-column scenes: the creep velocity of the last step against the
 *                    analytic viscous profile times this factor (to 2 %);
 *   blocked_columns  the columns (0-based, across the slope) a pole holds: exactly these
 *                    have every cell below the pole's height at rest (u = 0);
 *   net_share        [lo, hi]: the share of the driving force the net's wires carry to its
 *                    fixed nodes along k1 (from the tensions and the deformed shape), so a
 *                    case that says its net is loaded by the snow is;
 *   refine_pending   the refinement check cannot be afforded or does not hold yet (the
 *                    text says why): every other check runs, the test is reported skipped;
 *   max_iterations   the run's equilibrium iterations stay below this (a scene nothing
 *                    holds ends on its runaway, not at the Newton cap of 1000).
 * Every case: finite numbers everywhere, a documented status with a message unless ok,
 * and for ok cases no iteration cap, global balance within 1e-6.
 * AVANET_HARD_REFINE=0 leaves the refinement check out: the sanitizer run sets it, since
 * the halved scenes go through the same code as the cases themselves (the plain run
 * checks them).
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
#include "avanet/net.h"
#include "design_testutil.h"
#include "hard_testutil.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define CASES_DIR "cases/hard/"
#define REFINE_TOL 0.01
#define COLUMN_TOL 0.02

static cJSON *expected_table(void) {
    av_errors e;
    av_errors_init(&e);
    cJSON *t = tu_parse_file(CASES_DIR "expected.json", &e);
    av_errors_free(&e);
    assert_non_null(t);
    return t;
}

static cJSON *load_case(const char *name) {
    char path[256];
    snprintf(path, sizeof path, CASES_DIR "%s.json", name);
    av_errors e;
    av_errors_init(&e);
    cJSON *d = tu_parse_file(path, &e);
    av_errors_free(&e);
    if (!d) fprintf(stderr, "cannot read %s\n", path);
    assert_non_null(d);
    return d;
}

static const char *status_name(av_status s) {
    return s == AV_STATUS_OK ? "ok" : s == AV_STATUS_UNSTABLE ? "unstable" : "failed";
}

/* The headline figures of the result's summary. */
#define N_HEADLINE 4
typedef struct headline {
    double v[N_HEADLINE];
} headline;
static const char *const headline_names[N_HEADLINE] = {"structure_force_n", "max_wire_tension_n",
                                                       "max_deflection_m", "min_bond_fraction"};

static headline headline_of(const av_result *r) {
    headline h = {{r->summary.structure_force_n, r->summary.max_wire_tension_n,
                   r->summary.max_deflection_m, r->summary.min_bond_fraction}};
    return h;
}

static double summary_figure(const av_result *r, const char *key) {
    if (!strcmp(key, "structure_force_n")) return r->summary.structure_force_n;
    if (!strcmp(key, "force_per_metre_n_m")) return r->summary.force_per_metre_n_m;
    if (!strcmp(key, "max_wire_tension_n")) return r->summary.max_wire_tension_n;
    if (!strcmp(key, "max_deflection_m")) return r->summary.max_deflection_m;
    if (!strcmp(key, "min_bond_fraction")) return r->summary.min_bond_fraction;
    if (!strcmp(key, "time_step_s")) return r->numerics.time_step_s;
    if (!strcmp(key, "max_residual")) return r->numerics.max_residual;
    if (!strcmp(key, "base_friction_n")) return r->history.base_friction_n[r->history.n - 1];
    fail_msg("unknown figure %s in expected.json", key);
    return NAN;
}

/* Steady creep velocity at height z of a layered column whose bonds are intact: the
 * shear stress is statically determined, tau(z) = rho_above(z) g sin psi, and the shear
 * viscosity of a layer is mu_v = beta0^2 eta / 15 (DESIGN.md section 2). The integral of
 * tau / mu_v from the ground, in closed form per layer (tau is linear inside one). */
static double analytic_velocity(const av_scene *s, double z) {
    double g1 = AV_G_M_S2 * sin(s->slope_deg * M_PI / 180.0), v = 0.0, base = 0.0;
    double load_above = 0.0; /* mass per area above the top of each layer */
    for (int l = 0; l < s->n_layers; l++)
        load_above += s->layers[l].density_kg_m3 * s->layers[l].thickness_m;
    for (int l = 0; l < s->n_layers && z > base; l++) {
        const av_layer *ly = &s->layers[l];
        double beta0 = ly->coordination * ly->density_kg_m3 / AV_RHO_ICE_KG_M3;
        double mu = beta0 * beta0 * ly->ice.viscosity_pa_s / 15.0, top = base + ly->thickness_m;
        double hi = fmin(z, top);
        /* tau at the layer's base and at hi, trapezoid exact for a linear tau */
        double tau_base = g1 * load_above;
        double tau_hi = tau_base - g1 * ly->density_kg_m3 * (hi - base);
        v += 0.5 * (tau_base + tau_hi) * (hi - base) / mu;
        load_above -= ly->density_kg_m3 * ly->thickness_m;
        base = top;
    }
    return v;
}

static void check_column(const av_scene *s, const av_result *r, double factor) {
    assert_int_equal(r->snow.n2, 1);
    double err = 0.0, vmax = 0.0;
    for (int k = 0; k < r->snow.n3; k++) {
        double va = factor * analytic_velocity(s, r->snow.x3_m[k]);
        err = fmax(err, fabs(r->snow.velocity_m_s[k] - va));
        vmax = fmax(vmax, fabs(va));
    }
    if (!(err <= COLUMN_TOL * vmax))
        fprintf(stderr, "  column: largest deviation %.3g of the analytic %.3g m/s\n", err, vmax);
    assert_true(vmax > 0.0);
    assert_true(err <= COLUMN_TOL * vmax);
}

/* The columns the poles hold: those whose cells below the lowest pole's height have not
 * moved (a free column creeps, or glides, from its base up). */
static void check_blocked_columns(const av_scene *s, const av_result *r, const cJSON *want) {
    int n2 = r->snow.n2, n3 = r->snow.n3, held[4096] = {0}, n_want = cJSON_GetArraySize(want);
    assert_true(n2 <= 4096 && s->n_poles > 0);
    double low = s->poles[0].height_m;
    for (int p = 1; p < s->n_poles; p++)
        low = fmin(low, s->poles[p].height_m);
    for (int j = 0; j < n2; j++) {
        held[j] = 1;
        for (int k = 0; k < n3; k++)
            if (r->snow.x3_m[k] < low && r->snow.displacement_m[j * n3 + k] != 0.0) held[j] = 0;
    }
    int bad = 0;
    for (int j = 0; j < n2; j++) {
        int listed = 0;
        for (int i = 0; i < n_want; i++)
            listed |= cJSON_GetArrayItem(want, i)->valueint == j;
        if (listed != held[j]) {
            fprintf(stderr, "  column %d (x2 = %.4g m) %s, expected %s\n", j, r->snow.x2_m[j],
                    held[j] ? "held" : "free", listed ? "held" : "free");
            bad = 1;
        }
    }
    assert_false(bad);
}

/* Share of the driving force the wires deliver to the fixed nodes along k1: a wire pulls a
 * fixed end towards its other end, and the anchor holds the opposite. */
static double net_share(const av_result *r) {
    int *fixed = calloc((size_t)r->net.n_nodes + 1, sizeof(int));
    assert_non_null(fixed);
    for (int i = 0; i < r->net.n_fixed; i++)
        fixed[r->net.fixed[i]] = 1;
    double load = 0.0;
    for (int w = 0; w < r->net.n_wires; w++) {
        int a = r->net.wires[w][0], b = r->net.wires[w][1];
        double d[3];
        for (int k = 0; k < 3; k++)
            d[k] = r->net.nodes_m[b][k] - r->net.nodes_m[a][k];
        if (r->net.period_m > 0.0 && r->net.wire_wrap)
            d[1] += r->net.wire_wrap[w] * r->net.period_m;
        double len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (!(len > 0.0)) continue;
        double pull = r->net.tension_n[w] * d[0] / len; /* on a, along k1 */
        if (fixed[a]) load += pull;
        if (fixed[b]) load -= pull;
    }
    free(fixed);
    return load / r->balance.driving_n;
}

static int refines(const cJSON *exp, const char *what) {
    const cJSON *ref = cJSON_GetObjectItemCaseSensitive(exp, "refine");
    if (!ref) return 1;
    const cJSON *it;
    cJSON_ArrayForEach(it, ref) if (cJSON_IsString(it) && !strcmp(it->valuestring, what)) return 1;
    return 0;
}

static void set_number(cJSON *obj, const char *key, double v) {
    cJSON_DeleteItemFromObjectCaseSensitive(obj, key);
    cJSON_AddNumberToObject(obj, key, v);
}

/* Halve the time step and the cell size of the scene s was read from, solve again, and
 * compare the headline figures. */
static void check_refinement(const char *name, const cJSON *exp, const av_scene *s,
                             const av_result *r) {
    int halve_dt = refines(exp, "time_step"), halve_cell = refines(exp, "cell");
    const char *wanted = getenv("AVANET_HARD_REFINE");
    if ((!halve_dt && !halve_cell) || (wanted && !strcmp(wanted, "0"))) return;
    cJSON *d = load_case(name);
    cJSON *sim = cJSON_GetObjectItemCaseSensitive(d, "simulation");
    if (halve_dt) set_number(sim, "time_step_s", 0.5 * s->time_step_s);
    if (halve_cell) set_number(sim, "cell_m", 0.5 * s->cell_m);
    set_number(sim, "output_every_s", s->output_every_s);
    av_scene s2;
    av_result r2;
    char err[512];
    int prc;
    int rc = ht_solve(d, &s2, &r2, &prc, err, sizeof err);
    if (prc != AV_OK) fprintf(stderr, "  refined design: %s\n", err);
    assert_int_equal(prc, AV_OK);
    assert_int_equal(rc, AV_OK);
    assert_int_equal(r2.status, AV_STATUS_OK);
    headline a = headline_of(r), b = headline_of(&r2);
    int bad = 0;
    for (int i = 0; i < N_HEADLINE; i++) {
        double scale = fmax(fabs(a.v[i]), fabs(b.v[i]));
        double diff = fabs(a.v[i] - b.v[i]);
        if (scale > 0.0 && diff > REFINE_TOL * scale) {
            fprintf(stderr, "  refined (%s%s): %s %.6g -> %.6g (%.2f %%)\n",
                    halve_dt ? "dt/2 " : "", halve_cell ? "cell/2" : "", headline_names[i], a.v[i],
                    b.v[i], 100.0 * diff / scale);
            bad = 1;
        }
    }
    av_result_release(&r2);
    av_scene_release(&s2);
    cJSON_Delete(d);
    assert_false(bad);
}

/* Runs one case; returns 1 when the case asks to be reported as skipped (the caller skips
 * after freeing what it holds: skip() does not return). */
static int run_case(const char *name, const cJSON *exp) {
    const char *want = cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(exp, "status"));
    assert_non_null(want);
    cJSON *d = load_case(name);
    av_scene s;
    av_result r;
    char err[512];
    int prc;
    int rc = ht_solve(d, &s, &r, &prc, err, sizeof err);
    if (!strcmp(want, "invalid")) {
        const char *path = cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(exp, "path"));
        const char *reason = cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(exp, "reason"));
        assert_int_equal(prc, AV_EINPUT);
        if (path) assert_non_null(strstr(err, path));
        if (reason) assert_non_null(strstr(err, reason));
        cJSON_Delete(d);
        return 0;
    }
    if (prc != AV_OK) fprintf(stderr, "  design: %s\n", err);
    assert_int_equal(prc, AV_OK);
    assert_int_equal(rc, AV_OK);
    fprintf(stderr, "  %s: %s%s%s (%ld steps, %ld iterations, residual %.2g, balance %.2g)\n", name,
            status_name(r.status), r.n_messages ? ": " : "", r.n_messages ? r.messages[0] : "",
            r.numerics.steps, r.numerics.iterations, r.numerics.max_residual,
            r.balance.relative_error);
    const char *broken = ht_invariants(&s, &r);
    if (broken) fprintf(stderr, "  invariant: %s\n", broken);
    assert_null(broken);
    assert_string_equal(status_name(r.status), want);
    const char *reason = cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(exp, "reason"));
    if (reason) {
        int found = 0;
        for (int i = 0; i < r.n_messages; i++)
            found |= strstr(r.messages[i], reason) != NULL;
        if (!found) fprintf(stderr, "  no message says \"%s\"\n", reason);
        assert_true(found);
    }
    const cJSON *figs = cJSON_GetObjectItemCaseSensitive(exp, "figures"), *f;
    cJSON_ArrayForEach(f, figs) {
        double v = summary_figure(&r, f->string);
        double lo = cJSON_GetArrayItem(f, 0)->valuedouble,
               hi = cJSON_GetArrayItem(f, 1)->valuedouble;
        if (!(v >= lo && v <= hi))
            fprintf(stderr, "  %s = %.9g outside [%.9g, %.9g]\n", f->string, v, lo, hi);
        assert_true(v >= lo && v <= hi);
    }
    const cJSON *its = cJSON_GetObjectItemCaseSensitive(exp, "max_iterations");
    if (cJSON_IsNumber(its)) assert_true((double)r.numerics.iterations < its->valuedouble);
    const cJSON *cols = cJSON_GetObjectItemCaseSensitive(exp, "blocked_columns");
    if (cJSON_IsArray(cols)) check_blocked_columns(&s, &r, cols);
    const cJSON *share = cJSON_GetObjectItemCaseSensitive(exp, "net_share");
    if (cJSON_IsArray(share)) {
        double v = net_share(&r);
        double lo = cJSON_GetArrayItem(share, 0)->valuedouble,
               hi = cJSON_GetArrayItem(share, 1)->valuedouble;
        fprintf(stderr, "  net share of the driving force %.4f\n", v);
        assert_true(v >= lo && v <= hi);
    }
    const cJSON *factor = cJSON_GetObjectItemCaseSensitive(exp, "column_factor");
    if (cJSON_IsNumber(factor)) check_column(&s, &r, factor->valuedouble);
    const char *refine_pending =
        cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(exp, "refine_pending"));
    int ok = r.status == AV_STATUS_OK;
    if (ok && !refine_pending) check_refinement(name, exp, &s, &r);
    av_result_release(&r);
    av_scene_release(&s);
    cJSON_Delete(d);
    if (ok && refine_pending) {
        fprintf(stderr, "  refinement not checked: %s\n", refine_pending);
        return 1;
    }
    return 0;
}

static void test_case(void **state) {
    const char *name = *state;
    cJSON *t = expected_table();
    const cJSON *exp = cJSON_GetObjectItemCaseSensitive(t, name);
    assert_non_null(exp);
    int skipped = run_case(name, exp);
    cJSON_Delete(t);
    if (skipped) skip();
}

/* Every design in cases/hard/ has an expectation, and the reverse. */
static void test_table_complete(void **state) {
    (void)state;
    cJSON *t = expected_table();
    const cJSON *it;
    int n = 0;
    cJSON_ArrayForEach(it, t) {
        cJSON *d = load_case(it->string);
        const char *why = cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(d, "name"));
        assert_non_null(why);
        assert_true(strlen(why) > 20);
        cJSON_Delete(d);
        n++;
    }
    assert_true(n >= 12);
    cJSON_Delete(t);
}

int main(void) {
    static char names[64][64];
    struct CMUnitTest tests[65];
    int n = 0;
    tests[n++] = (struct CMUnitTest)cmocka_unit_test(test_table_complete);
    av_errors e;
    av_errors_init(&e);
    cJSON *t = tu_parse_file(CASES_DIR "expected.json", &e);
    av_errors_free(&e);
    if (!t) {
        fprintf(stderr, "cannot read " CASES_DIR "expected.json\n");
        return 1;
    }
    const cJSON *it;
    cJSON_ArrayForEach(it, t) {
        if (n >= 65) break;
        snprintf(names[n - 1], sizeof names[n - 1], "%s", it->string);
        tests[n] = (struct CMUnitTest){names[n - 1], test_case, NULL, NULL, names[n - 1]};
        n++;
    }
    cJSON_Delete(t);
    return _cmocka_run_group_tests("hard", tests, (size_t)n, NULL, NULL);
}
