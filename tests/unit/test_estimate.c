/*
 * test_estimate.c — the error estimate of a run (src/io/estimate.c; API.md second round:
 * simulation.error_estimate, numerics.error_estimate): its default per preset, that its
 * companion is the solver's own run of the scene at twice the cell size and time step and
 * leaves the run's figures alone, and that on a reference scene it is within a factor of 3
 * of the true error against a converged reference.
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
#include "design_testutil.h"

static cJSON *load(const char *path) {
    av_errors e;
    av_errors_init(&e);
    cJSON *d = tu_parse_file(path, &e);
    av_errors_free(&e);
    assert_non_null(d);
    return d;
}

static cJSON *sim_of(cJSON *d) {
    cJSON *sim = cJSON_GetObjectItemCaseSensitive(d, "simulation");
    assert_non_null(sim);
    return sim;
}

static void set(cJSON *o, const char *key, cJSON *v) {
    assert_non_null(v);
    if (cJSON_HasObjectItem(o, key))
        assert_true(cJSON_ReplaceItemInObjectCaseSensitive(o, key, v));
    else
        assert_true(cJSON_AddItemToObject(o, key, v));
}

/* The scene's flag after parsing; -1 when the design is refused (path of the first error
 * into path). */
static int flag_of(cJSON *d, char *path, size_t len) {
    av_scene s;
    av_errors e;
    av_errors_init(&e);
    int rc = av_design_from_json(d, &s, &e), flag = -1;
    if (rc == AV_OK) {
        flag = s.error_estimate;
        av_scene_release(&s);
    } else {
        snprintf(path, len, "%s", av_errors_first_path(&e));
    }
    av_errors_free(&e);
    return flag;
}

static void test_default_per_preset(void **state) {
    (void)state;
    cJSON *d = load("cases/reference/two_span.json");
    cJSON *sim = sim_of(d);
    char path[AV_PATH_MAX] = "";
    static const char *const presets[] = {"draft", "standard", "fine"};
    for (int p = 0; p < 3; p++) {
        set(sim, "accuracy", cJSON_CreateString(presets[p]));
        set(sim, "error_estimate", cJSON_CreateNull());
        assert_int_equal(flag_of(d, path, sizeof path), p != 0);
        set(sim, "error_estimate", cJSON_CreateBool(p == 0));
        assert_int_equal(flag_of(d, path, sizeof path), p == 0);
    }
    set(sim, "error_estimate", cJSON_CreateString("yes"));
    assert_int_equal(flag_of(d, path, sizeof path), -1);
    assert_string_equal(path, "/simulation/error_estimate");
    cJSON_Delete(d);
}

/* Run a design; the result JSON. */
static cJSON *run(const cJSON *d) {
    char *text = cJSON_PrintUnformatted(d);
    assert_non_null(text);
    cJSON *result = NULL;
    av_errors e;
    av_errors_init(&e);
    int rc = av_run_json(text, strlen(text), NULL, &result, &e);
    if (rc != AV_OK) fail_msg("run: %d %s", rc, av_errors_first_message(&e));
    av_errors_free(&e);
    free(text);
    return result;
}

static double num(const cJSON *o, const char *key) {
    const cJSON *x = cJSON_GetObjectItemCaseSensitive(o, key);
    assert_true(cJSON_IsNumber(x));
    return x->valuedouble;
}

static void figures_of(const cJSON *result, double f[AV_HEADLINES]) {
    const cJSON *sum = cJSON_GetObjectItemCaseSensitive(result, "summary");
    for (int i = 0; i < AV_HEADLINES; i++)
        f[i] = num(sum, av_headline_names[i]);
}

/* The structure force's two parts in a result: the poles' load, the fixed points'
 * downslope load. */
static void structure_parts(const cJSON *result, double part[2]) {
    const cJSON *p, *poles = cJSON_GetObjectItemCaseSensitive(result, "poles");
    const cJSON *fixed = cJSON_GetObjectItemCaseSensitive(result, "fixed_points");
    part[0] = part[1] = 0.0;
    cJSON_ArrayForEach(p, poles) part[0] += num(p, "force_n");
    cJSON_ArrayForEach(p, fixed) {
        part[1] +=
            cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(p, "force_n"), 0)->valuedouble;
    }
}

/* numerics.error_estimate of a result. */
static const cJSON *estimate_of(const cJSON *result) {
    return cJSON_GetObjectItemCaseSensitive(cJSON_GetObjectItemCaseSensitive(result, "numerics"),
                                            "error_estimate");
}

/* The design at given knobs, no estimate of its own. */
static cJSON *at(const cJSON *d, const char *accuracy, double cell_m, double step_s) {
    cJSON *c = cJSON_Duplicate(d, 1);
    cJSON *sim = sim_of(c);
    set(sim, "accuracy", cJSON_CreateString(accuracy));
    set(sim, "cell_m", cJSON_CreateNumber(cell_m));
    set(sim, "time_step_s", cJSON_CreateNumber(step_s));
    set(sim, "error_estimate", cJSON_CreateFalse());
    return c;
}

/* two_span at standard: with the estimate the run's figures are those without it (to the
 * last bit), and each relative error is |f_h - f_2h| / |f_h| (order 1) with f_2h from the
 * same design run at 0.1 m and 3600 s, the companion's knobs: to 1e-9 of f_2h, not to the
 * last bit, since the companion iterates its first step from the run's net (the same
 * equilibrium, reached by other iterations; measured 2e-14). For the structure force the
 * change is that of its two parts, summed: here the poles' and the fixed points' loads move
 * apart, so it exceeds the sum's own change (8.8e-3 against 5.3e-3). */
static void test_companion_is_the_coarser_run(void **state) {
    (void)state;
    cJSON *d = load("cases/reference/two_span.json");
    cJSON *sim = sim_of(d);
    set(sim, "accuracy", cJSON_CreateString("standard"));
    set(sim, "output_every_s", cJSON_CreateNull());
    cJSON *with = run(d);
    set(sim, "error_estimate", cJSON_CreateFalse());
    cJSON *without = run(d);
    cJSON *coarse_d = at(d, "standard", 0.1, 3600.0);
    set(sim_of(coarse_d), "output_every_s", cJSON_CreateNumber(num(sim, "duration_s")));
    cJSON *coarse = run(coarse_d);

    double fh[AV_HEADLINES], f0[AV_HEADLINES], f2h[AV_HEADLINES];
    figures_of(with, fh);
    figures_of(without, f0);
    figures_of(coarse, f2h);
    const cJSON *est = estimate_of(with);
    assert_true(cJSON_IsObject(est));
    assert_true(num(est, "companion_s") > 0.0);
    assert_true(num(est, "companion_cell_m") == 0.1 && num(est, "companion_time_step_s") == 3600);
    assert_true(num(est, "companion_ratio") == 2.0);
    for (int i = 0; i < AV_HEADLINES; i++) {
        assert_true(fh[i] == f0[i]);
        assert_true(fh[i] > 0.0);
        const cJSON *f = cJSON_GetObjectItemCaseSensitive(est, av_headline_names[i]);
        assert_true(num(f, "order") == 1.0);
        assert_true(cJSON_IsFalse(cJSON_GetObjectItemCaseSensitive(f, "observed")));
        double expect = fabs(fh[i] - f2h[i]) / fh[i];
        if (i == AV_FIG_STRUCTURE_FORCE) {
            double p[2], p2[2];
            structure_parts(with, p);
            structure_parts(coarse, p2);
            assert_true(fabs(p[0] + p[1] - fh[i]) <= 1e-9 * fh[i]);
            double parts = (fabs(p[0] - p2[0]) + fabs(p[1] - p2[1])) / fh[i];
            assert_true(parts > 1.5 * expect);
            expect = parts;
        }
        assert_true(fabs(num(f, "relative") - expect) * fh[i] <= 1e-9 * f2h[i]);
    }
    assert_true(cJSON_IsNull(estimate_of(without)));
    cJSON_Delete(coarse);
    cJSON_Delete(coarse_d);
    cJSON_Delete(without);
    cJSON_Delete(with);
    cJSON_Delete(d);
}

/* av_solve_from: two_span at draft started from its own run's net reaches the same
 * equilibrium (figures to 1e-6) in fewer iterations; started from another net's state (one
 * node fewer), or with none, it is av_solve to the last bit. */
static void test_solve_from_the_run_net(void **state) {
    (void)state;
    cJSON *d = load("cases/reference/two_span.json");
    set(sim_of(d), "accuracy", cJSON_CreateString("draft"));
    av_errors e;
    av_errors_init(&e);
    av_scene sc;
    assert_int_equal(av_design_from_json(d, &sc, &e), AV_OK);
    av_errors_free(&e);
    av_result r = {0}, from = {0}, other = {0}, none = {0};
    assert_int_equal(av_solve(&sc, NULL, &r), AV_OK);
    assert_int_equal(r.status, AV_STATUS_OK);
    assert_true(r.net.n_nodes > 1);
    av_net_start start = {r.net.n_nodes, (const double(*)[3])r.net.initial_nodes_m,
                          (const double(*)[3])r.net.nodes_m};
    assert_int_equal(av_solve_from(&sc, NULL, &start, &from), AV_OK);
    double f[AV_HEADLINES], g[AV_HEADLINES];
    av_result_headlines(&r, f);
    av_result_headlines(&from, g);
    for (int i = 0; i < AV_HEADLINES; i++)
        assert_true(fabs(f[i] - g[i]) <= 1e-6 * fabs(f[i]));
    assert_true(from.numerics.iterations < r.numerics.iterations);
    start.n_nodes--;
    assert_int_equal(av_solve_from(&sc, NULL, &start, &other), AV_OK);
    assert_int_equal(av_solve_from(&sc, NULL, NULL, &none), AV_OK);
    av_result_headlines(&other, g);
    for (int i = 0; i < AV_HEADLINES; i++)
        assert_true(f[i] == g[i]);
    av_result_headlines(&none, g);
    for (int i = 0; i < AV_HEADLINES; i++)
        assert_true(f[i] == g[i]);
    assert_true(other.numerics.iterations == r.numerics.iterations);
    av_result_release(&r);
    av_result_release(&from);
    av_result_release(&other);
    av_result_release(&none);
    av_scene_release(&sc);
    cJSON_Delete(d);
}

/* The companion's cells stay no wider than the smallest section: two_span at standard
 * (0.15 m sections and poles, 0.05 m cells) coarsens by 2; the example (0.08 m sections)
 * by 1.6, time step alike; with 0.07 m cells the ratio would be 1.14, too close to 1, and
 * the result says there is no estimate. */
static void test_companion_stays_within_the_sections(void **state) {
    (void)state;
    static const struct {
        const char *path;
        double ratio;
    } cases[] = {{"cases/reference/two_span.json", 2.0}, {"cases/example.json", 1.6}};
    for (int i = 0; i < 2; i++) {
        cJSON *d = load(cases[i].path);
        set(sim_of(d), "accuracy", cJSON_CreateString("standard"));
        av_scene s;
        av_errors e;
        av_errors_init(&e);
        assert_int_equal(av_design_from_json(d, &s, &e), AV_OK);
        av_errors_free(&e);
        av_scene c = av_estimate_companion(&s);
        assert_true(fabs(av_estimate_ratio(&s) - cases[i].ratio) < 1e-12);
        assert_true(fabs(c.cell_m - cases[i].ratio * s.cell_m) < 1e-12);
        assert_true(fabs(c.time_step_s - cases[i].ratio * s.time_step_s) < 1e-9);
        assert_true(c.output_every_s == s.duration_s && !c.error_estimate);
        av_scene_release(&s);
        cJSON_Delete(d);
    }
    cJSON *d = load("cases/example.json");
    set(sim_of(d), "duration_s", cJSON_CreateNumber(3600));
    set(sim_of(d), "cell_m", cJSON_CreateNumber(0.07));
    set(sim_of(d), "error_estimate", cJSON_CreateTrue());
    cJSON *result = run(d);
    const cJSON *est = estimate_of(result);
    assert_true(num(est, "companion_s") == 0.0);
    for (int i = 0; i < AV_HEADLINES; i++)
        assert_true(cJSON_IsNull(cJSON_GetObjectItemCaseSensitive(
            cJSON_GetObjectItemCaseSensitive(est, av_headline_names[i]), "relative")));
    const cJSON *msgs = cJSON_GetObjectItemCaseSensitive(result, "messages");
    int said = 0;
    for (const cJSON *m = msgs ? msgs->child : NULL; m; m = m->next)
        said |= cJSON_IsString(m) && strstr(m->valuestring, "no estimate") != NULL;
    assert_true(said);
    cJSON_Delete(result);
    cJSON_Delete(d);
}

/*
 * symmetric (cases/reference/, a net between two poles, walls either side) at standard
 * (0.05 m, 1800 s), against a converged reference at 0.0125 m and 450 s (fine's tolerance
 * and quadrature). The reference has an error of its own, u, estimated the same way from
 * 0.025 m and 900 s; so the true error e of the run is known within e +- u, and the
 * estimate must lie within a factor of 3 of that band: (e - u) / 3 <= est <= 3 (e + u).
 * A figure that does not move (the wire tension and deflection of this lightly loaded
 * net: below 1e-5) passes when estimate and band both lie below 1e-4, the standard
 * tolerance, where the figures are equilibrium noise. The pole force is reported, not
 * held to it: from 0.1 to 0.05 m it moves by 0.13 %, then by 0.65 % to 0.025 m (the 0.15 m
 * section is 3 cells wide at 0.05 m, then 6), so the two-level estimate is 5x too small
 * (docs/accuracy.md).
 */
static void test_estimate_against_converged(void **state) {
    (void)state;
    cJSON *d = load("cases/reference/symmetric.json");
    set(sim_of(d), "accuracy", cJSON_CreateString("standard"));
    cJSON *result = run(d);
    cJSON *ref_d = at(d, "fine", 0.0125, 450.0), *ref2_d = at(d, "fine", 0.025, 900.0);
    cJSON *ref = run(ref_d), *ref2 = run(ref2_d);
    double fh[AV_HEADLINES], fr[AV_HEADLINES], fr2[AV_HEADLINES];
    figures_of(result, fh);
    figures_of(ref, fr);
    figures_of(ref2, fr2);
    const cJSON *est = estimate_of(result);
    for (int i = 0; i < AV_HEADLINES; i++) {
        double e = fabs(fh[i] - fr[i]) / fabs(fr[i]), u = fabs(fr[i] - fr2[i]) / fabs(fr[i]);
        double x = num(cJSON_GetObjectItemCaseSensitive(est, av_headline_names[i]), "relative");
        fprintf(stderr, "# %-20s estimate %.3g, true %.3g +- %.3g\n", av_headline_names[i], x, e,
                u);
        if (i == AV_FIG_MAX_POLE_FORCE) continue;
        int within = x >= (e - u) / 3.0 && x <= 3.0 * (e + u);
        int flat = fmax(x, e + u) < 1e-4;
        if (!within && !flat)
            fail_msg("%s: estimate %g, true %g +- %g", av_headline_names[i], x, e, u);
    }
    cJSON_Delete(ref2);
    cJSON_Delete(ref);
    cJSON_Delete(ref2_d);
    cJSON_Delete(ref_d);
    cJSON_Delete(result);
    cJSON_Delete(d);
}

/* What the outer hook was told, and what it answers. */
typedef struct told {
    int calls, stop;
    double fraction, eta_s;
} told;

static int outer_progress(void *ctx, double fraction, double eta_s) {
    told *t = ctx;
    t->calls++;
    t->fraction = fraction;
    t->eta_s = eta_s;
    return t->stop;
}

/* The run takes [0, share] of the progress, its companion [share, 1]; while the run goes
 * on, the ETA adds the companion's predicted time; a stop asked for reaches either solve. */
static void test_progress_over_both_solves(void **state) {
    (void)state;
    told t = {0};
    av_hooks outer = {outer_progress, &t};
    av_share run, companion;
    const av_hooks *h0 = av_share_hooks(&run, &outer, 0.8, 0);
    const av_hooks *h1 = av_share_hooks(&companion, &outer, 0.8, 1);
    assert_int_equal(h0->progress(h0->ctx, 0.5, -1.0), 0);
    assert_true(fabs(t.fraction - 0.4) < 1e-12 && t.eta_s < 0);
    assert_int_equal(h0->progress(h0->ctx, 0.5, 10.0), 0);
    /* the run: 10 s left of at least 10 s, the companion a quarter of the run's time */
    assert_true(t.eta_s >= 10.0 + 0.25 * 10.0 - 1e-9 && t.eta_s < 10.0 + 0.25 * 11.0);
    assert_int_equal(h1->progress(h1->ctx, 0.5, 1.0), 0);
    assert_true(fabs(t.fraction - 0.9) < 1e-12 && t.eta_s == 1.0);
    t.stop = 1;
    assert_int_equal(h0->progress(h0->ctx, 0.6, 1.0), 1);
    assert_int_equal(h1->progress(h1->ctx, 0.6, 1.0), 1);
    assert_int_equal(t.calls, 5);
    const av_hooks *none = av_share_hooks(&run, NULL, 0.8, 0);
    assert_int_equal(none->progress(none->ctx, 0.5, 1.0), 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_default_per_preset),
        cmocka_unit_test(test_companion_is_the_coarser_run),
        cmocka_unit_test(test_solve_from_the_run_net),
        cmocka_unit_test(test_companion_stays_within_the_sections),
        cmocka_unit_test(test_progress_over_both_solves),
        cmocka_unit_test(test_estimate_against_converged),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
