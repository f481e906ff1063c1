/*
 * newton.c — Newton iterations on the equilibrium of one creep step (DESIGN.md section 6,
 * "known remedies"): the tangent of the whole scene — snow faces, ground (stick), net
 * wires (axial plus geometric stiffness of taut wires), contacts through the shared
 * unknowns — is symmetric and, regularised, positive definite. With the unknowns ordered
 * across the slope it is banded (a wire or a face couples only neighbours in x2), so GSL's
 * banded Cholesky factors it at a cost linear in the number of unknowns.
 *
 * A cable net has no stiffness across a slack wire, so the tangent is regularised in the
 * Levenberg-Marquardt way with the stiffness bound of dynamic relaxation: K + lambda D,
 * lambda raised when a step does not lower the out-of-balance force and lowered when it
 * does. A step that cannot be made to converge ends with AV_ENOCONV, and the caller falls
 * back to dynamic relaxation (relax.h) from the best state found.
 */
#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

#define AV_NEWTON_MAX_ITER 200
#define AV_NEWTON_LAMBDA0 1e-8
#define AV_NEWTON_LAMBDA_MAX 1e3
#define AV_NEWTON_BACKTRACK 12

typedef struct band {
    int p;
    int *pos; /* band position of each unknown */
    gsl_matrix *ab;
} band;

typedef struct keyed {
    double x2; /* place across the slope */
    int dof;
} keyed;

static int by_place(const void *a, const void *b) {
    const keyed *ka = a, *kb = b;
    return ka->x2 < kb->x2 ? -1 : ka->x2 > kb->x2 ? 1 : ka->dof - kb->dof;
}

/* Calls f(ctx, i, j, value) for every coupling of the tangent (both triangles' upper half
 * given once, i != j meaning the pair (i, j) and (j, i)). */
typedef void (*entry_fn)(void *ctx, int i, int j, double v);

static void add_pair(entry_fn f, void *ctx, int da, int db, double k) {
    if (da == db) return; /* two cells moving with one node: no relative motion */
    if (da >= 0) f(ctx, da, da, k);
    if (db >= 0) f(ctx, db, db, k);
    if (da >= 0 && db >= 0 && da != db) f(ctx, da, db, -k);
}

static void visit_tangent(av_model *m, entry_fn f, void *ctx) {
    for (int i = 0; i < m->n_faces; i++) {
        av_face *fc = &m->faces[i];
        double sigma[2], t[2][2];
        int da = m->cell_dof[fc->a], db = fc->b >= 0 ? m->cell_dof[fc->b] : -1;
        if (fc->kind == AV_FACE_GROUND && (fc->slipping || m->blocked[fc->a])) continue;
        av_point_trial(&m->laws[fc->law], &fc->pt, fc->d12, fc->d13, m->dt, sigma, t);
        int nn = fc->kind == AV_FACE_UP || fc->kind == AV_FACE_GROUND;
        double k = fc->area_m2 * fabs(t[nn][nn]) / (2.0 * fc->dist_m);
        add_pair(f, ctx, da, db, k);
    }
    if (!m->has_net) return;
    const av_net *net = &m->net;
    for (int w = 0; w < net->n_wires; w++) {
        int a = net->wire[w][0], b = net->wire[w][1];
        double d[3], l2 = 0.0;
        for (int c = 0; c < 3; c++) {
            d[c] = m->xt[b][c] - m->xt[a][c];
            l2 += d[c] * d[c];
        }
        double l = sqrt(l2);
        if (!(l > net->l0_m[w])) continue; /* slack: no stiffness */
        double ka = net->es_n[w] / net->l0_m[w], kg = m->tension[w] / l;
        for (int r = 0; r < 3; r++)
            for (int c = r; c < 3; c++) {
                double v = (ka - kg) * d[r] * d[c] / l2 + (r == c ? kg : 0.0);
                int ia = m->node_dof[a][r], ib = m->node_dof[b][r];
                int ja = m->node_dof[a][c], jb = m->node_dof[b][c];
                /* block [[B, -B], [-B, B]] of the pair, each symmetric entry once */
                if (ia >= 0 && ja >= 0) f(ctx, ia, ja, v);
                if (ib >= 0 && jb >= 0) f(ctx, ib, jb, v);
                if (ia >= 0 && jb >= 0) f(ctx, ia, jb, -v);
                if (r != c && ib >= 0 && ja >= 0) f(ctx, ib, ja, -v);
            }
    }
}

static void widen(void *ctx, int i, int j, double v) {
    (void)v;
    band *b = ctx;
    int d = abs(b->pos[i] - b->pos[j]);
    if (d > b->p) b->p = d;
}

static void accumulate(void *ctx, int i, int j, double v) {
    band *b = ctx;
    int pi = b->pos[i], pj = b->pos[j];
    int lo = pi < pj ? pi : pj, hi = pi < pj ? pj : pi;
    double *e = gsl_matrix_ptr(b->ab, (size_t)lo, (size_t)(hi - lo));
    *e += v;
}

/* Band positions: unknowns sorted by their place across the slope. */
static int order(av_model *m, band *b) {
    int n = m->n_dof;
    keyed *k = malloc(sizeof(keyed) * (size_t)(n + 1));
    if (!k) return AV_ENOMEM;
    for (int i = 0; i < n; i++)
        k[i] = (keyed){0.0, i};
    for (int c = 0; c < m->n_cells; c++)
        if (m->cell_dof[c] >= 0) k[m->cell_dof[c]].x2 = av_cell_x2(m, c);
    if (m->has_net) {
        for (int j = 0; j < m->net.n_nodes; j++)
            for (int d = 0; d < 3; d++)
                if (m->node_dof[j][d] >= 0) k[m->node_dof[j][d]].x2 = m->x[j][1];
    }
    qsort(k, (size_t)n, sizeof(keyed), by_place);
    for (int i = 0; i < n; i++)
        b->pos[k[i].dof] = i;
    free(k);
    return AV_OK;
}

static double norm2(const double *r, int n) {
    double s = 0.0;
    for (int i = 0; i < n; i++)
        s += r[i] * r[i];
    return sqrt(s);
}

static double norm_max(const double *r, int n) {
    double s = 0.0;
    for (int i = 0; i < n; i++)
        s = fmax(s, fabs(r[i]));
    return s;
}

/* Solve (K + lambda D) dx = r at the current trial; dx into step. */
static int newton_step(av_model *m, av_work *w, band *b, double lambda, double *step) {
    b->p = 0;
    visit_tangent(m, widen, b);
    size_t n = (size_t)m->n_dof;
    if (b->ab && (b->ab->size1 != n || b->ab->size2 != (size_t)b->p + 1)) {
        gsl_matrix_free(b->ab);
        b->ab = NULL;
    }
    if (!b->ab) b->ab = gsl_matrix_alloc(n, (size_t)b->p + 1);
    if (!b->ab) return AV_ENOMEM;
    gsl_matrix_set_zero(b->ab);
    visit_tangent(m, accumulate, b);
    av_dof_stiffness(m, w->x, w->k);
    for (int i = 0; i < m->n_dof; i++)
        *gsl_matrix_ptr(b->ab, (size_t)b->pos[i], 0) += lambda * w->k[i];
    if (gsl_linalg_cholesky_band_decomp(b->ab) != GSL_SUCCESS) return AV_ENOCONV;
    gsl_vector *rhs = gsl_vector_alloc(n);
    if (!rhs) return AV_ENOMEM;
    for (int i = 0; i < m->n_dof; i++)
        gsl_vector_set(rhs, (size_t)b->pos[i], w->r[i]);
    int rc = gsl_linalg_cholesky_band_svx(b->ab, rhs) == GSL_SUCCESS ? AV_OK : AV_ENOCONV;
    for (int i = 0; i < m->n_dof && rc == AV_OK; i++) {
        step[i] = gsl_vector_get(rhs, (size_t)b->pos[i]);
        if (!isfinite(step[i])) rc = AV_ENOCONV;
    }
    gsl_vector_free(rhs);
    return rc;
}

/* Potential of a face's shear over the step, 2 d A * integral of sigma from 0 to eps:
 * exact for linear bonds (the trial stress is affine in the strain), and the trapezoid
 * of the tangent otherwise, which is all a merit function needs. */
static double face_potential(const av_model *m, const av_face *fc, double eps, double *sigma0,
                             double *tangent) {
    double sigma[2], t[2][2];
    int nn = fc->kind == AV_FACE_UP || fc->kind == AV_FACE_GROUND;
    double d12 = nn ? fc->d12 : eps, d13 = nn ? eps : fc->d13;
    av_point_trial(&m->laws[fc->law], &fc->pt, d12, d13, m->dt, sigma, t);
    double k = t[nn][nn], s0 = sigma[nn] - k * eps;
    *sigma0 = s0;
    *tangent = k;
    return 2.0 * fc->dist_m * fc->area_m2 * (s0 * eps + 0.5 * k * eps * eps);
}

/* Potential energy of the trial (the last residual's state): gravity, shear faces, the
 * ground with Coulomb friction (the convex envelope of stick and slip), and the wires.
 * Its gradient is minus the residual, so Newton steps along K^-1 r descend it. */
static double potential(av_model *m) {
    double e = 0.0;
    for (int c = 0; c < m->n_cells; c++)
        e -= m->cell_weight1[c] * m->du[c];
    for (int i = 0; i < m->n_faces; i++) {
        const av_face *fc = &m->faces[i];
        double s0, k;
        if (fc->kind == AV_FACE_UP) {
            e += face_potential(m, fc, fc->d13, &s0, &k);
        } else if (fc->kind == AV_FACE_SIDE || fc->kind == AV_FACE_WALL) {
            e += face_potential(m, fc, fc->d12, &s0, &k);
        } else if (!m->blocked[fc->a]) {
            double es = m->du[fc->a] / (2.0 * fc->dist_m);
            double stick = face_potential(m, fc, es, &s0, &k);
            double cap = m->mu_ground * m->column_normal[fc->a / m->n3];
            double ss = s0 + k * es;
            if (fc->area_m2 * fabs(ss) <= cap || k <= 0.0) {
                e += stick;
            } else {
                double target = (ss > 0 ? cap : -cap) / fc->area_m2, estar = (target - s0) / k;
                double glide = m->du[fc->a] - 2.0 * fc->dist_m * estar;
                e += 2.0 * fc->dist_m * fc->area_m2 * (s0 * estar + 0.5 * k * estar * estar) +
                     cap * fabs(glide);
            }
        }
    }
    if (!m->has_net) return e;
    const av_net *net = &m->net;
    for (int j = 0; j < net->n_nodes; j++)
        e -= net->mass_kg[j] * (m->g1 * m->dx[j][0] + m->g3 * m->dx[j][2]);
    for (int w = 0; w < net->n_wires; w++) {
        int a = net->wire[w][0], b = net->wire[w][1];
        double l2 = 0.0;
        for (int c = 0; c < 3; c++)
            l2 += (m->xt[b][c] - m->xt[a][c]) * (m->xt[b][c] - m->xt[a][c]);
        double stretch = sqrt(l2) - net->l0_m[w];
        if (stretch > 0.0) e += 0.5 * net->es_n[w] / net->l0_m[w] * stretch * stretch;
    }
    return e;
}

static double dot(const double *a, const double *b, int n) {
    double s = 0.0;
    for (int i = 0; i < n; i++)
        s += a[i] * b[i];
    return s;
}

int av_newton_solve(av_model *m, av_work *w, double tol, long *iterations, double *max_residual) {
    int n = m->n_dof, rc = AV_OK;
    band b = {0};
    b.pos = malloc(sizeof(int) * (size_t)(n + 1));
    double *step = malloc(sizeof(double) * (size_t)(n + 1));
    double *x0 = malloc(sizeof(double) * (size_t)(n + 1));
    if (!b.pos || !step || !x0) {
        rc = AV_ENOMEM;
        goto cleanup;
    }
    rc = order(m, &b);
    if (rc != AV_OK) goto cleanup;
    rc = av_dof_residual(m, w->x, w->r, w->cell_f);
    if (rc != AV_OK) goto cleanup;
    double lambda = AV_NEWTON_LAMBDA0, target = tol * m->force_scale;
    double rnorm = norm2(w->r, n), p_now = potential(m);
    rc = AV_ENOCONV;
    for (long it = 0; it < AV_NEWTON_MAX_ITER; it++) {
        *max_residual = norm_max(w->r, n);
        if (*max_residual <= target) {
            rc = AV_OK;
            break;
        }
        ++*iterations;
        int src = newton_step(m, w, &b, lambda, step);
        if (src == AV_ENOMEM) {
            rc = src;
            break;
        }
        memcpy(x0, w->x, sizeof(double) * (size_t)n);
        /* backtrack along the Newton direction until the potential falls enough (Armijo):
         * a slack or nearly straight rope makes the full step overshoot, its stiffness
         * growing with its sag. Near the solution the potential's round-off hides the
         * decrease, and a smaller residual is progress enough. */
        double slope = src == AV_OK ? dot(step, w->r, n) : 0.0, rnew = INFINITY;
        int accepted = 0;
        for (int k = 0, tries = src == AV_OK && slope > 0.0 ? AV_NEWTON_BACKTRACK : 0; k < tries;
             k++) {
            double alpha = ldexp(1.0, -k);
            for (int i = 0; i < n; i++)
                w->x[i] = x0[i] + alpha * step[i];
            if (av_dof_residual(m, w->x, w->r, w->cell_f) != AV_OK) continue;
            rnew = norm2(w->r, n);
            double pnew = potential(m);
            if (pnew <= p_now - 1e-4 * alpha * slope || (k == 0 && rnew < 0.5 * rnorm)) {
                accepted = 1;
                p_now = pnew;
                break;
            }
        }
        if (accepted) {
            rnorm = rnew;
            lambda = fmax(lambda * 0.1, AV_NEWTON_LAMBDA0);
            continue;
        }
        /* no progress: back to the last state, more regularisation */
        memcpy(w->x, x0, sizeof(double) * (size_t)n);
        av_dof_residual(m, w->x, w->r, w->cell_f);
        p_now = potential(m);
        lambda *= 100.0;
        if (lambda > AV_NEWTON_LAMBDA_MAX) break;
    }
cleanup:
    if (b.ab) gsl_matrix_free(b.ab);
    free(b.pos);
    free(step);
    free(x0);
    return rc;
}
