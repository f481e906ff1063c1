/*
 * test_law_failure.c — bond failure (4): exactly the directions whose local stress
 * reaches sigma_f break (checked against an independent per-direction integration of
 * the local law, with its own rounds of failure), phi never grows, compression never
 * breaks, and a point with no bond left carries zero stress, not NaN.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdlib.h>

#include "law_fixture.h"

/* Independent model: every direction with its own stress and flag. */
typedef struct ref_point {
    double *s;
    unsigned char *on;
    double phi;
} ref_point;

/* Local stress of one direction after a step, from the local law (3) itself: the exact
 * Maxwell solution for alpha = 1, bisection on the backward Euler equation otherwise. */
static double ref_bond(const av_law *law, double s0, double de, double dt) {
    const double k = law->ice.young_pa, eta = law->ice.viscosity_pa_s, a = law->ice.exponent;
    if (a == 1.0) {
        double tau = eta / k;
        return s0 * exp(-dt / tau) + k * tau * (1 - exp(-dt / tau)) * de / dt;
    }
    double lo = fmin(0, s0 + k * de), hi = fmax(0, s0 + k * de);
    for (int it = 0; it < 200; it++) {
        double m = 0.5 * (lo + hi);
        double r = (m - s0) / (k * dt) + copysign(pow(fabs(m) / eta, a), m) - de / dt;
        if (r > 0)
            hi = m;
        else
            lo = m;
    }
    return 0.5 * (lo + hi);
}

/* One step of the independent model with rounds of failure; writes the macro stress. */
static void ref_step(const av_law *law, ref_point *r, double d12, double d13, double dt,
                     double sigma[2]) {
    const av_quad *q = law->quad;
    double *trial = malloc((size_t)q->n * sizeof *trial);
    assert_non_null(trial);
    int again = 1;
    while (again) {
        again = 0;
        for (int i = 0; i < q->n; i++) {
            const double *n = q->dir[i];
            double de = law->beta0 * r->phi * 2 * n[0] * (n[1] * d12 + n[2] * d13);
            trial[i] = r->on[i] ? ref_bond(law, r->s[i], de, dt) : 0.0;
        }
        for (int i = 0; i < q->n; i++) {
            if (r->on[i] && trial[i] >= law->ice.failure_stress_pa) {
                r->on[i] = 0;
                again = 1;
            }
        }
        r->phi = 0;
        for (int i = 0; i < q->n; i++)
            r->phi += r->on[i] ? q->w[i] : 0.0;
    }
    sigma[0] = sigma[1] = 0;
    for (int i = 0; i < q->n; i++) {
        const double *n = q->dir[i];
        r->s[i] = r->on[i] ? trial[i] : 0.0;
        sigma[0] += law->beta0 * q->w[i] * r->s[i] * n[0] * n[1];
        sigma[1] += law->beta0 * q->w[i] * r->s[i] * n[0] * n[2];
    }
    free(trial);
}

static void compare_along_path(double alpha, double eta, double sf) {
    av_layer layer = fixture_layer(1e9, eta, alpha, sf, 0.3);
    av_quad *q = av_quad_new(8, 8, 0.3);
    av_law law;
    av_point p;
    assert_int_equal(av_law_init(&law, &layer, q), AV_OK);
    assert_int_equal(av_point_init(&law, &p), AV_OK);
    ref_point r = {calloc((size_t)q->n, sizeof(double)), malloc((size_t)q->n), 1.0};
    assert_true(r.s && r.on);
    for (int i = 0; i < q->n; i++)
        r.on[i] = 1;
    double last_phi = 1.0, scale = 0;
    int total_broken = 0, broken_loading = 0;
    for (int s = 0; s < 60; s++) {
        /* load in 13 and 12, then reverse 13: new directions go into tension */
        double d12 = 2e-6, d13 = s < 30 ? 6e-6 : -12e-6, dt = 20.0;
        double sig_ref[2];
        ref_step(&law, &r, d12, d13, dt, sig_ref);
        int nb = av_point_break(&law, &p, d12, d13, dt);
        assert_true(nb >= 0);
        total_broken += nb;
        av_point_commit(&law, &p, d12, d13, dt, 0);
        int broken_here = 0;
        for (int i = 0; i < q->n; i++) {
            int on = p.lambda ? p.lambda[i] : 1;
            assert_int_equal(on, r.on[i]);
            broken_here += !on;
        }
        assert_int_equal(broken_here, total_broken);
        assert_true(p.phi <= last_phi && near(p.phi, r.phi, 1e-14, 1));
        last_phi = p.phi;
        if (s == 29) broken_loading = total_broken;
        scale = fmax(scale, fmax(fabs(sig_ref[0]), fabs(sig_ref[1])));
        assert_true(near(p.sigma12_pa, sig_ref[0], 1e-9, scale));
        assert_true(near(p.sigma13_pa, sig_ref[1], 1e-9, scale));
    }
    /* the path did break bonds, in both loading directions, but not all */
    assert_true(broken_loading > 0 && total_broken > broken_loading && p.phi > 0 && p.phi < 0.9);
    print_message("alpha %g: %d of %d bonds broken, phi %.4f\n", alpha, total_broken, q->n, p.phi);
    free(r.s);
    free(r.on);
    av_point_release(&p);
    av_quad_free(q);
}

static void test_linear_failures_match_per_direction(void **state) {
    (void)state;
    compare_along_path(1.0, 1e11, 2e4);
}

static void test_nonlinear_failures_match_per_direction(void **state) {
    (void)state;
    compare_along_path(3.0, 1e7, 6e4);
}

/* Compression never breaks: a bond stressed in compression far beyond sigma_f stays. */
static void test_compression_never_breaks(void **state) {
    (void)state;
    const double alphas[2] = {1.0, 2.0};
    for (int a = 0; a < 2; a++) {
        av_layer layer = fixture_layer(1e9, INFINITY, alphas[a], 1e3, 0.0);
        av_quad *q = av_quad_new(6, 6, 0.0);
        av_law law;
        av_point p;
        assert_int_equal(av_law_init(&law, &layer, q), AV_OK);
        assert_int_equal(av_point_init(&law, &p), AV_OK);
        assert_true(av_point_break(&law, &p, 0, 1e-2, 1.0) > 0);
        for (int i = 0; i < q->n; i++) {
            const double *n = q->dir[i];
            double local = 2 * n[0] * n[2];
            /* broken exactly where the (elastic) local stress reached 1e3 Pa */
            int should_break = 1e9 * law.beta0 * local * 1e-2 >= 1e3;
            assert_int_equal(!p.lambda[i], should_break);
            if (local < 0) assert_true(p.lambda[i]);
        }
        av_point_release(&p);
        av_quad_free(q);
    }
}

/* Tension one way, then the other: every bond breaks; the stress is then exactly 0. */
static void test_all_bonds_broken_gives_zero(void **state) {
    (void)state;
    const double alphas[2] = {1.0, 3.0};
    for (int a = 0; a < 2; a++) {
        av_layer layer = fixture_layer(1e9, alphas[a] == 1 ? 1e11 : 1e7, alphas[a], 1e3, 0.0);
        av_quad *q = av_quad_new(4, 4, 0.0);
        av_law law;
        av_point p;
        assert_int_equal(av_law_init(&law, &layer, q), AV_OK);
        assert_int_equal(av_point_init(&law, &p), AV_OK);
        const double d13[3] = {1e-3, -3e-3, 5e-3};
        for (int s = 0; s < 3; s++) {
            assert_true(av_point_break(&law, &p, 1e-4, d13[s], 1.0) >= 0);
            av_point_commit(&law, &p, 1e-4, d13[s], 1.0, 0);
        }
        assert_true(p.phi == 0.0);
        double sigma[2], tan[2][2];
        av_point_trial(&law, &p, 1e-3, 1e-3, 1.0, sigma, tan);
        assert_true(sigma[0] == 0.0 && sigma[1] == 0.0);
        assert_true(tan[0][0] == 0.0 && tan[0][1] == 0.0 && tan[1][1] == 0.0);
        assert_int_equal(av_point_break(&law, &p, 1e-3, 1e-3, 1.0), 0);
        av_point_commit(&law, &p, 1e-3, 1e-3, 1.0, 0);
        assert_true(p.sigma12_pa == 0.0 && p.sigma13_pa == 0.0);
        assert_true(av_law_ch(&law, &p) == 0.0);
        av_point_release(&p);
        av_quad_free(q);
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_linear_failures_match_per_direction),
        cmocka_unit_test(test_nonlinear_failures_match_per_direction),
        cmocka_unit_test(test_compression_never_breaks),
        cmocka_unit_test(test_all_bonds_broken_gives_zero),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
