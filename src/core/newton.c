/*
 * newton.c — Newton iterations on the equilibrium of one creep step (DESIGN.md section 6,
 * "known remedies"): the tangent of the whole scene — snow faces, ground (stick), net
 * wires (axial plus geometric stiffness of taut wires), contacts through the shared
 * unknowns — is symmetric and, regularised, positive definite.
 *
 * It is solved by block elimination, not as one band: a wire spans 0.25-0.5 m across the
 * slope, so with cells and nodes in one order across the slope the band would hold every
 * cell of that span and the factorisation would cost cells x (cells across a wire)^2.
 * The unknowns fall into three parts:
 *   - snow: free cells not tied to a node, ordered across the slope (band ~ n3, the rows);
 *   - net: node unknowns not coupled to a snow cell, ordered by the node's place (band:
 *     the node unknowns within a wire's span);
 *   - links: node unknowns a free cell pushes on (a tied cell's face to its free
 *     neighbour), and cells coupled across a periodic side, which would span the band.
 * Snow and net do not couple each other, so with L L^T the banded Cholesky of each part
 * and W = L^-1 B its coupling to the links, the links solve the dense Schur complement
 * S = C - W_snow^T W_snow - W_net^T W_net (only links a part touches need a solve), and
 * each part is back-substituted. The snow block and its W stay the same while the bond
 * law is linear, no ground face changes between stick and slip and lambda stays put, so
 * each part keeps its factor while the entries its block and coupling are assembled from
 * are bitwise the same: the iterates are those of a fresh factorisation.
 *
 * A cable net has no stiffness across a slack wire, so the tangent is regularised in the
 * Levenberg-Marquardt way with the stiffness bound of dynamic relaxation: K + lambda D,
 * lambda raised when a step does not lower the out-of-balance force and lowered when it
 * does. A step that cannot be made to converge ends with AV_ENOCONV, and the caller falls
 * back to dynamic relaxation (relax.h) from the best state found.
 *
 * The paper stencil's residual has no symmetric Jacobian; for it each iteration first tries
 * a step on that Jacobian, by GMRES preconditioned with the factor above (below).
 */
#include <gsl/gsl_blas.h>
#include <gsl/gsl_cblas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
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

/* The tangent's entries to f; slack_too: with a slack wire's pairs as well (zero), for the
 * order, which must hold every coupling a wire going taut within the solve can add (one
 * across a periodic row's seam would make its part's band as wide as the part). */
static void visit_tangent(av_model *m, entry_fn f, void *ctx, int slack_too) {
    for (int i = 0; i < m->n_faces; i++) {
        av_face *fc = &m->faces[i];
        double sigma[2], t[2][2];
        if (fc->kind == AV_FACE_GROUND && (fc->slipping || m->blocked[fc->a])) continue;
        av_point_trial(&m->laws[fc->law], &fc->pt, fc->d12, fc->d13, m->dt, sigma, t);
        int nn = fc->kind == AV_FACE_UP || fc->kind == AV_FACE_GROUND;
        double k = fc->area_m2 * fabs(t[nn][nn]) / (2.0 * fc->dist_m);
        add_pair(f, ctx, m, fc->a, fc->b, k);
    }
    if (!m->has_net) return;
    const av_net *net = &m->net;
    for (int w = 0; w < net->n_wires; w++) {
        int a = net->wire[w][0], b = net->wire[w][1];
        double d[3];
        av_net_wire_vector(net, w, (const double(*)[3])m->xt, d);
        double l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        double l = sqrt(l2);
        int taut = l > net->l0_m[w];
        if (!taut && !slack_too) continue; /* slack: no stiffness */
        double ka = taut ? net->es_n[w] / net->l0_m[w] : 0.0, kg = taut ? m->tension[w] / l : 0.0;
        for (int r = 0; r < 3; r++)
            for (int c = r; c < 3; c++) {
                /* a slack wire may fold to zero length: no direction, no stiffness */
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

enum { PART_SNOW, PART_NET, PART_LINK };

/* Entries of the tangent in the order they were assembled (duplicates add up): equal
 * lists give bitwise equal matrices, so a list tells whether a factor still holds at the
 * cost of the entries, not of the band. */
typedef struct entries {
    int len, cap;
    int *row, *col;
    double *v;
} entries;

/* One banded part: its unknowns in band order, the banded Cholesky factor of its
 * regularised block and, one row per link it touches, (L^-1 B)^T of its coupling B. */
typedef struct part {
    int n;
    int *dof;            /* unknown at each band position */
    gsl_matrix *ab;      /* the factor of `last`'s block (room for the widest band seen) */
    int factored;        /* ab, wt and g belong to last and blast */
    entries cur, last;   /* the block: (band position, band position, value), row <= col */
    entries bcur, blast; /* its coupling: (band position, link, value) */
    int nc;              /* links the part couples to */
    int *link;           /* link of each row of wt */
    int *slot;           /* row of wt of each link, -1 if none */
    gsl_matrix *wt;      /* nc x n */
    gsl_matrix *g;       /* W^T W, lower triangle */
    double *z, *t;       /* scratch: n, nc */
} part;

typedef struct tangent {
    unsigned char *kind; /* PART_* of each unknown */
    int *idx;            /* its position in its part, or its link index */
    double *x2;          /* its place across the slope */
    double half_width;
    part part[2];
    int n_link;
    int *link_dof;
    gsl_matrix *s; /* links' block, then its Schur complement and its factor */
    gsl_vector *xs;
    int err;
} tangent;

static void entries_add(tangent *t, entries *e, int row, int col, double v) {
    if (e->len == e->cap) {
        int cap = e->cap ? 2 * e->cap : 256;
        int *r = realloc(e->row, sizeof(int) * (size_t)cap);
        if (r) e->row = r;
        int *c = realloc(e->col, sizeof(int) * (size_t)cap);
        if (c) e->col = c;
        double *x = realloc(e->v, sizeof(double) * (size_t)cap);
        if (x) e->v = x;
        if (!r || !c || !x) {
            t->err = AV_ENOMEM;
            return;
        }
        e->cap = cap;
    }
    e->row[e->len] = row;
    e->col[e->len] = col;
    e->v[e->len++] = v;
}

static int entries_same(const entries *a, const entries *b) {
    size_t n = (size_t)a->len;
    return a->len == b->len && (n == 0 || (!memcmp(a->row, b->row, sizeof(int) * n) &&
                                           !memcmp(a->col, b->col, sizeof(int) * n) &&
                                           !memcmp(a->v, b->v, sizeof(double) * n)));
}

static void entries_swap(entries *a, entries *b) {
    entries c = *a;
    *a = *b;
    *b = c;
}

static void entries_free(entries *e) {
    free(e->row);
    free(e->col);
    free(e->v);
}

static void part_free(part *pt) {
    if (pt->ab) gsl_matrix_free(pt->ab);
    if (pt->wt) gsl_matrix_free(pt->wt);
    if (pt->g) gsl_matrix_free(pt->g);
    entries_free(&pt->cur);
    entries_free(&pt->last);
    entries_free(&pt->bcur);
    entries_free(&pt->blast);
    free(pt->dof);
    free(pt->link);
    free(pt->slot);
    free(pt->z);
    free(pt->t);
}

static void tangent_free(tangent *t) {
    for (int q = 0; q < 2; q++)
        part_free(&t->part[q]);
    if (t->s) gsl_matrix_free(t->s);
    if (t->xs) gsl_vector_free(t->xs);
    free(t->kind);
    free(t->idx);
    free(t->x2);
    free(t->link_dof);
}

/* A node unknown a free cell pushes on becomes a link, so that snow and net do not couple;
 * so does the right-hand end of a coupling longer than half the width (the periodic wrap),
 * which would make its part's band as wide as the part. */
static void classify(void *ctx, int i, int j, double v) {
    (void)v;
    tangent *t = ctx;
    if (i == j) return;
    if (t->kind[i] == PART_SNOW && t->kind[j] == PART_NET) t->kind[j] = PART_LINK;
    if (t->kind[j] == PART_SNOW && t->kind[i] == PART_NET) t->kind[i] = PART_LINK;
    if (fabs(t->x2[i] - t->x2[j]) > t->half_width) t->kind[t->x2[i] > t->x2[j] ? i : j] = PART_LINK;
}

static void accumulate(void *ctx, int i, int j, double v) {
    tangent *t = ctx;
    int qi = t->kind[i], qj = t->kind[j], a = t->idx[i], b = t->idx[j];
    if (qi == PART_LINK && qj == PART_LINK) {
        *gsl_matrix_ptr(t->s, (size_t)(a > b ? a : b), (size_t)(a > b ? b : a)) += v;
    } else if (qi == PART_LINK) {
        entries_add(t, &t->part[qj].bcur, b, a, v);
    } else if (qj == PART_LINK) {
        entries_add(t, &t->part[qi].bcur, a, b, v);
    } else if (qi == qj) {
        entries_add(t, &t->part[qi].cur, a < b ? a : b, a < b ? b : a, v);
    } else {
        t->err = AV_ENOCONV; /* snow coupled to net: classify() missed a coupling */
    }
}

/* The parts of the unknowns and their orders (fixed for the solve: the unknowns and their
 * couplings change only with the contacts, between solves). */
static int order(av_model *m, tangent *t) {
    int n = m->n_dof;
    size_t n1 = (size_t)(n + 1);
    t->kind = malloc(n1);
    t->idx = malloc(sizeof(int) * n1);
    t->x2 = malloc(sizeof(double) * n1);
    t->link_dof = malloc(sizeof(int) * n1);
    keyed *k = malloc(sizeof(keyed) * n1);
    int rc = AV_ENOMEM;
    if (!t->kind || !t->idx || !t->x2 || !t->link_dof || !k) goto done;
    for (int i = 0; i < n; i++) {
        t->kind[i] = PART_SNOW;
        t->x2[i] = 0.0;
    }
    for (int c = 0; c < m->n_cells; c++)
        if (m->cell_dof[c] >= 0) t->x2[m->cell_dof[c]] = av_cell_x2(m, c);
    if (m->has_net) {
        for (int j = 0; j < m->net.n_nodes; j++)
            for (int d = 0; d < 3; d++)
                if (m->node_dof[j][d] >= 0) {
                    t->kind[m->node_dof[j][d]] = PART_NET;
                    t->x2[m->node_dof[j][d]] = m->x[j][1];
                }
    }
    t->half_width = 0.5 * m->n2 * m->w_e;
    visit_tangent(m, classify, t, 1);
    t->n_link = 0;
    for (int i = 0; i < n; i++)
        if (t->kind[i] == PART_LINK) {
            t->idx[i] = t->n_link;
            t->link_dof[t->n_link++] = i;
        }
    size_t nl1 = (size_t)t->n_link + 1;
    for (int q = 0; q < 2; q++) {
        part *pt = &t->part[q];
        for (int i = 0; i < n; i++)
            if (t->kind[i] == q) k[pt->n++] = (keyed){t->x2[i], i};
        qsort(k, (size_t)pt->n, sizeof(keyed), by_place);
        pt->dof = malloc(sizeof(int) * ((size_t)pt->n + 1));
        pt->z = malloc(sizeof(double) * ((size_t)pt->n + 1));
        pt->link = malloc(sizeof(int) * nl1);
        pt->slot = malloc(sizeof(int) * nl1);
        pt->t = malloc(sizeof(double) * nl1);
        if (!pt->dof || !pt->z || !pt->link || !pt->slot || !pt->t) goto done;
        for (int s = 0; s < pt->n; s++) {
            pt->dof[s] = k[s].dof;
            t->idx[k[s].dof] = s;
        }
    }
    if (t->n_link > 0) {
        t->s = gsl_matrix_alloc((size_t)t->n_link, (size_t)t->n_link);
        t->xs = gsl_vector_alloc((size_t)t->n_link);
        if (!t->s || !t->xs) goto done;
    }
    rc = AV_OK;
done:
    free(k);
    return rc;
}

/* L y = x (or L^T y = x) in place, L the part's banded factor, x from position k on (the
 * entries before it being zero, so are y's). */
static void band_tri(const part *pt, CBLAS_TRANSPOSE_t trans, double *x, int k) {
    const gsl_matrix *ab = pt->ab;
    cblas_dtbsv(CblasColMajor, CblasLower, trans, CblasNonUnit, pt->n - k, (int)ab->size2 - 1,
                ab->data + (size_t)k * ab->tda, (int)ab->tda, x + k, 1);
}

/* Factor the part's block and form W = L^-1 B and W^T W, unless the block and the coupling
 * are those of the factor already held. */
static int part_factor(part *pt, int n_link) {
    if (pt->n == 0) return AV_OK;
    if (pt->factored && entries_same(&pt->cur, &pt->last) && entries_same(&pt->bcur, &pt->blast))
        return AV_OK;
    entries_swap(&pt->cur, &pt->last);
    entries_swap(&pt->bcur, &pt->blast);
    pt->factored = 0;
    const entries *e = &pt->last, *b = &pt->blast;
    int p = 0;
    for (int i = 0; i < e->len; i++)
        if (e->col[i] - e->row[i] > p) p = e->col[i] - e->row[i];
    if (pt->ab && pt->ab->size2 < (size_t)p + 1) {
        gsl_matrix_free(pt->ab);
        pt->ab = NULL;
    }
    if (!pt->ab) pt->ab = gsl_matrix_alloc((size_t)pt->n, (size_t)p + 1);
    if (!pt->ab) return AV_ENOMEM;
    gsl_matrix_set_zero(pt->ab);
    for (int i = 0; i < e->len; i++)
        *gsl_matrix_ptr(pt->ab, (size_t)e->row[i], (size_t)(e->col[i] - e->row[i])) += e->v[i];
    if (gsl_linalg_cholesky_band_decomp(pt->ab) != GSL_SUCCESS) return AV_ENOCONV;
    for (int l = 0; l < n_link; l++)
        pt->slot[l] = -1;
    pt->nc = 0;
    for (int i = 0; i < b->len; i++)
        if (pt->slot[b->col[i]] < 0) {
            pt->slot[b->col[i]] = pt->nc;
            pt->link[pt->nc++] = b->col[i];
        }
    if (pt->nc > 0) {
        if (!pt->wt || pt->wt->size1 != (size_t)pt->nc) {
            if (pt->wt) gsl_matrix_free(pt->wt);
            if (pt->g) gsl_matrix_free(pt->g);
            pt->wt = gsl_matrix_alloc((size_t)pt->nc, (size_t)pt->n);
            pt->g = gsl_matrix_alloc((size_t)pt->nc, (size_t)pt->nc);
            if (!pt->wt || !pt->g) {
                if (pt->wt) gsl_matrix_free(pt->wt);
                pt->wt = NULL;
                return AV_ENOMEM;
            }
        }
        gsl_matrix_set_zero(pt->wt);
        for (int i = 0; i < b->len; i++)
            *gsl_matrix_ptr(pt->wt, (size_t)pt->slot[b->col[i]], (size_t)b->row[i]) += b->v[i];
        for (int a = 0; a < pt->nc; a++) {
            double *row = gsl_matrix_ptr(pt->wt, (size_t)a, 0);
            int k = 0;
            while (k < pt->n && row[k] == 0.0)
                k++;
            if (k < pt->n) band_tri(pt, CblasNoTrans, row, k);
        }
        gsl_blas_dsyrk(CblasLower, CblasNoTrans, 1.0, pt->wt, 0.0, pt->g);
    }
    pt->factored = 1;
    return AV_OK;
}

/* Assemble and factor K + lambda D at the current trial: each part's banded factor, then
 * the links' Schur complement and its Cholesky factor. */
static int tangent_factor(av_model *m, av_work *w, tangent *t, double lambda) {
    for (int q = 0; q < 2; q++)
        t->part[q].cur.len = t->part[q].bcur.len = 0;
    if (t->s) gsl_matrix_set_zero(t->s);
    t->err = AV_OK;
    visit_tangent(m, accumulate, t, 0);
    av_dof_stiffness(m, w->x, w->k);
    for (int i = 0; i < m->n_dof; i++) {
        int a = t->idx[i];
        if (t->kind[i] == PART_LINK)
            *gsl_matrix_ptr(t->s, (size_t)a, (size_t)a) += lambda * w->k[i];
        else
            entries_add(t, &t->part[t->kind[i]].cur, a, a, lambda * w->k[i]);
    }
    if (t->err != AV_OK) return t->err;
    for (int q = 0; q < 2; q++) {
        part *pt = &t->part[q];
        int rc = part_factor(pt, t->n_link);
        if (rc != AV_OK) return rc;
        /* the Schur complement's lower triangle */
        for (int a = 0; a < pt->nc; a++)
            for (int c = 0; c <= a; c++) {
                size_t la = (size_t)pt->link[a], lc = (size_t)pt->link[c];
                *gsl_matrix_ptr(t->s, la > lc ? la : lc, la > lc ? lc : la) -=
                    gsl_matrix_get(pt->g, (size_t)a, (size_t)c);
            }
    }
    /* the factorisation reads the lower triangle only */
    if (t->n_link > 0 && gsl_linalg_cholesky_decomp1(t->s) != GSL_SUCCESS) return AV_ENOCONV;
    return AV_OK;
}

/* Solve (K + lambda D) dx = r with the factor held; dx into step. */
static int tangent_apply(const av_model *m, tangent *t, const double *r, double *step) {
    /* forward: z = L^-1 r of each part; the links' right-hand side less W^T z */
    for (int l = 0; l < t->n_link; l++)
        gsl_vector_set(t->xs, (size_t)l, r[t->link_dof[l]]);
    for (int q = 0; q < 2; q++) {
        part *pt = &t->part[q];
        if (pt->n == 0) continue;
        for (int s = 0; s < pt->n; s++)
            pt->z[s] = r[pt->dof[s]];
        band_tri(pt, CblasNoTrans, pt->z, 0);
        if (pt->nc == 0) continue;
        gsl_vector_view z = gsl_vector_view_array(pt->z, (size_t)pt->n);
        gsl_vector_view tv = gsl_vector_view_array(pt->t, (size_t)pt->nc);
        gsl_blas_dgemv(CblasNoTrans, 1.0, pt->wt, &z.vector, 0.0, &tv.vector);
        for (int a = 0; a < pt->nc; a++)
            *gsl_vector_ptr(t->xs, (size_t)pt->link[a]) -= pt->t[a];
    }
    if (t->n_link > 0) {
        if (gsl_linalg_cholesky_svx(t->s, t->xs) != GSL_SUCCESS) return AV_ENOCONV;
        for (int l = 0; l < t->n_link; l++)
            step[t->link_dof[l]] = gsl_vector_get(t->xs, (size_t)l);
    }
    /* back: each part's unknowns from L^T x = z - W x_links */
    for (int q = 0; q < 2; q++) {
        part *pt = &t->part[q];
        if (pt->n == 0) continue;
        if (pt->nc > 0) {
            for (int a = 0; a < pt->nc; a++)
                pt->t[a] = gsl_vector_get(t->xs, (size_t)pt->link[a]);
            gsl_vector_view z = gsl_vector_view_array(pt->z, (size_t)pt->n);
            gsl_vector_view tv = gsl_vector_view_array(pt->t, (size_t)pt->nc);
            gsl_blas_dgemv(CblasTrans, -1.0, pt->wt, &tv.vector, 1.0, &z.vector);
        }
        band_tri(pt, CblasTrans, pt->z, 0);
        for (int s = 0; s < pt->n; s++)
            step[pt->dof[s]] = pt->z[s];
    }
    for (int i = 0; i < m->n_dof; i++)
        if (!isfinite(step[i])) return AV_ENOCONV;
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
 * in t; the step into k->step. The model's trial is left near w->x: the caller evaluates
 * again. */
static int gmres_step(av_model *m, av_work *w, tangent *t, krylov *k) {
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
        int rc = tangent_apply(m, t, vj, k->z);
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
    return tangent_apply(m, t, k->s, k->step);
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
enum { AV_STEP_DESCENDS, AV_STEP_HALVED_AT_MOST_ONCE };

/* Backtrack along step from x0 until the step is acceptable; returns 1 with the accepted
 * state in w->x, w->r, its residual norm in rnew and its potential in p_now. */
static int backtrack(av_model *m, av_work *w, const double *x0, const double *step, double slope,
                     int rule, double rnorm, double *rnew, double *p_now) {
    int n = m->n_dof, tries = rule == AV_STEP_HALVED_AT_MOST_ONCE ? 2 : AV_NEWTON_BACKTRACK;
    for (int k = 0; k < tries; k++) {
        double alpha = ldexp(1.0, -k);
        for (int i = 0; i < n; i++)
            w->x[i] = x0[i] + alpha * step[i];
        if (av_dof_residual(m, w->x, w->r, w->cell_f) != AV_OK) continue;
        double r = norm2(w->r, n), pnew = potential(m);
        if (r < (1.0 - 0.5 * alpha) * rnorm ||
            (rule == AV_STEP_DESCENDS && pnew <= *p_now - 1e-4 * alpha * slope)) {
            *rnew = r;
            *p_now = pnew;
            return 1;
        }
    }
    return 0;
}

int av_newton_solve(av_model *m, av_work *w, double tol, long *iterations, double *max_residual) {
    int n = m->n_dof, rc = AV_OK;
    int paper = m->scene->stencil == AV_STENCIL_PAPER;
    tangent t = {0};
    krylov kr = {0};
    double *step = malloc(sizeof(double) * (size_t)(n + 1));
    double *x0 = malloc(sizeof(double) * (size_t)(n + 1));
    if (!step || !x0 || (paper && krylov_init(&kr, n) != AV_OK)) {
        rc = AV_ENOMEM;
        goto cleanup;
    }
    rc = order(m, &t);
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
        if (av_progress_poll(m, 0.0) != AV_OK) {
            rc = AV_ECANCEL;
            break;
        }
        ++*iterations;
        int src = tangent_factor(m, w, &t, lambda);
        if (src == AV_OK) src = tangent_apply(m, &t, w->r, step);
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
        int accepted = 0;
        if (src == AV_OK && paper) {
            int grc = gmres_step(m, w, &t, &kr);
            if (grc == AV_ENOMEM) {
                rc = grc;
                break;
            }
            if (grc == AV_OK && norm_max(kr.step, n) <= AV_GMRES_LONGEST * norm_max(step, n))
                accepted = backtrack(m, w, x0, kr.step, 0.0, AV_STEP_HALVED_AT_MOST_ONCE, rnorm,
                                     &rnew, &p_now);
        }
        if (!accepted && src == AV_OK && slope > 0.0)
            accepted = backtrack(m, w, x0, step, slope, AV_STEP_DESCENDS, rnorm, &rnew, &p_now);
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
    tangent_free(&t);
    krylov_free(&kr);
    free(step);
    free(x0);
    return rc;
}
