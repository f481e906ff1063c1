/*
 * law.h — the micro-directional constitutive law of one snow material point
 * (Nicot et al., Part I, section 2; DESIGN.md section 2).
 *
 * A material point is a set of ice-bond directions n(theta, phi) (5) on the half
 * sphere, each with a quadrature weight w_q (summing to 1) and an intact flag
 * lambda_q (21). Bonds obey the local law (3) and break for good at the tensile
 * strength (4). The macro stress is (22).
 *
 * Only the two shear strains a snow element feels are driven: eps12 and eps13
 * (tensor components; the engineering shear strain is twice these).
 *
 * No I/O, no threads, no globals: every object is owned by its caller.
 */
#ifndef AVANET_LAW_H
#define AVANET_LAW_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Density of ice used in beta0 and in the RVE volume (36), kg/m^3. */
#define AV_RHO_ICE_KG_M3 915.0
/** Number of bonds of the representative volume element in (36). */
#define AV_RVE_BONDS 1000.0

/** Ice-bond parameters of a layer. */
typedef struct av_ice {
    double young_pa;          /**< K_ice, Pa, > 0 */
    double viscosity_pa_s;    /**< eta_ice, Pa s, > 0; INFINITY for purely elastic bonds */
    double exponent;          /**< alpha_ice, dimensionless, > 0 (1 = linear Maxwell) */
    double failure_stress_pa; /**< sigma_f, Pa, > 0; INFINITY for bonds that never fail */
} av_ice;

/** One snow layer (DESIGN.md section 1). */
typedef struct av_layer {
    double thickness_m;      /**< h_l, m */
    double density_kg_m3;    /**< rho_l, kg/m^3 */
    double coordination;     /**< mean coordination number n_c */
    double grain_diameter_m; /**< d, m */
    av_ice ice;
    double fabric_a; /**< f_phi^0 proportional to 1 + a cos 2phi, |a| < 1; 0 = uniform */
} av_layer;

/** Status codes shared by the whole library. */
enum {
    AV_OK = 0,
    AV_EINPUT = 2,    /**< a parameter is out of its documented range */
    AV_ENOMEM = 3,    /**< allocation failed */
    AV_ENOCONV = 4,   /**< an iteration reached its cap */
    AV_EUNSTABLE = 5, /**< no equilibrium exists */
    AV_ECANCEL = 6    /**< the caller asked to stop */
};

/**
 * Directions and weights of the quadrature (DESIGN.md section 2): theta midpoints x
 * Gauss-Legendre in mu = cos(phi), weighted by the initial fabric f_phi^0.
 * Immutable once built; may be shared by any number of material points.
 */
typedef struct av_quad {
    int n_theta, n_mu; /**< resolution */
    int n;             /**< n_theta * n_mu directions */
    double *w;         /**< weights, sum 1 */
    double (*dir)[3];  /**< unit directions n_q */
} av_quad;

/**
 * Build the quadrature for an initial fabric cos2_anisotropy a (0 = uniform).
 * Returns NULL on bad arguments (n_theta, n_mu < 1, |a| >= 1) or allocation failure.
 * The caller frees it with av_quad_free().
 */
av_quad *av_quad_new(int n_theta, int n_mu, double fabric_a);
void av_quad_free(av_quad *q);

/**
 * The constant part of a material law: a layer's parameters bound to a quadrature.
 * Plain data filled by av_law_init(); holds a borrowed pointer to the quadrature.
 */
typedef struct av_law {
    const av_quad *quad; /**< borrowed; must outlive the law */
    av_ice ice;
    double beta0; /**< n_c rho / rho_ice */
    double tau_s; /**< relaxation time eta/K, s; INFINITY for elastic bonds */
} av_law;

/** Fill a law from a layer and a quadrature. Returns AV_OK or AV_EINPUT. */
int av_law_init(av_law *law, const av_layer *layer, const av_quad *quad);

/**
 * State of one material point at the end of the last accepted step.
 * Created by av_point_init(), released by av_point_release().
 */
typedef struct av_point {
    double sigma12_pa, sigma13_pa; /**< macro shear stress (22), Pa */
    double phi;                    /**< bond fraction phi(lambda), 0..1 */
    /* Linear bonds (exponent 1): Maxwell-filtered history of beta0-scaled strain, so the
     * local stress of every intact direction is K n.H.n (no per-direction state). */
    double hist12, hist13;
    /* Linear bonds: the localised strain rate beta0 phi dE / dt of the last creep step
     * committed and that step's length; has_rate 0 until one is (see av_point_commit). */
    double rate12, rate13, rate_dt_s;
    int has_rate;
    double a1212, a1213, a1313; /**< A_ijkl (24) of the current bonds */
    unsigned char *lambda;      /**< intact flag per direction; NULL while all are intact */
    double *sig;                /**< local stress per direction (exponent != 1 only), Pa */
} av_point;

/** Initialise an unstressed, intact point. Returns AV_OK or AV_ENOMEM. */
int av_point_init(const av_law *law, av_point *p);
void av_point_release(av_point *p);
/** Deep copy (dst must be released or uninitialised). Returns AV_OK or AV_ENOMEM. */
int av_point_copy(const av_law *law, av_point *dst, const av_point *src);

/**
 * Trial stress at the end of a step of dt_s seconds, from the accepted state p, under
 * a macro strain increment (d12, d13) over the step, with p's bonds as they are (no new
 * failure). The increment is spread evenly over the step, or, for linear bonds whose
 * point has the rate of a previous creep step, at a rate linear in time through that
 * step's mean rate and this one's (second order in dt). Writes the stress (Pa) and, when
 * tangent is not NULL, the tangent d sigma_1i / d eps_1j (Pa per unit strain, 2x2, rows
 * 12 and 13). Pure. dt_s >= 0; dt_s = 0 is an instantaneous (elastic) strain jump.
 */
void av_point_trial(const av_law *law, const av_point *p, double d12, double d13, double dt_s,
                    double sigma_pa[2], double tangent[2][2]);

/**
 * Break, for good, every intact direction whose trial local stress at the end of the
 * step reaches the failure stress, recomputing the step's stress after each round of
 * failures (the localisation (17) depends on phi) until no new bond fails.
 * p's accepted history is not advanced (nor are sigma12_pa, sigma13_pa: commit the step
 * to get the stress with the new bonds). Returns the number of bonds broken (>= 0), or
 * -AV_ENOMEM (p's bonds then hold the failures found so far).
 */
int av_point_break(const av_law *law, av_point *p, double d12, double d13, double dt_s);

/** Accept the step: advance p's history and stress by the step. creep_rate: the step's
 * increment is creep at a rate the next step may extrapolate (not a loading step's,
 * which holds the instantaneous elastic response; not an explicit dynamic step). */
void av_point_commit(const av_law *law, av_point *p, double d12, double d13, double dt_s,
                     int creep_rate);

/**
 * Mandel matrix M (27) of a set of bonds (lambda NULL = all intact), row-major 6x6 in
 * the order 11, 22, 33, 12, 13, 23.
 */
void av_mandel_matrix(const av_quad *q, const unsigned char *lambda, double m[6][6]);

/** Homogenisation coefficient C_h = beta0^2 phi (DESIGN.md section 2). */
double av_law_ch(const av_law *law, const av_point *p);

/** RVE volume (36), m^3, and its equivalent radius, m, for a layer. */
double av_rve_volume_m3(const av_layer *layer);
double av_rve_radius_m(const av_layer *layer);

#ifdef __cplusplus
}
#endif
#endif
