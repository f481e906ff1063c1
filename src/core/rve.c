/*
 * rve.c — size of the representative volume element of a snow layer (paper eq. 36).
 *
 * The RVE holds N_b^0 = 1000 bonds. With n_c bonds per grain it holds 1000/n_c grains,
 * each of volume pi d^3/6, and the grains fill the fraction rho/rho_ice of it:
 *   v_e = (pi d^3 / 6) (1000 / n_c) (rho_ice / rho),   r_e = (3 v_e / 4 pi)^(1/3).
 * Condition (47) compares r_e with the snow cell size; that check lives with the design.
 */
#include <math.h>

#include "avanet/law.h"
#include "law_internal.h"

double av_rve_volume_m3(const av_layer *layer) {
    double d = layer->grain_diameter_m;
    double grain_m3 = AV_PI * d * d * d / 6.0;
    return grain_m3 * (AV_RVE_BONDS / layer->coordination) *
           (AV_RHO_ICE_KG_M3 / layer->density_kg_m3);
}

double av_rve_radius_m(const av_layer *layer) {
    return cbrt(3.0 * av_rve_volume_m3(layer) / (4.0 * AV_PI));
}
