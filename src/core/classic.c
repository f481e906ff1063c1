/*
 * classic.c — the Swiss guideline's snow pressure S'_N on a supporting structure (see
 * avanet/classic.h), the classic method avanet's forces are compared with.
 */
#include "avanet/classic.h"

#include <math.h>

#define G_M_S2 9.81
#define PI 3.14159265358979323846

double av_classic_creep_c(double density_kg_m3) {
    static const double c[5] = {0.70, 0.76, 0.83, 0.92, 1.05};
    double x = (density_kg_m3 - 200.0) / 100.0; /* table index: 200, 300, ... 600 kg/m^3 */
    if (!(x > 0)) return c[0];
    if (x >= 4) return c[4];
    int i = (int)x;
    return c[i] + (x - i) * (c[i + 1] - c[i]);
}

double av_classic_glide_n(int ground_class) {
    static const double n[4] = {1.2, 1.6, 2.0, 2.6};
    return ground_class >= 1 && ground_class <= 4 ? n[ground_class - 1] : 0.0;
}

av_classic av_classic_compute(double slope_deg, double height_m, double density_kg_m3,
                              int ground_class, double avanet_force_per_metre_n_m) {
    av_classic out = {0};
    double psi = slope_deg * PI / 180.0;
    double h_v = height_m / cos(psi);
    out.creep_factor_k = av_classic_creep_c(density_kg_m3) * sin(2.0 * psi);
    out.glide_factor_n = av_classic_glide_n(ground_class);
    out.force_per_metre_n_m =
        density_kg_m3 * G_M_S2 * h_v * h_v / 2.0 * out.creep_factor_k * out.glide_factor_n;
    out.ratio =
        out.force_per_metre_n_m > 0 ? avanet_force_per_metre_n_m / out.force_per_metre_n_m : 0.0;
    return out;
}

av_classic av_classic_of_scene(const av_scene *s, double avanet_force_per_metre_n_m) {
    double h = 0, mass = 0;
    for (int i = 0; i < s->n_layers; i++) {
        h += s->layers[i].thickness_m;
        mass += s->layers[i].thickness_m * s->layers[i].density_kg_m3;
    }
    return av_classic_compute(s->slope_deg, h, h > 0 ? mass / h : 0.0, s->ground_class,
                              avanet_force_per_metre_n_m);
}
