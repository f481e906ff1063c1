/*
 * scene.h — what the solver is asked to compute (av_scene) and what it answers
 * (av_result). Plain data, SI units, names as in the design and result JSON of API.md.
 *
 * The design parser (io/design.c) fills an av_scene; av_solve() fills an av_result;
 * the result writer (io/result.c) turns it into JSON. No I/O happens in the solver.
 */
#ifndef AVANET_SCENE_H
#define AVANET_SCENE_H

#include "avanet/law.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AV_VERSION "0.4.0"
#define AV_SOLVER_NAME "avanet " AV_VERSION

typedef enum { AV_SIDES_FREE = 0, AV_SIDES_BLOCKED, AV_SIDES_PERIODIC } av_sides;
typedef enum { AV_INTEGRATOR_QUASI_STATIC = 0, AV_INTEGRATOR_DYNAMIC } av_integrator;
typedef enum { AV_STENCIL_COMPACT = 0, AV_STENCIL_PAPER } av_stencil;
typedef enum { AV_ACCURACY_DRAFT = 0, AV_ACCURACY_STANDARD, AV_ACCURACY_FINE } av_accuracy;
typedef enum { AV_WIRE_MESH = 0, AV_WIRE_PERIMETER } av_wire_kind;

typedef struct av_pole {
    double x2_m;     /**< position across the slope */
    double width_m;  /**< width along x2 */
    double height_m; /**< height normal to the slope */
} av_pole;

typedef struct av_wire_prop {
    double young_pa;
    double area_m2;
    double breaking_load_n; /**< 0 when not given (no utilisation) */
} av_wire_prop;

/** A triangular panel in the (x2, x3) plane; its three vertices are fixed points. */
typedef struct av_panel {
    double v[3][2]; /**< [vertex][x2, x3], m */
} av_panel;

typedef struct av_net_spec {
    int present;           /**< 0: no net */
    int layout_row;        /**< 1: panels are generated from the poles ("row") */
    int n_panels;          /**< explicit panels (layout_row == 0) */
    av_panel *panels;      /**< owned by the scene */
    double mesh_m;         /**< mesh opening (wire length of the subdivision), m */
    double sag_m;          /**< initial bulge at the centroid of each panel, m */
    double contact_size_m; /**< side s of each node's contact section, m */
    double node_mass_kg;   /**< 0: from the steel of half of each wire attached */
    av_wire_prop wire, perimeter;
} av_net_spec;

typedef struct av_scene {
    /* slope */
    double slope_deg;           /**< psi */
    double ground_friction_deg; /**< phi_s */
    int ground_class;           /**< 1..4 (I..IV) */
    /* snowpack */
    double length_m, width_m;
    av_sides sides;
    int n_layers;
    av_layer *layers; /**< ground first; owned by the scene */
    /* structure */
    int n_poles;
    av_pole *poles; /**< sorted by x2; owned by the scene */
    av_net_spec net;
    /* simulation (presets already resolved by the parser) */
    av_accuracy accuracy;
    av_integrator integrator;
    av_stencil stencil;
    double duration_s;
    double time_step_s;
    double cell_m;     /**< target cell size across the slope and in height, m */
    int n_theta, n_mu; /**< quadrature */
    double tolerance;  /**< equilibrium tolerance, relative to the largest cell weight */
    double output_every_s;
    double mass_scaling; /**< dynamic integrator: 1 = physical masses */
    int error_estimate;  /**< 1: the run driver adds a companion solve (io/estimate.c);
                              the solver itself ignores it */
} av_scene;

/** Free what av_scene owns (layers, poles, panels) and zero it. */
void av_scene_release(av_scene *s);

/**
 * 1 when nothing varies across the slope (no structure, sides free or periodic): the
 * grid is then one column spanning the whole width.
 */
int av_scene_one_column(const av_scene *s);

/** Columns of the grid: 1 for a one-column scene, else av_grid_columns() (cells.h). */
int av_scene_columns(const av_scene *s);

typedef enum { AV_STATUS_OK = 0, AV_STATUS_UNSTABLE, AV_STATUS_FAILED } av_status;

#define AV_MAX_EFFECTS 16
#define AV_MAX_MESSAGES 8
#define AV_MESSAGE_LEN 256

typedef struct av_effect_time {
    const char *name; /**< static string */
    double time_s;
} av_effect_time;

typedef struct av_classic {
    double creep_factor_k, glide_factor_n, force_per_metre_n_m, ratio;
} av_classic;

typedef struct av_pole_result {
    double x2_m, force_n, line_of_action_m;
    int n_profile;
    double *profile_n; /**< force per row of cells, ground first */
} av_pole_result;

typedef struct av_fixed_point {
    int node;
    double position_m[3];
    double force_n[3]; /**< force the net exerts on the support */
} av_fixed_point;

typedef struct av_result {
    av_status status;
    int n_messages;
    char messages[AV_MAX_MESSAGES][AV_MESSAGE_LEN];
    int n_effects;
    av_effect_time effects[AV_MAX_EFFECTS];
    struct {
        int n2, n3, faces, n_theta, n_mu;
        double time_step_s;
        long steps, iterations;
        double max_residual, wall_s, mass_scaling;
    } numerics;
    struct {
        double structure_force_n, force_per_metre_n_m, max_wire_tension_n, max_utilisation;
        double max_deflection_m, min_bond_fraction;
        av_classic classic;
    } summary;
    struct {
        int n_nodes, n_wires, n_fixed;
        double (*nodes_m)[3], (*initial_nodes_m)[3];
        int *fixed; /**< indices of fixed nodes */
        int (*wires)[2];
        av_wire_kind *wire_kind;
        double *tension_n, *utilisation;
        double period_m; /**< periodic sides: the row's period, else 0 */
        int *wire_wrap;  /**< with period_m: end 1 is its node's image this many periods on */
    } net;
    int n_fixed_points;
    av_fixed_point *fixed_points;
    int n_poles;
    av_pole_result *poles;
    struct {
        int n2, n3;
        double *x2_m, *x3_m;
        double *displacement_m, *velocity_m_s, *bond_fraction; /**< [i2 * n3 + i3] */
    } snow;
    struct {
        int n;
        double *time_s, *structure_force_n, *max_deflection_m, *base_friction_n;
    } history;
    struct {
        double driving_n, held_n, relative_error;
    } balance;
} av_result;

/** Free what av_result owns and zero it. */
void av_result_release(av_result *r);

/**
 * Hooks the caller may give the solver. progress() is called after every creep step and,
 * within a step, every Newton iteration, every 64 relaxation iterations and every 50
 * dynamic time steps, with the fraction done (0..1; within a quasi-static step it stays at
 * the step's start) and an estimate of the seconds left, negative while there is none
 * (until two steps are done: the first also holds the elastic response and is no measure
 * of the others). A non-zero return asks the solver to stop, and av_solve() then returns
 * AV_ECANCEL.
 */
typedef struct av_hooks {
    int (*progress)(void *ctx, double fraction, double eta_s);
    void *ctx;
} av_hooks;

/**
 * Solve a scene. The scene must have been validated (io/design.c). Fills *r (which the
 * caller releases with av_result_release() whatever the return). Returns AV_OK when the
 * run completed (r->status tells ok or unstable), AV_ECANCEL when cancelled, AV_ENOMEM,
 * or AV_EINPUT for a scene that cannot be built (r->messages says why).
 */
int av_solve(const av_scene *s, const av_hooks *hooks, av_result *r);

/**
 * The net's state a related run left, to start a solve from (av_solve_from): its
 * n_nodes nodes' initial positions and the positions they ended at, m.
 */
typedef struct av_net_start {
    int n_nodes;
    const double (*initial_m)[3];
    const double (*nodes_m)[3];
} av_net_start;

/**
 * av_solve(), the first creep step's equilibrium iterated from the net's positions in
 * *start instead of its initial shape (the error estimate's companion starts from the
 * run's net: the same net over a coarser grid). The equilibrium is the same; only the
 * iterations to it change. start is ignored when NULL, when its net is not this scene's
 * (another node count or initial shape) and for the dynamic integrator.
 */
int av_solve_from(const av_scene *s, const av_hooks *hooks, const av_net_start *start,
                  av_result *r);

/**
 * The explicit steps the dynamic integrator would take over a validated scene: *step_s
 * gets its stable step (the bound of src/core/dynamic.c on the model at rest, mass
 * scaling included), *steps their number over the duration. Builds the model, does not
 * solve. Returns AV_OK, AV_ENOMEM, or AV_EINPUT when the scene cannot be built (*step_s
 * and *steps are then 0).
 */
int av_dynamic_plan(const av_scene *s, double *step_s, double *steps);

#ifdef __cplusplus
}
#endif
#endif
