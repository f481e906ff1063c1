/*
 * cells.c — rows per layer and columns across the slope from a target cell size
 * (see avanet/cells.h for the rule; condition (47) of the paper bounds the rows).
 */
#include "avanet/cells.h"

#include <math.h>

/* ceil() with a small relative slack, so 0.6 / 0.2 (2.9999999999999996) gives 3. */
static int count_of(double ratio) {
    double n = ceil(ratio * (1.0 - 1e-12));
    if (!(n >= 1.0)) return 1;
    if (n > AV_CELLS_COUNT_CAP) return AV_CELLS_COUNT_CAP;
    return (int)n;
}

int av_layer_rows(double thickness_m, double cell_m, double rve_radius_m) {
    int rows = count_of(thickness_m / cell_m);
    if (rows >= AV_MIN_ROWS_PER_LAYER) return rows;
    /* The most rows whose height still exceeds r_e: h / n > r_e. */
    int most = AV_MIN_ROWS_PER_LAYER;
    if (rve_radius_m > 0.0) {
        double m = ceil(thickness_m / rve_radius_m) - 1.0;
        if (m < most) most = m < 1.0 ? 1 : (int)m;
    }
    return rows > most ? rows : most;
}

int av_grid_columns(double width_m, double cell_m) {
    return count_of(width_m / cell_m);
}
