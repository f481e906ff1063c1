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
 * (2-core x86-64, -O2), fitted on the reference scenes at cell_m 0.1, 0.05 and 0.025 m,
 * cases/example.json at draft, standard and fine, and a column of 100 cells over 10 000
 * steps (worst a factor 1.3 on those):
 *   AV_COST_FLOOR_S + AV_COST_SETUP_S x N^AV_COST_P_SIZE
 *   + AV_COST_STEP_S x N x steps x (1 + AV_COST_NET if there is a net),
 * N = snow cells + net nodes, steps = duration / time step. The floor is what any run pays
 * (start, reading the design, writing the result). The second term is the set-up and the
 * first steps, which start from rest: the snow's banded factorisation costs cells x rows^2,
 * about N^1.5. The last is the work of the later steps, each warm-started from the last
 * increment: about one residual per step without a net, while the net's tension-only
 * wires and contacts take tens of Newton iterations a step. Tolerance and quadrature do
 * not enter (a Newton solve of a linear step is exact whatever the tolerance; without bond
 * failure the linear law needs no per-direction work), nor do periodic sides (the columns
 * coupled across them are eliminated apart, src/core/newton.c). Its use is to budget and
 * refuse absurd designs: a run whose Newton iterations fall back to dynamic relaxation
 * (cases/hard: the 5 cm mesh, the paper stencil) takes up to 40 times longer, and halving
 * the time step of a net scene costs less than twice (two_span at standard: 2-3 times
 * less than predicted).
 */
#define AV_COST_FLOOR_S 0.02
#define AV_COST_SETUP_S 1.0e-6
#define AV_COST_P_SIZE 1.38
#define AV_COST_STEP_S 4.8e-7
#define AV_COST_NET 31.0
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
