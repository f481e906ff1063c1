/*
 * net.h — the discrete cable net (Nicot et al., Part I, section 3.2.3 and 3.3.2;
 * DESIGN.md section 4): triangular panels, their regular subdivision, tension-only
 * wires (54), the initial bulge, node masses and gravity (53).
 *
 * Coordinates: x1 down the fall line, x2 across the slope, x3 normal to the ground (m).
 * The net stands at x1 = L (the front of the snowpack) and bulges downstream.
 */
#ifndef AVANET_NET_H
#define AVANET_NET_H

#include "avanet/relax.h"
#include "avanet/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AV_STEEL_DENSITY_KG_M3 7850.0
#define AV_G_M_S2 9.81

typedef struct av_net {
    int n_nodes;
    double (*x0)[3];      /**< initial (unstressed) positions, m */
    double *mass_kg;      /**< node mass */
    unsigned char *fixed; /**< 1 for a panel vertex (pole head or anchor) */
    int n_wires;
    int (*wire)[2];     /**< node indices */
    signed char *wrap;  /**< end 1 is its node's image wrap periods on in x2 (NULL: none) */
    double period_m;    /**< the period of wrap, 0 without periodic sides */
    double *l0_m;       /**< rest length = initial length */
    double *es_n;       /**< axial stiffness E S, N */
    double *breaking_n; /**< breaking load, 0 if not given */
    av_wire_kind *kind;
    int n_panels;
    av_panel *panels; /**< the panels the net was built from (owned) */
} av_net;

/**
 * Build the net of a scene: panels from the "row" layout (poles sorted by x2, at least
 * two, or one with period_m > 0; period_m as for av_net_row_panels(), 0 unless the sides
 * are periodic) or the
 * explicit list, each cut into the regular subdivision whose edge length is
 * at most spec->mesh_m (interior nodes have six neighbours), nodes on shared edges merged
 * (with period_m > 0, a point and its images a period away too: see wrap), perimeter ropes
 * along panel edges, the bulge x1 = L + sag 27 b1 b2 b3 in each panel.
 * Returns AV_OK, AV_EINPUT (msg says why, e.g. a panel of zero area), or AV_ENOMEM.
 * The caller releases the net with av_net_release() whatever the return.
 */
int av_net_build(const av_net_spec *spec, const av_pole *poles, int n_poles, double length_m,
                 double period_m, av_net *net, char *msg, size_t msg_len);

/**
 * The panels of the "row" layout into out (room for 2 n_poles panels; poles sorted by x2,
 * at least two, or one with period_m > 0): around each pole an upright triangle, apex at its head,
 * base on the ground from half a spacing before to half a spacing after it; between neighbouring
 * pole heads an inverted triangle, apex on the ground midway. With period_m > 0 (periodic sides, an
 * endless row) the last pole's neighbour is the first one's image at x2 + period_m: the end poles
 * use that spacing, and one more inverted triangle joins the last head to that image, reaching
 * beyond the period (the snow contact wraps it). Without, the end poles use the spacing to their
 * one neighbour. Returns the count.
 */
int av_net_row_panels(const av_pole *poles, int n_poles, double period_m, av_panel *out);
void av_net_release(av_net *net);

/** Vector from end 0 to end 1 of wire w at positions x (its end 1's image, see wrap). */
static inline void av_net_wire_vector(const av_net *net, int w, const double (*x)[3], double d[3]) {
    const double *a = x[net->wire[w][0]], *b = x[net->wire[w][1]];
    d[0] = b[0] - a[0];
    d[1] = b[1] - a[1] + (net->wrap ? net->wrap[w] * net->period_m : 0.0);
    d[2] = b[2] - a[2];
}

/**
 * Forces on the nodes at positions x (n_nodes x 3): wire forces (54), tension only, plus
 * gravity m g (sin psi, 0, -cos psi). f is overwritten (N); tension_n (may be NULL) gets
 * each wire's tension (N, >= 0). Fixed nodes get the force the wires put on them too
 * (their reaction is its opposite).
 */
void av_net_forces(const av_net *net, double slope_rad, const double (*x)[3], double (*f)[3],
                   double *tension_n);

/**
 * Stiffness bound per node and direction at x (n_nodes x 3, N/m): sum over attached
 * wires of E S / l0 plus the geometric stiffness T / l, for the fictitious masses.
 */
void av_net_stiffness(const av_net *net, const double (*x)[3], double (*k)[3]);

/**
 * Equilibrium of the net alone (wires, gravity on a slope of slope_rad, and the extra
 * nodal loads load_n, N, n_nodes x 3, may be NULL) by av_relax() over every node's three
 * coordinates; fixed nodes keep the positions they have in x. x (n_nodes x 3, m) is the
 * start in and the equilibrium out. o and st as for av_relax() (st may be NULL).
 * Returns av_relax()'s status (AV_OK, AV_ENOCONV, AV_EUNSTABLE, AV_EINPUT, AV_ENOMEM).
 */
int av_net_relax(const av_net *net, double slope_rad, const double (*load_n)[3],
                 const av_relax_opts *o, double (*x)[3], av_relax_stats *st);

#ifdef __cplusplus
}
#endif
#endif
