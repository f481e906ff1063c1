/*
 * estimate.c — the error estimate of a run (avanet/design.h, API.md second round:
 * numerics.error_estimate). The solver runs the same scene a second time, coarsened: cell
 * size and time step r = 2 times the run's (the companion). With f_h the run's figure and
 * f_rh the companion's, Richardson's rule for a method of order p gives the run's error
 *
 *     f_h - f = (f_rh - f_h) / (r^p - 1),  so  relative = |f_h - f_rh| / ((r^p - 1) |f_h|).
 *
 * The structure force is the sum of the poles' load and the fixed points' downslope load,
 * and |f_h - f_rh| is there the sum of the two parts' changes (at least the sum's own): on
 * cases/reference/deep_row at standard the sum was 98 840 N at 0.1 m and 98 935 N at 0.05 m
 * (an estimate of 0.1 %), while its true error is 1.4 % (100 245 N at 0.025 m); its parts
 * moved by -0.8 % and +1.4 %, an estimate of 1.1 %.
 *
 * The order is assumed, p = 1 (ESTIMATE_ORDER), not observed: a third, coarser solve (4 h)
 * would observe it, but on the reference scenes that level is not yet in the asymptotic
 * range (a 0.2 m cell is wider than a 0.15 m pole or anchor section) and the order it
 * shows is wrong by far. On two_span the largest anchor force moves by 240, 36, 36 and 15 N
 * from 0.2 to 0.1, 0.05, 0.025 and 0.0125 m cells: from 0.05 m the observed order is
 * between 0 and 1.2, while 0.2 / 0.1 / 0.05 m would give 2.7 and an estimate 5x too small.
 * Order 1 is what the discretisation has at least: a cell is held when its centre is inside
 * a section (first order in the cell size), and non-linear bonds' backward Euler is first
 * order in the step (linear bonds' update is of order 2). Where a figure converges at order
 * 2 the estimate is 3x too large; where it converges more slowly than order 1 it is too
 * small (docs/accuracy.md).
 *
 * The companion's cells stay no wider than the smallest section that catches snow (the
 * net's contact sections, the poles' widths): a coarser grid catches snow by another rule
 * (a section may hold no cell centre at all), so it is not the same discretisation. Where
 * 2 h would be wider, r = smallest section / h. On cases/example.json at standard (0.08 m
 * sections, 0.05 m cells) r = 2 gave the largest tension 3.51 kN against 2.22 kN, an
 * estimate of 58 % where the true error is 0.008 %; r = 1.6 gives 1.8 %. Below r = 1.25
 * (MIN_RATIO) the two solves are too alike for their difference to mean more than the
 * equilibrium tolerance, and there is no estimate.
 *
 * Choices where the contract is silent:
 * - The companion runs only after a run whose status is ok; else there is no estimate.
 * - Row heights follow avanet/cells.h at the coarser cell size, so a layer held at its
 *   minimum rows keeps them: its rows do not coarsen.
 * - A figure that is zero in the run (no net: no tension, no anchor, no deflection) has no
 *   relative error (NAN, written as null).
 * - A companion that does not solve (unstable, failed, cannot be built) leaves every figure
 *   without an estimate and says why.
 */
#include "avanet/design.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#define ESTIMATE_ORDER 1.0
#define MAX_RATIO 2.0
#define MIN_RATIO AV_ESTIMATE_MIN_RATIO

static double monotonic_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double av_estimate_ratio(const av_scene *s) {
    double smallest = INFINITY;
    if (s->net.present && s->net.contact_size_m > 0) smallest = s->net.contact_size_m;
    for (int i = 0; i < s->n_poles && s->poles; i++)
        if (s->poles[i].width_m > 0) smallest = fmin(smallest, s->poles[i].width_m);
    return fmin(MAX_RATIO, smallest / s->cell_m);
}

av_scene av_estimate_companion(const av_scene *s) {
    av_scene c = *s;
    double r = fmax(1.0, av_estimate_ratio(s));
    c.cell_m = r * s->cell_m;
    c.time_step_s = fmin(r * s->time_step_s, s->duration_s);
    c.output_every_s = s->duration_s;
    c.error_estimate = 0;
    return c;
}

/* The phase's fraction and ETA as the outer hook sees them: the run takes [0, share] of
 * the whole, the companion [share, 1]; while the run goes on, its ETA adds the companion's
 * predicted time, the run's own (elapsed + left) times the ratio of their costs. */
static int forward(void *ctx, double fraction, double eta_s) {
    av_share *sh = ctx;
    if (!sh->outer || !sh->outer->progress) return 0;
    double whole, eta = eta_s;
    if (sh->phase == 0) {
        whole = fraction * sh->share;
        if (eta_s >= 0) eta = eta_s + (monotonic_s() - sh->start_s + eta_s) * sh->ratio;
    } else {
        whole = sh->share + fraction * (1.0 - sh->share);
    }
    return sh->outer->progress(sh->outer->ctx, whole, eta);
}

const av_hooks *av_share_hooks(av_share *sh, const av_hooks *outer, double share, int phase) {
    sh->outer = outer;
    sh->share = share;
    sh->phase = phase;
    sh->start_s = monotonic_s();
    sh->ratio = share > 0.0 && share < 1.0 ? (1.0 - share) / share : 0.0;
    sh->hooks = (av_hooks){forward, sh};
    return &sh->hooks;
}

/* The structure force is a sum: the poles' own load and the fixed points' downslope load
 * (poles[].force_n, fixed_points[].force_n[0]). Two levels whose parts move apart can agree
 * on the sum by chance, and that agreement says nothing of the error; the bound on a sum's
 * change is the sum of its parts' changes. */
static double structure_change(const av_result *a, const av_result *b) {
    double d[2] = {0.0, 0.0};
    for (int i = 0; i < a->n_poles && a->poles; i++)
        d[0] += a->poles[i].force_n;
    for (int i = 0; i < b->n_poles && b->poles; i++)
        d[0] -= b->poles[i].force_n;
    for (int i = 0; i < a->n_fixed_points && a->fixed_points; i++)
        d[1] += a->fixed_points[i].force_n[0];
    for (int i = 0; i < b->n_fixed_points && b->fixed_points; i++)
        d[1] -= b->fixed_points[i].force_n[0];
    return fabs(d[0]) + fabs(d[1]);
}

int av_estimate_errors(const av_scene *s, const av_result *r, const av_hooks *hooks,
                       av_estimate *est, char *why, size_t why_len) {
    static const char *const status_names[] = {"ok", "unstable", "failed"};
    av_scene c = av_estimate_companion(s);
    av_result cr = {0};
    memset(est, 0, sizeof *est);
    est->made = 1;
    est->order = ESTIMATE_ORDER;
    est->cell_m = c.cell_m;
    est->time_step_s = c.time_step_s;
    for (int i = 0; i < AV_HEADLINES; i++)
        est->relative[i] = NAN;
    est->ratio = c.cell_m / s->cell_m;
    if (why && why_len) why[0] = '\0';
    if (av_estimate_ratio(s) < MIN_RATIO) {
        if (why && why_len)
            snprintf(why, why_len,
                     "error estimate: the cells (%g m) are too close to the smallest section "
                     "that catches snow for a coarser companion (at most %g m, a ratio "
                     "below %g); no estimate",
                     s->cell_m, av_estimate_ratio(s) * s->cell_m, MIN_RATIO);
        return AV_OK;
    }
    /* the companion holds the same net over coarser cells and steps: its first step starts
     * from the run's net, not from the unstressed shape, where the net's wires go taut one
     * after another over hundreds of Newton iterations (the example: 292 in the
     * companion's first step, 82 from the run's net). The equilibrium is the same. */
    av_net_start start = {r->net.n_nodes, (const double(*)[3])r->net.initial_nodes_m,
                          (const double(*)[3])r->net.nodes_m};
    int rc = av_solve_from(&c, hooks, r->net.n_nodes > 0 ? &start : NULL, &cr);
    est->companion_s = cr.numerics.wall_s;
    if (rc == AV_ECANCEL || rc == AV_ENOMEM) {
        av_result_release(&cr);
        return rc;
    }
    if (rc != AV_OK || cr.status != AV_STATUS_OK) {
        const char *status = rc != AV_OK ? "could not be built" : status_names[cr.status];
        if (why && why_len)
            snprintf(why, why_len,
                     "error estimate: the companion solve (cell %g m, step %g s) %s%s%s%s; no "
                     "estimate",
                     c.cell_m, c.time_step_s, rc != AV_OK ? "" : "ended ", status,
                     cr.n_messages ? ": " : "", cr.n_messages ? cr.messages[0] : "");
        av_result_release(&cr);
        return AV_OK;
    }
    double fh[AV_HEADLINES], f2h[AV_HEADLINES];
    av_result_headlines(r, fh);
    av_result_headlines(&cr, f2h);
    double scale = pow(est->ratio, est->order) - 1.0;
    for (int i = 0; i < AV_HEADLINES; i++) {
        double change = fabs(fh[i] - f2h[i]);
        if (i == AV_FIG_STRUCTURE_FORCE) change = fmax(change, structure_change(r, &cr));
        if (fabs(fh[i]) > 0.0) est->relative[i] = change / (scale * fabs(fh[i]));
    }
    est->ok = 1;
    av_result_release(&cr);
    return AV_OK;
}
