/*
 * net.c — mechanics of the cable net (Nicot et al., Part I, section 3.3.2; DESIGN.md
 * section 4): tension-only wires (54), node weight on the slope (53 without the snow
 * term, which the contact module adds), the stiffness bound that sets the fictitious
 * masses of dynamic relaxation, and the equilibrium of the net alone.
 *
 * Stiffness bound: a taut wire's tangent stiffness is E S / l0 along it and T / l across
 * it (geometric stiffness); E S / l0 + T / l bounds every component of it in every
 * direction. The E S / l0 part is kept for slack wires too, so the fictitious masses
 * stay stable when a slack wire comes taut, and so a flat unstressed net (zero
 * transverse stiffness at the start) still has finite masses: the load itself moves
 * the nodes out of plane and the tension builds up, no perturbation is needed.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "avanet/law.h"
#include "avanet/net.h"

/* Tension of wire w at positions x, N (>= 0); d gets the vector from end 0 to end 1 and
 * *len its length. */
static double wire_tension(const av_net *net, int w, const double (*x)[3], double d[3],
                           double *len) {
    av_net_wire_vector(net, w, x, d);
    double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    *len = l;
    double l0 = net->l0_m[w];
    return l > l0 ? net->es_n[w] * (l - l0) / l0 : 0.0;
}

void av_net_forces(const av_net *net, double slope_rad, const double (*x)[3], double (*f)[3],
                   double *tension_n) {
    const double g[3] = {AV_G_M_S2 * sin(slope_rad), 0.0, -AV_G_M_S2 * cos(slope_rad)};
    for (int i = 0; i < net->n_nodes; i++)
        for (int c = 0; c < 3; c++)
            f[i][c] = net->mass_kg[i] * g[c];
    for (int w = 0; w < net->n_wires; w++) {
        double d[3], l;
        double t = wire_tension(net, w, x, d, &l);
        if (tension_n) tension_n[w] = t;
        if (t == 0.0) continue;
        int a = net->wire[w][0], b = net->wire[w][1];
        for (int c = 0; c < 3; c++) {
            double fc = t * d[c] / l;
            f[a][c] += fc;
            f[b][c] -= fc;
        }
    }
}

void av_net_stiffness(const av_net *net, const double (*x)[3], double (*k)[3]) {
    memset(k, 0, (size_t)net->n_nodes * sizeof *k);
    for (int w = 0; w < net->n_wires; w++) {
        double d[3], l;
        double t = wire_tension(net, w, x, d, &l);
        /* Gershgorin row of the wire's block a n n^T + b (I - n n^T) in direction c:
         * (a - b) |n_c| sum_d |n_d| + b. A net lying across the slope is soft along k1,
         * where the snow pushes it: a per-direction bound lets it move there quickly. */
        double a = net->es_n[w] / net->l0_m[w], b = t > 0.0 ? t / l : 0.0;
        double n[3] = {0.0, 0.0, 0.0}, sum = 0.0;
        if (l > 0.0) {
            for (int c = 0; c < 3; c++)
                n[c] = fabs(d[c]) / l;
            sum = n[0] + n[1] + n[2];
        }
        for (int c = 0; c < 3; c++) {
            /* a slack wire folded to zero length (its ends met) points nowhere: the bound
             * of every direction, max |n_c| sum |n_d| = (1 + sqrt 3) / 2 */
            double s = l > 0.0 ? fmax(a - b, 0.0) * n[c] * sum + b : 1.3660254037844386 * a;
            k[net->wire[w][0]][c] += s;
            k[net->wire[w][1]][c] += s;
        }
    }
}

typedef struct net_problem {
    const av_net *net;
    double slope_rad;
    const double (*load)[3];
    double (*f)[3];
} net_problem;

static int net_residual(void *ctx, const double *x, double *r) {
    net_problem *np = ctx;
    const av_net *net = np->net;
    av_net_forces(net, np->slope_rad, (const double(*)[3])x, np->f, NULL);
    for (int i = 0; i < net->n_nodes; i++)
        for (int c = 0; c < 3; c++)
            r[3 * i + c] = net->fixed[i] ? 0.0 : np->f[i][c] + (np->load ? np->load[i][c] : 0.0);
    return AV_OK;
}

static void net_stiffness(void *ctx, const double *x, double *k) {
    net_problem *np = ctx;
    av_net_stiffness(np->net, (const double(*)[3])x, (double(*)[3])k);
}

int av_net_relax(const av_net *net, double slope_rad, const double (*load_n)[3],
                 const av_relax_opts *o, double (*x)[3], av_relax_stats *st) {
    if (!net || !x || net->n_nodes < 1) return AV_EINPUT;
    net_problem np = {net, slope_rad, load_n, NULL};
    np.f = malloc((size_t)net->n_nodes * sizeof *np.f);
    if (!np.f) return AV_ENOMEM;
    av_relax_problem p = {3 * net->n_nodes, &np, net_residual, net_stiffness, NULL};
    int rc = av_relax(&p, o, &x[0][0], st);
    free(np.f);
    return rc;
}
