/*
 * classic.h — the classic design method the engineers compare with: the Swiss
 * guideline's snow pressure on a structure, S'_N = rho g H_v^2 / 2 * K * N
 * (API.md "Result", summary.classic).
 */
#ifndef AVANET_CLASSIC_H
#define AVANET_CLASSIC_H

#include "avanet/scene.h"

/**
 * The guideline's force per metre for the scene's snow: H_v = H / cos psi (vertical
 * height), K = c sin 2psi with c from the mean (thickness-weighted) density (0.70, 0.76,
 * 0.83, 0.92, 1.05 at 200..600 kg/m^3, linear between, held constant outside), N from the
 * ground class (1.2, 1.6, 2.0, 2.6 for I..IV). ratio = avanet_n_m / S'_N (0 when S'_N is 0).
 */
void av_classic_compute(const av_scene *s, double avanet_n_m, av_classic *out);

#endif
