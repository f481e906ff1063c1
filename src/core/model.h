/*
 * model.h — the assembled scene the integrators work on (internal to the solver library).
 *
 * The snowpack is a Lagrangian grid of snow elements (Nicot et al., Part I, section
 * 3.2.2 and 3.3.1; DESIGN.md section 3): n2 columns across the slope times n3 rows
 * normal to it, each cell a bar of length L along k1 with one unknown u (its displacement
 * along k1). Cells interact through shear faces, each a material point of section 2.
 * The net (net.h) and the contacts between cells and net nodes (section 3.3.3) complete
 * the system. Each physical effect lives in its own file and adds its forces to one
 * residual; the integrators (quasistatic.c, dynamic.c) only see degrees of freedom.
 *
 * Units: m, N, Pa, kg, s. Cells are indexed c = i2 * n3 + i3 (x2 outer, ground first).
 */
#ifndef AVANET_MODEL_H
#define AVANET_MODEL_H

#include <time.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#include "avanet/law.h"
#include "avanet/net.h"
#include "avanet/scene.h"

/* The effects a scene can switch on (DESIGN.md section 7). */
typedef enum {
    AV_FX_SNOW = 0,  /* snow elements and their shear faces: always */
    AV_FX_FRICTION,  /* Coulomb friction on the ground */
    AV_FX_POLES,     /* cells blocked upstream of poles */
    AV_FX_WALLS,     /* blocked lateral sides */
    AV_FX_NET,       /* cable net */
    AV_FX_CONTACT,   /* snow-net contact */
    AV_FX_FAILURE,   /* ice-bond failure */
    AV_FX_NONLINEAR, /* bonds with exponent != 1 */
    AV_FX_COUPLING,  /* eps12 at x3-faces and eps13 at x2-faces (anisotropic bonds) */
    AV_FX_COUNT
} av_effect;

typedef enum {
    AV_FACE_UP = 0, /* between a cell and the one above it (normal x3): sigma13 */
    AV_FACE_SIDE,   /* between a cell and its neighbour in +x2 (normal x2): sigma12 */
    AV_FACE_GROUND, /* between a base cell and the ground, half a cell below */
    AV_FACE_WALL    /* between an edge cell and a blocked side, half a cell away */
} av_face_kind;

typedef struct av_face {
    av_face_kind kind;
    int a, b;        /* cells: a below/left, b above/right; b = -1 for ground and walls */
    int wall_side;   /* AV_FACE_WALL: -1 the wall at x2 = 0, +1 the wall at x2 = w */
    int law;         /* index of the layer whose law the face takes */
    double area_m2;  /* L w_e (normal x3) or L h_e (normal x2) */
    double dist_m;   /* distance the strain is taken over (d or d_eff) */
    double dist0_m;  /* dist_m of the grid and the poles, before any net section's edge */
    double area0_m2; /* area_m2 of the grid, before any net section's aperture */
    av_point pt;     /* material state at the start of the current step */
    double d12, d13; /* strain increment of the current trial */
    double force_n;  /* shear force on a (and -force on b) of the current trial */
    int coupled;     /* 1 once the bonds couple eps12 and eps13 (A_1213 != 0) */
    int slipping;    /* ground faces: the trial slips on the ground */
} av_face;

/* Contact state of a cell with respect to the net (DESIGN.md section 5). */
typedef enum {
    AV_CELL_FREE = 0, /* under no node: flows through the mesh */
    AV_CELL_UNDER,    /* under a node, upstream of it */
    AV_CELL_TOUCH,    /* in contact: moves with the node (55) */
    AV_CELL_PASSED    /* under a node but already downstream of it: not caught */
} av_cell_contact;

/* The free nodes a cell in contact moves with along k1 and their shares of it (summing to
 * 1): the parts of the cell inside each node's section, nearest node where they overlap. */
#define AV_TIE_MAX 4
typedef struct av_tie {
    int n;
    int node[AV_TIE_MAX];
    double w[AV_TIE_MAX];
} av_tie;

/* What the caller's hooks were last told (solve.c), so that an integrator can call them
 * within a step too: a step can last most of a run (the first holds the elastic response),
 * and a cancel must not wait for its end. */
typedef struct av_progress {
    const av_hooks *hooks;  /* may be NULL */
    double done;            /* fraction of the duration done when the current step began */
    double share;           /* fraction of the duration the current step adds */
    double eta_s, eta_at_s; /* last estimate of the seconds left (< 0: none yet), and when */
} av_progress;

typedef struct av_model {
    const av_scene *scene;
    double slope_rad, mu_ground; /* psi, tan(phi_s) */
    double g1, g3;               /* gravity along k1 and k3 (g3 < 0) */
    /* grid */
    int n2, n3, n_cells;
    double w_e;            /* column width */
    double *row_h, *row_z; /* row height and centre height, n3 */
    int *row_layer;        /* layer of each row */
    double *cell_mass;     /* rho V, per cell */
    double *cell_weight1;  /* rho V g sin psi */
    double *column_normal; /* weight of the column normal to the ground, per column */
    av_quad **quads;       /* one per layer */
    av_law *laws;          /* one per layer */
    int n_faces;
    av_face *faces;
    int *cell_faces; /* faces touching each cell: CSR offsets in cell_face_ptr */
    int *cell_face_ptr;
    /* state of the cells at the start of the step */
    double *u;              /* displacement along k1 */
    double *du;             /* increment of the current trial */
    double *du_last;        /* increment of the last accepted step */
    double *glide;          /* ground slip under each column (accumulated) */
    double *ground_force;   /* friction on each base cell of the current trial (N, <0 holds) */
    double *ground_force_c; /* ground_force at the last commit: the state a result reports */
    double walls_c;         /* the walls' force on the snow at the last commit */
    /* blocking */
    unsigned char *blocked; /* 1: pole, 2: fixed net node */
    int *cell_pole;         /* pole index of a pole-blocked cell, else -1 */
    double *reaction;       /* force on each blocked or tied cell from the structure */
    double *kcell;          /* scratch: cell stiffness */
    /* net */
    int has_net;
    av_net net;
    double (*x)[3];  /* node positions at the start of the step */
    double (*dx)[3]; /* increments of the current trial */
    double (*dx_last)[3];
    double (*node_force)[3];   /* of the current trial */
    double *tension;           /* per wire, current trial */
    double (*node_force_c)[3]; /* node_force at the last commit */
    double *tension_c;         /* tension at the last commit */
    double (*xt)[3];           /* scratch: node positions of the current trial */
    double (*knode)[3];        /* scratch: node stiffness */
    /* contact */
    av_cell_contact *contact;
    int *cell_node;  /* node whose section holds the cell's centre, or -1 */
    int *node_holds; /* scratch: whether a node's section holds a cell's centre */
    int *cell_owner; /* scratch: each cell's node by the catch rule, or -1 (contact.c) */
    av_tie *tie;     /* the nodes the cell moves with once in contact */
    double *gap;     /* front's gap to its nodes' X1 when the contact was made */
    /* degrees of freedom */
    int n_dof;
    int *cell_dof;      /* own unknown; -1: blocked or in contact (then its nodes' k1) */
    int (*node_dof)[3]; /* -1: fixed */
    /* effects */
    unsigned char on[AV_FX_COUNT];
    double fx_time[AV_FX_COUNT];
    /* per-step settings */
    double dt;
    long steps_done;    /* accepted steps */
    int creep_rate;     /* the step being solved is creep a later one may extrapolate */
    double force_scale; /* the largest cell weight, N */
    av_progress progress;
} av_model;

/* Wall-clock helpers for the per-effect timing. */
double av_now(void);

/* solve.c: call the caller's progress hook from within a step, within (0..1) of the step
 * done (0 when unknown: the fraction stays at the step's start). AV_ECANCEL when the
 * caller asks to stop, else AV_OK. */
int av_progress_poll(const av_model *m, double within);

/* --- grid.c --- */
int av_model_build(av_model *m, const av_scene *s, char *msg, size_t msg_len);
void av_model_release(av_model *m);
static inline double av_cell_x2(const av_model *m, int c) {
    return (c / m->n3 + 0.5) * m->w_e;
}
static inline double av_cell_x3(const av_model *m, int c) {
    return m->row_z[c % m->n3];
}

/* Distance of a face whose no-slip side is a wall (a pole's side, a net section's edge)
 * lying free_gap from the free cell's centre, the cells' centres being centre_gap apart:
 * the centre distance scaled to the wall, kept between a quarter of it (a wall just beside
 * a free centre cannot make the face arbitrarily stiff) and 1.25 times it (a blocked cell
 * whose centre lies up to a quarter of a cell outside the pole, poles.c). */
static inline double av_wall_dist(double dist, double free_gap, double centre_gap) {
    double d = dist * free_gap / centre_gap;
    return d < 0.25 * dist ? 0.25 * dist : d > 1.25 * dist ? 1.25 * dist : d;
}

/* --- snow.c: shear faces --- */
void av_snow_forces(av_model *m, double *f);
void av_snow_stiffness(av_model *m, double *k);
int av_snow_break(av_model *m);
void av_snow_commit(av_model *m);
double av_snow_min_bond_fraction(const av_model *m, double *cell_phi);

/* --- friction.c: the ground --- */
void av_friction_forces(av_model *m, double *f);
void av_friction_commit(av_model *m);

/* --- poles.c --- */
int av_poles_block(av_model *m, char *msg, size_t msg_len);

/* --- contact.c --- */
void av_contact_refresh(av_model *m);
int av_contact_update(av_model *m, const double *cell_force);
/* Cells (not blocked by a pole) a node's section holds at the nodes' present positions:
 * those whose centre lies in it, or the cell a node lies in when its section holds no
 * centre. */
int av_contact_cells_under(av_model *m);
/* The k1 position the front of cell c in contact meets: its nodes' X1 in x, by their shares. */
double av_contact_x1(const av_model *m, int c, const double (*x)[3]);

/* --- dof.c: degrees of freedom and the assembled residual --- */
int av_dof_number(av_model *m);
/* The unknowns cell c moves with along k1 and their weights (its own with weight 1, or its
 * nodes' k1 unknowns by their shares); returns how many, 0 when it is blocked. */
int av_cell_dofs(const av_model *m, int c, int dof[AV_TIE_MAX], double w[AV_TIE_MAX]);
/* v[d] += w value over the unknowns d cell c moves with (a force, stiffness, mass or
 * momentum of the cell onto them). */
void av_cell_spread(const av_model *m, int c, double value, double *v);
/* start + sum of w v[d] over the unknowns d cell c moves with (its value from theirs). */
double av_cell_gather(const av_model *m, int c, const double *v, double start);
void av_dof_scatter(av_model *m, const double *x);
void av_dof_gather(const av_model *m, double *x);
void av_model_forces(av_model *m, double *cell_f);
int av_dof_residual(av_model *m, const double *x, double *r, double *cell_f);
void av_dof_stiffness(av_model *m, const double *x, double *k);
/* The global balance along k1: the out-of-balance forces r summed over the unknowns that
 * move along k1, each counted once (a cell in contact has none of its own: it moves with
 * its nodes'; a dynamic state's r is its inertia), and the weight along k1 of the cells
 * and the net's nodes that drives it. */
double av_dof_sum_k1(const av_model *m, const double *r);
double av_driving_k1(const av_model *m);
void av_model_commit(av_model *m);

#endif

/* --- integrators --- */
typedef struct av_step_stats {
    long iterations;     /* equilibrium iterations of the step (dynamic relaxation) */
    long newton;         /* Newton iterations of the step */
    double max_residual; /* largest out-of-balance force at the end, relative to force_scale */
    int rounds;          /* equilibria solved (contact changes, new failures) */
    int broken;          /* bonds broken in the step */
} av_step_stats;

/* sparse.c: the tangent as one sparse symmetric matrix and its Cholesky factor (CHOLMOD).
 * Usage: pattern_begin, pattern_add for every coupling, pattern_end (analyses a new
 * pattern, keeps the factor of an unchanged one); then per factorisation zero, add,
 * factor; then solve. Errors: AV_ENOMEM; AV_ENOCONV from add for a pair outside the
 * pattern, from factor for a matrix that is not positive definite, from solve without a
 * factor. One per solver: never shared between threads. */
typedef struct av_sparse av_sparse;
av_sparse *av_sparse_new(void); /* NULL when out of memory */
void av_sparse_free(av_sparse *s);
void av_sparse_pattern_begin(av_sparse *s, int n);
int av_sparse_pattern_add(av_sparse *s, int i, int j);
int av_sparse_pattern_end(av_sparse *s);
/* A key the caller gives the pattern it built (after pattern_end), to know it again
 * without building it: keyed says whether s holds the pattern of n unknowns given key. */
void av_sparse_set_key(av_sparse *s, unsigned long long key);
int av_sparse_keyed(const av_sparse *s, int n, unsigned long long key);
void av_sparse_zero(av_sparse *s);
int av_sparse_add(av_sparse *s, int i, int j, double v);
int av_sparse_factor(av_sparse *s);
/* The factor held, of A, made that of A + C C^T (update) or A - C C^T (downdate): C has k
 * columns, column j its rows i[p[j]] .. i[p[j + 1] - 1] (repeats summed) with values x,
 * inside the pattern. AV_ENOCONV when there is no factor, the result is not positive
 * definite (then none is held) or the update would cost more than factoring again (then
 * the factor is unchanged): factor again; AV_ENOMEM. */
int av_sparse_updown(av_sparse *s, int update, int k, const int *p, const int *i, const double *x);
int av_sparse_solve(av_sparse *s, const double *r, double *x);

/* Scratch an integrator needs, sized for the largest number of unknowns, and the tangent's
 * sparse factor (made by the first Newton solve, kept while the pattern holds). */
typedef struct av_work {
    double *x, *r, *cell_f, *k, *v, *mass;
    int cap;
    av_sparse *sparse;
} av_work;

int av_work_init(av_work *w, const av_model *m);
void av_work_release(av_work *w);

/* quasistatic.c: one creep step of dt (equilibrium, contacts, failures, commit). */
int av_quasistatic_step(av_model *m, av_work *w, double dt, av_step_stats *st, char *msg,
                        size_t msg_len);

/* newton.c: Newton iterations with the sparse tangent on the step's equilibrium, from
 * w->x. AV_OK when the largest out-of-balance force is below tol * force_scale; AV_ENOCONV
 * when it cannot get there (w->x is then the best state found); AV_EUNSTABLE when a step
 * takes an unknown beyond bound_m and leaves the out-of-balance force as it was (nothing
 * holds the snow: its potential falls without end). */
int av_newton_solve(av_model *m, av_work *w, double tol, double bound_m, long *iterations,
                    double *max_residual);

/* dynamic.c: explicit central differences with physical (optionally scaled) masses. */
typedef struct av_dynamic {
    double dt;           /* stable time step used, s */
    double dt_critical;  /* estimated critical step, s */
    double damping;      /* mass-proportional damping coefficient, 1/s */
    double omega_max;    /* highest frequency bound, rad/s */
    double mass_scaling; /* factor applied to every mass */
    double *vcell;       /* velocity of each cell along k1, m/s (owned) */
    double (*vnode)[3];  /* velocity of each net node, m/s (owned) */
    long steps;          /* time steps taken */
} av_dynamic;

/* Estimate the stable step and damping, allocate the velocities. */
int av_dynamic_init(av_model *m, av_work *w, av_dynamic *dyn);
void av_dynamic_release(av_dynamic *dyn);

int av_dynamic_advance(av_model *m, av_work *w, av_dynamic *dyn, double span_s, av_step_stats *st,
                       char *msg, size_t msg_len);
