/*
 * dynamic.c — the explicit integrator (DESIGN.md section 6): central differences on the
 * equations of motion (48) and (53) with the physical masses (optionally scaled), cells in
 * contact moving with their node (55) as one body. The time step is found from the
 * critical step 2 / omega_max, bounded with the same stiffness bound that sets the
 * fictitious masses of dynamic relaxation (a Gershgorin bound, diagonal and off-diagonal
 * together, so the estimate is safe).
 * A mass-proportional damping lets a short scene settle on its static state. It follows
 * the frequency of the motion that is going on (Underwood's adaptive estimate, the
 * Rayleigh quotient of the last increment: omega^2 = -dr.dx / dx.M.dx) and is critical
 * there, so the slow sag of a net and the fast shear of the snow both die out quickly.
 *
 * The stable step is set by the stiffest cell or node, whatever simulation.time_step_s
 * says: on 0.1 m cells of ordinary snow it is some 3e-5 s (the shear wave crosses a cell
 * that fast), so an hour of snow is 1e8 steps. A run is held to AV_DYNAMIC_MAX_STEPS
 * explicit steps; one that needs more stops at its first step with status failed and a
 * message naming the cap, rather than run for days. av_dynamic_plan() counts the steps
 * of a scene without solving it (the design's cost estimate, io/design.c).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

#define AV_DYN_SAFETY 0.8
#define AV_DYN_REFRESH 50

/* Explicit steps of one run. At the measured 1-2.5e-7 s of one core per cell or node and
 * step, 1e7 steps of a scene of a thousand cells and nodes are about half an hour: the
 * integrator is meant for seconds of motion, not hours of creep. */
#define AV_DYNAMIC_MAX_STEPS 10000000L

/* Steps a span of span_s is cut into (av_dynamic_advance): whole steps of at most dt. */
static double span_steps(double span_s, double dt) {
    double n = ceil(span_s / dt - 1e-9);
    return n < 1.0 ? 1.0 : n;
}

/* Steps over the scene's duration, handed over in spans of time_step_s (solve.c), the
 * last one cut to what is left of the duration. */
static double scene_steps(const av_scene *s, double dt) {
    double spans = ceil(s->duration_s / s->time_step_s - 1e-9);
    if (spans < 1.0) spans = 1.0;
    double last = s->duration_s - (spans - 1.0) * s->time_step_s;
    return (spans - 1.0) * span_steps(s->time_step_s, dt) + span_steps(last, dt);
}

/* Mass of every unknown: the entities that share it, scaled. */
static void dof_masses(const av_model *m, const av_dynamic *dyn, double *mass) {
    memset(mass, 0, sizeof(double) * (size_t)m->n_dof);
    for (int c = 0; c < m->n_cells; c++) /* a tied cell lumped on its nodes by share */
        av_cell_spread(m, c, m->cell_mass[c], mass);
    if (m->has_net) {
        for (int j = 0; j < m->net.n_nodes; j++)
            for (int k = 0; k < 3; k++)
                if (m->node_dof[j][k] >= 0) mass[m->node_dof[j][k]] += m->net.mass_kg[j];
    }
    for (int i = 0; i < m->n_dof; i++)
        mass[i] *= dyn->mass_scaling;
}

/* Velocity of every unknown: the momentum of its entities over their mass (a cell that
 * meets its node merges with it in a perfectly plastic impact). */
static void dof_velocities(const av_model *m, const av_dynamic *dyn, const double *mass,
                           double *v) {
    memset(v, 0, sizeof(double) * (size_t)m->n_dof);
    int dof[AV_TIE_MAX];
    double w[AV_TIE_MAX];
    for (int c = 0; c < m->n_cells; c++) { /* each cell's momentum onto its unknowns, by share */
        int n = av_cell_dofs(m, c, dof, w);
        for (int i = 0; i < n; i++)
            v[dof[i]] += w[i] * dyn->mass_scaling * m->cell_mass[c] * dyn->vcell[c];
    }
    if (m->has_net) {
        for (int j = 0; j < m->net.n_nodes; j++)
            for (int k = 0; k < 3; k++)
                if (m->node_dof[j][k] >= 0)
                    v[m->node_dof[j][k]] +=
                        dyn->mass_scaling * m->net.mass_kg[j] * dyn->vnode[j][k];
    }
    for (int i = 0; i < m->n_dof; i++)
        v[i] = mass[i] > 0.0 ? v[i] / mass[i] : 0.0;
}

static void entity_velocities(const av_model *m, av_dynamic *dyn, const double *v) {
    for (int c = 0; c < m->n_cells; c++)
        dyn->vcell[c] = av_cell_gather(m, c, v, 0.0);
    if (!m->has_net) return;
    for (int j = 0; j < m->net.n_nodes; j++)
        for (int k = 0; k < 3; k++)
            dyn->vnode[j][k] = m->node_dof[j][k] >= 0 ? v[m->node_dof[j][k]] : 0.0;
}

int av_dynamic_init(av_model *m, av_work *w, av_dynamic *dyn) {
    double scaling = m->scene->mass_scaling >= 1.0 ? m->scene->mass_scaling : 1.0;
    memset(dyn, 0, sizeof *dyn);
    dyn->mass_scaling = scaling;
    dyn->vcell = calloc((size_t)m->n_cells, sizeof(double));
    dyn->vnode = m->has_net ? calloc((size_t)m->net.n_nodes, sizeof *dyn->vnode) : NULL;
    if (!dyn->vcell || (m->has_net && !dyn->vnode)) return AV_ENOMEM;
    av_contact_refresh(m);
    av_dof_number(m);
    /* the stiffest response is the elastic one, seen by the shortest step */
    m->dt = 1e-12;
    memset(w->x, 0, sizeof(double) * (size_t)w->cap);
    av_dof_residual(m, w->x, w->r, w->cell_f);
    av_dof_stiffness(m, w->x, w->k);
    dof_masses(m, dyn, w->mass);
    double w2max = 0.0;
    for (int i = 0; i < m->n_dof; i++) {
        double w2 = w->mass[i] > 0.0 ? w->k[i] / w->mass[i] : 0.0;
        if (w2 > w2max) w2max = w2;
    }
    /* a cell in contact now may leave its nodes later, and a node its cells: the step must
     * hold for each of them alone too (m->kcell and m->knode: the bounds just computed) */
    for (int c = 0; c < m->n_cells; c++)
        if (!m->blocked[c] && m->cell_mass[c] > 0.0)
            w2max = fmax(w2max, m->kcell[c] / (scaling * m->cell_mass[c]));
    for (int j = 0; m->has_net && j < m->net.n_nodes; j++)
        for (int d = 0; d < 3 && m->net.mass_kg[j] > 0.0; d++)
            if (m->node_dof[j][d] >= 0)
                w2max = fmax(w2max, m->knode[j][d] / (scaling * m->net.mass_kg[j]));
    /* k holds the diagonal of the stiffness; each face or wire between two unknowns puts
     * as much again off it, so Gershgorin bounds omega^2 by twice k / m (a uniform chain
     * reaches it: 4 s / m). Without the factor a three-layer pack went unstable at 0.8 of
     * the step (property test seed 341: stable up to 0.75). */
    double omega_max = sqrt(w2max > 0.0 ? 2.0 * w2max : 1.0);
    dyn->dt_critical = 2.0 / omega_max;
    dyn->dt = AV_DYN_SAFETY * dyn->dt_critical;
    dyn->omega_max = omega_max;
    /* start critical for the lowest mode of a chain of N equal elements, omega_max pi / 2N */
    int chain = m->n2 > m->n3 ? m->n2 : m->n3;
    dyn->damping = 2.0 * omega_max * M_PI / (2.0 * (chain + 1));
    return AV_OK;
}

void av_dynamic_release(av_dynamic *dyn) {
    free(dyn->vcell);
    free(dyn->vnode);
    memset(dyn, 0, sizeof *dyn);
}

int av_dynamic_plan(const av_scene *s, double *step_s, double *steps) {
    *step_s = 0.0;
    *steps = 0.0;
    /* The bound sees the elastic stiffness at rest and the masses only, so it is found on
     * a twin that is cheap to build. Its bonds are linear and never fail: the same elastic
     * stiffness as the scene's (for exponents above 1; below 1 an unstressed bond has
     * none, so the twin's step is the shorter), without the per-direction stresses
     * non-linear bonds would allocate for every face. Its quadrature is at most 4 x 4: the
     * intact stiffness depends on the directions only through A_ijkl (24), which
     * quadrature.c integrates exactly from 3 x 4 directions on, so a finer one changes
     * nothing but the cost of setting up every face. */
    av_layer *layers = malloc((size_t)s->n_layers * sizeof *layers);
    if (!layers) return AV_ENOMEM;
    for (int l = 0; l < s->n_layers; l++) {
        layers[l] = s->layers[l];
        layers[l].ice.exponent = 1.0;
        layers[l].ice.failure_stress_pa = INFINITY;
    }
    av_scene twin = *s;
    twin.layers = layers;
    twin.n_theta = s->n_theta < 4 ? s->n_theta : 4;
    twin.n_mu = s->n_mu < 4 ? s->n_mu : 4;
    av_model m;
    av_work w = {0};
    av_dynamic dyn = {0};
    char msg[AV_MESSAGE_LEN];
    int rc = av_model_build(&m, &twin, msg, sizeof msg);
    if (rc == AV_OK) rc = av_work_init(&w, &m);
    if (rc == AV_OK) rc = av_dynamic_init(&m, &w, &dyn);
    if (rc == AV_OK) {
        *step_s = dyn.dt;
        *steps = scene_steps(s, dyn.dt);
    }
    av_dynamic_release(&dyn);
    av_work_release(&w);
    if (m.scene) av_model_release(&m);
    free(layers);
    return rc;
}

/* Damping critical at the frequency of the current motion (Rayleigh quotient of the
 * step's increment), bounded by the highest frequency of the mesh. */
static void adapt_damping(const av_model *m, av_work *w, av_dynamic *dyn) {
    double num = 0.0, den = 0.0;
    for (int i = 0; i < m->n_dof; i++) {
        num -= (w->r[i] - w->k[i]) * w->x[i];
        den += w->mass[i] * w->x[i] * w->x[i];
    }
    if (den <= 0.0 || num <= 0.0) return;
    double omega = sqrt(num / den);
    dyn->damping = 2.0 * fmin(omega, dyn->omega_max);
}

/* Cell forces as the contact sees them: what is left after the body's own acceleration. */
static void contact_forces(const av_model *m, av_work *w, const av_dynamic *dyn) {
    int dof[AV_TIE_MAX];
    double wt[AV_TIE_MAX];
    for (int c = 0; c < m->n_cells; c++) {
        int n = av_cell_dofs(m, c, dof, wt);
        double a = 0.0;
        for (int i = 0; i < n; i++)
            if (w->mass[dof[i]] > 0.0) a += wt[i] * w->r[dof[i]] / w->mass[dof[i]];
        w->k[c] = w->cell_f[c] - dyn->mass_scaling * m->cell_mass[c] * a;
    }
}

/* Forces of the committed state (a vanishing step), on the present numbering of the
 * unknowns: after any change of the contact sets, which renumbers them. */
static int committed_forces(av_model *m, av_work *w) {
    m->dt = 1e-12;
    memset(w->x, 0, sizeof(double) * (size_t)w->cap);
    return av_dof_residual(m, w->x, w->r, w->cell_f);
}

int av_dynamic_advance(av_model *m, av_work *w, av_dynamic *dyn, double span_s, av_step_stats *st,
                       char *msg, size_t msg_len) {
    memset(st, 0, sizeof *st);
    double span_n = span_steps(span_s, dyn->dt);
    /* the whole run is judged at its first span, so one that cannot finish stops at once;
     * later spans are judged too, for callers whose spans are not the scene's */
    double needed = dyn->steps == 0 ? fmax(scene_steps(m->scene, dyn->dt), span_n)
                                    : (double)dyn->steps + span_n;
    if (needed > (double)AV_DYNAMIC_MAX_STEPS) {
        snprintf(msg, msg_len,
                 "the dynamic integrator needs %.3g explicit steps of %.3g s (its stable "
                 "step), more than its cap of %ld (AV_DYNAMIC_MAX_STEPS): shorten "
                 "duration_s, use larger cells or raise mass_scaling",
                 needed, dyn->dt, AV_DYNAMIC_MAX_STEPS);
        return AV_ENOCONV;
    }
    long n = (long)span_n;
    double h = span_s / n;
    double bound = 10.0 * (m->scene->length_m + m->scene->width_m);
    int rc = committed_forces(m, w);
    if (rc != AV_OK) return rc;
    for (long s = 0; s < n; s++) {
        if (dyn->steps % AV_DYN_REFRESH == 0 && s > 0) {
            av_contact_refresh(m);
            av_dof_number(m);
            if ((rc = committed_forces(m, w)) != AV_OK) return rc;
        }
        if (s % AV_DYN_REFRESH == 0 && (rc = av_progress_poll(m, (double)s / n)) != AV_OK)
            return rc;
        dof_masses(m, dyn, w->mass);
        dof_velocities(m, dyn, w->mass, w->v);
        double c = dyn->damping;
        for (int i = 0; i < m->n_dof; i++) {
            double a = w->mass[i] > 0.0 ? w->r[i] / w->mass[i] : 0.0;
            w->v[i] = ((1.0 - 0.5 * c * h) * w->v[i] + h * a) / (1.0 + 0.5 * c * h);
            w->k[i] = w->r[i]; /* forces before the step, for the frequency estimate */
            w->x[i] = h * w->v[i];
            if (!(fabs(w->x[i]) <= bound)) {
                snprintf(msg, msg_len, "the snow moves without bound: nothing holds it");
                return AV_EUNSTABLE;
            }
        }
        entity_velocities(m, dyn, w->v);
        m->dt = h;
        rc = av_dof_residual(m, w->x, w->r, w->cell_f);
        if (rc == AV_OK && m->on[AV_FX_FAILURE]) {
            int broken = av_snow_break(m);
            if (broken < 0) return -broken;
            st->broken += broken;
            if (broken > 0) rc = av_dof_residual(m, w->x, w->r, w->cell_f);
        }
        if (rc != AV_OK) {
            snprintf(msg, msg_len, "non-finite force in the dynamic step %ld", dyn->steps);
            return rc;
        }
        adapt_damping(m, w, dyn);
        for (int k = 0; k < m->n_cells; k++)
            m->reaction[k] = w->cell_f[k];
        av_model_commit(m);
        contact_forces(m, w, dyn);
        /* contacts are judged on the committed state: no increment pending */
        memset(m->du, 0, sizeof(double) * (size_t)m->n_cells);
        if (m->has_net) memset(m->dx, 0, sizeof(double) * 3 * (size_t)m->net.n_nodes);
        if (av_contact_update(m, w->k) > 0) {
            av_dof_number(m);
            if ((rc = committed_forces(m, w)) != AV_OK) return rc;
        }
        dyn->steps++;
        st->iterations++;
    }
    double mx = 0.0;
    for (int i = 0; i < m->n_dof; i++)
        if (fabs(w->r[i]) > mx) mx = fabs(w->r[i]);
    st->max_residual = mx / m->force_scale;
    st->rounds = 1;
    return AV_OK;
}
