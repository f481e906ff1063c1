/*
 * test_relax.c — dynamic relaxation with kinetic damping: a spring chain with a stiffness
 * contrast of 1e6 against its exact linear solution (GSL), a tension-only case against
 * its closed form, the constrain hook, the iteration cap, a non-finite residual, bad
 * options and a residual's own status.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <gsl/gsl_linalg.h>
#include <gsl/gsl_vector.h>

#include "avanet/law.h"
#include "avanet/relax.h"

/* A chain of n free nodes between two walls: spring j joins node j-1 and node j (nodes -1
 * and n are the walls, displacement 0). held >= 0 pins that node at held_at. */
#define CHAIN_MAX 16
typedef struct chain {
    int n;
    double k[CHAIN_MAX + 1]; /* N/m */
    double f[CHAIN_MAX];     /* N */
    int held;
    double held_at;
    int calls;
} chain;

static double chain_u(const chain *c, const double *x, int i) {
    return (i < 0 || i >= c->n) ? 0.0 : x[i];
}

static int chain_residual(void *ctx, const double *x, double *r) {
    chain *c = ctx;
    c->calls++;
    for (int i = 0; i < c->n; i++) {
        double left = c->k[i] * (x[i] - chain_u(c, x, i - 1));
        double right = c->k[i + 1] * (chain_u(c, x, i + 1) - x[i]);
        r[i] = c->f[i] - left + right;
    }
    if (c->held >= 0) r[c->held] = 0.0; /* the support takes whatever is there */
    return AV_OK;
}

static void chain_stiffness(void *ctx, const double *x, double *k) {
    (void)x;
    chain *c = ctx;
    for (int i = 0; i < c->n; i++)
        k[i] = c->k[i] + c->k[i + 1];
}

static int chain_hold(void *ctx, double *x, double *v) {
    chain *c = ctx;
    if (c->held < 0) return 0;
    x[c->held] = c->held_at;
    v[c->held] = 0.0;
    return 1;
}

/* Exact solution of K u = f with u[held] prescribed: GSL tridiagonal solve. */
static void chain_exact(const chain *c, double *u) {
    int n = c->n;
    gsl_vector *diag = gsl_vector_alloc(n), *off = gsl_vector_alloc(n - 1);
    gsl_vector *rhs = gsl_vector_alloc(n), *sol = gsl_vector_alloc(n);
    for (int i = 0; i < n; i++) {
        gsl_vector_set(diag, i, c->k[i] + c->k[i + 1]);
        gsl_vector_set(rhs, i, c->f[i]);
        if (i < n - 1) gsl_vector_set(off, i, -c->k[i + 1]);
    }
    if (c->held >= 0) {
        int h = c->held;
        /* move the known displacement to the right-hand side, keep the row as u_h = value */
        if (h > 0) {
            gsl_vector_set(rhs, h - 1, gsl_vector_get(rhs, h - 1) + c->k[h] * c->held_at);
            gsl_vector_set(off, h - 1, 0.0);
        }
        if (h < n - 1) {
            gsl_vector_set(rhs, h + 1, gsl_vector_get(rhs, h + 1) + c->k[h + 1] * c->held_at);
            gsl_vector_set(off, h, 0.0);
        }
        gsl_vector_set(diag, h, 1.0);
        gsl_vector_set(rhs, h, c->held_at);
    }
    assert_int_equal(gsl_linalg_solve_symm_tridiag(diag, off, rhs, sol), 0);
    for (int i = 0; i < n; i++)
        u[i] = gsl_vector_get(sol, i);
    gsl_vector_free(diag);
    gsl_vector_free(off);
    gsl_vector_free(rhs);
    gsl_vector_free(sol);
}

static void chain_init(chain *c) {
    memset(c, 0, sizeof *c);
    c->n = 12;
    /* steel-like and snow-like springs mixed, contrast 1e6 */
    const double pattern[] = {1.0e6, 1.0,   1.0e6, 1.0e6, 1.0,   1.0, 1.0e6,
                              1.0,   1.0e6, 1.0e6, 1.0,   1.0e6, 1.0};
    for (int j = 0; j <= c->n; j++)
        c->k[j] = pattern[j];
    for (int i = 0; i < c->n; i++)
        c->f[i] = 1.0 + 0.25 * (i % 3);
    c->held = -1;
}

static void check_chain(chain *c, av_relax_opts o, const char *label) {
    double x[CHAIN_MAX] = {0}, u[CHAIN_MAX];
    av_relax_problem p = {c->n, c, chain_residual, chain_stiffness, chain_hold};
    if (c->held < 0) p.constrain = NULL;
    av_relax_stats st;
    assert_int_equal(av_relax(&p, &o, x, &st), AV_OK);
    assert_true(st.converged);
    assert_true(st.max_residual <= o.tol * o.force_scale);
    assert_true(st.energy_peaks > 0);
    chain_exact(c, u);
    double umax = 0.0, err = 0.0;
    for (int i = 0; i < c->n; i++) {
        umax = fmax(umax, fabs(u[i]));
        err = fmax(err, fabs(x[i] - u[i]));
    }
    printf("# %s: %ld iterations, %ld energy peaks, max error %.3e m of %.3e m\n", label,
           st.iterations, st.energy_peaks, err, umax);
    assert_true(umax > 0.1);
    assert_true(err <= 1e-6 * umax);
}

static void test_chain_stiffness_contrast(void **state) {
    (void)state;
    chain c;
    chain_init(&c);
    av_relax_opts o = {1e-8, 1.0, 2000000, 1};
    check_chain(&c, o, "chain 1e6 contrast");
}

static void test_constrain_hook_holds_a_node(void **state) {
    (void)state;
    chain c;
    chain_init(&c);
    c.held = 5;
    c.held_at = -2.0; /* against the loads, so the support really works */
    av_relax_opts o = {1e-8, 1.0, 2000000, 10};
    check_chain(&c, o, "chain with a held node");
}

/* One unknown on a line between two tension-only bars: bar A from an anchor at 0, bar B
 * from an anchor at 3, both of rest length 1. The load F pushes towards 3: B goes slack and
 * A alone holds the node at 1 + F / kA (B would need the node below 2 to pull). */
typedef struct tension1d {
    double ka, kb, f;
    double tension_b; /* last tension of B */
} tension1d;

static int t1_residual(void *ctx, const double *x, double *r) {
    tension1d *t = ctx;
    double la = x[0], lb = 3.0 - x[0];
    double ta = la > 1.0 ? t->ka * (la - 1.0) : 0.0;
    double tb = lb > 1.0 ? t->kb * (lb - 1.0) : 0.0;
    t->tension_b = tb;
    r[0] = t->f - ta + tb;
    return AV_OK;
}

static void t1_stiffness(void *ctx, const double *x, double *k) {
    (void)x;
    tension1d *t = ctx;
    k[0] = t->ka + t->kb; /* bound: both bars as if taut */
}

static void test_tension_only_closed_form(void **state) {
    (void)state;
    tension1d t = {2.0e3, 5.0e3, 2.5e3, 0.0};
    double x = 1.5; /* both slack at the start: only the load acts */
    av_relax_problem p = {1, &t, t1_residual, t1_stiffness, NULL};
    av_relax_opts o = {1e-12, t.f, 100000, 1};
    av_relax_stats st;
    assert_int_equal(av_relax(&p, &o, &x, &st), AV_OK);
    double exact = 1.0 + t.f / t.ka;
    printf("# tension-only 1-D: %ld iterations, x = %.12f, exact %.12f\n", st.iterations, x, exact);
    assert_true(fabs(x - exact) <= 1e-9);
    assert_true(t.tension_b == 0.0);
}

static void test_iteration_cap(void **state) {
    (void)state;
    chain c;
    chain_init(&c);
    double x[CHAIN_MAX] = {0};
    av_relax_problem p = {c.n, &c, chain_residual, chain_stiffness, NULL};
    av_relax_opts o = {1e-12, 1.0, 7, 1};
    av_relax_stats st;
    assert_int_equal(av_relax(&p, &o, x, &st), AV_ENOCONV);
    assert_int_equal(st.iterations, 7);
    assert_false(st.converged);
    assert_true(st.max_residual > o.tol);
    /* x is the last iterate: its residual is the one reported */
    double r[CHAIN_MAX], rmax = 0.0;
    chain_residual(&c, x, r);
    for (int i = 0; i < c.n; i++) {
        assert_true(isfinite(x[i]));
        rmax = fmax(rmax, fabs(r[i]));
    }
    assert_true(rmax == st.max_residual);
}

/* A spring pushed towards 2 whose residual is not finite beyond 1.5. */
static int nan_residual(void *ctx, const double *x, double *r) {
    (void)ctx;
    r[0] = x[0] > 1.5 ? NAN : 10.0 * (2.0 - x[0]);
    return AV_OK;
}

static void one_stiffness(void *ctx, const double *x, double *k) {
    (void)ctx;
    (void)x;
    k[0] = 10.0;
}

static void test_nan_residual(void **state) {
    (void)state;
    double x = 0.0;
    av_relax_problem p = {1, NULL, nan_residual, one_stiffness, NULL};
    av_relax_opts o = {1e-9, 1.0, 1000, 1};
    av_relax_stats st;
    assert_int_equal(av_relax(&p, &o, &x, &st), AV_EUNSTABLE);
    assert_true(isfinite(x));
    assert_true(x <= 1.5);
    assert_false(st.converged);
    assert_true(isfinite(st.max_residual));
}

static int cancel_residual(void *ctx, const double *x, double *r) {
    int *calls = ctx;
    if (++*calls > 3) return AV_ECANCEL;
    r[0] = 10.0 * (2.0 - x[0]);
    return AV_OK;
}

static void test_residual_status_and_bad_options(void **state) {
    (void)state;
    int calls = 0;
    double x = 0.0;
    av_relax_problem p = {1, &calls, cancel_residual, one_stiffness, NULL};
    av_relax_opts o = {1e-9, 1.0, 1000, 1};
    assert_int_equal(av_relax(&p, &o, &x, NULL), AV_ECANCEL);
    assert_true(isfinite(x));

    av_relax_opts bad[] = {{0.0, 1.0, 10, 1},
                           {1e-6, 0.0, 10, 1},
                           {1e-6, 1.0, 0, 1},
                           {1e-6, 1.0, 10, 0},
                           {NAN, 1, 10, 1}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        calls = 0;
        assert_int_equal(av_relax(&p, &bad[i], &x, NULL), AV_EINPUT);
    }
    av_relax_problem none = {1, &calls, NULL, one_stiffness, NULL};
    assert_int_equal(av_relax(&none, &o, &x, NULL), AV_EINPUT);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_chain_stiffness_contrast),
        cmocka_unit_test(test_constrain_hook_holds_a_node),
        cmocka_unit_test(test_tension_only_closed_form),
        cmocka_unit_test(test_iteration_cap),
        cmocka_unit_test(test_nan_residual),
        cmocka_unit_test(test_residual_status_and_bad_options),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
