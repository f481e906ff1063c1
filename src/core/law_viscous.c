/*
 * law_viscous.c — non-linear bonds (exponent alpha != 1) of the local law (3):
 *   dsig/dt / K + sign(sig) |sig/eta|^alpha = deps/dt,
 * integrated by backward Euler per direction (unconditionally stable; DESIGN.md section 2).
 *
 * With the elastic predictor b = s0 + K deps and c = K dt the step is the root of
 *   R(s) = s - b + c sign(s) |s/eta|^alpha,
 * increasing in s, with the root between 0 and b and of the sign of b. With B = |b|,
 * y = |s|/B and k = (c/B)(B/eta)^alpha it reads y - 1 + k y^alpha = 0 on (0, 1]. For
 * alpha >= 1 this is convex in y; for alpha < 1 the same root in z = k y^alpha,
 * (z/k)^(1/alpha) + z - 1 = 0, is convex in z. Newton on a convex increasing function
 * started where it is >= 0 converges monotonically; a guess (the bond's previous stress)
 * is used as the start only when it lies there too. A bracket and bisection guard
 * against round-off all the same.
 */
#include <math.h>

#include "law_internal.h"

/* k y^alpha; for a small whole alpha (Glen's n = 3) by products when k is representable,
 * else through logk. */
static double flow_term(double logk, double k, int n_int, double alpha, double y) {
    if (n_int) {
        double t = k;
        for (int i = 0; i < n_int; i++)
            t *= y;
        return t;
    }
    return exp(logk + alpha * log(y));
}

/* Newton with bracketing on a convex increasing r on [0, 1]. x_safe is a point where
 * r >= 0, so an upper bound of the root; the start is the guess x0 when it is below
 * x_safe (nearer the root), else x_safe: from far right Newton on a power law only gains
 * a factor (alpha-1)/alpha per step. From the left of the root Newton on a convex
 * function lands right of it, possibly far: beyond x_safe it restarts from x_safe.
 * mode 0: r(y) = y - 1 + k y^alpha; mode 1: r(z) = exp((log z - logk)/alpha) + z - 1.
 * Returns the root. */
static double solve_unit(int mode, double logk, int n_int, double alpha, double x0, double x_safe) {
    double lo = 0.0, hi = x_safe, x = fmin(x0, x_safe), k = n_int ? exp(logk) : 0.0;
    for (int it = 0; it < 200; it++) {
        double r, rp;
        if (mode == 0) {
            double t = x > 0 ? flow_term(logk, k, n_int, alpha, x) : 0.0;
            r = x - 1.0 + t;
            rp = 1.0 + (x > 0 ? alpha * t / x : 0.0);
        } else {
            double y = x > 0 ? exp((log(x) - logk) / alpha) : 0.0;
            r = y + x - 1.0;
            rp = 1.0 + (x > 0 ? y / (alpha * x) : 0.0);
        }
        if (r > 0)
            hi = x;
        else if (r < 0)
            lo = x;
        else
            return x;
        double xn = x - r / rp;
        if (fabs(xn - x) <= 1e-15 * xn) return xn; /* before the bracket test: xn may be x */
        if (!(xn > lo && xn < hi)) xn = it == 0 && hi == x_safe ? x_safe : 0.5 * (lo + hi);
        if (hi - lo <= 1e-15 * hi) return xn;
        x = xn;
    }
    return x;
}

double av_bond_backward_euler(double b, double c, double eta, double alpha, double guess,
                              double *dsdb) {
    double big_b = fabs(b);
    if (!(c > 0) || isinf(eta)) { /* no time for flow, or no flow at all */
        *dsdb = 1.0;
        return b;
    }
    if (big_b == 0.0) {
        /* R'(0) = 1 + c alpha |s|^(alpha-1)/eta^alpha: 1, 1 + c/eta or infinite */
        *dsdb = alpha > 1.0 ? 1.0 : alpha == 1.0 ? 1.0 / (1.0 + c / eta) : 0.0;
        return 0.0;
    }
    double logk = log(c / big_b) + alpha * log(big_b / eta);
    /* a guess of the root's sign and below B saves iterations: in steady flow the bond
     * stress barely changes over a step */
    double y_guess = guess * b > 0 && fabs(guess) < big_b ? fabs(guess) / big_b : 0.0;
    double y, z;
    int n_int = alpha == floor(alpha) && alpha <= 8 && fabs(logk) < 600 ? (int)alpha : 0;
    if (alpha >= 1.0) {
        /* safe start: min(1, k^(-1/alpha)), where r >= 0 */
        double y_safe = logk > 0 ? exp(-logk / alpha) : 1.0;
        y = solve_unit(0, logk, n_int, alpha, y_guess > 0 ? y_guess : y_safe, y_safe);
        z = flow_term(logk, exp(logk), n_int, alpha, y);
    } else {
        double z_safe = logk < 0 ? exp(logk) : 1.0; /* min(1, k), where r >= 0 */
        double z0 = y_guess > 0 ? fmin(1.0, exp(logk + alpha * log(y_guess))) : z_safe;
        z = solve_unit(1, logk, 0, alpha, z0, z_safe);
        /* y = 1 - z loses digits when flow dominates (z near 1) */
        y = z > 0.5 ? exp((log(z) - logk) / alpha) : 1.0 - z;
    }
    /* ds/db = 1/R'(s) and R'(s) = 1 + alpha k y^(alpha-1) = 1 + alpha z / y */
    *dsdb = y / (y + alpha * z);
    return copysign(big_b * y, b);
}

void av_viscous_step(const av_law *law, const av_point *p, double d12, double d13, double dt_s,
                     double sigma_pa[2], double tangent[2][2], double *sig) {
    const av_quad *q = law->quad;
    const double k = law->ice.young_pa, c = k * dt_s, eta = law->ice.viscosity_pa_s;
    const double alpha = law->ice.exponent, loc = law->beta0 * p->phi;
    double s12 = 0, s13 = 0, t1212 = 0, t1213 = 0, t1313 = 0;
    for (int i = 0; i < q->n; i++) {
        if (p->lambda && !p->lambda[i]) {
            if (sig) sig[i] = 0.0;
            continue;
        }
        const double *n = q->dir[i];
        double dsdb, b = p->sig[i] + k * loc * av_dir_strain(n, d12, d13);
        double s = av_bond_backward_euler(b, c, eta, alpha, p->sig[i], &dsdb);
        if (sig) sig[i] = s;
        double w12 = q->w[i] * n[0] * n[1], w13 = q->w[i] * n[0] * n[2];
        s12 += w12 * s;
        s13 += w13 * s;
        if (tangent) {
            /* d sig~ / d E_1j = dsdb K beta0 phi 2 n_1 n_j */
            t1212 += dsdb * w12 * n[0] * n[1];
            t1213 += dsdb * w12 * n[0] * n[2];
            t1313 += dsdb * w13 * n[0] * n[2];
        }
    }
    if (sigma_pa) {
        sigma_pa[0] = law->beta0 * s12;
        sigma_pa[1] = law->beta0 * s13;
    }
    if (tangent) {
        double f = 2.0 * law->beta0 * k * loc;
        tangent[0][0] = f * t1212;
        tangent[0][1] = tangent[1][0] = f * t1213;
        tangent[1][1] = f * t1313;
    }
}
