/*
 * classic.h — the Swiss guideline's snow pressure on a supporting structure, for
 * comparison with avanet's force (API.md "summary.classic"):
 *
 *   S'_N = (rho g H_v^2 / 2) K N    force per metre of structure, along the slope, N/m
 *   H_v  = H / cos psi              vertical snow height from the height H normal to the slope
 *   K    = c sin 2 psi              creep factor; c = 0.70, 0.76, 0.83, 0.92, 1.05 at
 *                                   rho = 200, 300, 400, 500, 600 kg/m^3, linear between,
 *                                   held at the end values outside
 *   N    = 1.2, 1.6, 2.0, 2.6       glide factor of ground classes I..IV
 *
 * rho is the thickness-weighted mean density of the pack. Pure functions, no I/O.
 */
#ifndef AVANET_CLASSIC_H
#define AVANET_CLASSIC_H

#include "avanet/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The guideline's c of the creep factor at a density (kg/m^3). */
double av_classic_creep_c(double density_kg_m3);

/** The glide factor N of a ground class 1..4 (I..IV); 0 for any other class. */
double av_classic_glide_n(int ground_class);

/**
 * The guideline's figures for a snow pack of total height height_m (normal to the
 * slope, m) and mean density density_kg_m3 on a slope of slope_deg, ground class 1..4,
 * compared with avanet's force per metre (N/m): ratio = avanet / S'_N (0 when S'_N is 0).
 */
av_classic av_classic_compute(double slope_deg, double height_m, double density_kg_m3,
                              int ground_class, double avanet_force_per_metre_n_m);

/** av_classic_compute() for a scene's snowpack (H = sum of layers, rho their mean). */
av_classic av_classic_of_scene(const av_scene *s, double avanet_force_per_metre_n_m);

#ifdef __cplusplus
}
#endif
#endif
