/*
 * law.c — a snow material point of the micro-directional law (paper section 2,
 * DESIGN.md section 2): its state, and the linear (exponent 1) bonds.
 *
 * Localisation (17)/(18): eps~_q = beta0 phi sum_kl E_kl n_k n_l; macro stress (22):
 * sigma_ij = beta0 sum_q w_q lambda_q sig~_q n_i n_j; C_h = beta0^2 phi.
 *
 * Linear bonds obey the Maxwell law (3) with alpha = 1. Over a step with an evenly
 * spread strain increment the exact solution is
 *   sig(t+dt) = e^{-dt/tau} sig(t) + K tau (1 - e^{-dt/tau}) deps/dt,  tau = eta/K.
 * That is first order in dt where the rate changes (a net loading up slows the creep).
 * Once a creep step's mean rate r0 is known (from the third step: the first holds the
 * elastic response), the rate is taken linear in time through r0 at that step's
 * midpoint and deps/dt at this one's, and the exact integral adds
 *   K c (deps - dt r0),  c = 2 G(x) / (1 + dt0/dt),
 *   G(x) = (1/dt^2) int_0^dt e^{-v/tau} (dt/2 - v) dv = (1-e^{-x})/(2x) - (1-e^{-x}(1+x))/x^2
 * with x = dt/tau: second order in dt; in the viscous limit (x >> 1) it is BDF2,
 * sig = eta (3/2 deps - 1/2 deps0) / dt, and in steady creep (deps = dt r0) it adds
 * nothing.
 * Since phi is one scalar for all directions and the local law is linear, every intact
 * direction's stress is K n.H.n, with H the same Maxwell filter applied to the tensor
 * beta0 phi dE. So the point keeps only H (hist12, hist13) and the three components of
 * A_ijkl (24) it needs, even after failures: sigma_1i = 2 beta0 K (A_1i12 H12 + A_1i13 H13)
 * — the form (25)/(28) of the paper with the failures in A.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "law_internal.h"

int av_law_init(av_law *law, const av_layer *layer, const av_quad *quad) {
    const av_ice *ice = &layer->ice;
    if (!quad || !(layer->density_kg_m3 > 0) || !isfinite(layer->density_kg_m3) ||
        !(layer->coordination > 0) || !isfinite(layer->coordination) || !(ice->young_pa > 0) ||
        !isfinite(ice->young_pa) || !(ice->viscosity_pa_s > 0) || !(ice->exponent > 0) ||
        !isfinite(ice->exponent) || !(ice->failure_stress_pa > 0))
        return AV_EINPUT;
    law->quad = quad;
    law->ice = *ice;
    law->beta0 = layer->coordination * layer->density_kg_m3 / AV_RHO_ICE_KG_M3;
    law->tau_s = ice->viscosity_pa_s / ice->young_pa;
    return AV_OK;
}

void av_point_refresh_bonds(const av_law *law, av_point *p) {
    const av_quad *q = law->quad;
    double phi = 0, a1212 = 0, a1213 = 0, a1313 = 0;
    for (int k = 0; k < q->n; k++) {
        if (p->lambda && !p->lambda[k]) continue;
        const double *n = q->dir[k];
        double w11 = q->w[k] * n[0] * n[0];
        phi += q->w[k];
        a1212 += w11 * n[1] * n[1];
        a1213 += w11 * n[1] * n[2];
        a1313 += w11 * n[2] * n[2];
    }
    /* all intact: the weights sum to 1 by construction; keep phi exactly 1 */
    p->phi = p->lambda ? phi : 1.0;
    p->a1212 = a1212;
    p->a1213 = a1213;
    p->a1313 = a1313;
}

int av_point_init(const av_law *law, av_point *p) {
    memset(p, 0, sizeof *p);
    if (!av_law_linear(law)) {
        p->sig = calloc((size_t)law->quad->n, sizeof *p->sig);
        if (!p->sig) return AV_ENOMEM;
    }
    av_point_refresh_bonds(law, p);
    return AV_OK;
}

void av_point_release(av_point *p) {
    free(p->lambda);
    free(p->sig);
    p->lambda = NULL;
    p->sig = NULL;
}

int av_point_copy(const av_law *law, av_point *dst, const av_point *src) {
    size_t n = (size_t)law->quad->n;
    *dst = *src;
    dst->lambda = NULL;
    dst->sig = NULL;
    if (src->lambda) {
        dst->lambda = malloc(n);
        if (!dst->lambda) goto fail;
        memcpy(dst->lambda, src->lambda, n);
    }
    if (src->sig) {
        dst->sig = malloc(n * sizeof *dst->sig);
        if (!dst->sig) goto fail;
        memcpy(dst->sig, src->sig, n * sizeof *dst->sig);
    }
    return AV_OK;
fail:
    av_point_release(dst);
    return AV_ENOMEM;
}

double av_law_ch(const av_law *law, const av_point *p) {
    return law->beta0 * law->beta0 * p->phi;
}

/* Maxwell factors of a step: decay e^{-x} and gain (1 - e^{-x})/x, x = dt/tau; both 1
 * for elastic bonds or a zero-length step (an instantaneous strain jump). Past x = 746
 * e^{-x} is 0 and past x = 40 1 - e^{-x} is 1 in double precision: written out, since
 * libm's exp takes its slow, errno-setting path on every underflow, and steps of many
 * relaxation times (warm bonds) call this once per face and residual. */
static void maxwell_factors(const av_law *law, double dt_s, double *decay, double *gain) {
    double x = dt_s / law->tau_s;
    if (!(x > 0)) {
        *decay = 1.0;
        *gain = 1.0;
        return;
    }
    *decay = x > 746.0 ? 0.0 : exp(-x);
    *gain = x < 1e-8 ? 1.0 - 0.5 * x : x > 40.0 ? 1.0 / x : -expm1(-x) / x;
}

/* G(x) of the header from the step's Maxwell factors: with 1 - e^{-x} = x gain,
 * G = gain / 2 - (gain - decay) / x; 0 for x <= 0 (elastic bonds, a strain jump); its
 * series below x = 1e-4, where the closed form cancels (x/12 against 1/2). */
static double ramp_factor(double x, double decay, double gain) {
    if (!(x > 0)) return 0.0;
    if (x < 1e-4) return x / 12.0 - x * x / 24.0;
    return 0.5 * gain - (gain - decay) / x;
}

void av_linear_history(const av_law *law, const av_point *p, double d12, double d13, double dt_s,
                       double h[2], double *gain_out) {
    double decay, gain, c = 0.0;
    maxwell_factors(law, dt_s, &decay, &gain);
    if (p->has_rate && dt_s > 0.0)
        c = 2.0 * ramp_factor(dt_s / law->tau_s, decay, gain) / (1.0 + p->rate_dt_s / dt_s);
    double loc = law->beta0 * p->phi;
    h[0] = decay * p->hist12 + (gain + c) * loc * d12 - c * dt_s * p->rate12;
    h[1] = decay * p->hist13 + (gain + c) * loc * d13 - c * dt_s * p->rate13;
    if (gain_out) *gain_out = gain + c;
}

void av_point_trial(const av_law *law, const av_point *p, double d12, double d13, double dt_s,
                    double sigma_pa[2], double tangent[2][2]) {
    if (!av_law_linear(law)) {
        av_viscous_step(law, p, d12, d13, dt_s, sigma_pa, tangent, NULL);
        return;
    }
    double h[2], gain;
    av_linear_history(law, p, d12, d13, dt_s, h, &gain);
    double k2 = 2.0 * law->beta0 * law->ice.young_pa;
    sigma_pa[0] = k2 * (p->a1212 * h[0] + p->a1213 * h[1]);
    sigma_pa[1] = k2 * (p->a1213 * h[0] + p->a1313 * h[1]);
    if (tangent) {
        double t = k2 * gain * law->beta0 * p->phi;
        tangent[0][0] = t * p->a1212;
        tangent[0][1] = tangent[1][0] = t * p->a1213;
        tangent[1][1] = t * p->a1313;
    }
}

void av_point_commit(const av_law *law, av_point *p, double d12, double d13, double dt_s,
                     int creep_rate) {
    double sigma[2];
    if (av_law_linear(law)) {
        double h[2];
        av_point_trial(law, p, d12, d13, dt_s, sigma, NULL);
        av_linear_history(law, p, d12, d13, dt_s, h, NULL);
        p->hist12 = h[0];
        p->hist13 = h[1];
        p->has_rate = creep_rate && dt_s > 0.0;
        if (p->has_rate) {
            double loc = law->beta0 * p->phi;
            p->rate12 = loc * d12 / dt_s;
            p->rate13 = loc * d13 / dt_s;
            p->rate_dt_s = dt_s;
        }
    } else {
        /* the new stresses overwrite the old ones direction by direction */
        av_viscous_step(law, p, d12, d13, dt_s, sigma, NULL, p->sig);
    }
    p->sigma12_pa = sigma[0];
    p->sigma13_pa = sigma[1];
}
