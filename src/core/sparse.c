/*
 * sparse.c — the scene's symmetric tangent as one sparse matrix and its Cholesky factor
 * (DESIGN.md section 6, "known remedies": the Newton step solves (K + lambda D) dx = r).
 *
 * CHOLMOD (SuiteSparse) does the work: L L^T with its own fill-reducing ordering (AMD or
 * METIS, whichever fills less). The factor is simplicial: Debian's CHOLMOD opens an OpenMP
 * region per supernode, and its supernodal factor was slower on every scene measured (the
 * example 5.4 s against 2.6 s, a periodic row of 32 spans 18 s against 11 s). The matrix keeps its
 * lower triangle in compressed columns (CHOLMOD then transposes it once per factorisation, not
 * twice). Its pattern is given once per set of unknowns (the contacts change it, between solves)
 * and analysed only when it differs from the pattern analysed last; values are then added entry by
 * entry into that pattern, and a factorisation whose values are bitwise those of the factor held is
 * skipped (linear bonds, no ground face changing between stick and slip, the same regularisation):
 * the solve is that of a fresh factor.
 *
 * Values are added in the order the pattern's pairs were given (the caller's visit of its
 * couplings): each pair's place in the matrix is found once per pattern, and a value that
 * comes in that order takes it at once; one out of order is found by bisection in its
 * column. The caller may key a pattern (a hash of what it depends on) and skip building it
 * while the key holds.
 *
 * A factor can also be changed by a few rank-one terms without factoring again (CHOLMOD's
 * Modify module, cholmod_updown: the factor becomes L D L^T, and the next factorisation
 * makes it L L^T again): the Newton step's predicted wires (newton.c) each add one.
 *
 * One av_sparse, with its own cholmod_common, belongs to one solver's scratch (av_work):
 * never shared between threads.
 */
#include <stdlib.h>
#include <string.h>

#include <cholmod.h>

#include "model.h"

struct av_sparse {
    cholmod_common c;
    int started;
    int n;                  /* unknowns of the pattern being built or held */
    long len, cap;          /* pairs (i <= j) collected for the next pattern */
    int (*pair)[2];         /* pairs as (row, column), row >= column */
    int *cp, *ci;           /* the pairs' pattern in compressed columns */
    cholmod_sparse *a;      /* the matrix: lower triangle, sorted columns */
    cholmod_factor *l;      /* its symbolic analysis, then its numeric factor */
    double *factored;       /* the values l was factored from, NULL if none or changed */
    int held;               /* l holds a numeric factor that solves may use */
    int changed;            /* l was updated since it was factored */
    double flops;           /* a factorisation's work: the sum of L's column counts squared */
    unsigned char *seen;    /* per column of L, for the work of an update */
    int *inv;               /* inverse of L's fill-reducing permutation */
    cholmod_dense *b, *x;   /* right-hand side and solution */
    cholmod_dense *y, *e;   /* cholmod_solve2's workspace */
    unsigned long long key; /* the caller's key of the pattern held, if keyed */
    int keyed;
    long *slot;  /* slot[k]: where in a->x the k-th pair of the pattern goes */
    long cursor; /* pairs added since av_sparse_zero */
};

av_sparse *av_sparse_new(void) {
    av_sparse *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    if (!cholmod_start(&s->c)) {
        free(s);
        return NULL;
    }
    s->started = 1;
    s->c.print = 0; /* the solver library writes nothing: statuses are returned */
    s->c.supernodal = CHOLMOD_SIMPLICIAL; /* see above */
    s->c.final_ll = 1;                    /* L L^T, not L D L^T */
    s->c.quick_return_if_not_posdef = 1;
    return s;
}

static void drop_matrix(av_sparse *s) {
    cholmod_free_sparse(&s->a, &s->c);
    cholmod_free_factor(&s->l, &s->c);
    cholmod_free_dense(&s->b, &s->c);
    cholmod_free_dense(&s->x, &s->c);
    cholmod_free_dense(&s->y, &s->c);
    cholmod_free_dense(&s->e, &s->c);
    free(s->factored);
    s->factored = NULL;
    s->held = 0;
    s->keyed = 0;
}

void av_sparse_free(av_sparse *s) {
    if (!s) return;
    drop_matrix(s);
    free(s->pair);
    free(s->slot);
    free(s->seen);
    free(s->inv);
    free(s->cp);
    free(s->ci);
    if (s->started) cholmod_finish(&s->c);
    free(s);
}

void av_sparse_pattern_begin(av_sparse *s, int n) {
    s->n = n;
    s->len = 0;
    s->keyed = 0;
}

int av_sparse_keyed(const av_sparse *s, int n, unsigned long long key) {
    return s->a && s->keyed && s->n == n && s->key == key;
}

void av_sparse_set_key(av_sparse *s, unsigned long long key) {
    s->key = key;
    s->keyed = s->a != NULL;
}

int av_sparse_pattern_add(av_sparse *s, int i, int j) {
    if (s->len == s->cap) {
        long cap = s->cap ? 2 * s->cap : 4096;
        int(*p)[2] = realloc(s->pair, sizeof *p * (size_t)cap);
        if (!p) return AV_ENOMEM;
        s->pair = p;
        s->cap = cap;
    }
    s->pair[s->len][0] = i > j ? i : j;
    s->pair[s->len++][1] = i > j ? j : i;
    return AV_OK;
}

/* Sorts v[0..n) ascending: insertion, a column holds a few tens of rows at most. */
static void sort_rows(int *v, int n) {
    for (int i = 1; i < n; i++) {
        int x = v[i], j = i - 1;
        while (j >= 0 && v[j] > x) {
            v[j + 1] = v[j];
            j--;
        }
        v[j + 1] = x;
    }
}

/* The collected pairs as compressed columns into s->cp, s->ci (sorted, unique, the diagonal
 * included): a counting sort by column, then each column's rows sorted. */
static int compress(av_sparse *s) {
    int n = s->n;
    long total = s->len + n;
    int *cp = realloc(s->cp, sizeof(int) * ((size_t)n + 2));
    if (cp) s->cp = cp;
    int *ci = cp ? realloc(s->ci, sizeof(int) * (size_t)(total + 1)) : NULL;
    if (!ci) return AV_ENOMEM;
    s->ci = ci;
    memset(cp, 0, sizeof(int) * ((size_t)n + 2));
    for (long k = 0; k < s->len; k++)
        cp[s->pair[k][1] + 2]++;
    for (int col = 0; col < n; col++)
        cp[col + 2]++; /* the diagonal: the regularisation puts it in */
    for (int col = 0; col < n; col++)
        cp[col + 2] += cp[col + 1];
    for (int col = 0; col < n; col++)
        ci[cp[col + 1]++] = col;
    for (long k = 0; k < s->len; k++)
        ci[cp[s->pair[k][1] + 1]++] = s->pair[k][0];
    /* cp[col] .. cp[col + 1] now bound column col: sort it and drop repeats in place */
    int out = 0;
    for (int col = 0, from = 0; col < n; col++) {
        int to = cp[col + 1];
        sort_rows(ci + from, to - from);
        cp[col] = out;
        for (int k = from; k < to; k++)
            if (k == from || ci[k] != ci[k - 1]) ci[out++] = ci[k];
        from = to;
    }
    cp[n] = out;
    return AV_OK;
}

/* Position of (row, col) in the matrix's arrays, -1 when outside the pattern. */
static long position(const av_sparse *s, int row, int col) {
    const int *p = s->a->p, *ri = s->a->i;
    int lo = p[col], hi = p[col + 1] - 1;
    while (lo <= hi) { /* the column's rows are sorted */
        int mid = lo + (hi - lo) / 2;
        if (ri[mid] == row) return mid;
        if (ri[mid] < row)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

/* Where each pair of the pattern goes: values added in the order the pattern was given
 * (the caller's usual order) take their slot at once, with no search. */
static int place_pairs(av_sparse *s) {
    long *slot = realloc(s->slot, sizeof(long) * (size_t)(s->len + 1));
    if (!slot) return AV_ENOMEM;
    s->slot = slot;
    for (long k = 0; k < s->len; k++)
        slot[k] = position(s, s->pair[k][0], s->pair[k][1]);
    return AV_OK;
}

int av_sparse_pattern_end(av_sparse *s) {
    int n = s->n;
    if (compress(s) != AV_OK) return AV_ENOMEM;
    size_t nnz = (size_t)s->cp[n];
    if (s->a && (int)s->a->ncol == n && !memcmp(s->a->p, s->cp, sizeof(int) * ((size_t)n + 1)) &&
        !memcmp(s->a->i, s->ci, sizeof(int) * nnz))
        return place_pairs(s); /* the pattern analysed last: its factor holds */
    drop_matrix(s);
    s->a = cholmod_allocate_sparse((size_t)n, (size_t)n, nnz, 1, 1, -1, CHOLMOD_REAL, &s->c);
    s->b = cholmod_zeros((size_t)n, 1, CHOLMOD_REAL, &s->c);
    if (!s->a || !s->b) return AV_ENOMEM;
    memcpy(s->a->p, s->cp, sizeof(int) * ((size_t)n + 1));
    memcpy(s->a->i, s->ci, sizeof(int) * nnz);
    memset(s->a->x, 0, sizeof(double) * nnz);
    s->l = cholmod_analyze(s->a, &s->c);
    if (!s->l) return AV_ENOMEM;
    const int *count = s->l->ColCount;
    s->flops = 0.0;
    for (int j = 0; j < n; j++)
        s->flops += (double)count[j] * count[j];
    unsigned char *seen = realloc(s->seen, (size_t)n + 1);
    if (seen) s->seen = seen;
    int *inv = seen ? realloc(s->inv, sizeof(int) * ((size_t)n + 1)) : NULL;
    if (!inv) return AV_ENOMEM;
    s->inv = inv;
    const int *perm = s->l->Perm;
    for (int q = 0; q < n; q++)
        inv[perm[q]] = q;
    return place_pairs(s);
}

void av_sparse_zero(av_sparse *s) {
    memset(s->a->x, 0, sizeof(double) * (size_t)((int *)s->a->p)[s->n]);
    s->cursor = 0;
}

int av_sparse_add(av_sparse *s, int i, int j, double v) {
    int row = i > j ? i : j, col = i > j ? j : i;
    long k = s->cursor;
    if (k < s->len && s->pair[k][0] == row && s->pair[k][1] == col) {
        s->cursor++; /* the pattern's next pair: its slot is known */
        ((double *)s->a->x)[s->slot[k]] += v;
        return AV_OK;
    }
    long at = position(s, row, col);
    if (at < 0) return AV_ENOCONV; /* not in the pattern: the caller's pattern missed a coupling */
    ((double *)s->a->x)[at] += v;
    return AV_OK;
}

int av_sparse_factor(av_sparse *s) {
    size_t nnz = (size_t)((int *)s->a->p)[s->n];
    if (s->factored && !memcmp(s->factored, s->a->x, sizeof(double) * nnz)) return AV_OK;
    free(s->factored);
    s->factored = NULL;
    s->held = 0;
    if (s->changed) {
        /* back to the symbolic factor: factoring into one updated leaves L unpacked, and
         * the factorisation slower */
        if (!cholmod_change_factor(CHOLMOD_PATTERN, 1, 0, 1, 1, s->l, &s->c)) return AV_ENOMEM;
        s->changed = 0;
    }
    if (!cholmod_factorize(s->a, s->l, &s->c)) return AV_ENOMEM;
    if (s->c.status == CHOLMOD_NOT_POSDEF || s->l->minor < (size_t)s->n) return AV_ENOCONV;
    if (s->c.status != CHOLMOD_OK) return AV_ENOMEM;
    s->factored = malloc(sizeof(double) * (nnz + 1));
    if (!s->factored) return AV_ENOMEM;
    memcpy(s->factored, s->a->x, sizeof(double) * nnz);
    s->held = 1;
    return AV_OK;
}

/* The work of updating L by C (rows in L's order): each column of C changes the columns of
 * L on the path up the elimination tree from its first row, CHOLMOD takes the columns
 * together, so about k times the column counts over the union of the paths. An update
 * whose work is above AV_SPARSE_UPDATE_MAX times a factorisation's (the sum of the column
 * counts squared) is not made: on the periodic rows of bench/rows.py at draft, the 32-span
 * row took 9.4 s of CPU updating always, 7.6 s factoring again always, 6.2 s with the
 * bound at 4 (6.3-6.4 s at 2 to 16, 7.8 s at 0.25); the example 0.77 s at 2 to 16. */
#define AV_SPARSE_UPDATE_MAX 4.0

static double update_work(av_sparse *s, const cholmod_sparse *c) {
    const int *lp = s->l->p, *li = s->l->i, *lnz = s->l->nz, *cp = c->p, *ci = c->i;
    int n = s->n, k = (int)c->ncol;
    double work = 0.0;
    memset(s->seen, 0, (size_t)n);
    for (int j = 0; j < k; j++)
        for (int q = cp[j]; q < cp[j + 1]; q++)
            for (int col = ci[q]; col >= 0 && !s->seen[col];) {
                s->seen[col] = 1;
                work += lnz[col];
                col = lnz[col] > 1 ? li[lp[col] + 1] : -1; /* its parent */
            }
    return work * k;
}

int av_sparse_updown(av_sparse *s, int update, int k, const int *p, const int *i, const double *x) {
    if (!s->held) return AV_ENOCONV;
    if (k == 0) return AV_OK;
    /* the factor is no longer that of the matrix's values: the next factor() factors */
    free(s->factored);
    s->factored = NULL;
    int n = s->n, *inv = s->inv;
    cholmod_sparse *c =
        cholmod_allocate_sparse((size_t)n, (size_t)k, (size_t)p[k], 1, 1, 0, CHOLMOD_REAL, &s->c);
    if (!c) return AV_ENOMEM;
    /* C's rows in the factor's order (L L^T factors P A P^T), each column sorted, repeats
     * summed */
    int *cp = c->p, *ci = c->i, out = 0;
    double *cx = c->x;
    for (int j = 0; j < k; j++) {
        cp[j] = out;
        for (int q = p[j]; q < p[j + 1]; q++) {
            int row = inv[i[q]], at = out;
            while (at > cp[j] && ci[at - 1] > row)
                at--;
            if (at > cp[j] && ci[at - 1] == row) {
                cx[at - 1] += x[q];
                continue;
            }
            memmove(ci + at + 1, ci + at, sizeof(int) * (size_t)(out - at));
            memmove(cx + at + 1, cx + at, sizeof(double) * (size_t)(out - at));
            ci[at] = row;
            cx[at] = x[q];
            out++;
        }
    }
    cp[k] = out;
    if (update_work(s, c) > AV_SPARSE_UPDATE_MAX * s->flops) {
        /* many columns whose paths up L's elimination tree span a long row: factoring
         * again is cheaper */
        cholmod_free_sparse(&c, &s->c);
        return AV_ENOCONV;
    }
    s->changed = 1;
    int ok = cholmod_updown(update, c, s->l, &s->c) && s->c.status == CHOLMOD_OK;
    cholmod_free_sparse(&c, &s->c);
    /* the factor is L D L^T now, D on L's diagonal: a downdate past definiteness leaves a
     * pivot that is not positive, which cholmod_updown does not report */
    const int *lp = s->l->p;
    const double *lx = s->l->x;
    for (int j = 0; ok && j < n; j++)
        ok = s->l->is_ll || lx[lp[j]] > 0.0;
    if (ok) return AV_OK;
    s->held = 0;
    return s->c.status == CHOLMOD_OUT_OF_MEMORY ? AV_ENOMEM : AV_ENOCONV;
}

int av_sparse_solve(av_sparse *s, const double *r, double *x) {
    if (!s->held) return AV_ENOCONV;
    memcpy(s->b->x, r, sizeof(double) * (size_t)s->n);
    if (!cholmod_solve2(CHOLMOD_A, s->l, s->b, NULL, &s->x, NULL, &s->y, &s->e, &s->c))
        return AV_ENOMEM;
    memcpy(x, s->x->x, sizeof(double) * (size_t)s->n);
    return AV_OK;
}
