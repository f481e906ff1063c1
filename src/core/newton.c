/*
 * newton.c — Newton iterations on the equilibrium of one creep step (DESIGN.md section 6,
 * "known remedies"): the tangent of the whole scene — snow faces, ground (stick), net
 * wires (axial plus geometric stiffness of taut wires), contacts through the shared
 * unknowns — is symmetric and, regularised, positive definite.
 *
 * It is assembled as one sparse symmetric matrix over all the unknowns, periodic couplings
 * and the wires of a slack net included, and factored by sparse Cholesky (sparse.c,
 * CHOLMOD): the factor's fill follows the structure, so a row of barriers costs in
 * proportion to its length.
 *
 * A cable net has no stiffness across a slack wire, so the tangent is regularised in the
 * Levenberg-Marquardt way with the stiffness bound of dynamic relaxation: K + lambda D,
 * lambda raised when a step does not lower the out-of-balance force and lowered when it
 * does. A step that cannot be made to converge ends with AV_ENOCONV, and the caller falls
 * back to dynamic relaxation (relax.h) from the best state found. Where nothing holds the
 * snow its potential falls without end and every step is accepted while the residual
 * stays: such a step beyond the caller's bound (the one relaxation applies) ends the solve
 * with AV_EUNSTABLE, not at the iteration cap.
 *
 * Where the tangent's full step is not acceptable, and a slack wire goes taut early in it,
 * the wires it would stretch past their rest length are predicted taut (predict_taut below:
 * the tension-only wire (54) linearised on its taut branch) and the step solved again. The
 * residual, the potential and the acceptance of a step are those of the equations as they
 * are: only the direction changes, not the equilibrium.
 *
 * The paper stencil's residual has no symmetric Jacobian; for it each iteration first tries
 * a step on that Jacobian, by GMRES preconditioned with the factor above (below).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

/* A net whose wires go taut one after another needs hundreds of Newton steps (each wire
 * that changes between slack and taut changes the tangent): a 5 cm steel net covering the
 * whole pack took 522 in one creep step, and 200 sent it to relaxation, which ran out. */
#define AV_NEWTON_MAX_ITER 1000
#define AV_NEWTON_LAMBDA0 1e-8
#define AV_NEWTON_LAMBDA_MAX 1e3
#define AV_NEWTON_BACKTRACK 12
/* A step beyond the bound that leaves the out-of-balance force as it was (to this share)
 * is snow sliding on under its unbalanced weight. Beyond the bound alone is not: a cell
 * whose bonds have all broken, resting on its base by friction, has no stiffness along
 * the slope, and a step may carry it far before the residual falls to an equilibrium. */
#define AV_NEWTON_RUNAWAY 0.999

/* Calls f(ctx, i, j, value) for every coupling of the tangent (both triangles' upper half
 * given once, i != j meaning the pair (i, j) and (j, i)). */
typedef void (*entry_fn)(void *ctx, int i, int j, double v);

/* A face of stiffness k between cells a and b (b < 0: the ground under a): the energy
 * k (du_a - du_b)^2 / 2 with each du the weighted sum of the unknowns its cell moves with,
 * so the entries k c_p c_q over the merged coefficients c (a's weights, minus b's). */
static void add_pair(entry_fn f, void *ctx, const av_model *m, int a, int b, double k) {
    int dof[2 * AV_TIE_MAX];
    double c[2 * AV_TIE_MAX];
    int n = av_cell_dofs(m, a, dof, c);
    if (b >= 0) {
        int db[AV_TIE_MAX];
        double wb[AV_TIE_MAX];
        int nb = av_cell_dofs(m, b, db, wb);
        for (int i = 0; i < nb; i++) {
            int p = 0;
            while (p < n && dof[p] != db[i])
                p++;
            if (p == n) {
                dof[n] = db[i];
                c[n++] = 0.0;
            }
            c[p] -= wb[i];
        }
    }
    for (int p = 0; p < n; p++) {
        if (fabs(c[p]) < 1e-15) continue; /* two cells moving with one node: no relative motion */
        f(ctx, dof[p], dof[p], k * c[p] * c[p]);
        for (int q = p + 1; q < n; q++)
            if (fabs(c[q]) >= 1e-15) f(ctx, dof[p], dof[q], k * c[p] * c[q]);
    }
}

/* The faces' stiffness of the last assembly within one solve: a linear bond's tangent
 * depends on its state at the step's start and the step (fixed within the solve), not on
 * the trial's strain, so it is computed once (the tangent took as long to assemble as to
 * factor on the example). */
typedef struct face_cache {
    double *k; /* per face */
    int valid;
} face_cache;

/* The tangent's entries to f; pattern: every coupling the solve can meet, those of slack
 * wires and slipping bases too (their values are of no use then), since a wire goes taut and
 * a base sticks again from one trial to the next while the pattern stays. taut (NULL: none)
 * marks slack wires the step is to treat as taut (predict_taut below): their axial
 * stiffness, no geometric one (they carry no tension). */
static void visit_tangent(av_model *m, entry_fn f, void *ctx, int pattern,
                          const unsigned char *taut_too, face_cache *fk) {
    for (int i = 0; i < m->n_faces; i++) {
        av_face *fc = &m->faces[i];
        double sigma[2], t[2][2];
        if (fc->kind == AV_FACE_GROUND && m->blocked[fc->a]) continue;
        /* a pattern needs no value, a slipping base has none; both still give their
         * entries, so that the values come in the pattern's order (sparse.c) */
        double k = 0.0;
        if (!pattern) {
            if (fk && fk->valid && m->laws[fc->law].ice.exponent == 1.0) {
                k = fk->k[i];
            } else {
                av_point_trial(&m->laws[fc->law], &fc->pt, fc->d12, fc->d13, m->dt, sigma, t);
                int nn = fc->kind == AV_FACE_UP || fc->kind == AV_FACE_GROUND;
                k = fc->area_m2 * fabs(t[nn][nn]) / (2.0 * fc->dist_m);
                if (fk) fk->k[i] = k;
            }
            if (fc->kind == AV_FACE_GROUND && fc->slipping) k = 0.0;
        }
        add_pair(f, ctx, m, fc->a, fc->b, k);
    }
    if (fk && !pattern) fk->valid = 1;
    if (!m->has_net) return;
    const av_net *net = &m->net;
    for (int w = 0; w < net->n_wires; w++) {
        int a = net->wire[w][0], b = net->wire[w][1];
        double d[3];
        av_net_wire_vector(net, w, (const double(*)[3])m->xt, d);
        double l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        double l = sqrt(l2);
        int taut = l > net->l0_m[w] || (taut_too && taut_too[w] == 1);
        double ka = taut ? net->es_n[w] / net->l0_m[w] : 0.0, kg = taut ? m->tension[w] / l : 0.0;
        for (int r = 0; r < 3; r++)
            for (int c = r; c < 3; c++) {
                /* a slack wire has no stiffness (it may fold to zero length: no direction),
                 * its zeros keep the pattern's order */
                double v = taut ? (ka - kg) * d[r] * d[c] / l2 + (r == c ? kg : 0.0) : 0.0;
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

/* The tangent's pattern or its values, through visit_tangent. */
typedef struct assembly {
    av_sparse *s;
    int err;
} assembly;

static void pattern_entry(void *ctx, int i, int j, double v) {
    (void)v;
    assembly *as = ctx;
    if (av_sparse_pattern_add(as->s, i, j) != AV_OK) as->err = AV_ENOMEM;
}

static void value_entry(void *ctx, int i, int j, double v) {
    assembly *as = ctx;
    if (av_sparse_add(as->s, i, j, v) != AV_OK) as->err = AV_ENOCONV;
}

/* FNV-1a of n bytes into h. */
static unsigned long long fnv(unsigned long long h, const void *p, size_t n) {
    const unsigned char *b = p;
    for (size_t i = 0; i < n; i++)
        h = (h ^ b[i]) * 1099511628211ULL;
    return h;
}

/* What the pattern depends on: the unknowns each cell moves with and their weights (a
 * face's couplings), and the nodes' unknowns (the wires'). The faces and wires are those
 * of the scene. */
static unsigned long long pattern_key(const av_model *m) {
    unsigned long long h = fnv(14695981039346656037ULL, &m->n_dof, sizeof m->n_dof);
    for (int c = 0; c < m->n_cells; c++) {
        int dof[AV_TIE_MAX];
        double wt[AV_TIE_MAX];
        int n = av_cell_dofs(m, c, dof, wt);
        h = fnv(h, &n, sizeof n);
        h = fnv(h, dof, sizeof(int) * (size_t)n);
        h = fnv(h, wt, sizeof(double) * (size_t)n);
    }
    if (m->has_net) h = fnv(h, m->node_dof, sizeof *m->node_dof * (size_t)m->net.n_nodes);
    return h;
}

/* The pattern of every coupling the solve can meet (the unknowns and their couplings
 * change only with the contacts, between solves), analysed if it is new; built only when
 * its key differs from the one held (building it cost as much as a factorisation). */
static int tangent_pattern(av_model *m, av_work *w) {
    if (!w->sparse && !(w->sparse = av_sparse_new())) return AV_ENOMEM;
    unsigned long long key = pattern_key(m);
    if (av_sparse_keyed(w->sparse, m->n_dof, key)) return AV_OK;
    assembly as = {w->sparse, AV_OK};
    av_sparse_pattern_begin(as.s, m->n_dof);
    visit_tangent(m, pattern_entry, &as, 1, NULL, NULL);
    int rc = as.err != AV_OK ? as.err : av_sparse_pattern_end(as.s);
    if (rc == AV_OK) av_sparse_set_key(as.s, key);
    return rc;
}

/* Assemble and factor K + lambda D at the current trial (taut_too, fk: see visit_tangent);
 * same_d: D is that of the last call (the same trial), in w->k. */
static int tangent_factor(av_model *m, av_work *w, double lambda, const unsigned char *taut_too,
                          face_cache *fk, int same_d) {
    assembly as = {w->sparse, AV_OK};
    av_sparse_zero(as.s);
    visit_tangent(m, value_entry, &as, 0, taut_too, fk);
    if (!same_d) av_dof_stiffness(m, w->x, w->k);
    for (int i = 0; i < m->n_dof; i++)
        value_entry(&as, i, i, lambda * w->k[i]);
    return as.err != AV_OK ? as.err : av_sparse_factor(as.s);
}

/* Solve (K + lambda D) dx = r with the factor held; dx into step. */
static int tangent_apply(const av_model *m, av_work *w, const double *r, double *step) {
    int rc = av_sparse_solve(w->sparse, r, step);
    for (int i = 0; rc == AV_OK && i < m->n_dof; i++)
        if (!isfinite(step[i])) rc = AV_ENOCONV;
    return rc;
}

/* A wire slack at the trial has no stiffness in the tangent, and a step that stretches it
 * past its rest length meets the steel's whole axial stiffness: the line search then cuts
 * the step to a few per cent, and the net's wires go taut a handful per iteration (the
 * example's first creep step took 330 iterations, the potential along the step rising
 * steeply past the first wires to go taut). So the step is predicted: the wires slack at
 * the trial that the step would stretch past their rest length are taken as taut in the
 * linear model, which is then exact for them to first order — axial stiffness E S / l0
 * along their present direction n, and the force E S / l0 (l - l0) n (compressive, l < l0)
 * that a taut wire of their length would exert, added to the residual r of the step's
 * right-hand side only: the model lets them lengthen freely up to l0 and resist beyond.
 * The step is solved again with them, and so on while more wires join (the set only
 * grows, so it cannot cycle), at most AV_NEWTON_PREDICT times. The residual, the
 * potential and the line search are those of the true, tension-only wires: only the
 * direction changes, and the equilibrium is the same. */
#define AV_NEWTON_PREDICT 8

/* Wire w's vector d at the trial and the change e that step makes to it. */
static void wire_change(const av_model *m, int w, const double *step, double d[3], double e[3]) {
    int a = m->net.wire[w][0], b = m->net.wire[w][1];
    av_net_wire_vector(&m->net, w, (const double(*)[3])m->xt, d);
    for (int c = 0; c < 3; c++) {
        int ia = m->node_dof[a][c], ib = m->node_dof[b][c];
        e[c] = (ib >= 0 ? step[ib] : 0.0) - (ia >= 0 ? step[ia] : 0.0);
    }
}

/* Marks in taut_too the wires slack at the trial that step stretches past l0, and adds
 * the force of every marked wire to rhs (which holds r); returns how many it marked. */
static int predict_taut(const av_model *m, const double *step, unsigned char *taut_too, double *rhs,
                        int drop) {
    const av_net *net = &m->net;
    int added = 0;
    for (int w = 0; w < net->n_wires; w++) {
        int a = net->wire[w][0], b = net->wire[w][1];
        double d[3], e[3], d1[3];
        wire_change(m, w, step, d, e);
        for (int c = 0; c < 3; c++)
            d1[c] = d[c] + e[c];
        double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), l0 = net->l0_m[w];
        if (l > l0 || !(l > 0.0)) continue; /* taut already, or folded: no direction */
        double ext = l - l0;
        for (int c = 0; c < 3; c++)
            ext += (d1[c] - d[c]) * d[c] / l;
        if (drop && taut_too[w] == 1 && ext < 0.0) {
            taut_too[w] = 2;
            added++;
        } else if (!taut_too[w] && sqrt(d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2]) > l0) {
            taut_too[w] = 1;
            added++;
        }
        if (taut_too[w] != 1) continue;
        double t = net->es_n[w] / l0 * (l - l0);
        for (int c = 0; c < 3; c++) {
            int ia = m->node_dof[a][c], ib = m->node_dof[b][c];
            if (ia >= 0) rhs[ia] += t * d[c] / l;
            if (ib >= 0) rhs[ib] -= t * d[c] / l;
        }
    }
    return added;
}

/* The predicted wires' own factor. A wire slack at the trial (no tension, so no geometric
 * stiffness) that the step takes as taut adds E S / l0 n n^T to its ends' block, n = d / l:
 * the rank-one term c c^T of c = sqrt(E S / l0) (-n at end 0, n at end 1). So the factor
 * held — the trial's tangent with the wires in_factor marks — is updated by the wires newly
 * predicted and downdated by those dropped (CHOLMOD's update/downdate of a sparse factor)
 * instead of assembling and factoring the tangent again, which on the example took two
 * thirds of the run. Where CHOLMOD cannot, the tangent is factored again. */
typedef struct predicted {
    unsigned char *in_factor; /* per wire: its term is in the factor held */
    int *p, *i;               /* the terms' columns, at most 6 rows each */
    double *x;
} predicted;

/* Wire w's column c into i, x; returns its number of entries. */
static int wire_column(const av_model *m, int w, int *i, double *x) {
    const av_net *net = &m->net;
    int a = net->wire[w][0], b = net->wire[w][1], k = 0;
    double d[3];
    av_net_wire_vector(net, w, (const double(*)[3])m->xt, d);
    double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    double scale = sqrt(net->es_n[w] / net->l0_m[w]) / l;
    for (int c = 0; c < 3; c++) {
        int ia = m->node_dof[a][c], ib = m->node_dof[b][c];
        if (ia >= 0) {
            i[k] = ia;
            x[k++] = -scale * d[c];
        }
        if (ib >= 0) {
            i[k] = ib;
            x[k++] = scale * d[c];
        }
    }
    return k;
}

/* Adds (update) the terms of the wires taut_too marks 1 that the factor lacks, or removes
 * (!update) those it holds that taut_too no longer marks. */
static int predicted_updown(av_model *m, av_work *w, predicted *pr, const unsigned char *taut_too,
                            int update) {
    int k = 0;
    pr->p[0] = 0;
    for (int q = 0; q < m->net.n_wires; q++) {
        int want = taut_too[q] == 1; /* its term belongs in the factor */
        if (want == pr->in_factor[q] || want != update) continue;
        pr->p[k + 1] = pr->p[k] + wire_column(m, q, pr->i + pr->p[k], pr->x + pr->p[k]);
        k++;
        pr->in_factor[q] = (unsigned char)update;
    }
    return av_sparse_updown(w->sparse, update, k, pr->p, pr->i, pr->x);
}

static int predicted_factor(av_model *m, av_work *w, double lambda, const unsigned char *taut_too,
                            predicted *pr, face_cache *fk) {
    int rc = predicted_updown(m, w, pr, taut_too, 1);
    if (rc == AV_OK) rc = predicted_updown(m, w, pr, taut_too, 0);
    if (rc != AV_ENOCONV) return rc;
    for (int q = 0; q < m->net.n_wires; q++)
        pr->in_factor[q] = taut_too[q] == 1;
    return tangent_factor(m, w, lambda, taut_too, fk, 1); /* x0's D */
}

/* The least fraction of step at which a wire slack at the trial reaches its rest length
 * (1 if none does): |d + t e| = l0 for the wire's vector d and the change e the step makes
 * to it. The prediction pays where the line search would cut the step short, where a wire
 * goes taut within its first AV_NEWTON_PREDICT_BEFORE; a step whose first such wire comes
 * later is left to the line search (on the hard case stiff_net_5cm_mesh, 246 iterations
 * instead of 344; the example alike). */
#define AV_NEWTON_PREDICT_BEFORE 0.25

static double first_taut(const av_model *m, const double *step) {
    const av_net *net = &m->net;
    double first = 1.0;
    for (int w = 0; w < net->n_wires; w++) {
        double d[3], e[3];
        wire_change(m, w, step, d, e);
        double l0 = net->l0_m[w], cc = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - l0 * l0;
        if (cc > 0.0) continue; /* taut */
        double aa = e[0] * e[0] + e[1] * e[1] + e[2] * e[2],
               bb = 2.0 * (d[0] * e[0] + d[1] * e[1] + d[2] * e[2]);
        if (!(aa > 0.0) || aa + bb + cc <= 0.0) continue; /* not taut at the full step */
        double t = (-bb + sqrt(bb * bb - 4.0 * aa * cc)) / (2.0 * aa);
        if (t < first) first = t;
    }
    return first;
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

/* The paper stencil's residual is not the gradient of a potential: a face's strain comes
 * from six cells and its force goes to two. The symmetric tangent is then not its Jacobian,
 * and steps on the tangent alone converge linearly at best: five random designs in 200
 * ended failed, their relaxation out of iterations (one does now; the hard case
 * net_paper_stencil took 3 693 iterations, 451 now). For that stencil each iteration first
 * tries the step on the residual's own Jacobian, applied as a difference of residuals (so
 * that it sees a base that starts to slip or a wire that goes taut), and solved by GMRES
 * preconditioned on the right by the tangent's factor (one cycle of at most AV_GMRES_DIM
 * vectors, modified Gram-Schmidt, Givens rotations; GSL's own GMRES takes an assembled
 * matrix and no preconditioner). A step far longer than the tangent's is a mode with next
 * to no stiffness (a slack net, the checkerboard) and is not taken; a step not taken, or
 * not accepted, leaves the iteration to the tangent's step as for the compact stencil. */
#define AV_GMRES_DIM 40
#define AV_GMRES_RTOL 1e-8
#define AV_GMRES_LONGEST 10.0

typedef struct krylov {
    double *v;               /* (AV_GMRES_DIM + 1) basis vectors of n */
    double *z, *s, *xp, *rp; /* scratch of n */
    double *step;            /* the GMRES step */
} krylov;

static void krylov_free(krylov *k) {
    free(k->v);
    free(k->z);
    free(k->s);
    free(k->xp);
    free(k->rp);
    free(k->step);
}

static int krylov_init(krylov *k, int n) {
    size_t n1 = (size_t)n + 1;
    k->v = malloc(sizeof(double) * n1 * (AV_GMRES_DIM + 1));
    k->z = malloc(sizeof(double) * n1);
    k->s = malloc(sizeof(double) * n1);
    k->xp = malloc(sizeof(double) * n1);
    k->rp = malloc(sizeof(double) * n1);
    k->step = malloc(sizeof(double) * n1);
    return k->v && k->z && k->s && k->xp && k->rp && k->step ? AV_OK : AV_ENOMEM;
}

static double dot(const double *a, const double *b, int n) {
    double s = 0.0;
    for (int i = 0; i < n; i++)
        s += a[i] * b[i];
    return s;
}

/* out = J z: the out-of-balance force at x less that at x + h z, per unit h (w->r at
 * w->x). */
static int jacobian_times(av_model *m, av_work *w, krylov *k, const double *z, double *out) {
    int n = m->n_dof;
    double zmax = norm_max(z, n);
    if (zmax == 0.0) {
        memset(out, 0, sizeof(double) * (size_t)n);
        return AV_OK;
    }
    double h = 1e-7 * (1e-3 + norm_max(w->x, n)) / zmax;
    for (int i = 0; i < n; i++)
        k->xp[i] = w->x[i] + h * z[i];
    int rc = av_dof_residual(m, k->xp, k->rp, w->cell_f);
    if (rc != AV_OK) return rc;
    for (int i = 0; i < n; i++)
        out[i] = (w->r[i] - k->rp[i]) / h;
    return AV_OK;
}

/* J step = r (w->r at w->x) by right-preconditioned GMRES, the factor of K + lambda D held
 * in w->sparse; the step into k->step. The model's trial is left near w->x: the caller evaluates
 * again. */
static int gmres_step(av_model *m, av_work *w, krylov *k) {
    int n = m->n_dof, dim = 0;
    double h[AV_GMRES_DIM + 1][AV_GMRES_DIM], cs[AV_GMRES_DIM], sn[AV_GMRES_DIM];
    double g[AV_GMRES_DIM + 1], y[AV_GMRES_DIM];
    double beta = norm2(w->r, n);
    if (beta == 0.0) return AV_ENOCONV;
    for (int i = 0; i < n; i++)
        k->v[i] = w->r[i] / beta;
    memset(g, 0, sizeof g);
    g[0] = beta;
    for (int j = 0; j < AV_GMRES_DIM; j++) {
        double *vj = k->v + (size_t)j * (size_t)n, *vn = vj + n;
        int rc = tangent_apply(m, w, vj, k->z);
        if (rc == AV_OK) rc = jacobian_times(m, w, k, k->z, vn);
        if (rc != AV_OK) return rc;
        for (int i = 0; i <= j; i++) {
            const double *vi = k->v + (size_t)i * (size_t)n;
            h[i][j] = dot(vn, vi, n);
            for (int p = 0; p < n; p++)
                vn[p] -= h[i][j] * vi[p];
        }
        double hn = norm2(vn, n);
        h[j + 1][j] = hn;
        for (int i = 0; i < j; i++) {
            double a = h[i][j], b = h[i + 1][j];
            h[i][j] = cs[i] * a + sn[i] * b;
            h[i + 1][j] = -sn[i] * a + cs[i] * b;
        }
        double rr = hypot(h[j][j], h[j + 1][j]);
        if (rr == 0.0) break;
        cs[j] = h[j][j] / rr;
        sn[j] = h[j + 1][j] / rr;
        h[j][j] = rr;
        h[j + 1][j] = 0.0;
        g[j + 1] = -sn[j] * g[j];
        g[j] *= cs[j];
        dim = j + 1;
        if (fabs(g[j + 1]) <= AV_GMRES_RTOL * beta || hn == 0.0) break;
        for (int p = 0; p < n; p++)
            vn[p] /= hn;
    }
    if (dim == 0) return AV_ENOCONV;
    for (int i = dim - 1; i >= 0; i--) {
        double sum = g[i];
        for (int c = i + 1; c < dim; c++)
            sum -= h[i][c] * y[c];
        y[i] = sum / h[i][i];
    }
    for (int p = 0; p < n; p++) {
        double sum = 0.0;
        for (int i = 0; i < dim; i++)
            sum += k->v[(size_t)i * (size_t)n + (size_t)p] * y[i];
        k->s[p] = sum;
    }
    return tangent_apply(m, w, k->s, k->step);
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
        double d[3];
        av_net_wire_vector(net, w, (const double(*)[3])m->xt, d);
        double l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        double stretch = sqrt(l2) - net->l0_m[w];
        if (stretch > 0.0) e += 0.5 * net->es_n[w] / net->l0_m[w] * stretch * stretch;
    }
    return e;
}

/* What makes a damped step acceptable: AV_STEP_DESCENDS, the potential falls enough
 * (Armijo, along a step that descends it: slope = step . r > 0) or the residual by half the
 * step's share; AV_STEP_HALVED_AT_MOST_ONCE (the GMRES step, which descends no potential),
 * the residual falls by half the step's share at the full step or at half of it. A GMRES
 * step that needs more damping than that has met a kink its linear model does not see (a
 * base that starts to slip, a wire that goes slack), and the tangent's step, judged by the
 * potential, copes with those better: over the property test's 200 designs, accepting it
 * at any damping ended 7 runs failed instead of 1. */
enum { AV_STEP_DESCENDS, AV_STEP_HALVED_AT_MOST_ONCE, AV_STEP_FULL };

/* Backtrack along step from x0 until the step is acceptable; returns the fraction of step
 * accepted (0: none), with the accepted state in w->x, w->r, its residual norm in rnew and
 * its potential in p_now. */
static double backtrack(av_model *m, av_work *w, const double *x0, const double *step, double slope,
                        int rule, double rnorm, double *rnew, double *p_now) {
    int n = m->n_dof;
    int tries = rule == AV_STEP_FULL                  ? 1
                : rule == AV_STEP_HALVED_AT_MOST_ONCE ? 2
                                                      : AV_NEWTON_BACKTRACK;
    for (int k = 0; k < tries; k++) {
        double alpha = ldexp(1.0, -k);
        for (int i = 0; i < n; i++)
            w->x[i] = x0[i] + alpha * step[i];
        if (av_dof_residual(m, w->x, w->r, w->cell_f) != AV_OK) continue;
        double r = norm2(w->r, n), pnew = potential(m);
        if (r < (1.0 - 0.5 * alpha) * rnorm ||
            (rule != AV_STEP_HALVED_AT_MOST_ONCE && pnew <= *p_now - 1e-4 * alpha * slope)) {
            *rnew = r;
            *p_now = pnew;
            return alpha;
        }
    }
    return 0.0;
}

/* Levenberg-Marquardt's lambda after a step accepted at the fraction alpha of its length.
 * A full step says the tangent held: lambda falls tenfold. A step cut to alpha met a
 * potential about 1/alpha^2 stiffer along it than the tangent said — a taut wire nearly
 * straight across the step stiffens as the square of its sideways travel, which the
 * tangent's geometric stiffness T / l does not see — and lambda rises by that much (from
 * at least AV_NEWTON_LAMBDA_CUT, at most AV_NEWTON_LAMBDA_CUT_MAX: D's bound doubled), so
 * the next step leans towards the scaled gradient instead of taking the tangent's soft
 * mode again. Before, lambda only rose on a step that nothing made acceptable: the deep
 * row's first creep step (cases/reference/deep_row.json) took 230 iterations, 100 of them
 * steps cut to 1/8-1/16 that each lowered the residual by 3 %; 501 iterations in all, now
 * 368 (results within 1e-8). */
#define AV_NEWTON_LAMBDA_CUT 1e-6
#define AV_NEWTON_LAMBDA_CUT_MAX 1.0

static double next_lambda(double lambda, double alpha) {
    if (alpha >= 1.0) return fmax(lambda * 0.1, AV_NEWTON_LAMBDA0);
    return fmin(fmax(lambda, AV_NEWTON_LAMBDA_CUT) / (alpha * alpha), AV_NEWTON_LAMBDA_CUT_MAX);
}

int av_newton_solve(av_model *m, av_work *w, double tol, double bound_m, long *iterations,
                    double *max_residual) {
    int n = m->n_dof, rc = AV_OK;
    int paper = m->scene->stencil == AV_STENCIL_PAPER;
    krylov kr = {0};
    double *step = malloc(sizeof(double) * (size_t)(n + 1));
    double *x0 = malloc(sizeof(double) * (size_t)(n + 1));
    double *rhs = malloc(sizeof(double) * (size_t)(n + 1));
    double *plain = malloc(sizeof(double) * (size_t)(n + 1));
    face_cache fk = {malloc(sizeof(double) * (size_t)(m->n_faces + 1)), 0};
    /* the paper stencil's steps go through GMRES on the tangent's factor: no prediction */
    int predict = m->has_net && m->net.n_wires > 0 && !paper;
    size_t n_wires = predict ? (size_t)m->net.n_wires : 0;
    unsigned char *taut_too = predict ? malloc(n_wires) : NULL;
    predicted pr = {malloc(n_wires + 1), malloc(sizeof(int) * (n_wires + 1)),
                    malloc(sizeof(int) * 6 * (n_wires + 1)),
                    malloc(sizeof(double) * 6 * (n_wires + 1))};
    if (!step || !x0 || !rhs || !plain || !fk.k || (predict && !taut_too) || !pr.in_factor ||
        !pr.p || !pr.i || !pr.x || (paper && krylov_init(&kr, n) != AV_OK)) {
        rc = AV_ENOMEM;
        goto cleanup;
    }
    rc = av_dof_residual(m, w->x, w->r, w->cell_f);
    if (rc != AV_OK) goto cleanup;
    double lambda = AV_NEWTON_LAMBDA0, target = tol * m->force_scale;
    double rnorm = norm2(w->r, n), p_now = 0.0;
    rc = AV_ENOCONV;
    for (long it = 0; it < AV_NEWTON_MAX_ITER; it++) {
        *max_residual = norm_max(w->r, n);
        if (*max_residual <= target) {
            rc = AV_OK;
            break;
        }
        if (av_progress_poll(m, 0.0) != AV_OK) {
            rc = AV_ECANCEL;
            break;
        }
        if (it == 0) {
            /* only a step that iterates needs the pattern and the potential: most creep
             * steps start from a warm start that is already an equilibrium */
            int prc = tangent_pattern(m, w);
            if (prc != AV_OK) {
                rc = prc;
                break;
            }
            p_now = potential(m);
        }
        ++*iterations;
        int src = tangent_factor(m, w, lambda, NULL, &fk, 0);
        if (src == AV_OK) src = tangent_apply(m, w, w->r, step);
        if (src == AV_ENOMEM) {
            rc = src;
            break;
        }
        memcpy(x0, w->x, sizeof(double) * (size_t)n);
        /* backtrack along the Newton direction until the potential falls enough (Armijo):
         * a slack or nearly straight rope makes the full step overshoot, its stiffness
         * growing with its sag. Near the solution the potential's round-off hides the
         * decrease, and a residual smaller by half the step's share is progress enough, at
         * any length of step (accepted at the full step only, a damped step that halved
         * the residual was thrown away and Newton stalled at its cap on slack nets). The
         * paper stencil's GMRES step descends no potential: it is judged by the residual. */
        double slope = src == AV_OK ? dot(step, w->r, n) : 0.0, rnew = INFINITY;
        double accepted = 0.0; /* the fraction of the step taken */
        if (src == AV_OK && paper) {
            int grc = gmres_step(m, w, &kr);
            if (grc == AV_ENOMEM) {
                rc = grc;
                break;
            }
            if (grc == AV_OK && norm_max(kr.step, n) <= AV_GMRES_LONGEST * norm_max(step, n))
                accepted = backtrack(m, w, x0, kr.step, 0.0, AV_STEP_HALVED_AT_MOST_ONCE, rnorm,
                                     &rnew, &p_now);
        }
        if (taut_too && src == AV_OK && slope > 0.0 && it + 1 < AV_NEWTON_MAX_ITER) {
            /* the tangent's full step first: where it is acceptable, as near an equilibrium,
             * no wire needs predicting */
            accepted = backtrack(m, w, x0, step, slope, AV_STEP_FULL, rnorm, &rnew, &p_now);
            if (accepted == 0.0) {
                /* back to the trial at x0, whose tangent the predictions extend; each
                 * prediction is one more factorisation, counted as an iteration (the cap
                 * bounds the work) */
                memcpy(w->x, x0, sizeof(double) * (size_t)n);
                av_dof_residual(m, w->x, w->r, w->cell_f);
                memcpy(plain, step, sizeof(double) * (size_t)n);
            }
            if (accepted == 0.0 && first_taut(m, step) < AV_NEWTON_PREDICT_BEFORE) {
                memset(taut_too, 0, n_wires);
                memset(pr.in_factor, 0, n_wires); /* the factor is the trial's tangent's */
                int predicted = 0, prc = AV_OK, drop = 0;
                for (int q = 0; prc == AV_OK && q < AV_NEWTON_PREDICT; q++) {
                    memcpy(rhs, w->r, sizeof(double) * (size_t)n);
                    if (predicted && !drop && dot(step, w->r, n) <= 0.0) drop = 1;
                    if (predict_taut(m, step, taut_too, rhs, drop) == 0 ||
                        it + 1 >= AV_NEWTON_MAX_ITER) {
                        if (drop || !predicted || dot(step, w->r, n) > 0.0) break;
                        drop = 1;
                        memcpy(rhs, w->r, sizeof(double) * (size_t)n);
                        if (predict_taut(m, step, taut_too, rhs, drop) == 0 ||
                            it + 1 >= AV_NEWTON_MAX_ITER)
                            break;
                    }
                    it++;
                    ++*iterations;
                    predicted = 1;
                    prc = predicted_factor(m, w, lambda, taut_too, &pr, &fk);
                    if (prc == AV_OK) prc = tangent_apply(m, w, rhs, step);
                }
                if (prc == AV_ENOMEM) {
                    rc = prc;
                    break;
                }
                double pslope = dot(step, w->r, n);
                if (predicted && prc == AV_OK && pslope > 0.0)
                    accepted =
                        backtrack(m, w, x0, step, pslope, AV_STEP_DESCENDS, rnorm, &rnew, &p_now);
                /* a predicted step that does not descend, or finds no acceptable length,
                 * leaves the tangent's own (a descent direction: its factor is positive
                 * definite) to backtrack along */
                memcpy(step, plain, sizeof(double) * (size_t)n);
            }
        }
        if (accepted == 0.0 && src == AV_OK && slope > 0.0)
            accepted = backtrack(m, w, x0, step, slope, AV_STEP_DESCENDS, rnorm, &rnew, &p_now);
        if (accepted > 0.0) {
            if (rnew >= AV_NEWTON_RUNAWAY * rnorm && norm_max(w->x, n) > bound_m) {
                rc = AV_EUNSTABLE;
                break;
            }
            rnorm = rnew;
            lambda = paper ? fmax(lambda * 0.1, AV_NEWTON_LAMBDA0) : next_lambda(lambda, accepted);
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
    krylov_free(&kr);
    free(step);
    free(x0);
    free(rhs);
    free(plain);
    free(fk.k);
    free(taut_too);
    free(pr.in_factor);
    free(pr.p);
    free(pr.i);
    free(pr.x);
    return rc;
}
