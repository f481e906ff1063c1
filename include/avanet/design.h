/*
 * design.h — the design JSON of API.md in and the result JSON out: the layer between
 * the solver library and the programs (CLI, HTTP service).
 */
#ifndef AVANET_DESIGN_H
#define AVANET_DESIGN_H

#include <cjson/cJSON.h>
#include <stddef.h>

#include "avanet/jsonv.h"
#include "avanet/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/*
 * Limits against absurd designs (each error message states the one it hits). A design
 * inside them can still be too expensive: see av_design_cost_s().
 */
#define AV_MAX_LAYERS 32        /**< layers in the snowpack */
#define AV_MAX_POLES 256        /**< poles in the structure */
#define AV_MAX_PANELS 1024      /**< explicit net panels */
#define AV_MAX_CELLS 200000     /**< snow cells n2 x n3 */
#define AV_MAX_NET_NODES 50000  /**< net nodes (estimated from the panels and mesh_m) */
#define AV_MAX_STEPS 1000000    /**< time steps, duration_s / time_step_s */
#define AV_MAX_OUTPUTS 100000   /**< history samples, duration_s / output_every_s */
#define AV_MAX_QUADRATURE 64    /**< n_theta and n_mu, each */
#define AV_MAX_SIZE_M 1000.0    /**< length_m, width_m, pole height, panel vertex x3 */
#define AV_MAX_DURATION_S 3.2e7 /**< about one year */
#define AV_MAX_NAME_LEN 200     /**< bytes of "name" */
#define AV_MIN_TOLERANCE 1e-12  /**< simulation.tolerance, smallest (round-off below it) */

/**
 * What an accuracy preset resolves to, chosen from the accuracy study (bench/accuracy.md,
 * `make bench-accuracy`): the cheapest knobs whose measured error stays within the
 * preset's target (draft 5 %, standard 1 %, fine 0.2 %) on the reference scenes
 * (cases/reference/). expected_error is the largest relative error the study measured for
 * the preset over those scenes and the headline figures (structure force, largest wire
 * tension, deflection and pole force, smallest bond fraction, largest snow displacement),
 * against converged references. Row heights then follow avanet/cells.h (at least
 * AV_MIN_ROWS_PER_LAYER rows per layer where condition (47) allows). A preset time step
 * longer than the duration is cut to the duration; an explicit one is an error.
 */
typedef struct av_preset {
    double cell_m, time_step_s;
    int n_theta, n_mu;
    double tolerance;
    double expected_error; /**< measured, relative (0.01 = 1 %) */
} av_preset;

/** The preset of an accuracy level (static storage). */
const av_preset *av_accuracy_preset(av_accuracy accuracy);

/**
 * The measured expected error (relative) of the scene's preset when the scene runs it
 * unchanged (cell size, time step, quadrature and tolerance all the preset's, the time
 * step possibly cut to the duration); -1 when any knob was overridden (not measured).
 */
double av_scene_expected_error(const av_scene *scene);

/**
 * Parse and validate a layer object (API.md "snowpack.layers[i]") at path into *layer.
 * Returns 1 when valid; else reports every error and returns 0.
 */
int av_layer_from_json(const cJSON *node, const char *path, av_layer *layer, av_errors *e);

/**
 * Parse and validate a whole design into *scene (presets resolved, poles sorted,
 * condition (47) checked per layer). Returns AV_OK, or AV_EINPUT with every error in e
 * (scene is then released), or AV_ENOMEM (reported in e at path ""). The caller releases
 * the scene with av_scene_release().
 */
int av_design_from_json(const cJSON *root, av_scene *scene, av_errors *e);

/**
 * The canonical form of a valid design: defaults filled in, keys sorted, numbers in one
 * form; equal designs give equal text. Returns a string the caller frees with free(),
 * or NULL (errors in e) when the design is invalid.
 */
char *av_design_canonical(const cJSON *root, av_errors *e);

/**
 * Predicted CPU time of running a scene, in seconds of one core of this reference machine
 * (2-core x86-64, -O2, shared with other jobs: measured CPU times vary by some 30 %). Its
 * use is to budget and refuse absurd designs, so it errs on the expensive side: fitted
 * on the reference scenes at draft and standard, cases/example.json at draft, two_span
 * with failing bonds at quadratures [8, 6] to [64, 64], exponent-3 bonds on poles_only,
 * symmetric, two_span and a column, and the dynamic integrator on two_span, poles_only,
 * a column and the example (estimate over measured 0.9 to 3 on those but poles_only at
 * standard, 4.4, whose bonds count as failing; see the numbers beside each constant).
 * With N = snow cells + net nodes:
 *
 *   AV_COST_FLOOR_S + AV_COST_SETUP_S x N^AV_COST_P_SIZE + steps x (work of a step).
 *
 * The floor is what any run pays (start, reading the design, writing the result). The
 * second term is the set-up and the first steps, which start from rest: the snow's
 * banded factorisation costs cells x rows^2, about N^1.5.
 *
 * Quasi-static: steps = duration / time step, each
 *   AV_COST_STEP_S x N x (1 + AV_COST_NET with a net + AV_COST_FAIL if bonds can fail)
 *   + AV_COST_NODE_S x net nodes + D_fail x AV_COST_DIR_FAIL_S
 *   + D_nl x AV_COST_DIR_NL_S x (1 + AV_COST_NET_NL with a net),
 * about one residual per step without a net (each step is warm-started from the last
 * increment), while the net's tension-only wires and contacts take tens of Newton
 * iterations a step, and on a net of hundreds of nodes dynamic relaxation after them.
 * D = faces x n_theta x n_mu, over the faces of the layers whose bonds keep a state per
 * direction: D_nl of non-linear bonds (exponent != 1: a backward-Euler solve per
 * direction at every face update, some 1e-7 s), D_fail of linear bonds that can fail
 * (finite failure_stress_pa: each direction checked once the face nears sigma_f, and the
 * broken bonds cost more Newton iterations). Whether they do fail is not known before
 * solving, so a finite failure stress always counts: on the reference scenes, whose bonds
 * never break, that raises the estimate 2-3.5 times at the presets' quadratures and 6.5
 * times at [64, 64] (two_span at standard). Linear bonds that never fail need no
 * per-direction work (src/core/law.c), nor do tolerance (a Newton solve of a linear step
 * is exact whatever the tolerance) or periodic sides (the columns coupled across them are
 * eliminated apart, src/core/newton.c).
 *
 * Dynamic: steps = the explicit steps of av_dynamic_plan() (the stable step of
 * src/core/dynamic.c, far shorter than time_step_s: some 3e-5 s on 0.1 m cells of
 * ordinary snow, so an hour is 1e8 steps), each
 *   AV_COST_EXPLICIT_S x N + AV_COST_EXPLICIT_DIR_FAIL_S x D_fail
 *   + AV_COST_EXPLICIT_DIR_NL_S x D_nl,
 * one residual per step. A run of more than AV_DYNAMIC_MAX_STEPS (dynamic.c) stops at
 * once with status failed; its estimate still counts every step, so the budget refuses
 * it. A scene whose model cannot be built costs the set-up only (its run stops there).
 *
 * Known misses: a run whose Newton iterations fall back to dynamic relaxation
 * (cases/hard: the 5 cm mesh, the paper stencil) takes up to 40 times longer, and halving
 * the time step of a net scene costs less than twice (two_span at standard: 2-3 times
 * less than predicted).
 */
#define AV_COST_FLOOR_S 0.02
#define AV_COST_SETUP_S 1.0e-6
#define AV_COST_P_SIZE 1.38
#define AV_COST_STEP_S 4.8e-7
#define AV_COST_NET 31.0
/** per net node and quasi-static step: the rest of cases/example.json at draft (697 nodes) */
#define AV_COST_NODE_S 4.0e-5
/** bonds that can fail: 6e-6 s per cell and step more, poles_only and two_span at [8, 6] */
#define AV_COST_FAIL 6.0
/** per face and direction, quasi-static step: measured 0.7-1.0e-8 (failing, [8,6]-[64,64]) */
#define AV_COST_DIR_FAIL_S 1.3e-8
/** per face and direction, quasi-static step, no net: measured 1.3-1.6e-6 (exponent 3) */
#define AV_COST_DIR_NL_S 2.2e-6
/** with a net: measured 4.6 (symmetric) and 11.6 (two_span) times the no-net work */
#define AV_COST_NET_NL 7.0
/** per cell or node and explicit step: measured 1.1-1.6e-7 (2.5e-7 on a loaded machine) */
#define AV_COST_EXPLICIT_S 2.0e-7
/** per face and direction, explicit step: measured 0.7e-9 (failing linear bonds) */
#define AV_COST_EXPLICIT_DIR_FAIL_S 1.0e-9
/** per face and direction, explicit step: measured 0.9-1.0e-7 (exponent 3) */
#define AV_COST_EXPLICIT_DIR_NL_S 1.4e-7
double av_design_cost_s(const av_scene *scene);

/**
 * The result JSON of API.md for a solved scene. design_sha256 is the 64-hex digest of the
 * canonical design (may be NULL). Returns a new object (cJSON_Delete) or NULL on ENOMEM.
 */
cJSON *av_result_to_json(const av_scene *scene, const av_result *r, const char *design_sha256);

/** SHA-256 of canonical design text + solver version, as 64 lowercase hex + NUL. */
void av_design_key(const char *canonical, char out[65]);

/**
 * Parse, validate, solve and write one design. On AV_OK *result is the result JSON
 * (status ok or unstable inside). On AV_EINPUT errors are in e. AV_ECANCEL when hooks
 * asked to stop. Other codes: internal failure (message in e at path "").
 */
int av_run_json(const char *text, size_t len, const av_hooks *hooks, cJSON **result, av_errors *e);

#ifdef __cplusplus
}
#endif
#endif
