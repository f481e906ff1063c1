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
 * started where it is >= 0 converges monotonically; a bracket and bisection guard
 * against round-off all the same.
 */
#include <math.h>

#include "law_internal.h"

/* Newton with bracketing on a convex increasing r on [0, 1] from x0 with r(x0) >= 0.
 * mode 0: r(y) = y - 1 + exp(logk + alpha log y); mode 1: r(z) = exp((log z - logk)/alpha)
 * + z - 1. Returns the root. */
static double solve_unit(int mode, double logk, double alpha, double x0) {
    double lo = 0.0, hi = 1.0, x = x0;
    for (int it = 0; it < 200; it++) {
        double r, rp;
        if (mode == 0) {
            double t = x > 0 ? exp(logk + alpha * log(x)) : 0.0;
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
        if (!(xn > lo && xn < hi)) xn = 0.5 * (lo + hi);
        if (fabs(xn - x) <= 1e-15 * xn || hi - lo <= 1e-15 * hi) return xn;
        x = xn;
    }
    return x;
}

double av_bond_backward_euler(double b, double c, double eta, double alpha, double *dsdb) {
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
    double y, z;
    if (alpha >= 1.0) {
        /* start at min(1, k^(-1/alpha)), where r >= 0 */
        y = solve_unit(0, logk, alpha, logk > 0 ? exp(-logk / alpha) : 1.0);
        z = exp(logk + alpha * log(y));
    } else {
        z = solve_unit(1, logk, alpha, logk < 0 ? exp(logk) : 1.0);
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
        double s = av_bond_backward_euler(b, c, eta, alpha, &dsdb);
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
