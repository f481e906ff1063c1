/*
 * law_internal.h — what the files of the snow law (rve.c, quadrature.c, law*.c) share
 * and nobody else needs.
 */
#ifndef AVANET_LAW_INTERNAL_H
#define AVANET_LAW_INTERNAL_H

#include "avanet/law.h"

/* M_PI is not in strict C11 / POSIX. */
#define AV_PI 3.14159265358979323846

/** 1 when the bonds are linear Maxwell bonds (exponent 1): no per-direction state. */
static inline int av_law_linear(const av_law *law) {
    return law->ice.exponent == 1.0;
}

/** Local strain per unit macro strain: n.E.n with only E12 = E21 and E13 = E31 set. */
static inline double av_dir_strain(const double n[3], double e12, double e13) {
    return 2.0 * n[0] * (n[1] * e12 + n[2] * e13);
}

/** Recompute phi and the A components of p from its lambda flags (law.c). */
void av_point_refresh_bonds(const av_law *law, av_point *p);

/**
 * End-of-step history tensor (h12, h13) of a linear point under a step (law.c), with
 * p's current phi; *gain (may be NULL) is the Maxwell gain (1 - e^{-dt/tau}) tau/dt.
 */
void av_linear_history(const av_law *law, const av_point *p, double d12, double d13, double dt_s,
                       double h[2], double *gain);

/**
 * Backward Euler step of the local law (3) for one bond (law_viscous.c): solve
 * (s - s0)/(K dt) + sign(s)|s/eta|^alpha = deps/dt for s, given the elastic predictor
 * b = s0 + K deps and c = K dt. guess (Pa) is a first estimate of s, e.g. s0; it is
 * used only when it has the sign of b and is smaller in size. Writes ds/db to *dsdb
 * (0..1). Returns s (Pa), to a relative accuracy of about 1e-14.
 */
double av_bond_backward_euler(double b, double c, double eta, double alpha, double guess,
                              double *dsdb);

/**
 * Non-linear step of every intact direction of p (law_viscous.c). Writes the macro
 * stress and the tangent (either may be NULL) and, when sig is not NULL, each direction's
 * end-of-step stress (0 for broken ones).
 */
void av_viscous_step(const av_law *law, const av_point *p, double d12, double d13, double dt_s,
                     double sigma_pa[2], double tangent[2][2], double *sig);

#endif
