/*
 * dynamic.c — the explicit integrator (DESIGN.md section 6): central differences on the
 * equations of motion (48) and (53) with the physical masses (optionally scaled), cells in
 * contact moving with their node (55) as one body. The time step is found from the
 * critical step 2 / omega_max, bounded with the same stiffness bound that sets the
 * fictitious masses of dynamic relaxation (a Gershgorin bound, so the estimate is safe).
 * A mass-proportional damping lets a short scene settle on its static state. It follows
 * the frequency of the motion that is going on (Underwood's adaptive estimate, the
 * Rayleigh quotient of the last increment: omega^2 = -dr.dx / dx.M.dx) and is critical
 * there, so the slow sag of a net and the fast shear of the snow both die out quickly.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

#define AV_DYN_SAFETY 0.8
#define AV_DYN_REFRESH 50

/* Mass of every unknown: the entities that share it, scaled. */
static void dof_masses(const av_model *m, const av_dynamic *dyn, double *mass) {
    memset(mass, 0, sizeof(double) * (size_t)m->n_dof);
    for (int c = 0; c < m->n_cells; c++)
        if (m->cell_dof[c] >= 0) mass[m->cell_dof[c]] += m->cell_mass[c];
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
    for (int c = 0; c < m->n_cells; c++)
        if (m->cell_dof[c] >= 0)
            v[m->cell_dof[c]] += dyn->mass_scaling * m->cell_mass[c] * dyn->vcell[c];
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
        dyn->vcell[c] = m->cell_dof[c] >= 0 ? v[m->cell_dof[c]] : 0.0;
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
    double omega_max = sqrt(w2max > 0.0 ? w2max : 1.0);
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
    for (int c = 0; c < m->n_cells; c++) {
        int d = m->cell_dof[c];
        double a = d >= 0 && w->mass[d] > 0.0 ? w->r[d] / w->mass[d] : 0.0;
        w->k[c] = w->cell_f[c] - dyn->mass_scaling * m->cell_mass[c] * a;
    }
}

int av_dynamic_advance(av_model *m, av_work *w, av_dynamic *dyn, double span_s, av_step_stats *st,
                       char *msg, size_t msg_len) {
    memset(st, 0, sizeof *st);
    long n = (long)ceil(span_s / dyn->dt - 1e-9);
    if (n < 1) n = 1;
    double h = span_s / n;
    double bound = 10.0 * (m->scene->length_m + m->scene->width_m);
    /* forces of the current state: the committed stresses (a vanishing step) */
    m->dt = 1e-12;
    memset(w->x, 0, sizeof(double) * (size_t)w->cap);
    int rc = av_dof_residual(m, w->x, w->r, w->cell_f);
    if (rc != AV_OK) return rc;
    for (long s = 0; s < n; s++) {
        if (dyn->steps % AV_DYN_REFRESH == 0 && s > 0) {
            av_contact_refresh(m);
            av_dof_number(m);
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
            m->dt = 1e-12;
            memset(w->x, 0, sizeof(double) * (size_t)w->cap);
            rc = av_dof_residual(m, w->x, w->r, w->cell_f);
            if (rc != AV_OK) return rc;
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
