/*
 * progress.h — the progress and ETA a running job shows (API.md "GET /api/v1/jobs/{id}":
 * progress 0..1, eta_s), from what is known of it: the seconds spent, the design's cost
 * estimate (av_design_cost_s) and what the solver's hook said (the fraction of the
 * simulated duration done and, from the second step on, the seconds it expects are left).
 *
 * The solver's fraction counts simulated time, but the first step, which holds the
 * instantaneous response, is often most of the work (cases/example.json: 5.5 s of 7.5 s,
 * 1 % of the duration). So the progress is the fraction of the run's wall time done,
 *     p = e / (e + R),
 * with e the seconds spent and R the seconds left: the solver's estimate once it has one,
 * before that the cost estimate less e, and never less than AV_LEFT_MIN * e while the
 * solver has no estimate (past the cost estimate the run is late, not nearly done). p
 * never goes back and stays below 1 until the solver says it is done; the ETA is the one
 * the progress implies, e (1 - p) / p, so that the two always agree.
 *
 * The cost estimate is made for a reference machine and errs on the expensive side; the
 * service scales it by what its own solves took against their estimates (a calibration,
 * av_calibration_*), so the first step of a run is measured against the time such runs
 * take here. Until a solve of at least AV_CALIBRATE_MIN_S estimated seconds has finished
 * the estimate is used as it is.
 */
#ifndef AVANET_PROGRESS_H
#define AVANET_PROGRESS_H

/** While the solver has no estimate, at least this fraction of the time spent is left. */
#define AV_LEFT_MIN 0.25

typedef struct av_progress_in {
    double elapsed_s;       /**< wall time since the solve started */
    double cost_s;          /**< the design's cost estimate, s; < 0 when none */
    double solver_fraction; /**< the hook's fraction of the duration, 0..1 */
    double solver_eta_s;    /**< the hook's seconds left; < 0 while it has none */
} av_progress_in;

/** Solves estimated below this are too short to calibrate with (set-up and timer noise). */
#define AV_CALIBRATE_MIN_S 0.5
/** Each solve's weight in the calibration against the ones before (the last ~10 count). */
#define AV_CALIBRATE_KEEP 0.9

/** Wall time against estimated cost of recent solves, each sum decayed by AV_CALIBRATE_KEEP. */
typedef struct av_calibration {
    double actual_s, estimated_s;
} av_calibration;

/** Count a finished solve estimated at estimated_s that took actual_s. */
void av_calibration_add(av_calibration *c, double estimated_s, double actual_s);

/** The estimate estimated_s scaled to this machine (unchanged while c holds nothing). */
double av_calibration_apply(const av_calibration *c, double estimated_s);

/**
 * Update *shown (the progress shown so far, 0 at the start; it only grows) from in, and
 * return the ETA in seconds it implies (< 0 when unknown: nothing is known yet).
 */
double av_progress_update(const av_progress_in *in, double *shown);

/** The cost estimate (av_design_cost_s) of a design's text, s; -1 when it cannot be read
 * (the run then reports why). */
double av_progress_cost_s(const char *design);

/** Monotonic clock, s. */
double av_progress_now_s(void);

#endif
