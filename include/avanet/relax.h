/*
 * relax.h — dynamic relaxation with kinetic damping (Barnes): the equilibrium solver of
 * the quasi-static integrator (DESIGN.md section 6).
 *
 * Each unknown gets a fictitious mass from its stiffness so that a fictitious time step
 * of 1 is stable whatever the stiffness contrast (steel against snow); the motion is
 * undamped except that every peak of the kinetic energy resets the velocities to zero.
 * Converged when the largest out-of-balance force is at most tol * force_scale.
 */
#ifndef AVANET_RELAX_H
#define AVANET_RELAX_H

#ifdef __cplusplus
extern "C" {
#endif

typedef struct av_relax_problem {
    int n;     /**< number of unknowns */
    void *ctx; /**< passed to every callback */
    /**
     * Out-of-balance force at x (external plus internal forces, the direction in which
     * x should move), length n, in N. Returns 0 (AV_OK) or a status that ends the solve.
     */
    int (*residual)(void *ctx, const double *x, double *r);
    /**
     * Stiffness estimate per unknown at x, N/m, > 0 (diagonal dominance bound: the sum
     * of the absolute stiffness of everything attached). Sets the fictitious masses.
     */
    void (*stiffness)(void *ctx, const double *x, double *k);
    /**
     * Optional (may be NULL): called after each position update, may change x and v
     * (a stuck degree of freedom, a released contact). Returns 1 if it changed anything.
     */
    int (*constrain)(void *ctx, double *x, double *v);
} av_relax_problem;

typedef struct av_relax_opts {
    double tol;         /**< relative tolerance on the largest residual */
    double force_scale; /**< N: the force the tolerance is relative to (> 0) */
    long max_iter;      /**< iteration cap (> 0) */
    int mass_every;     /**< refresh the fictitious masses every this many iterations (>= 1) */
} av_relax_opts;

typedef struct av_relax_stats {
    long iterations;     /**< iterations done */
    long energy_peaks;   /**< kinetic-energy resets */
    double max_residual; /**< N, at the end */
    int converged;       /**< 1 if max_residual <= tol * force_scale */
} av_relax_stats;

/**
 * Relax x (length p->n, in and out) to equilibrium. Allocates its own workspace.
 * Returns 0 (AV_OK) when converged, AV_ENOCONV at the iteration cap (x is the last
 * iterate, finite), AV_ENOMEM, AV_EINPUT for bad options, or the residual's own status.
 * Never leaves NaN in x: a non-finite residual ends the solve with AV_EUNSTABLE.
 */
int av_relax(const av_relax_problem *p, const av_relax_opts *o, double *x, av_relax_stats *st);

#ifdef __cplusplus
}
#endif
#endif
