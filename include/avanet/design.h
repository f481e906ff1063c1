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
/**
 * The headline figures of a result (API.md, second round), in the order of the keys of
 * numerics.expected_error and numerics.error_estimate: structure force, largest wire
 * tension, largest anchor resultant (over the fixed points), largest pole force, largest
 * net deflection.
 */
enum {
    AV_FIG_STRUCTURE_FORCE,
    AV_FIG_MAX_WIRE_TENSION,
    AV_FIG_MAX_ANCHOR_FORCE,
    AV_FIG_MAX_POLE_FORCE,
    AV_FIG_MAX_DEFLECTION,
    AV_HEADLINES
};
/** Their keys: "structure_force_n", ... (static storage). */
extern const char *const av_headline_names[AV_HEADLINES];
/** The headline figures of a solved result into f (0 where the scene has none). */
void av_result_headlines(const av_result *r, double f[AV_HEADLINES]);

typedef struct av_preset {
    double cell_m, time_step_s;
    int n_theta, n_mu;
    double tolerance;
    double expected_error; /**< measured, relative (0.01 = 1 %), worst over the figures */
    double figure_error[AV_HEADLINES]; /**< measured per headline figure; NAN: unmeasured */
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
 * The per-figure measured errors of the scene's preset into err (NAN where the study did
 * not measure the figure) when the scene runs it unchanged (as av_scene_expected_error());
 * returns 1 then, else 0 (err untouched).
 */
int av_scene_expected_errors(const av_scene *scene, double err[AV_HEADLINES]);

/**
 * The error estimate of a run (src/io/estimate.c, API.md numerics.error_estimate): the
 * relative error of each headline figure from a companion solve of the scene at r times
 * the cell size and time step (r = 2 unless a section is narrower), by Richardson's rule
 * at order `order`.
 */
typedef struct av_estimate {
    int made;                      /**< 0: none was asked for (written as null) */
    int ok;                        /**< the companion solved (status ok) */
    double relative[AV_HEADLINES]; /**< NAN where not defined (a zero figure, or !ok) */
    double order;                  /**< the convergence order used */
    int observed;                  /**< 1: order observed; 0: assumed */
    double companion_s;            /**< the companion's wall time, s */
    double cell_m, time_step_s;    /**< the companion's knobs */
    double ratio;                  /**< companion's cell over the run's, r */
} av_estimate;

/**
 * The coarsening ratio r of the companion of s: 2, or less where twice the cell would be
 * wider than the smallest section that catches snow (net contact sections, pole widths):
 * min(2, smallest / cell_m). Below AV_ESTIMATE_MIN_RATIO no estimate is made.
 */
double av_estimate_ratio(const av_scene *s);
#define AV_ESTIMATE_MIN_RATIO 1.25

/**
 * The companion scene of s: a shallow copy (it shares s's layers, poles and panels; never
 * release it) with r = av_estimate_ratio() (at least 1) times the cell size and time step
 * (the step cut to the duration), one history sample and no estimate of its own.
 */
av_scene av_estimate_companion(const av_scene *s);

/**
 * Solve the companion of s (av_estimate_companion()) and estimate the run's errors from
 * the run's result r into *est. hooks: as for av_solve(). Returns AV_OK (est->ok says
 * whether the companion solved; when not, why holds the reason), AV_ECANCEL or
 * AV_ENOMEM.
 */
int av_estimate_errors(const av_scene *s, const av_result *r, const av_hooks *hooks,
                       av_estimate *est, char *why, size_t why_len);

/**
 * Progress of a run made of two solves, the run and then its companion: the outer hook sees
 * one fraction 0..1 over both, the run's share of it `share` (from av_design_cost_s()), and
 * an ETA that adds the companion's predicted time. av_share_hooks() gives the hooks for one
 * phase (0: the run, 1: the companion) that forward to outer; outer may be NULL.
 */
typedef struct av_share {
    const av_hooks *outer;
    double share;   /**< the run's part of the whole, 0..1 */
    int phase;      /**< 0: the run, 1: the companion */
    double start_s; /**< monotonic clock when the phase began */
    double ratio;   /**< companion's predicted time over the run's */
    av_hooks hooks; /**< what the phase's solve is given */
} av_share;
const av_hooks *av_share_hooks(av_share *sh, const av_hooks *outer, double share, int phase);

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
 * Predicted CPU time of running a scene, in seconds of one core of the reference machine
 * (2-core x86-64, -O2, shared with other jobs: measured times vary by some 30 %): the
 * budget of the daemon and the ETA of a job before the solver has its own. It is a sum of
 * terms (av_design_cost_terms), each a count the design fixes times a cost per unit
 * (av_cost_coef_s), fitted by `bench/cost.py` (make bench-cost) on the reference scenes,
 * the hard cases, the example at each preset and periodic rows of 2 to 32 spans; the fit's
 * ratios of estimate to measured time are in bench/cost.md. With N = snow cells + net
 * nodes, D_fail and D_nl = faces x n_theta x n_mu over the layers whose bonds can fail
 * (linear) or are non-linear:
 *
 *   FLOOR + SETUP N
 *   quasi-static, once: NET_SETTLE N x nodes / width (with a net: the first steps' Newton
 *     iterations, one or more for each wire that goes taut, grow with the net's nodes per
 *     metre across the slope, and each costs in proportion to N)
 *   per creep step: STEP N + STEP_NET N (with a net) + STEP_FAIL N (bonds
 *     that can fail) + NODE nodes + DIR_FAIL D_fail + (DIR_NL + DIR_NL_NET with a net) D_nl
 *     + DIR_NL_STIFF D_stiff (D_nl weighted by each layer's |exponent - 1| times the
 *     decades of its Maxwell time a step spans, log10(1 + dt E / eta): the further from
 *     linear and the longer the step, the more Newton iterations each direction's
 *     backward-Euler update and the equilibrium take) + STEP_PAPER N (the paper stencil,
 *     whose Newton steps go through GMRES on its own Jacobian)
 *   with a net, once more: NET_SAG N x nodes / width x sag / mesh (a slack net's snow
 *     travels about its sag before the net holds it, its contacts changing on the way),
 *     and per step NET_CREEP N x rho g sin(psi) H dt / eta_min (the creep strain a step
 *     takes, the pack's basal shear stress over the softest layer's ice viscosity: the
 *     further the snow moves in a step, the more Newton iterations its net takes)
 *   dynamic, per explicit step (av_dynamic_plan()): EXPLICIT N + EXPLICIT_DIR_FAIL D_fail
 *     + EXPLICIT_DIR_NL D_nl.
 *
 * Every term is linear in the scene's size: the sparse factorisation of the tangent costs
 * in proportion to the unknowns on these strip-like grids (src/core/sparse.c). The net's
 * tension-only wires and its contacts take several Newton iterations a step; whether
 * bonds fail is not known before solving, so a finite failure stress always counts. A
 * scene whose model cannot be built costs the set-up only (its run stops there).
 * With simulation.error_estimate, av_design_cost_s() adds the cost of the companion solve
 * (av_estimate_companion(), when one is made), priced by the same terms.
 */
enum {
    AV_COST_T_FLOOR,
    AV_COST_T_SETUP,
    AV_COST_T_STEP,
    AV_COST_T_STEP_NET,
    AV_COST_T_STEP_FAIL,
    AV_COST_T_NODE,
    AV_COST_T_DIR_FAIL,
    AV_COST_T_DIR_NL,
    AV_COST_T_DIR_NL_NET,
    AV_COST_T_NET_SETTLE,
    AV_COST_T_DIR_NL_STIFF,
    AV_COST_T_STEP_PAPER,
    AV_COST_T_NET_SAG,
    AV_COST_T_NET_CREEP,
    AV_COST_T_EXPLICIT,
    AV_COST_T_EXPLICIT_DIR_FAIL,
    AV_COST_T_EXPLICIT_DIR_NL,
    AV_COST_TERMS
};
#define AV_COST_FLOOR_S 0.018
#define AV_COST_SETUP_S 5e-06
#define AV_COST_STEP_S 4.5e-07
#define AV_COST_STEP_NET_S 0
#define AV_COST_STEP_FAIL_S 1.8e-07
#define AV_COST_NODE_S 6.9e-06
#define AV_COST_DIR_FAIL_S 0
#define AV_COST_DIR_NL_S 1.1e-08
#define AV_COST_DIR_NL_NET_S 3.5e-06
#define AV_COST_NET_SETTLE_S 9.9e-07
#define AV_COST_DIR_NL_STIFF_S 7.5e-08
#define AV_COST_STEP_PAPER_S 0.0001
#define AV_COST_NET_CREEP_S 0.00069
#define AV_COST_NET_SAG_S 1.4e-06
#define AV_COST_EXPLICIT_S 7e-08
#define AV_COST_EXPLICIT_DIR_FAIL_S 0
#define AV_COST_EXPLICIT_DIR_NL_S 1.2e-08
/** Seconds per unit of each term, indexed by AV_COST_T_*. */
extern const double av_cost_coef_s[AV_COST_TERMS];
/** The scene's count of each term (units as above) into t. */
void av_design_cost_terms(const av_scene *scene, double t[AV_COST_TERMS]);
/** The sum of av_cost_coef_s x terms, s, and the companion's with an error estimate. */
double av_design_cost_s(const av_scene *scene);

/**
 * The result JSON of API.md for a solved scene. design_sha256 is the 64-hex digest of the
 * canonical design (may be NULL). Returns a new object (cJSON_Delete) or NULL on ENOMEM.
 */
cJSON *av_result_to_json(const av_scene *scene, const av_result *r, const char *design_sha256);

/** As av_result_to_json(), with the run's error estimate (NULL or est->made 0: null). */
cJSON *av_result_to_json_estimated(const av_scene *scene, const av_result *r,
                                   const av_estimate *est, const char *design_sha256);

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
