/*
 * progress.c — a running job's progress and ETA as a fraction of wall time (see progress.h).
 */
#include "progress.h"

#include <math.h>
#include <string.h>
#include <time.h>

#include "avanet/design.h"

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

void av_calibration_add(av_calibration *c, double estimated_s, double actual_s) {
    if (!(estimated_s >= AV_CALIBRATE_MIN_S) || !(actual_s > 0.0)) return;
    c->actual_s = AV_CALIBRATE_KEEP * c->actual_s + actual_s;
    c->estimated_s = AV_CALIBRATE_KEEP * c->estimated_s + estimated_s;
}

double av_calibration_apply(const av_calibration *c, double estimated_s) {
    if (estimated_s < 0.0 || !(c->estimated_s > 0.0)) return estimated_s;
    return estimated_s * c->actual_s / c->estimated_s;
}

double av_progress_cost_s(const char *design) {
    double cost = -1.0;
    av_scene scene = {0};
    av_errors e;
    av_errors_init(&e);
    cJSON *root = av_json_parse(design, strlen(design), &e);
    if (root && av_design_from_json(root, &scene, &e) == AV_OK) {
        cost = av_design_cost_s(&scene);
        av_scene_release(&scene);
    }
    cJSON_Delete(root);
    av_errors_free(&e);
    return cost;
}

double av_progress_now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
