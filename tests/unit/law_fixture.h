/*
 * law_fixture.h — a layer and a material point set up for the law tests.
 */
#ifndef AVANET_TEST_LAW_FIXTURE_H
#define AVANET_TEST_LAW_FIXTURE_H

#include <math.h>
#include <string.h>

#include "avanet/law.h"

#define M_PI_VALUE 3.14159265358979323846

/* A 300 kg/m^3 layer with n_c = 3.5 and the given ice parameters. */
static inline av_layer fixture_layer(double young, double eta, double alpha, double sf,
                                     double fabric_a) {
    av_layer l;
    memset(&l, 0, sizeof l);
    l.thickness_m = 0.6;
    l.density_kg_m3 = 300;
    l.coordination = 3.5;
    l.grain_diameter_m = 0.002;
    l.ice.young_pa = young;
    l.ice.viscosity_pa_s = eta;
    l.ice.exponent = alpha;
    l.ice.failure_stress_pa = sf;
    l.fabric_a = fabric_a;
    return l;
}

/* |a - b| <= tol * scale */
static inline int near(double a, double b, double tol, double scale) {
    return fabs(a - b) <= tol * scale;
}

#endif
