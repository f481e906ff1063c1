/*
 * quasistatic.c — the default integrator (DESIGN.md section 6): creep steps of dt, each
 * solved for the equilibrium of every cell, net node and contact group by Newton
 * iterations on the sparse tangent (newton.c), with dynamic relaxation (relax.h) as the
 * fallback from the best state Newton found. Then contacts are updated (new fronts reaching their
 * node, cells that would pull their node upslope released) and bond failures checked; any change
 * re-enters the equilibrium of the same step until none is left. Each step starts from
 * the last step's increment scaled to the new step (a warm start: creep is nearly steady).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avanet/relax.h"
#include "model.h"

#define AV_MAX_ROUNDS 200
#define AV_BALANCE_TOL 1e-7
#define AV_BALANCE_LIMIT 1e-6
#define AV_TIGHTENINGS 4 /* equilibria, each at a tenth of the last tolerance */
#define AV_POLL_EVERY 64 /* relaxation iterations are one residual each: cheap */

int av_work_init(av_work *w, const av_model *m) {
    memset(w, 0, sizeof *w);
    w->cap = m->n_cells + (m->has_net ? 3 * m->net.n_nodes : 0) + 1;
    size_t n = (size_t)w->cap;
    w->x = calloc(n, sizeof(double));
    w->r = calloc(n, sizeof(double));
    w->k = calloc(n, sizeof(double));
    w->v = calloc(n, sizeof(double));
    w->mass = calloc(n, sizeof(double));
    w->cell_f = calloc((size_t)m->n_cells, sizeof(double));
    if (!w->x || !w->r || !w->k || !w->v || !w->mass || !w->cell_f) {
        av_work_release(w);
        return AV_ENOMEM;
    }
    return AV_OK;
}

void av_work_release(av_work *w) {
    free(w->x);
    free(w->r);
    free(w->k);
    free(w->v);
    free(w->mass);
    free(w->cell_f);
    av_sparse_free(w->sparse);
    memset(w, 0, sizeof *w);
}

typedef struct qs_ctx {
    av_model *m;
    av_work *w;
    double bound_m; /* an increment beyond this means nothing holds the snow */
    long calls;     /* residuals evaluated, to ask the caller's hook every AV_POLL_EVERY */
} qs_ctx;

static int qs_residual(void *ctx, const double *x, double *r) {
    qs_ctx *q = ctx;
    if (q->calls++ % AV_POLL_EVERY == 0 && av_progress_poll(q->m, 0.0) != AV_OK) return AV_ECANCEL;
    for (int i = 0; i < q->m->n_dof; i++)
        if (!(fabs(x[i]) <= q->bound_m)) return AV_EUNSTABLE;
    return av_dof_residual(q->m, x, r, q->w->cell_f);
}

static void qs_stiffness(void *ctx, const double *x, double *k) {
    qs_ctx *q = ctx;
    av_dof_stiffness(q->m, x, k);
}

/* The global balance along k1 the result reports: the out-of-balance forces along k1
 * relative to the weight that drives them. */
static double imbalance(const av_model *m, const double *r) {
    double drive = fabs(av_driving_k1(m));
    return drive > 0.0 ? fabs(av_dof_sum_k1(m, r)) / drive : 0.0;
}

static double max_abs(const double *r, int n) {
    double mx = 0.0;
    for (int i = 0; i < n; i++)
        if (fabs(r[i]) > mx) mx = fabs(r[i]);
    return mx;
}

/* Warm start: the last accepted increments, scaled to the new step length. The first step
 * iterates from the net's trial the model holds: its initial shape, or the positions a
 * related run left (av_solve_from). */
static void warm_start(av_model *m, av_work *w, double ratio) {
    for (int c = 0; c < m->n_cells; c++)
        m->du[c] = ratio * m->du_last[c];
    if (m->has_net && m->steps_done > 0) {
        for (int j = 0; j < m->net.n_nodes; j++)
            for (int k = 0; k < 3; k++)
                m->dx[j][k] = ratio * m->dx_last[j][k];
    }
    av_dof_gather(m, w->x);
}

static int equilibrium(av_model *m, av_work *w, av_step_stats *st, char *msg, size_t msg_len) {
    const av_scene *s = m->scene;
    qs_ctx q = {m, w, 10.0 * (s->length_m + s->width_m), 0};
    av_relax_problem p = {m->n_dof, &q, qs_residual, qs_stiffness, NULL};
    double tol = s->tolerance;
    for (int attempt = 0; attempt < AV_TIGHTENINGS; attempt++) {
        long cap = 20000 + 400L * (m->n2 + m->n3);
        av_relax_opts o = {tol, m->force_scale, cap, 20};
        av_relax_stats rs = {0};
        double newton_residual = 0.0;
        int rc = m->n_dof > 0 ? av_newton_solve(m, w, tol, q.bound_m, &st->newton, &newton_residual)
                              : AV_OK;
        /* Newton's last residual is that of w->x (and the model's trial is its state) */
        int fresh = m->n_dof > 0 && rc == AV_OK;
        if (rc == AV_ENOCONV) rc = av_relax(&p, &o, w->x, &rs);
        st->iterations += rs.iterations;
        if (rc == AV_EUNSTABLE) {
            snprintf(msg, msg_len, "the snow moves without bound: nothing holds it");
            return rc;
        }
        if (rc == AV_ENOCONV) {
            snprintf(msg, msg_len,
                     "equilibrium not reached in %ld iterations (largest out-of-balance force "
                     "%.3g of the largest cell weight, tolerance %.3g)",
                     rs.iterations, rs.max_residual / m->force_scale, tol);
            st->max_residual = rs.max_residual / m->force_scale;
            return rc;
        }
        if (rc != AV_OK) return rc;
        rc = fresh ? AV_OK : av_dof_residual(m, w->x, w->r, w->cell_f);
        if (rc != AV_OK) return rc;
        st->max_residual = max_abs(w->r, m->n_dof) / m->force_scale;
        /* the global balance must hold as well as the local one: tighten until it does */
        double off = imbalance(m, w->r);
        if (off <= AV_BALANCE_TOL) return AV_OK;
        tol *= 0.1;
        /* the results promise a balance within AV_BALANCE_LIMIT: no run ends above it unsaid */
        if (attempt == AV_TIGHTENINGS - 1 && off > AV_BALANCE_LIMIT) {
            snprintf(msg, msg_len,
                     "global balance not reached: the out-of-balance forces sum to %.3g of the "
                     "driving weight after %d tightenings of the tolerance (limit %.0e)",
                     off, AV_TIGHTENINGS, AV_BALANCE_LIMIT);
            return AV_ENOCONV;
        }
    }
    return AV_OK;
}

int av_quasistatic_step(av_model *m, av_work *w, double dt, av_step_stats *st, char *msg,
                        size_t msg_len) {
    /* the first step holds the instantaneous (elastic) response as well as creep, so its
     * increment is no guess for the second; from then on creep is nearly steady */
    double ratio = m->steps_done >= 2 && m->dt > 0.0 ? dt / m->dt : 0.0;
    memset(st, 0, sizeof *st);
    m->dt = dt;
    /* the same reason: the second step's rate is the first the law may extrapolate */
    m->creep_rate = m->steps_done >= 1;
    av_contact_refresh(m);
    av_dof_number(m);
    warm_start(m, w, ratio);
    for (st->rounds = 1; st->rounds <= AV_MAX_ROUNDS; st->rounds++) {
        int rc = equilibrium(m, w, st, msg, msg_len);
        if (rc != AV_OK) return rc;
        int changes = av_contact_update(m, w->cell_f);
        if (changes > 0) {
            av_dof_number(m);
            av_dof_gather(m, w->x);
            continue;
        }
        if (m->on[AV_FX_FAILURE]) {
            int broken = av_snow_break(m);
            if (broken < 0) return -broken;
            st->broken += broken;
            if (broken > 0) continue;
        }
        for (int c = 0; c < m->n_cells; c++)
            m->reaction[c] = w->cell_f[c];
        av_model_commit(m);
        m->steps_done++;
        return AV_OK;
    }
    snprintf(msg, msg_len, "contacts and bond failures still changing after %d equilibria",
             AV_MAX_ROUNDS);
    return AV_ENOCONV;
}
