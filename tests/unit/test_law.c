/*
 * test_law.c — quadrature, Mandel matrix (27)/(29)/(31), and the linear bonds in their
 * elastic and viscous limits, against the closed forms of DESIGN.md section 2; an intact
 * linear point stores nothing per direction.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <gsl/gsl_integration.h>
#include <math.h>
#include <stdio.h>

#include "law_fixture.h"

static void test_quadrature_weights_and_directions(void **state) {
    (void)state;
    assert_null(av_quad_new(0, 4, 0));
    assert_null(av_quad_new(4, 4, 1.0));
    av_quad *q = av_quad_new(7, 5, 0.3);
    assert_non_null(q);
    assert_int_equal(q->n, 35);
    double sum = 0;
    for (int k = 0; k < q->n; k++) {
        const double *n = q->dir[k];
        assert_true(near(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0, 1e-15, 1));
        assert_true(n[1] >= 0); /* theta in [0, pi]: the half sphere n2 >= 0 */
        assert_true(q->w[k] > 0);
        sum += q->w[k];
    }
    assert_true(near(sum, 1.0, 1e-15, 1));
    av_quad_free(q);
}

static void test_mandel_uniform_is_31(void **state) {
    (void)state;
    const double expect[3][3] = {{3, 1, 1}, {1, 3, 1}, {1, 1, 3}};
    const int sizes[3][2] = {{3, 3}, {8, 8}, {16, 12}};
    for (int s = 0; s < 3; s++) {
        av_quad *q = av_quad_new(sizes[s][0], sizes[s][1], 0.0);
        double m[6][6];
        av_mandel_matrix(q, NULL, m);
        for (int i = 0; i < 6; i++)
            for (int j = 0; j < 6; j++) {
                double e = i < 3 && j < 3 ? expect[i][j] / 15 : i == j ? 2.0 / 15 : 0.0;
                assert_true(near(m[i][j], e, 1e-12, 1));
            }
        av_quad_free(q);
    }
}

static double fabric_sin_p(double phi, void *params) {
    const double *ap = params; /* a, c, p */
    return ap[1] * (1 + ap[0] * cos(2 * phi)) * pow(sin(phi), ap[2]);
}

/* S_p = int_0^pi f sin^p dphi (30), by adaptive Gauss-Kronrod, independent of the code. */
static double s_p(double a, int p) {
    double params[3] = {a, 0, 1}, c_int, err, result;
    gsl_integration_workspace *w = gsl_integration_workspace_alloc(1000);
    gsl_function f = {fabric_sin_p, params};
    params[1] = 1.0;
    gsl_integration_qag(&f, 0, M_PI_VALUE, 1e-14, 1e-12, 1000, GSL_INTEG_GAUSS61, w, &c_int, &err);
    params[1] = 1.0 / c_int; /* normalise: int f sin(phi) dphi = 1 */
    params[2] = p;
    gsl_integration_qag(&f, 0, M_PI_VALUE, 1e-14, 1e-12, 1000, GSL_INTEG_GAUSS61, w, &result, &err);
    gsl_integration_workspace_free(w);
    return result;
}

static void test_mandel_anisotropic_is_29(void **state) {
    (void)state;
    const double as[3] = {-0.6, 0.35, 0.9};
    for (int t = 0; t < 3; t++) {
        double s3 = s_p(as[t], 3), s5 = s_p(as[t], 5);
        double e[6][6] = {{0}};
        e[0][0] = e[1][1] = 3.0 / 8 * s5;
        e[0][1] = e[1][0] = s5 / 8;
        e[0][2] = e[2][0] = e[1][2] = e[2][1] = 0.5 * (s3 - s5);
        e[2][2] = 1 - 2 * s3 + s5;
        e[3][3] = s5 / 4;
        e[4][4] = e[5][5] = s3 - s5;
        av_quad *q = av_quad_new(8, 8, as[t]);
        double m[6][6];
        av_mandel_matrix(q, NULL, m);
        for (int i = 0; i < 6; i++)
            for (int j = 0; j < 6; j++)
                assert_true(near(m[i][j], e[i][j], 1e-10, 1));
        av_quad_free(q);
    }
    /* uniform values of (30) */
    assert_true(near(s_p(0, 3), 2.0 / 3, 1e-12, 1) && near(s_p(0, 5), 8.0 / 15, 1e-12, 1));
}

/* A_ijkl of all bonds, from the quadrature's directions. */
static double a_ijkl(const av_quad *q, int i, int j, int k, int l) {
    double s = 0;
    for (int n = 0; n < q->n; n++)
        s += q->w[n] * q->dir[n][i] * q->dir[n][j] * q->dir[n][k] * q->dir[n][l];
    return s;
}

/* Isotropic elasticity with Lame constants lambda and mu (Pa) is the closed form of
 * DESIGN.md section 2: lambda = mu = C_h K / 15, Young K_s = C_h K / 6, Poisson 1/4. */
static void assert_isotropic_closed_form(double lame, double mu, double chk) {
    double ks = mu * (3 * lame + 2 * mu) / (lame + mu), nu = lame / (2 * (lame + mu));
    assert_true(near(lame, chk / 15, 1e-12, chk / 15) && near(mu, chk / 15, 1e-12, chk / 15));
    assert_true(near(ks, chk / 6, 1e-12, chk / 6) && near(nu, 0.25, 1e-12, 1));
}

static void test_elastic_limit(void **state) {
    (void)state;
    const double k = 9e9;
    av_layer layer = fixture_layer(k, INFINITY, 1.0, INFINITY, 0.0);
    av_quad *q = av_quad_new(8, 8, 0.0);
    av_law law;
    assert_int_equal(av_law_init(&law, &layer, q), AV_OK);
    assert_true(near(law.beta0, 3.5 * 300 / 915.0, 1e-15, 1));
    av_point p;
    assert_int_equal(av_point_init(&law, &p), AV_OK);
    double ch = av_law_ch(&law, &p), mu = ch * k / 15;
    assert_true(near(ch, law.beta0 * law.beta0, 1e-15, 1));
    /* the full law: Lame lambda = mu = C_h K / 15, K_s = C_h K / 6, nu = 1/4 */
    double c1111 = ch * k * a_ijkl(q, 0, 0, 0, 0), c1122 = ch * k * a_ijkl(q, 0, 0, 1, 1);
    double c1212 = ch * k * a_ijkl(q, 0, 1, 0, 1), c3333 = ch * k * a_ijkl(q, 2, 2, 2, 2);
    double c2233 = ch * k * a_ijkl(q, 1, 1, 2, 2), c2323 = ch * k * a_ijkl(q, 1, 2, 1, 2);
    double lame = c1122;
    assert_true(near(lame, mu, 1e-12, mu) && near(c1212, mu, 1e-12, mu));
    assert_true(near(c1111, lame + 2 * mu, 1e-12, mu) && near(c3333, lame + 2 * mu, 1e-12, mu));
    assert_true(near(c2233, lame, 1e-12, mu) && near(c2323, mu, 1e-12, mu));
    assert_isotropic_closed_form(lame, c1212, ch * k);
    /* and from the library's 6x6 law C_h K M (27): Mandel components carry sqrt 2 on each
     * shear index, so M[0][1] = A_1122 but M[3][3] = 2 A_1212 */
    double mm[6][6];
    av_mandel_matrix(q, NULL, mm);
    double lame_m = ch * k * mm[0][1], mu_m = ch * k * mm[3][3] / 2;
    assert_true(near(ch * k * mm[0][0], lame_m + 2 * mu_m, 1e-12, mu));
    assert_isotropic_closed_form(lame_m, mu_m, ch * k);
    /* the point: sigma_1i = 2 mu eps_1i, in one step or many, tangent 2 mu */
    double sigma[2], tan[2][2];
    av_point_trial(&law, &p, 3e-4, -7e-4, 10.0, sigma, tan);
    assert_true(near(sigma[0], 2 * mu * 3e-4, 1e-12, 2 * mu * 7e-4));
    assert_true(near(sigma[1], 2 * mu * -7e-4, 1e-12, 2 * mu * 7e-4));
    assert_true(near(tan[0][0], 2 * mu, 1e-12, mu) && near(tan[1][1], 2 * mu, 1e-12, mu));
    assert_true(near(tan[0][1], 0, 1e-12, mu) && tan[0][1] == tan[1][0]);
    for (int s = 0; s < 10; s++)
        av_point_commit(&law, &p, 1e-4, 0, 3600.0, 0);
    assert_true(near(p.sigma12_pa, 2 * mu * 1e-3, 1e-12, 2 * mu * 1e-3));
    assert_true(near(p.sigma13_pa, 0, 1e-12, 2 * mu * 1e-3));
    assert_true(p.lambda == NULL && p.sig == NULL); /* linear and intact: no per-direction state */
    av_point_release(&p);
    av_quad_free(q);
}

/* An intact linear point keeps no per-direction state (DESIGN.md section 2): up to just
 * below the failure bound beta0 K sqrt(E12^2 + E13^2) = sigma_f no bond breaks and nothing
 * is stored per direction; the first failure is what creates the flags. */
static void test_intact_linear_point_has_no_directions(void **state) {
    (void)state;
    const double k = 1e9, sf = 1e5, e12 = 3e-5, e13 = -4e-5; /* |E| = 5e-5 */
    const double etas[2] = {INFINITY, 1e11};
    for (int v = 0; v < 2; v++) {
        av_layer layer = fixture_layer(k, etas[v], 1.0, sf, 0.0);
        av_quad *q = av_quad_new(8, 8, 0.0);
        av_law law;
        av_point p, c;
        assert_int_equal(av_law_init(&law, &layer, q), AV_OK);
        assert_int_equal(av_point_init(&law, &p), AV_OK);
        /* ramped to 95 % of the bound over 10 steps, then held for 10 */
        double scale = 0.95 * sf / (law.beta0 * k * hypot(e12, e13));
        for (int s = 0; s < 20; s++) {
            double d12 = s < 10 ? scale * e12 / 10 : 0, d13 = s < 10 ? scale * e13 / 10 : 0;
            assert_int_equal(av_point_break(&law, &p, d12, d13, 600.0), 0);
            av_point_commit(&law, &p, d12, d13, 600.0, 0);
            assert_true(p.lambda == NULL && p.sig == NULL && p.phi == 1.0);
        }
        assert_true(fabs(p.sigma13_pa) > 0);
        assert_int_equal(av_point_copy(&law, &c, &p), AV_OK);
        assert_true(c.lambda == NULL && c.sig == NULL);
        av_point_release(&c);
        /* past the bound (from the unrelaxed elastic state): bonds break, flags appear */
        if (v == 0) {
            assert_true(av_point_break(&law, &p, 0.1 * scale * e12, 0.1 * scale * e13, 1.0) > 0);
            assert_non_null(p.lambda);
            assert_null(p.sig);
        }
        av_point_release(&p);
        av_quad_free(q);
    }
}

/* Anisotropic fabric, elastic: sigma_ij = C_h K sum_kl A_ijkl eps_kl. */
static void test_elastic_anisotropic_matches_a(void **state) {
    (void)state;
    const double k = 1e9, e12 = 2e-4, e13 = 5e-4;
    av_layer layer = fixture_layer(k, INFINITY, 1.0, INFINITY, 0.5);
    av_quad *q = av_quad_new(6, 5, 0.5);
    av_law law;
    av_point p;
    assert_int_equal(av_law_init(&law, &layer, q), AV_OK);
    assert_int_equal(av_point_init(&law, &p), AV_OK);
    double ch = av_law_ch(&law, &p), sigma[2];
    av_point_trial(&law, &p, e12, e13, 1.0, sigma, NULL);
    double s12 = 2 * ch * k * (a_ijkl(q, 0, 1, 0, 1) * e12 + a_ijkl(q, 0, 1, 0, 2) * e13);
    double s13 = 2 * ch * k * (a_ijkl(q, 0, 2, 0, 1) * e12 + a_ijkl(q, 0, 2, 0, 2) * e13);
    assert_true(near(sigma[0], s12, 1e-12, fabs(s13)));
    assert_true(near(sigma[1], s13, 1e-12, fabs(s13)));
    av_point_release(&p);
    av_quad_free(q);
}

/* A linear Maxwell law (isotropic, bonds that never fail) and an unstressed point of it;
 * returns the quadrature, for the caller to free. */
static av_quad *maxwell_point(av_law *law, av_point *p, double k, double eta) {
    av_layer layer = fixture_layer(k, eta, 1.0, INFINITY, 0.0);
    av_quad *q = av_quad_new(8, 8, 0.0);
    assert_int_equal(av_law_init(law, &layer, q), AV_OK);
    assert_int_equal(av_point_init(law, p), AV_OK);
    return q;
}

static void test_viscous_limit_and_relaxation(void **state) {
    (void)state;
    const double k = 1e9, eta = 1e11, tau = eta / k, rate = 1e-8;
    av_law law;
    av_point p;
    av_quad *q = maxwell_point(&law, &p, k, eta);
    assert_true(near(law.tau_s, tau, 1e-15, tau));
    double ch = av_law_ch(&law, &p), mu_v = ch * eta / 15, steady = 2 * mu_v * rate;
    /* constant rate: sigma13 = 2 mu_v rate (1 - e^{-t/tau}) at every step, any step size,
     * with the rate constant over each step or extrapolated from the last (steady creep) */
    double t = 0, dts[3] = {0.01 * tau, 0.7 * tau, 5 * tau};
    for (int creep_rate = 0; creep_rate <= 1; creep_rate++) {
        av_point_release(&p);
        assert_int_equal(av_point_init(&law, &p), AV_OK);
        t = 0;
        for (int s = 0; s < 300; s++) {
            double dt = dts[s % 3];
            av_point_commit(&law, &p, 0, rate * dt, dt, creep_rate);
            t += dt;
            assert_true(near(p.sigma13_pa, steady * -expm1(-t / tau), 1e-9, steady));
        }
        assert_true(t > 30 * tau);
        assert_true(near(p.sigma13_pa, steady, 1e-9, steady));
    }
    av_point_release(&p);
    /* relaxation after a strain step: sigma(t) = sigma(0) exp(-t/tau) */
    assert_int_equal(av_point_init(&law, &p), AV_OK);
    av_point_commit(&law, &p, 0, 1e-4, 0.0, 0);
    double s0 = p.sigma13_pa;
    assert_true(near(s0, 2 * ch * k / 15 * 1e-4, 1e-12, s0));
    t = 0;
    for (int s = 0; s < 50; s++) {
        double dt = tau / 7;
        av_point_commit(&law, &p, 0, 0, dt, 0);
        t += dt;
        assert_true(near(p.sigma13_pa, s0 * exp(-t / tau), 1e-9, s0));
    }
    av_point_release(&p);
    av_quad_free(q);
}

/* sigma13 after steps of dt along eps13 = a t^(n+1) / (n+1) (the rate a t^n), from
 * rest; creep_rate: every step's rate may be extrapolated by the next */
static double ramp_stress(const av_law *law, double dt, int steps, double a, int n,
                          int creep_rate) {
    av_point p;
    assert_int_equal(av_point_init(law, &p), AV_OK);
    for (int s = 0; s < steps; s++) {
        double t0 = s * dt, t1 = t0 + dt;
        double d = a * (pow(t1, n + 1) - pow(t0, n + 1)) / (n + 1);
        av_point_commit(law, &p, 0, d, dt, creep_rate);
    }
    double sigma = p.sigma13_pa;
    av_point_release(&p);
    return sigma;
}

/* A linear Maxwell point under a rate growing as t^2, eps13 = a t^3 / 3: the exact
 * stress is 2 mu_v a [t^2 - 2 tau t + 2 tau^2 (1 - e^{-t/tau})]. In the viscous limit
 * (dt >> tau, snow under steps of hours) the evenly spread increment converges at order
 * 1 in dt, the rate extrapolated from the last step at order 2 (BDF2); with the Maxwell
 * time resolved both are of order 2 at least (the mean rate is a midpoint rule). Under a rate
 * growing linearly (2 mu_v a [t - tau (1 - e^{-t/tau})]) the extrapolated rate is exact
 * once the first step is forgotten (steady creep: test_viscous_limit_and_relaxation). */
static void test_linear_rate_second_order(void **state) {
    (void)state;
    const double k = 1e9, eta = 1e11, tau = eta / k, a = 1e-10;
    av_law law;
    av_point p;
    av_quad *q = maxwell_point(&law, &p, k, eta);
    double mu_v = av_law_ch(&law, &p) * eta / 15;
    av_point_release(&p);
    /* steps of 40 and 20 tau over 4000 tau (the viscous limit), of 0.2 and 0.1 tau over
     * 40 tau (the Maxwell time resolved): an order shows where dt / tau stays in one
     * regime */
    const double dts[2] = {40 * tau, 0.2 * tau}, ends[2] = {4000 * tau, 40 * tau};
    for (int d = 0; d < 2; d++) {
        double t_end = ends[d], decay = -expm1(-t_end / tau);
        double exact = 2 * mu_v * a * (t_end * t_end - 2 * tau * t_end + 2 * tau * tau * decay);
        double linear = 2 * mu_v * a * (t_end - tau * decay);
        int steps = (int)lround(t_end / dts[d]);
        double rel = fabs(ramp_stress(&law, dts[d], steps, a, 1, 1) - linear) / linear;
        fprintf(stderr, "  dt %g tau, rate a t, order 2: error %.3g\n", dts[d] / tau, rel);
        assert_true(rel < (d == 0 ? 1e-12 : 1e-5));
        for (int order = 1; order <= 2; order++) {
            double err[2];
            for (int h = 0; h < 2; h++) {
                double dt = dts[d] / (1 << h);
                err[h] =
                    fabs(ramp_stress(&law, dt, (int)lround(t_end / dt), a, 2, order == 2) - exact) /
                    exact;
            }
            double observed = log2(err[0] / err[1]);
            fprintf(stderr, "  dt %g tau, order %d: errors %.3g %.3g, observed %.2f\n",
                    dts[d] / tau, order, err[0], err[1], observed);
            if (d == 0)
                assert_true(fabs(observed - order) < 0.15);
            else
                assert_true(observed > 1.85);
        }
    }
    av_quad_free(q);
}

/* trial is pure, copy is deep, and commit agrees with trial */
static void test_trial_pure_commit_consistent(void **state) {
    (void)state;
    const double alphas[2] = {1.0, 3.0};
    for (int a = 0; a < 2; a++) {
        av_layer layer = fixture_layer(1e9, alphas[a] == 1 ? 1e11 : 1e7, alphas[a], 1e5, 0.2);
        av_quad *q = av_quad_new(8, 8, 0.2);
        av_law law;
        av_point p, c;
        assert_int_equal(av_law_init(&law, &layer, q), AV_OK);
        assert_int_equal(av_point_init(&law, &p), AV_OK);
        av_point_commit(&law, &p, 1e-5, 3e-5, 50, 0);
        assert_int_equal(av_point_copy(&law, &c, &p), AV_OK);
        double s1[2], s2[2], tan[2][2];
        av_point_trial(&law, &p, 2e-5, -1e-5, 20, s1, tan);
        av_point_trial(&law, &p, 2e-5, -1e-5, 20, s2, NULL);
        assert_true(s1[0] == s2[0] && s1[1] == s2[1]);
        assert_true(p.sigma12_pa == c.sigma12_pa && p.hist13 == c.hist13);
        av_point_commit(&law, &c, 2e-5, -1e-5, 20, 0);
        assert_true(c.sigma12_pa == s1[0] && c.sigma13_pa == s1[1]);
        assert_true(tan[0][1] == tan[1][0] && tan[0][0] > 0 && tan[1][1] > 0);
        av_point_release(&c);
        av_point_release(&p);
        av_quad_free(q);
    }
}

static void test_law_init_rejects(void **state) {
    (void)state;
    av_quad *q = av_quad_new(4, 4, 0);
    av_law law;
    av_layer bad = fixture_layer(-1, 1e11, 1, 1e5, 0);
    assert_int_equal(av_law_init(&law, &bad, q), AV_EINPUT);
    bad = fixture_layer(1e9, 1e11, 0, 1e5, 0);
    assert_int_equal(av_law_init(&law, &bad, q), AV_EINPUT);
    bad = fixture_layer(1e9, NAN, 1, 1e5, 0);
    assert_int_equal(av_law_init(&law, &bad, q), AV_EINPUT);
    bad = fixture_layer(1e9, 1e11, 1, 1e5, 0);
    assert_int_equal(av_law_init(&law, &bad, NULL), AV_EINPUT);
    av_quad_free(q);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_quadrature_weights_and_directions),
        cmocka_unit_test(test_mandel_uniform_is_31),
        cmocka_unit_test(test_mandel_anisotropic_is_29),
        cmocka_unit_test(test_elastic_limit),
        cmocka_unit_test(test_intact_linear_point_has_no_directions),
        cmocka_unit_test(test_elastic_anisotropic_matches_a),
        cmocka_unit_test(test_viscous_limit_and_relaxation),
        cmocka_unit_test(test_linear_rate_second_order),
        cmocka_unit_test(test_trial_pure_commit_consistent),
        cmocka_unit_test(test_law_init_rejects),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
