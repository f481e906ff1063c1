/*
 * classic.c — the Swiss guideline's snow pressure S'_N = rho g H_v^2 / 2 * K * N, for
 * the comparison every result carries (API.md "Result", summary.classic).
 */
#include <math.h>

#include "avanet/classic.h"
#include "avanet/net.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Creep factor c of the guideline against the mean density. */
static double creep_c(double rho) {
    static const double rho_t[] = {200, 300, 400, 500, 600};
    static const double c_t[] = {0.70, 0.76, 0.83, 0.92, 1.05};
    if (rho <= rho_t[0]) return c_t[0];
    for (int i = 1; i < 5; i++)
        if (rho <= rho_t[i])
            return c_t[i - 1] +
                   (c_t[i] - c_t[i - 1]) * (rho - rho_t[i - 1]) / (rho_t[i] - rho_t[i - 1]);
    return c_t[4];
}

void av_classic_compute(const av_scene *s, double avanet_n_m, av_classic *out) {
    static const double glide_n[] = {1.2, 1.6, 2.0, 2.6};
    double h = 0.0, mass = 0.0;
    for (int l = 0; l < s->n_layers; l++) {
        h += s->layers[l].thickness_m;
        mass += s->layers[l].thickness_m * s->layers[l].density_kg_m3;
    }
    double rho = h > 0.0 ? mass / h : 0.0, psi = s->slope_deg * M_PI / 180.0;
    double hv = h / cos(psi);
    int cls = s->ground_class >= 1 && s->ground_class <= 4 ? s->ground_class : 3;
    out->creep_factor_k = creep_c(rho) * sin(2.0 * psi);
    out->glide_factor_n = glide_n[cls - 1];
    out->force_per_metre_n_m =
        rho * AV_G_M_S2 * hv * hv / 2.0 * out->creep_factor_k * out->glide_factor_n;
    out->ratio = out->force_per_metre_n_m > 0.0 ? avanet_n_m / out->force_per_metre_n_m : 0.0;
}
