/*
 * test_law_nonlinear.c — non-linear bonds (exponent 3): backward Euler against GSL's
 * stiff integrator (msbdf with Jacobian) on the same strain path, observed order of
 * convergence, stability over eight decades of step size, and the tangent (any exponent).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_odeiv2.h>
#include <math.h>
#include <stdlib.h>

#include "law_fixture.h"

#define K_PA 1e9
#define ETA 1e7 /* Pa s^(1/3): steady local stress ~1e5 Pa at a local rate of 1e-6/s */
#define ALPHA 3.0
#define RATE 1e-6 /* d eps13 / dt on the ramp, 1/s */
#define T_RAMP 300.0
#define T_END 600.0

typedef struct ode_ctx {
    const av_quad *q;
    double loc; /* beta0 phi */
    double rate;
} ode_ctx;

/* (3) for every direction: ds/dt = K (deps~/dt - sign(s) |s/eta|^alpha) */
static int rhs(double t, const double y[], double f[], void *params) {
    (void)t;
    const ode_ctx *c = params;
    for (int i = 0; i < c->q->n; i++) {
        const double *n = c->q->dir[i];
        double de = c->loc * 2 * n[0] * n[2] * c->rate;
        f[i] = K_PA * (de - copysign(pow(fabs(y[i]) / ETA, ALPHA), y[i]));
    }
    return GSL_SUCCESS;
}

static int jac(double t, const double y[], double *dfdy, double dfdt[], void *params) {
    (void)t;
    const ode_ctx *c = params;
    int n = c->q->n;
    for (int i = 0; i < n; i++) {
        dfdt[i] = 0;
        for (int j = 0; j < n; j++)
            dfdy[i * n + j] = i == j ? -K_PA * ALPHA * pow(fabs(y[i]) / ETA, ALPHA - 1) / ETA : 0.0;
    }
    return GSL_SUCCESS;
}

/* Reference sigma13 at T_END: ramp at RATE to T_RAMP, then hold. */
static double reference_sigma13(const av_law *law) {
    const av_quad *q = law->quad;
    ode_ctx c = {q, law->beta0, RATE};
    gsl_odeiv2_system sys = {rhs, jac, (size_t)q->n, &c};
    double *y = calloc((size_t)q->n, sizeof *y), t = 0;
    assert_non_null(y);
    gsl_odeiv2_driver *d =
        gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_msbdf, 1e-6, 1e-10, 1e-12);
    gsl_odeiv2_driver_set_nmax(d, 1000000);
    assert_int_equal(gsl_odeiv2_driver_apply(d, &t, T_RAMP, y), GSL_SUCCESS);
    c.rate = 0;
    gsl_odeiv2_driver_reset(d);
    assert_int_equal(gsl_odeiv2_driver_apply(d, &t, T_END, y), GSL_SUCCESS);
    double s13 = 0;
    for (int i = 0; i < q->n; i++)
        s13 += q->w[i] * q->dir[i][0] * q->dir[i][2] * y[i];
    gsl_odeiv2_driver_free(d);
    free(y);
    return law->beta0 * s13;
}

static double backward_euler_sigma13(const av_law *law, int steps) {
    av_point p;
    assert_int_equal(av_point_init(law, &p), AV_OK);
    double dt = T_END / steps;
    for (int s = 0; s < steps; s++) {
        double d13 = (s + 1) * dt <= T_RAMP ? RATE * dt : 0.0;
        av_point_commit(law, &p, 0, d13, dt, 0);
    }
    double s13 = p.sigma13_pa;
    av_point_release(&p);
    return s13;
}

static void test_backward_euler_first_order(void **state) {
    (void)state;
    av_layer layer = fixture_layer(K_PA, ETA, ALPHA, INFINITY, 0.0);
    av_quad *q = av_quad_new(4, 4, 0.0);
    av_law law;
    assert_int_equal(av_law_init(&law, &layer, q), AV_OK);
    double ref = reference_sigma13(&law);
    const int steps[4] = {100, 200, 400, 800};
    double err[4];
    for (int i = 0; i < 4; i++) {
        err[i] = fabs(backward_euler_sigma13(&law, steps[i]) - ref);
        print_message("steps %d: sigma13 error %.3e of %.6e Pa\n", steps[i], err[i], ref);
    }
    assert_true(ref > 1e3); /* the path does load the bonds, and flow matters: */
    assert_true(err[0] > 1e-4 * ref);
    for (int i = 0; i + 1 < 4; i++) {
        double order = log2(err[i] / err[i + 1]);
        print_message("observed order %d->%d: %.4f\n", steps[i], steps[i + 1], order);
        assert_true(order > 0.85 && order < 1.15);
    }
    av_quad_free(q);
}

/* Steps from 1e-3 to 1e6 times the time scale give finite stress, bounded by the
 * elastic response and of the sign of the load. */
static void test_stable_for_any_step(void **state) {
    (void)state;
    av_layer layer = fixture_layer(K_PA, ETA, ALPHA, INFINITY, 0.0);
    av_quad *q = av_quad_new(8, 8, 0.0);
    av_law law;
    assert_int_equal(av_law_init(&law, &layer, q), AV_OK);
    /* flow time scale at the ramp's stress level: s / (K rate) with s = eta rate^(1/3) */
    double t_flow = ETA * cbrt(RATE) / (K_PA * RATE);
    double elastic = 2 * law.beta0 * law.beta0 * K_PA / 15; /* sigma13 per unit eps13 */
    for (double f = 1e-3; f <= 1e6 * 1.0001; f *= 10) {
        av_point p;
        assert_int_equal(av_point_init(&law, &p), AV_OK);
        double dt = f * t_flow, strain = 0;
        for (int s = 0; s < 20; s++) {
            double d13 = s < 10 ? 1e-5 : -2e-5;
            double sigma[2], tan[2][2];
            av_point_trial(&law, &p, 0, d13, dt, sigma, tan);
            assert_true(isfinite(sigma[0]) && isfinite(sigma[1]) && isfinite(tan[1][1]));
            assert_true(tan[1][1] >= 0 && tan[1][1] <= elastic * (1 + 1e-12));
            av_point_commit(&law, &p, 0, d13, dt, 0);
            strain += d13;
            double bound = elastic * (s < 10 ? 1e-4 : 3e-4) * (1 + 1e-9);
            assert_true(fabs(p.sigma13_pa) <= bound);
            assert_true(fabs(p.sigma12_pa) <= 1e-9 * bound);
        }
        (void)strain;
        av_point_release(&p);
    }
    av_quad_free(q);
}

/* Each bond's backward Euler step satisfies its equation (s - s0)/(K dt) + sign(s)
 * |s/eta|^alpha = deps/dt to 1e-12 of its largest term, for exponents on both sides of
 * 1, elastic- and flow-dominated steps, from rest and from a stressed state, in loading
 * and unloading. */
static void test_other_exponents_satisfy_step_equation(void **state) {
    (void)state;
    const double alphas[5] = {0.3, 0.7, 1.7, 3.0, 6.0};
    for (int a = 0; a < 5; a++) {
        av_layer layer = fixture_layer(K_PA, ETA, alphas[a], INFINITY, 0.0);
        av_quad *q = av_quad_new(4, 2, 0.0);
        av_law law;
        av_point p;
        double s0[8];
        assert_int_equal(av_law_init(&law, &layer, q), AV_OK);
        const double dts[3] = {1e-3, 10, 1e5}, d13s[4] = {1e-4, 1e-6, -1e-5, 0};
        for (int d = 0; d < 3; d++) {
            assert_int_equal(av_point_init(&law, &p), AV_OK);
            for (int step = 0; step < 4; step++) {
                double d13 = d13s[step], dt = dts[(d + step) % 3];
                for (int i = 0; i < q->n; i++)
                    s0[i] = p.sig[i];
                av_point_commit(&law, &p, 0, d13, dt, 0);
                for (int i = 0; i < q->n; i++) {
                    const double *n = q->dir[i];
                    double de = law.beta0 * 2 * n[0] * n[2] * d13, s = p.sig[i];
                    double flow = copysign(pow(fabs(s) / ETA, alphas[a]), s);
                    double lhs = (s - s0[i]) / (K_PA * dt) + flow, rhs_v = de / dt;
                    double scale = fabs(s / (K_PA * dt)) + fabs(s0[i] / (K_PA * dt)) + fabs(flow) +
                                   fabs(rhs_v);
                    assert_true(near(lhs, rhs_v, 1e-12, scale));
                    /* the root lies between 0 and the elastic predictor */
                    double b = s0[i] + K_PA * de;
                    assert_true(s * b >= 0 && fabs(s) <= fabs(b) * (1 + 1e-15));
                }
            }
            av_point_release(&p);
        }
        av_quad_free(q);
    }
}

/* The tangent is the derivative of the trial stress (central differences, 1e-6). */
static void test_tangent_is_derivative(void **state) {
    (void)state;
    const double alphas[3] = {0.5, 1.0, 3.0};
    for (int a = 0; a < 3; a++) {
        av_layer layer = fixture_layer(K_PA, alphas[a] == 1 ? 1e11 : ETA, alphas[a], INFINITY, 0.4);
        av_quad *q = av_quad_new(8, 6, 0.4);
        av_law law;
        av_point p;
        assert_int_equal(av_law_init(&law, &layer, q), AV_OK);
        assert_int_equal(av_point_init(&law, &p), AV_OK);
        av_point_commit(&law, &p, 3e-5, 8e-5, 40, 0);
        const double d[2] = {-1e-5, 4e-5}, dt = 30, h = 1e-9;
        double sigma[2], tan[2][2];
        av_point_trial(&law, &p, d[0], d[1], dt, sigma, tan);
        for (int j = 0; j < 2; j++) {
            double up[2], dn[2];
            av_point_trial(&law, &p, d[0] + (j == 0) * h, d[1] + (j == 1) * h, dt, up, NULL);
            av_point_trial(&law, &p, d[0] - (j == 0) * h, d[1] - (j == 1) * h, dt, dn, NULL);
            for (int i = 0; i < 2; i++) {
                double fd = (up[i] - dn[i]) / (2 * h);
                assert_true(near(tan[i][j], fd, 1e-6, fabs(tan[0][0]) + fabs(tan[1][1])));
            }
        }
        av_point_release(&p);
        av_quad_free(q);
    }
}

int main(void) {
    gsl_set_error_handler_off();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_backward_euler_first_order),
        cmocka_unit_test(test_stable_for_any_step),
        cmocka_unit_test(test_other_exponents_satisfy_step_equation),
        cmocka_unit_test(test_tangent_is_derivative),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
