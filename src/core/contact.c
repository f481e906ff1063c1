/*
 * contact.c — snow against the net (Nicot et al., Part I, section 3.3.3; DESIGN.md
 * section 5). Each net node owns a closed square section of side s in the (x2, x3) plane;
 * a cell whose centre is inside a section is under that node (the nearest one where
 * sections overlap), and a node whose section holds no centre has the cell with the
 * largest part of its area in it (a gap the paper leaves: cells as wide as the sections
 * fall between them). Where the
 * sections of neighbouring nodes meet inside the cell, the cell is shared: it moves with
 * each of those nodes by the share of its area in that node's part, and pushes on each by
 * the same share (with one node, this is (55) as the paper has it). It comes into contact when its
 * front L + u reaches its nodes' X1 from upstream, and then moves with them along k1; the reaction
 * R >= 0 follows from that constraint. A cell that would pull the node upslope (R < 0) leaves it. A
 * cell already downstream of a node when it comes under it has passed through the mesh, unless it
 * was in contact: when the net's deflection makes another node its nearest, it stays in contact
 * with that one, moving on from where it is. Cells under a fixed node are blocked, like those
 * upstream of a pole.
 *
 * The snow held by a node shears against the free snow beside it at the edge of the
 * node's section, not at the held cell's centre: as on a pole's side (poles.c), a face
 * between a held cell and a free one takes as its distance the free cell's distance to the
 * section's edge. Without it the held area would be the whole cells whose centres fall in
 * the section, between one cell narrower and one cell wider than the section as the grid
 * slides under the nodes, an error of the first order in the cell size that changes sign
 * from one grid to the next. Under a fixed node the faces also take as their area the
 * share of the held cell's side the section covers (an aperture, as in cut cells): the
 * free snow above a held cell that overhangs the section rests on it only where the
 * section is.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

#define AV_CONTACT_EPS_M 1e-9

/* Where a node at x2 = xn is seen from x2 = at: on periodic sides its image nearest to
 * it (a periodic row layout reaches beyond the period, av_net_row_panels()). */
static double seen_from(const av_model *m, double xn, double at) {
    if (m->scene->sides != AV_SIDES_PERIODIC) return xn;
    /* remainder() by hand where it is one period at most (it cost 85 % of building a
     * 200 m row): the result is exact either way, d itself within half a period, and
     * d -/+ w up to one and a half (Sterbenz: w/2 <= |d| <= 2 w) */
    double d = xn - at, w = m->scene->width_m, a = fabs(d);
    if (a <= 0.5 * w) return at + d;
    if (a < 1.5 * w) return at + (d > 0.0 ? d - w : d + w);
    return at + remainder(d, w);
}

/* The nodes in order of their place across the slope (on periodic sides, of their place
 * within the period), so that those whose sections may reach a cell are found by
 * bisection instead of a pass over the whole net: a pass per cell made contact cost
 * cells x nodes, quadratic in a row's length. */
typedef struct node_index {
    int n;
    int *order;   /* node indices, by key */
    double *key;  /* their keys */
    int *found;   /* the last query's nodes, ascending */
    double width; /* the period, 0 on other sides */
} node_index;

static double index_key(const node_index *ix, double x2) {
    if (ix->width <= 0.0) return x2;
    double k = fmod(x2, ix->width);
    return k < 0.0 ? k + ix->width : k;
}

static void index_free(node_index *ix) {
    free(ix->order);
    free(ix->key);
    free(ix->found);
}

typedef struct keyed_node {
    double key;
    int j;
} keyed_node;

static int by_key(const void *a, const void *b) {
    const keyed_node *p = a, *q = b;
    return p->key < q->key ? -1 : p->key > q->key ? 1 : p->j - q->j;
}

/* Builds the index of the nodes at x; on failure (no memory) ix->n is -1 and every query
 * falls back to all the nodes. */
static void index_build(const av_model *m, const double (*x)[3], node_index *ix) {
    int n = m->net.n_nodes;
    size_t n1 = (size_t)n + 1;
    *ix = (node_index){-1, malloc(sizeof(int) * n1), malloc(sizeof(double) * n1),
                       malloc(sizeof(int) * n1),
                       m->scene->sides == AV_SIDES_PERIODIC ? m->scene->width_m : 0.0};
    keyed_node *k = malloc(sizeof *k * n1);
    if (ix->order && ix->key && ix->found && k) {
        for (int j = 0; j < n; j++)
            k[j] = (keyed_node){index_key(ix, x[j][1]), j};
        qsort(k, (size_t)n, sizeof *k, by_key);
        for (int a = 0; a < n; a++) {
            ix->order[a] = k[a].j;
            ix->key[a] = k[a].key;
        }
        ix->n = n;
    }
    free(k);
}

static int by_index(const void *a, const void *b) {
    return *(const int *)a - *(const int *)b;
}

/* Appends to ix->found the nodes with keys in [lo, hi]. */
static int index_range(const node_index *ix, double lo, double hi, int nf) {
    int a = 0, b = ix->n;
    while (a < b) { /* first key >= lo */
        int mid = a + (b - a) / 2;
        if (ix->key[mid] < lo)
            a = mid + 1;
        else
            b = mid;
    }
    for (; a < ix->n && ix->key[a] <= hi; a++)
        ix->found[nf++] = ix->order[a];
    return nf;
}

/* Nodes that may lie within reach of x2 = c2 across the slope (a superset: the callers
 * test each exactly), ascending, into ix->found; returns their count, or -1 when the
 * index could not be built (then every node is a candidate). */
static int index_near(const node_index *ix, double c2, double reach) {
    if (ix->n < 0) return -1;
    reach += 1e-6 + 1e-12 * fabs(c2);
    int nf = 0;
    if (ix->width <= 0.0 || 2.0 * reach >= ix->width) {
        if (ix->width > 0.0) return -1;
        nf = index_range(ix, c2 - reach, c2 + reach, 0);
    } else {
        double k = index_key(ix, c2), lo = k - reach, hi = k + reach;
        nf = index_range(ix, fmax(lo, 0.0), fmin(hi, ix->width), 0);
        if (lo < 0.0) nf = index_range(ix, lo + ix->width, ix->width, nf);
        if (hi > ix->width) nf = index_range(ix, 0.0, hi - ix->width, nf);
        qsort(ix->found, (size_t)nf, sizeof(int), by_index);
        int out = 0; /* a key near 0 or w may be found twice */
        for (int i = 0; i < nf; i++)
            if (out == 0 || ix->found[out - 1] != ix->found[i]) ix->found[out++] = ix->found[i];
        return out;
    }
    qsort(ix->found, (size_t)nf, sizeof(int), by_index);
    return nf;
}

/* Node whose section holds the point (c2, c3), the nearest where sections overlap; -1 if
 * none. Ties (within a nanometre) go to the node nearer the middle of the snowpack, then
 * the lower one, so that a symmetric design stays symmetric. */
/* Whether node j, at distance d of the point (c2, c3), comes before node o at distance
 * best: the nearer, and within a nanometre the one nearer the middle, then the lower. */
static int nearer(const av_model *m, double c2, const double (*x)[3], int j, double d, int o,
                  double best) {
    if (o < 0 || d < best - AV_CONTACT_EPS_M) return 1;
    if (d > best + AV_CONTACT_EPS_M) return 0;
    double mid = 0.5 * m->scene->width_m;
    double cj = fabs(seen_from(m, x[j][1], c2) - mid), co = fabs(seen_from(m, x[o][1], c2) - mid);
    return cj < co - AV_CONTACT_EPS_M ||
           (cj <= co + AV_CONTACT_EPS_M && x[j][2] < x[o][2] - AV_CONTACT_EPS_M);
}

static double node_dist(const av_model *m, double c2, double c3, const double (*x)[3], int j) {
    return hypot(seen_from(m, x[j][1], c2) - c2, x[j][2] - c3);
}

static int owner_at(const av_model *m, const node_index *ix, double c2, double c3,
                    const double (*x)[3]) {
    double half = 0.5 * m->scene->net.contact_size_m;
    double best = INFINITY;
    int owner = -1, nf = index_near(ix, c2, half + AV_CONTACT_EPS_M);
    for (int q = 0; q < (nf < 0 ? m->net.n_nodes : nf); q++) {
        int j = nf < 0 ? q : ix->found[q];
        double d2 = fabs(seen_from(m, x[j][1], c2) - c2), d3 = fabs(x[j][2] - c3);
        if (d2 > half + AV_CONTACT_EPS_M || d3 > half + AV_CONTACT_EPS_M) continue;
        double d = sqrt(d2 * d2 + d3 * d3);
        if (nearer(m, c2, x, j, d, owner, best)) {
            best = d;
            owner = j;
        }
    }
    return owner;
}

/* Length of [c - h/2, c + h/2] inside [x - half, x + half]. */
static double overlap(double c, double h, double x, double half) {
    double lo = fmax(c - 0.5 * h, x - half), hi = fmin(c + 0.5 * h, x + half);
    return hi > lo ? hi - lo : 0.0;
}

/* The owners of every cell (-1: none) into owner: the node whose section holds its centre
 * (owner_at), and for a node in the snow whose section holds no centre, the cell (or the
 * cells, when tied, so that a symmetric design stays symmetric) that has the largest part
 * of its area in the section, of those no pole blocks; two nodes wanting one cell, the
 * nearer its centre has it. Without the second rule a section narrower than a cell, or
 * one whose edges fall on the cells' centres, held nothing or four cells as the grid slid
 * under it (sections of 0.099 m instead of 0.1 m on 0.1 m cells took 9 % off a row's
 * structure force, and cases/example.json's 0.08 m sections on 0.1 m cells put its
 * largest tension 58 % above the converged value, 2.8 % with it). */
static void owners(const av_model *m, const node_index *ix, const double (*x)[3], int *owner) {
    const av_scene *s = m->scene;
    int nn = m->net.n_nodes, periodic = s->sides == AV_SIDES_PERIODIC;
    double half = 0.5 * s->net.contact_size_m, w = m->w_e;
    for (int c = 0; c < m->n_cells; c++)
        owner[c] = m->blocked[c] == 1 ? -1 : owner_at(m, ix, av_cell_x2(m, c), av_cell_x3(m, c), x);
    int *holds = m->node_holds;
    for (int j = 0; j < nn; j++)
        holds[j] = 0;
    for (int c = 0; c < m->n_cells; c++)
        if (owner[c] >= 0) holds[owner[c]] = 1;
    double depth = 0.0;
    for (int r = 0; r < m->n3; r++)
        depth += m->row_h[r];
    for (int j = 0; j < nn; j++) {
        double xj = x[j][1], zj = x[j][2], best = 0.0;
        /* a node outside the snow whose section dips into it holds what its centres catch */
        if (holds[j] || zj < 0.0 || zj > depth || (!periodic && (xj < 0.0 || xj > s->width_m)))
            continue;
        int k0 = (int)floor((xj - half) / w), k1 = (int)floor((xj + half) / w);
        for (int pass = 0; pass < 2; pass++) /* the largest part, then the cells that have it */
            for (int k = k0; k <= k1; k++) {
                if (!periodic && (k < 0 || k >= m->n2)) continue;
                int col = ((k % m->n2) + m->n2) % m->n2;
                double a2 = overlap((k + 0.5) * w, w, xj, half);
                for (int r = 0; r < m->n3 && a2 > 0.0; r++) {
                    int c = col * m->n3 + r, o = owner[c];
                    double a = a2 * overlap(m->row_z[r], m->row_h[r], zj, half);
                    if (!(a > 0.0) || m->blocked[c] == 1 || (o >= 0 && holds[o])) continue;
                    if (pass == 0) {
                        best = fmax(best, a);
                        continue;
                    }
                    if (a < best * (1.0 - 1e-9)) continue;
                    double c2 = av_cell_x2(m, c), c3 = av_cell_x3(m, c);
                    if (o < 0 || nearer(m, c2, x, j, node_dist(m, c2, c3, x, j), o,
                                        node_dist(m, c2, c3, x, o)))
                        owner[c] = j;
                }
            }
    }
}

/* Nodes whose sections may reach one cell: far more than any net has there. */
#define AV_CANDIDATES 32

/* Area of the convex polygon p[0..n-1]. */
static double polygon_area(const double (*p)[2], int n) {
    double a = 0.0;
    for (int i = 0; i < n; i++) {
        const double *u = p[i], *v = p[(i + 1) % n];
        a += u[0] * v[1] - v[0] * u[1];
    }
    return 0.5 * fabs(a);
}

/* Clip the convex polygon p (n vertices) to the half-plane a x + b y <= c, in place;
 * returns the new count (Sutherland-Hodgman). */
#define AV_CLIP_MAX (4 + AV_CANDIDATES)
static int clip(double (*p)[2], int n, double a, double b, double c) {
    double out[AV_CLIP_MAX][2];
    int m = 0;
    for (int i = 0; i < n && m < AV_CLIP_MAX - 1; i++) {
        const double *u = p[i], *v = p[(i + 1) % n];
        double fu = a * u[0] + b * u[1] - c, fv = a * v[0] + b * v[1] - c;
        if (fu <= 0.0) {
            out[m][0] = u[0], out[m][1] = u[1], m++;
        }
        if ((fu < 0.0 && fv > 0.0) || (fu > 0.0 && fv < 0.0)) {
            double t = fu / (fu - fv);
            out[m][0] = u[0] + t * (v[0] - u[0]), out[m][1] = u[1] + t * (v[1] - u[1]), m++;
        }
    }
    memcpy(p, out, sizeof(double[2]) * (size_t)m);
    return m;
}

/* The free nodes cell c (under the free node j) moves with, and their shares: node k's
 * share is the area of the cell inside its section and nearer to k than to every other
 * node whose section reaches the cell (exact: the cell clipped to k's section, then to
 * the half-planes of those nodes), over the area the free nodes have. A cell inside one
 * section moves with that node alone, as in (55); one that straddles the sections of
 * neighbouring nodes pushes on each by the part it has there, so that a node's load is
 * the snow of its part of the section, not the whole cells whose centres fall in it
 * (between one cell less and one more as the grid slides under the nodes). Beyond
 * AV_TIE_MAX nodes the smallest shares go to j. */
static void tie_cell(const av_model *m, const node_index *ix, int c, int j, av_tie *t) {
    const double(*x)[3] = (const double(*)[3])m->x;
    double half = 0.5 * m->scene->net.contact_size_m, h2 = 0.5 * m->w_e,
           h3 = 0.5 * m->row_h[c % m->n3];
    double c2 = av_cell_x2(m, c), c3 = av_cell_x3(m, c);
    /* j first: a cell far wider than the mesh reaches more nodes than are looked at */
    int cand[AV_CANDIDATES] = {j}, nc = 1;
    double cx[AV_CANDIDATES] = {seen_from(m, x[j][1], c2)}; /* their x2 seen from the cell */
    int nf = index_near(ix, c2, half + h2);
    for (int q = 0; q < (nf < 0 ? m->net.n_nodes : nf) && nc < AV_CANDIDATES; q++) {
        int k = nf < 0 ? q : ix->found[q];
        double xk = seen_from(m, x[k][1], c2);
        if (k != j && fabs(xk - c2) < half + h2 && fabs(x[k][2] - c3) < half + h3) {
            cx[nc] = xk;
            cand[nc++] = k;
        }
    }
    int node[AV_CANDIDATES], n = 0;
    double area[AV_CANDIDATES], total = 0.0;
    for (int a = 0; a < nc; a++) {
        int k = cand[a];
        double lo2 = fmax(c2 - h2, cx[a] - half), hi2 = fmin(c2 + h2, cx[a] + half);
        double lo3 = fmax(c3 - h3, x[k][2] - half), hi3 = fmin(c3 + h3, x[k][2] + half);
        if (!(hi2 > lo2 && hi3 > lo3)) continue;
        double p[AV_CLIP_MAX][2] = {{lo2, lo3}, {hi2, lo3}, {hi2, hi3}, {lo2, hi3}};
        int np = 4;
        for (int b = 0; b < nc && np >= 3; b++) {
            int o = cand[b];
            if (o == k) continue;
            double d2 = cx[b] - cx[a], d3 = x[o][2] - x[k][2];
            double mid = 0.5 * (d2 * (cx[b] + cx[a]) + d3 * (x[o][2] + x[k][2]));
            np = clip(p, np, d2, d3, mid);
        }
        double ak = np >= 3 ? polygon_area((const double(*)[2])p, np) : 0.0;
        if (k == j) ak = fmax(ak, 1e-12 * h2 * h3); /* j holds the centre: never none */
        if (!(ak > 0.0) || (m->net.fixed[k] && k != j)) continue;
        node[n] = k, area[n++] = ak, total += ak;
    }
    /* the largest shares first, the rest given to j */
    for (int a = 1; a < n; a++)
        for (int b = a; b > 0 && area[b] > area[b - 1]; b--) {
            int tn = node[b];
            double ta = area[b];
            node[b] = node[b - 1], area[b] = area[b - 1];
            node[b - 1] = tn, area[b - 1] = ta;
        }
    int keep = n < AV_TIE_MAX ? n : AV_TIE_MAX, has_j = 0;
    for (int a = 0; a < keep; a++)
        has_j |= node[a] == j;
    if (!has_j) { /* j among the dropped: it takes the last kept place */
        int a = keep;
        while (node[a] != j)
            a++;
        node[keep - 1] = j, area[keep - 1] = area[a];
    }
    double kept = 0.0;
    for (int a = 0; a < keep; a++)
        kept += area[a];
    t->n = keep;
    for (int a = 0; a < keep; a++) {
        t->node[a] = node[a];
        t->w[a] = (area[a] + (node[a] == j ? total - kept : 0.0)) / total;
    }
}

double av_contact_x1(const av_model *m, int c, const double (*x)[3]) {
    const av_tie *t = &m->tie[c];
    double x1 = 0.0;
    for (int i = 0; i < t->n; i++)
        x1 += t->w[i] * x[t->node[i]][0];
    return x1;
}

static int held_by_node(const av_model *m, int c) {
    return m->blocked[c] == 2 || (!m->blocked[c] && m->contact[c] == AV_CELL_TOUCH);
}

/* Share of the held cell's extent [c - h/2, c + h/2] inside the section [x - s/2, x + s/2]. */
static double inside(double c, double h, double x, double half) {
    return overlap(c, h, x, half) / h;
}

/* Distance of face f to the edge of the section holding one of its cells, and the share
 * of its area the held snow really covers (the held cell overhangs the section across
 * the face's direction), or its grid distance and area when no section's edge lies
 * between its two cells. */
static void section_dist(const av_model *m, const av_face *f, double *dist, double *area) {
    *dist = f->dist0_m;
    *area = f->area0_m2;
    int ha = held_by_node(m, f->a), hb = held_by_node(m, f->b);
    if (ha == hb) return;
    int held = ha ? f->a : f->b, open = ha ? f->b : f->a, j = m->cell_node[held];
    if (m->blocked[open] || m->cell_node[open] == j) return;
    double half = 0.5 * m->scene->net.contact_size_m, free_gap, centre_gap, share;
    double xh = av_cell_x2(m, held), zh = av_cell_x3(m, held);
    if (f->kind == AV_FACE_SIDE) {
        /* the open cell's centre beside the held one's, across a periodic wrap too */
        double xo = xh + (open == f->b ? m->w_e : -m->w_e);
        free_gap = fabs(xo - seen_from(m, m->x[j][1], xh)) - half;
        centre_gap = m->w_e;
        share = inside(zh, m->row_h[held % m->n3], m->x[j][2], half);
    } else {
        double zo = av_cell_x3(m, open);
        free_gap = fabs(zo - m->x[j][2]) - half;
        centre_gap = fabs(zo - zh);
        share = inside(xh, m->w_e, seen_from(m, m->x[j][1], xh), half);
    }
    if (!(free_gap > 0.0)) return;
    *dist = av_wall_dist(f->dist0_m, free_gap, centre_gap);
    /* apertures under fixed nodes only: a moving node's section is often smaller than a
     * cell, and there the aperture starves the node's neighbours of the shear that holds
     * them (cases/example.json: largest tension 12 kN at 0.1 m cells instead of 4.6 kN,
     * 2.4 kN converged) */
    if (m->blocked[held] == 2) *area = f->area0_m2 * share;
}

/* Face distances from the contact sets: set at the start of a step; within the step a
 * face only gets its longer distance back (a cell released from its node), so that the
 * contact sets of the step's equilibria cannot cycle on the faces' stiffness. */
static void section_faces(av_model *m, int step_start) {
    for (int i = 0; i < m->n_faces; i++) {
        av_face *f = &m->faces[i];
        if (f->kind != AV_FACE_SIDE && f->kind != AV_FACE_UP) continue;
        double d, a;
        section_dist(m, f, &d, &a);
        f->dist_m = step_start ? d : fmax(f->dist_m, d);
        f->area_m2 = step_start ? a : fmax(f->area_m2, a);
    }
}

void av_contact_refresh(av_model *m) {
    if (!m->has_net) return;
    double t0 = av_now();
    double L = m->scene->length_m;
    node_index ix;
    index_build(m, (const double(*)[3])m->x, &ix);
    owners(m, &ix, (const double(*)[3])m->x, m->cell_owner);
    for (int c = 0; c < m->n_cells; c++) {
        if (m->blocked[c] == 1) continue; /* upstream of a pole */
        int j = m->cell_owner[c];
        int same = j >= 0 && j == m->cell_node[c];
        double front = L + m->u[c], x1 = 0.0;
        if (j >= 0 && !m->net.fixed[j]) {
            /* a cell in contact stays on the points of the net it met: its shares are those
             * of that moment (re-shared as the nodes move, its front would jump to another
             * point of the net, an impulse to the dynamic integrator) */
            if (!(same && m->contact[c] == AV_CELL_TOUCH)) tie_cell(m, &ix, c, j, &m->tie[c]);
            x1 = av_contact_x1(m, c, (const double(*)[3])m->x);
        }
        if (j < 0) {
            m->contact[c] = AV_CELL_FREE;
        } else if (m->net.fixed[j]) {
            m->blocked[c] = 2;
            m->contact[c] = AV_CELL_TOUCH;
        } else if (same && m->contact[c] == AV_CELL_TOUCH) {
            /* stays with its nodes (and its shares of them): the front closed its gap in
             * the step it met them */
            m->gap[c] = fmax(0.0, x1 - front);
        } else if (same && m->contact[c] == AV_CELL_PASSED) {
            /* still through the mesh */
        } else if (front > x1 + AV_CONTACT_EPS_M && !same && m->contact[c] != AV_CELL_TOUCH) {
            m->contact[c] = AV_CELL_PASSED;
        } else if (front >= x1 - AV_CONTACT_EPS_M) {
            m->contact[c] = AV_CELL_TOUCH;
            m->gap[c] = fmax(0.0, x1 - front);
        } else {
            m->contact[c] = AV_CELL_UNDER;
        }
        m->cell_node[c] = j;
    }
    index_free(&ix);
    section_faces(m, 1);
    m->fx_time[AV_FX_CONTACT] += av_now() - t0;
}

int av_contact_update(av_model *m, const double *cell_force) {
    if (!m->has_net) return 0;
    double t0 = av_now();
    double L = m->scene->length_m, tiny = 1e-12 * m->force_scale;
    int changes = 0;
    for (int c = 0; c < m->n_cells; c++) {
        if (m->blocked[c]) continue;
        if (m->contact[c] == AV_CELL_TOUCH && cell_force[c] < -tiny) {
            m->contact[c] = AV_CELL_UNDER;
            changes++;
        } else if (m->contact[c] == AV_CELL_UNDER) {
            double x1 = av_contact_x1(m, c, (const double(*)[3])m->x);
            double dx1 = av_contact_x1(m, c, (const double(*)[3])m->dx);
            if (L + m->u[c] + m->du[c] >= x1 + dx1 + AV_CONTACT_EPS_M) {
                m->contact[c] = AV_CELL_TOUCH;
                m->gap[c] = x1 - (L + m->u[c]);
                changes++;
            }
        }
    }
    if (changes > 0) section_faces(m, 0);
    m->fx_time[AV_FX_CONTACT] += av_now() - t0;
    return changes;
}

int av_contact_cells_under(av_model *m) {
    if (!m->has_net) return 0;
    int n = 0;
    node_index ix;
    index_build(m, (const double(*)[3])m->x, &ix);
    owners(m, &ix, (const double(*)[3])m->x, m->cell_owner);
    for (int c = 0; c < m->n_cells; c++)
        if (m->cell_owner[c] >= 0) n++;
    index_free(&ix);
    return n;
}
