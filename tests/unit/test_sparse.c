/*
 * test_sparse.c — the tangent's sparse Cholesky (src/core/sparse.c): solutions against
 * GSL's dense Cholesky of the same matrix (an independent factorisation), a pattern that
 * is kept while it holds and analysed anew when it changes, the refactorisation skipped
 * for equal values, a factor changed by rank-one terms (update and downdate) against the
 * dense factor of the changed matrix, and the errors: a pair outside the pattern, a matrix
 * that is not positive definite, a solve without a factor.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <gsl/gsl_linalg.h>
#include <math.h>
#include <stdlib.h>

#include "../../src/core/model.h"

/* A ring of n unknowns (a periodic row: i couples to i + 1 and n - 1 to 0) with a coupling
 * to i + stride as well, each coupling of stiffness k between its two unknowns, and a
 * diagonal ground spring g: symmetric, positive definite for g > 0. */
typedef struct ring {
    int n, stride;
    double k, g;
} ring;

static void ring_pairs(const ring *r, void (*f)(void *, int, int, double), void *ctx) {
    for (int i = 0; i < r->n; i++) {
        int nb[2] = {(i + 1) % r->n, (i + r->stride) % r->n};
        for (int q = 0; q < 2; q++) {
            f(ctx, i, i, r->k);
            f(ctx, nb[q], nb[q], r->k);
            f(ctx, i, nb[q], -r->k);
        }
        f(ctx, i, i, r->g);
    }
}

static void add_sparse(void *ctx, int i, int j, double v) {
    assert_int_equal(av_sparse_add(ctx, i, j, v), AV_OK);
}

static void add_pattern(void *ctx, int i, int j, double v) {
    (void)v;
    assert_int_equal(av_sparse_pattern_add(ctx, i, j), AV_OK);
}

typedef struct dense {
    gsl_matrix *a;
} dense;

static void add_dense(void *ctx, int i, int j, double v) {
    gsl_matrix *a = ((dense *)ctx)->a;
    *gsl_matrix_ptr(a, (size_t)i, (size_t)j) += v;
    if (i != j) *gsl_matrix_ptr(a, (size_t)j, (size_t)i) += v;
}

/* The largest difference between s's solution for b and GSL's dense Cholesky solution
 * with a (factored in place), relative to the solution's size. */
static double dense_error(av_sparse *s, gsl_matrix *a, double *b) {
    size_t n = a->size1;
    double *x = malloc(sizeof(double) * n);
    assert_int_equal(av_sparse_solve(s, b, x), AV_OK);
    gsl_vector_view bv = gsl_vector_view_array(b, n);
    gsl_vector *xd = gsl_vector_alloc(n);
    assert_int_equal(gsl_linalg_cholesky_decomp1(a), 0);
    assert_int_equal(gsl_linalg_cholesky_solve(a, &bv.vector, xd), 0);
    double worst = 0.0, scale = 0.0;
    for (size_t i = 0; i < n; i++) {
        worst = fmax(worst, fabs(x[i] - gsl_vector_get(xd, i)));
        scale = fmax(scale, fabs(gsl_vector_get(xd, i)));
    }
    gsl_vector_free(xd);
    free(x);
    return worst / scale;
}

/* Factor the ring with s (pattern first, unless keep) and solve for b; compare with GSL. */
static void check_ring(av_sparse *s, const ring *r, int pattern) {
    int n = r->n;
    if (pattern) {
        av_sparse_pattern_begin(s, n);
        ring_pairs(r, add_pattern, s);
        assert_int_equal(av_sparse_pattern_end(s), AV_OK);
    }
    av_sparse_zero(s);
    ring_pairs(r, add_sparse, s);
    assert_int_equal(av_sparse_factor(s), AV_OK);
    double *b = malloc(sizeof(double) * (size_t)n);
    for (int i = 0; i < n; i++)
        b[i] = sin(1.0 + i) + (i % 3);
    dense d = {gsl_matrix_calloc((size_t)n, (size_t)n)};
    ring_pairs(r, add_dense, &d);
    assert_true(dense_error(s, d.a, b) <= 1e-10);
    gsl_matrix_free(d.a);
    free(b);
}

static void test_solves_as_dense_cholesky(void **state) {
    (void)state;
    av_sparse *s = av_sparse_new();
    assert_non_null(s);
    ring r = {200, 17, 3.0, 1e-3}; /* stiff couplings, a weak ground: badly conditioned */
    check_ring(s, &r, 1);
    /* the same pattern, new values: the factor is recomputed, the analysis kept */
    r.k = 40.0;
    check_ring(s, &r, 1);
    /* values only, no new pattern */
    r.g = 2.0;
    check_ring(s, &r, 0);
    /* another pattern (other couplings, other size): analysed anew */
    ring q = {150, 5, 1.0, 0.5};
    check_ring(s, &q, 1);
    av_sparse_free(s);
}

/* Equal values keep the factor: the solve is that of the factor already held. */
static void test_equal_values_keep_the_factor(void **state) {
    (void)state;
    av_sparse *s = av_sparse_new();
    ring r = {50, 7, 1.0, 0.1};
    check_ring(s, &r, 1);
    check_ring(s, &r, 1); /* same pattern and values: factor skipped, same solution */
    av_sparse_free(s);
}

/* Fills a 3 x 3 chain [[4, 1, 0], [1, 4, 1], [0, 1, 4]] whose pattern was given as
 * (0, 1), (1, 2): in the pattern's order (each value takes its slot at once), or in
 * another (each found by its row), the same matrix. */
static void fill_chain(av_sparse *s, int in_order) {
    av_sparse_zero(s);
    if (in_order) {
        assert_int_equal(av_sparse_add(s, 0, 1, 1.0), AV_OK);
        assert_int_equal(av_sparse_add(s, 2, 1, 1.0), AV_OK);
    } else {
        assert_int_equal(av_sparse_add(s, 1, 2, 1.0), AV_OK);
        assert_int_equal(av_sparse_add(s, 1, 0, 1.0), AV_OK);
    }
    for (int i = 0; i < 3; i++)
        assert_int_equal(av_sparse_add(s, i, i, 4.0), AV_OK);
}

/* The caller's key names the pattern held until another is begun; values come in any
 * order. */
static void test_keys_and_any_order(void **state) {
    (void)state;
    av_sparse *s = av_sparse_new();
    assert_false(av_sparse_keyed(s, 3, 42));
    av_sparse_pattern_begin(s, 3);
    assert_int_equal(av_sparse_pattern_add(s, 0, 1), AV_OK);
    assert_int_equal(av_sparse_pattern_add(s, 1, 2), AV_OK);
    assert_int_equal(av_sparse_pattern_end(s), AV_OK);
    assert_false(av_sparse_keyed(s, 3, 42)); /* no key given */
    av_sparse_set_key(s, 42);
    assert_true(av_sparse_keyed(s, 3, 42));
    assert_false(av_sparse_keyed(s, 3, 43));
    assert_false(av_sparse_keyed(s, 4, 42));
    double b[3] = {1, 2, 3}, x1[3], x2[3];
    fill_chain(s, 1);
    assert_int_equal(av_sparse_factor(s), AV_OK);
    assert_int_equal(av_sparse_solve(s, b, x1), AV_OK);
    fill_chain(s, 0);
    assert_int_equal(av_sparse_factor(s), AV_OK);
    assert_int_equal(av_sparse_solve(s, b, x2), AV_OK);
    for (int i = 0; i < 3; i++)
        assert_true(x1[i] == x2[i]);
    /* 4 x1 + x2 = 1, x1 + 4 x2 + x3 = 2, x2 + 4 x3 = 3 */
    assert_true(fabs(4 * x1[0] + x1[1] - 1) < 1e-12 && fabs(x1[1] + 4 * x1[2] - 3) < 1e-12);
    av_sparse_pattern_begin(s, 3);
    assert_false(av_sparse_keyed(s, 3, 42)); /* a new pattern is being given */
    av_sparse_free(s);
}

/* C's columns for the update test: (row, value) pairs, a column ending at row -1. */
typedef struct term {
    int row[4];
    double v[4];
} term;

/* The relative difference between s's solution and the dense Cholesky solution of the ring
 * plus sign times the terms' c c^T (dense_error). */
static double updown_error(av_sparse *s, const ring *r, const term *t, int nt, double sign) {
    int n = r->n;
    dense d = {gsl_matrix_calloc((size_t)n, (size_t)n)};
    ring_pairs(r, add_dense, &d);
    for (int k = 0; k < nt; k++)
        for (int p = 0; p < 4 && t[k].row[p] >= 0; p++)
            for (int q = 0; q < 4 && t[k].row[q] >= 0; q++)
                *gsl_matrix_ptr(d.a, (size_t)t[k].row[p], (size_t)t[k].row[q]) +=
                    sign * t[k].v[p] * t[k].v[q];
    double *b = malloc(sizeof(double) * (size_t)n);
    for (int i = 0; i < n; i++)
        b[i] = cos(0.5 * i) + 1.0;
    double err = dense_error(s, d.a, b);
    gsl_matrix_free(d.a);
    free(b);
    return err;
}

/* Terms t[from .. to) as the compressed columns av_sparse_updown takes. */
static int updown(av_sparse *s, int update, const term *t, int from, int to) {
    int p[8] = {0}, i[32];
    double x[32];
    for (int k = from; k < to; k++) {
        int at = p[k - from];
        for (int q = 0; q < 4 && t[k].row[q] >= 0; q++, at++) {
            i[at] = t[k].row[q];
            x[at] = t[k].v[q];
        }
        p[k - from + 1] = at;
    }
    return av_sparse_updown(s, update, to - from, p, i, x);
}

/* A factor changed by rank-one terms inside the pattern solves as the changed matrix's own
 * factor; taking a term back off solves as before it; the next factorisation of new values
 * is that of a fresh factor. */
static void test_update_and_downdate(void **state) {
    (void)state;
    av_sparse *s = av_sparse_new();
    ring r = {120, 17, 3.0, 1e-2};
    /* a wire's term between unknowns coupled in the ring (i, i + 1 and i, i + 17), one
     * with a row given twice (its values summed) */
    const term t[3] = {{{3, 4, -1, -1}, {2.0, -2.0, 0, 0}},
                       {{10, 27, 10, -1}, {1.5, -4.0, 1.0, 0}},
                       {{119, 0, -1, -1}, {-30.0, 30.0, 0, 0}}};
    double b[120], x[120];
    for (int i = 0; i < 120; i++)
        b[i] = 1.0;
    check_ring(s, &r, 1);
    assert_int_equal(updown(s, 1, t, 0, 3), AV_OK);
    assert_true(updown_error(s, &r, t, 3, 1.0) <= 1e-10);
    assert_int_equal(updown(s, 0, t, 2, 3), AV_OK); /* the third off again */
    assert_true(updown_error(s, &r, t, 2, 1.0) <= 1e-10);
    /* the same values factored again: not skipped, since the factor was changed */
    check_ring(s, &r, 0);
    r.k = 7.0;
    check_ring(s, &r, 0);
    /* a downdate past definiteness: refused, and nothing is held to solve with */
    const term big = {{5, -1, -1, -1}, {1e3, 0, 0, 0}};
    assert_int_equal(updown(s, 0, &big, 0, 1), AV_ENOCONV);
    assert_int_equal(av_sparse_solve(s, b, x), AV_ENOCONV);
    assert_int_equal(updown(s, 1, t, 0, 1), AV_ENOCONV); /* no factor to change */
    check_ring(s, &r, 0);
    av_sparse_free(s);
}

static void test_errors(void **state) {
    (void)state;
    av_sparse *s = av_sparse_new();
    av_sparse_pattern_begin(s, 3);
    assert_int_equal(av_sparse_pattern_add(s, 0, 1), AV_OK);
    assert_int_equal(av_sparse_pattern_end(s), AV_OK);
    double b[3] = {1, 2, 3}, x[3];
    assert_int_equal(av_sparse_solve(s, b, x), AV_ENOCONV); /* nothing factored yet */
    av_sparse_zero(s);
    assert_int_equal(av_sparse_add(s, 0, 2, 1.0), AV_ENOCONV); /* (0, 2) is not in the pattern */
    /* indefinite: diag(1, 1, -1) with a coupling */
    assert_int_equal(av_sparse_add(s, 0, 0, 1.0), AV_OK);
    assert_int_equal(av_sparse_add(s, 1, 1, 1.0), AV_OK);
    assert_int_equal(av_sparse_add(s, 2, 2, -1.0), AV_OK);
    assert_int_equal(av_sparse_add(s, 1, 0, 0.5), AV_OK);
    assert_int_equal(av_sparse_factor(s), AV_ENOCONV);
    assert_int_equal(av_sparse_solve(s, b, x), AV_ENOCONV);
    /* made definite, it factors and solves */
    av_sparse_zero(s);
    av_sparse_add(s, 0, 0, 2.0);
    av_sparse_add(s, 1, 1, 2.0);
    av_sparse_add(s, 2, 2, 4.0);
    av_sparse_add(s, 0, 1, 1.0);
    assert_int_equal(av_sparse_factor(s), AV_OK);
    assert_int_equal(av_sparse_solve(s, b, x), AV_OK);
    /* [[2, 1], [1, 2]] x = [1, 2]: x = [0, 1]; 4 x2 = 3 */
    assert_true(fabs(x[0]) < 1e-14 && fabs(x[1] - 1.0) < 1e-14 && fabs(x[2] - 0.75) < 1e-14);
    av_sparse_free(s);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_solves_as_dense_cholesky),
        cmocka_unit_test(test_equal_values_keep_the_factor),
        cmocka_unit_test(test_keys_and_any_order),
        cmocka_unit_test(test_update_and_downdate),
        cmocka_unit_test(test_errors),
    };
    return cmocka_run_group_tests_name("sparse", tests, NULL, NULL);
}
