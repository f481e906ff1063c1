/*
 * law_failure.c — bond failure (4) inside a step: a direction whose trial local stress
 * reaches sigma_f breaks for good (lambda = 0); compression never breaks a bond; no bond
 * is ever created. Breaking lowers phi, and the localisation (17) of the step's strain
 * increment with it, so the step is recomputed after each round of failures.
 *
 * Linear points look at directions only when the bound max_n K n.H.n = K |H| (the
 * largest eigenvalue of a symmetric tensor with only its 12 and 13 entries set is
 * sqrt(H12^2 + H13^2)) reaches sigma_f. Non-linear points skip the Newton solve of a
 * direction whose elastic predictor stays below sigma_f (the backward Euler root lies
 * between 0 and the predictor).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "law_internal.h"

static int ensure_lambda(const av_law *law, av_point *p) {
    if (p->lambda) return AV_OK;
    p->lambda = malloc((size_t)law->quad->n);
    if (!p->lambda) return AV_ENOMEM;
    memset(p->lambda, 1, (size_t)law->quad->n);
    return AV_OK;
}

/* Flag direction i broken. Returns AV_OK or AV_ENOMEM. */
static int break_bond(const av_law *law, av_point *p, int i) {
    if (ensure_lambda(law, p) != AV_OK) return AV_ENOMEM;
    p->lambda[i] = 0;
    if (p->sig) p->sig[i] = 0.0;
    return AV_OK;
}

/* One round for a linear point; returns bonds broken or -AV_ENOMEM. */
static int round_linear(const av_law *law, av_point *p, double d12, double d13, double dt_s) {
    double h[2];
    av_linear_history(law, p, d12, d13, dt_s, h, NULL);
    const double h12 = h[0], h13 = h[1];
    const double k = law->ice.young_pa, sf = law->ice.failure_stress_pa;
    if (k * hypot(h12, h13) < sf) return 0;
    const av_quad *q = law->quad;
    int broken = 0;
    for (int i = 0; i < q->n; i++) {
        if (p->lambda && !p->lambda[i]) continue;
        if (k * av_dir_strain(q->dir[i], h12, h13) >= sf) {
            if (break_bond(law, p, i) != AV_OK) return -AV_ENOMEM;
            broken++;
        }
    }
    return broken;
}

/* One round for a non-linear point; returns bonds broken or -AV_ENOMEM. */
static int round_viscous(const av_law *law, av_point *p, double d12, double d13, double dt_s) {
    const av_quad *q = law->quad;
    const double k = law->ice.young_pa, sf = law->ice.failure_stress_pa;
    const double loc = law->beta0 * p->phi;
    int broken = 0;
    unsigned char *flag = NULL;
    /* decide every direction against the same phi before flagging any */
    for (int i = 0; i < q->n; i++) {
        if (p->lambda && !p->lambda[i]) continue;
        double dsdb, b = p->sig[i] + k * loc * av_dir_strain(q->dir[i], d12, d13);
        if (b < sf) continue;
        double s = av_bond_backward_euler(b, k * dt_s, law->ice.viscosity_pa_s, law->ice.exponent,
                                          p->sig[i], &dsdb);
        if (s < sf) continue;
        if (!flag) {
            flag = calloc((size_t)q->n, 1);
            if (!flag) return -AV_ENOMEM;
        }
        flag[i] = 1;
        broken++;
    }
    for (int i = 0; flag && i < q->n; i++) {
        if (flag[i] && break_bond(law, p, i) != AV_OK) {
            broken = -AV_ENOMEM;
            break;
        }
    }
    free(flag);
    return broken;
}

int av_point_break(const av_law *law, av_point *p, double d12, double d13, double dt_s) {
    if (isinf(law->ice.failure_stress_pa)) return 0;
    int total = 0;
    for (;;) {
        int n = av_law_linear(law) ? round_linear(law, p, d12, d13, dt_s)
                                   : round_viscous(law, p, d12, d13, dt_s);
        if (n < 0) {
            av_point_refresh_bonds(law, p); /* keep phi and A in step with lambda */
            return n;
        }
        if (n == 0) break;
        total += n;
        av_point_refresh_bonds(law, p);
    }
    return total;
}
