/*
 * progress.c — a running job's progress and ETA as a fraction of wall time (see progress.h).
 */
#include "progress.h"

#include <math.h>

double av_progress_update(const av_progress_in *in, double *shown) {
    double e = fmax(in->elapsed_s, 0.0), left = -1.0;
    if (in->solver_eta_s >= 0.0)
        left = in->solver_eta_s;
    else if (in->cost_s >= 0.0)
        left = fmax(in->cost_s - e, AV_LEFT_MIN * e);
    double p = in->solver_fraction;
    if (in->solver_fraction >= 1.0)
        p = 1.0;
    else if (left >= 0.0 && e + left > 0.0)
        p = fmin(e / (e + left), 0.999);
    if (p > *shown) *shown = p;
    if (*shown >= 1.0) return 0.0;
    if (*shown > 0.0) return e * (1.0 - *shown) / *shown;
    return left;
}
