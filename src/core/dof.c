/*
 * dof.c — degrees of freedom of the assembled scene and its out-of-balance force (48),
 * (53): one unknown per free cell (its displacement increment along k1), three per free
 * net node, and a cell in contact moves with its nodes' k1 unknowns (55), weighted by the
 * shares of the cell inside their sections. Blocked cells (poles, fixed nodes) have none;
 * the force on them is the structure's reaction.
 */
#include <math.h>
#include <string.h>

#include "model.h"

int av_dof_number(av_model *m) {
    int n = 0;
    if (m->has_net) {
        for (int j = 0; j < m->net.n_nodes; j++)
            for (int d = 0; d < 3; d++)
                m->node_dof[j][d] = m->net.fixed[j] ? -1 : n++;
    }
    for (int c = 0; c < m->n_cells; c++) {
        if (m->blocked[c])
            m->cell_dof[c] = -1;
        else if (m->has_net && m->contact[c] == AV_CELL_TOUCH)
            m->cell_dof[c] = -1;
        else
            m->cell_dof[c] = n++;
    }
    m->n_dof = n;
    return n;
}

static int tied(const av_model *m, int c) {
    return m->has_net && !m->blocked[c] && m->contact[c] == AV_CELL_TOUCH;
}

int av_cell_dofs(const av_model *m, int c, int dof[AV_TIE_MAX], double w[AV_TIE_MAX]) {
    if (m->blocked[c]) return 0;
    if (!tied(m, c)) {
        dof[0] = m->cell_dof[c];
        w[0] = 1.0;
        return 1;
    }
    const av_tie *t = &m->tie[c];
    for (int i = 0; i < t->n; i++) {
        dof[i] = m->node_dof[t->node[i]][0];
        w[i] = t->w[i];
    }
    return t->n;
}

void av_cell_spread(const av_model *m, int c, double value, double *v) {
    int dof[AV_TIE_MAX];
    double w[AV_TIE_MAX];
    int n = av_cell_dofs(m, c, dof, w);
    for (int i = 0; i < n; i++)
        v[dof[i]] += w[i] * value;
}

double av_cell_gather(const av_model *m, int c, const double *v, double start) {
    int dof[AV_TIE_MAX];
    double w[AV_TIE_MAX];
    int n = av_cell_dofs(m, c, dof, w);
    for (int i = 0; i < n; i++)
        start += w[i] * v[dof[i]];
    return start;
}

void av_dof_scatter(av_model *m, const double *x) {
    for (int c = 0; c < m->n_cells; c++)
        m->du[c] = av_cell_gather(m, c, x, tied(m, c) ? m->gap[c] : 0.0);
    if (!m->has_net) return;
    for (int j = 0; j < m->net.n_nodes; j++)
        for (int k = 0; k < 3; k++) {
            int d = m->node_dof[j][k];
            m->dx[j][k] = d < 0 ? 0.0 : x[d];
        }
}

void av_dof_gather(const av_model *m, double *x) {
    for (int c = 0; c < m->n_cells; c++) {
        int d = m->cell_dof[c];
        if (d >= 0 && !tied(m, c)) x[d] = m->du[c];
    }
    if (!m->has_net) return;
    for (int j = 0; j < m->net.n_nodes; j++)
        for (int k = 0; k < 3; k++)
            if (m->node_dof[j][k] >= 0) x[m->node_dof[j][k]] = m->dx[j][k];
}

/* Node positions at the end of the trial, into m->xt. */
static void trial_positions(av_model *m) {
    for (int j = 0; j < m->net.n_nodes; j++)
        for (int k = 0; k < 3; k++)
            m->xt[j][k] = m->x[j][k] + m->dx[j][k];
}

void av_model_forces(av_model *m, double *cell_f) {
    for (int c = 0; c < m->n_cells; c++)
        cell_f[c] = m->cell_weight1[c];
    av_snow_forces(m, cell_f);
    av_friction_forces(m, cell_f);
    if (!m->has_net) return;
    double t0 = av_now();
    for (int j = 0; j < m->net.n_nodes; j++)
        for (int k = 0; k < 3; k++)
            m->node_force[j][k] = 0.0;
    trial_positions(m);
    av_net_forces(&m->net, m->slope_rad, (const double(*)[3])m->xt, m->node_force, m->tension);
    m->fx_time[AV_FX_NET] += av_now() - t0;
}

int av_dof_residual(av_model *m, const double *x, double *r, double *cell_f) {
    av_dof_scatter(m, x);
    av_model_forces(m, cell_f);
    memset(r, 0, sizeof(double) * (size_t)m->n_dof);
    for (int c = 0; c < m->n_cells; c++)
        av_cell_spread(m, c, cell_f[c], r);
    if (m->has_net) {
        for (int j = 0; j < m->net.n_nodes; j++)
            for (int k = 0; k < 3; k++)
                if (m->node_dof[j][k] >= 0) r[m->node_dof[j][k]] += m->node_force[j][k];
    }
    for (int i = 0; i < m->n_dof; i++)
        if (!isfinite(r[i])) return AV_EUNSTABLE;
    return AV_OK;
}

void av_dof_stiffness(av_model *m, const double *x, double *k) {
    (void)x; /* the face strains of the last residual are the ones wanted */
    int nc = m->n_cells;
    memset(k, 0, sizeof(double) * (size_t)m->n_dof);
    double *kc = m->kcell;
    memset(kc, 0, sizeof(double) * (size_t)nc);
    av_snow_stiffness(m, kc);
    for (int i = 0; i < m->n_faces; i++) {
        const av_face *fc = &m->faces[i];
        if (fc->kind != AV_FACE_GROUND || m->blocked[fc->a]) continue;
        double sigma[2], t[2][2];
        av_point_trial(&m->laws[fc->law], &fc->pt, 0.0, fc->d13, m->dt, sigma, t);
        kc[fc->a] += fc->area_m2 * fabs(t[1][1]) / (2.0 * fc->dist_m);
    }
    /* a tied cell's row bound w_i sum_k w_k kc = w_i kc on each of its nodes */
    for (int c = 0; c < nc; c++)
        av_cell_spread(m, c, kc[c], k);
    if (m->has_net) {
        double(*kn)[3] = m->knode;
        trial_positions(m);
        av_net_stiffness(&m->net, (const double(*)[3])m->xt, kn);
        for (int j = 0; j < m->net.n_nodes; j++)
            for (int d = 0; d < 3; d++)
                if (m->node_dof[j][d] >= 0) k[m->node_dof[j][d]] += kn[j][d];
    }
    double kmax = 0.0;
    for (int i = 0; i < m->n_dof; i++)
        if (k[i] > kmax) kmax = k[i];
    /* an unloaded slack node has no stiffness yet: give it a floor so its mass is finite */
    double floor_k = kmax > 0.0 ? 1e-9 * kmax : 1.0;
    for (int i = 0; i < m->n_dof; i++)
        if (k[i] < floor_k) k[i] = floor_k;
}

void av_model_commit(av_model *m) {
    av_snow_commit(m);
    av_friction_commit(m);
    for (int c = 0; c < m->n_cells; c++) {
        m->u[c] += m->du[c];
        m->du_last[c] = m->du[c];
    }
    memcpy(m->ground_force_c, m->ground_force, sizeof(double) * (size_t)m->n_cells);
    m->walls_c = 0.0;
    for (int i = 0; i < m->n_faces; i++)
        if (m->faces[i].kind == AV_FACE_WALL) m->walls_c -= m->faces[i].force_n;
    if (!m->has_net) return;
    memcpy(m->node_force_c, m->node_force, sizeof *m->node_force * (size_t)m->net.n_nodes);
    memcpy(m->tension_c, m->tension, sizeof(double) * (size_t)m->net.n_wires);
    for (int j = 0; j < m->net.n_nodes; j++)
        for (int k = 0; k < 3; k++) {
            m->x[j][k] += m->dx[j][k];
            m->dx_last[j][k] = m->dx[j][k];
        }
}

double av_dof_sum_k1(const av_model *m, const double *r) {
    double sum = 0.0;
    for (int c = 0; c < m->n_cells; c++) {
        int d = m->cell_dof[c];
        if (d >= 0) sum += r[d];
    }
    if (m->has_net) {
        for (int j = 0; j < m->net.n_nodes; j++)
            if (m->node_dof[j][0] >= 0) sum += r[m->node_dof[j][0]];
    }
    return sum;
}

double av_driving_k1(const av_model *m) {
    double sum = 0.0;
    for (int c = 0; c < m->n_cells; c++)
        sum += m->cell_weight1[c];
    if (m->has_net) {
        for (int j = 0; j < m->net.n_nodes; j++)
            sum += m->net.mass_kg[j] * m->g1;
    }
    return sum;
}
