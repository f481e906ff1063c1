/*
 * relax.c — dynamic relaxation with kinetic damping (Barnes 1977, 1999), the equilibrium
 * solver of the quasi-static integrator (DESIGN.md section 6; the paper solves its
 * equilibria (53)-(55) by the same pseudo-dynamic route).
 *
 * Scheme (fictitious time step 1, leapfrog):
 *   v^{n+1/2} = v^{n-1/2} + r(x^n) / m,   x^{n+1} = x^n + v^{n+1/2},
 * started from rest with a half step. Kinetic damping: when the kinetic energy at n+1/2
 * is below the one at n-1/2 the energy peaked in between; the positions go back to the
 * peak's estimate x* = x^n - v^{n-1/2} / 2 (the usual backward correction
 * x^{n+1} - 3/2 v^{n+1/2} + r^n / (2m), written without advancing x first), the velocities
 * are reset to zero and the motion restarts from rest.
 *
 * Fictitious masses: m_i = k_i, k_i the stiffness bound the problem gives (the sum of the
 * absolute stiffness of everything attached to unknown i). A bar of stiffness s between
 * two unknowns adds s to both diagonals and s to the off-diagonals, so a Gershgorin
 * bound on the eigenvalues of M^-1 K is 2 for chains (1 + sqrt 3 for bars at any
 * angle in 3-D, where one bar couples three directions). Central differences with step
 * 1 are stable while that eigenvalue is below 4: m = k keeps a margin of at least 1.46
 * whatever the stiffness contrast between unknowns, and is the mass Barnes recommends
 * (m = dt^2 S / 2 with S the Gershgorin row sum 2k). A non-positive k (an unknown
 * with nothing attached) falls back to the largest k of the problem, the conservative
 * (stable, slow) choice.
 *
 * Cost and limits: the iterations grow like sqrt(k_max / k_min) over the modes that matter
 * (about 5e4 for a 12-spring chain with a contrast of 1e6). A residual is known only to
 * about 1e-16 k |x| (k the stiffest attachment, |x| the coordinates' size): a tol * force_scale
 * below that floor is never met and the solve ends at the cap with AV_ENOCONV.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "avanet/law.h"
#include "avanet/relax.h"

/* Residual at x into r; its largest magnitude into *rmax. AV_EUNSTABLE if not finite. */
static int eval_residual(const av_relax_problem *p, const double *x, double *r, double *rmax) {
    int rc = p->residual(p->ctx, x, r);
    if (rc != AV_OK) return rc;
    double big = 0.0;
    for (int i = 0; i < p->n; i++) {
        if (!isfinite(r[i])) return AV_EUNSTABLE;
        double a = fabs(r[i]);
        if (a > big) big = a;
    }
    *rmax = big;
    return AV_OK;
}

/* Fictitious masses at x (see the file header). AV_EUNSTABLE on a non-finite bound. */
static int set_masses(const av_relax_problem *p, const double *x, double *m) {
    p->stiffness(p->ctx, x, m);
    double kmax = 0.0;
    for (int i = 0; i < p->n; i++) {
        if (!isfinite(m[i])) return AV_EUNSTABLE;
        if (m[i] > kmax) kmax = m[i];
    }
    if (!(kmax > 0.0)) return AV_EINPUT; /* nothing stiff at all: no equilibrium to find */
    for (int i = 0; i < p->n; i++)
        if (!(m[i] > 0.0)) m[i] = kmax;
    return AV_OK;
}

static double kinetic(int n, const double *m, const double *v) {
    double e = 0.0;
    for (int i = 0; i < n; i++)
        e += 0.5 * m[i] * v[i] * v[i];
    return e;
}

static int all_finite(int n, const double *x) {
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

int av_relax(const av_relax_problem *p, const av_relax_opts *o, double *x, av_relax_stats *st) {
    int rc = AV_OK;
    double *r = NULL, *v = NULL, *m = NULL, *xs = NULL;
    int have_xs = 0; /* xs holds an iterate with a finite residual */
    av_relax_stats s = {0, 0, 0.0, 0};

    if (!p || !o || !x || p->n < 0 || !p->residual || !p->stiffness) return AV_EINPUT;
    if (!(o->tol > 0.0) || !isfinite(o->tol) || !(o->force_scale > 0.0) ||
        !isfinite(o->force_scale) || o->max_iter <= 0 || o->mass_every < 1)
        return AV_EINPUT;
    if (!all_finite(p->n, x)) return AV_EINPUT;

    const int n = p->n;
    const double limit = o->tol * o->force_scale;
    size_t bytes = (size_t)(n > 0 ? n : 1) * sizeof(double);
    r = malloc(bytes);
    v = calloc((size_t)(n > 0 ? n : 1), sizeof(double));
    m = malloc(bytes);
    xs = malloc(bytes);
    if (!r || !v || !m || !xs) {
        rc = AV_ENOMEM;
        goto cleanup;
    }

    double rmax = 0.0;
    rc = eval_residual(p, x, r, &rmax);
    if (rc != AV_OK) goto cleanup;
    s.max_residual = rmax;
    memcpy(xs, x, bytes);
    have_xs = 1;
    if (rmax <= limit) goto done;
    rc = set_masses(p, x, m);
    if (rc != AV_OK) goto cleanup;

    double ke_prev = 0.0;
    int from_rest = 1;
    for (;;) {
        if (rmax <= limit) break;
        if (s.iterations >= o->max_iter) {
            rc = AV_ENOCONV;
            break;
        }
        s.iterations++;
        if (!from_rest && s.iterations % o->mass_every == 0) {
            rc = set_masses(p, x, m);
            if (rc != AV_OK) goto cleanup;
            ke_prev = kinetic(n, m, v); /* compare energies measured with the same masses */
        }

        const double h = from_rest ? 0.5 : 1.0;
        for (int i = 0; i < n; i++)
            v[i] += h * r[i] / m[i];
        from_rest = 0;
        double ke = kinetic(n, m, v);

        if (ke < ke_prev) {
            /* Peak between n-1/2 and n+1/2: back to x^n - v^{n-1/2} / 2, restart at rest. */
            for (int i = 0; i < n; i++)
                x[i] -= 0.5 * (v[i] - r[i] / m[i]);
            memset(v, 0, bytes);
            ke_prev = 0.0;
            from_rest = 1;
            s.energy_peaks++;
        } else {
            for (int i = 0; i < n; i++)
                x[i] += v[i];
            ke_prev = ke;
        }
        if (p->constrain && p->constrain(p->ctx, x, v)) ke_prev = kinetic(n, m, v);

        if (!all_finite(n, x)) {
            rc = AV_EUNSTABLE;
            goto cleanup;
        }
        rc = eval_residual(p, x, r, &rmax);
        if (rc != AV_OK) goto cleanup;
        if (from_rest) {
            rc = set_masses(p, x, m);
            if (rc != AV_OK) goto cleanup;
        }
        memcpy(xs, x, bytes);
        s.max_residual = rmax;
    }

done:
    s.converged = s.max_residual <= limit;
cleanup:
    /* Whatever ended the solve, x is the last iterate whose residual was finite. */
    if (have_xs && rc != AV_OK && rc != AV_ENOCONV) memcpy(x, xs, bytes);
    if (st) *st = s;
    free(r);
    free(v);
    free(m);
    free(xs);
    return rc;
}
