/*
 * contact.c — snow against the net (Nicot et al., Part I, section 3.3.3; DESIGN.md
 * section 5). Each net node owns a closed square section of side s in the (x2, x3) plane;
 * a cell whose centre is inside a section is under that node (the nearest one where
 * sections overlap). It comes into contact when its front L + u reaches the node's X1
 * from upstream, and then moves with the node along k1 (55); the reaction R >= 0 follows
 * from that constraint. A cell that would pull the node upslope (R < 0) leaves it. A cell
 * already downstream of a node when it comes under it has passed through the mesh. Cells
 * under a fixed node are blocked, like those upstream of a pole.
 */
#include <math.h>

#include "model.h"

#define AV_CONTACT_EPS_M 1e-9

/* Node whose section holds the centre of cell c, nearest first; -1 if none. */
static int owner_of(const av_model *m, int c, const double (*x)[3]) {
    double half = 0.5 * m->scene->net.contact_size_m;
    double c2 = av_cell_x2(m, c), c3 = av_cell_x3(m, c), best = INFINITY;
    int owner = -1;
    for (int j = 0; j < m->net.n_nodes; j++) {
        double d2 = fabs(x[j][1] - c2), d3 = fabs(x[j][2] - c3);
        if (d2 > half || d3 > half) continue;
        double d = d2 * d2 + d3 * d3;
        if (d < best) {
            best = d;
            owner = j;
        }
    }
    return owner;
}

void av_contact_refresh(av_model *m) {
    if (!m->has_net) return;
    double t0 = av_now();
    double L = m->scene->length_m;
    for (int c = 0; c < m->n_cells; c++) {
        if (m->blocked[c] == 1) continue; /* upstream of a pole */
        int j = owner_of(m, c, (const double(*)[3])m->x);
        int same = j >= 0 && j == m->cell_node[c];
        double front = L + m->u[c];
        if (j < 0) {
            m->contact[c] = AV_CELL_FREE;
        } else if (m->net.fixed[j]) {
            m->blocked[c] = 2;
            m->contact[c] = AV_CELL_TOUCH;
        } else if (same && m->contact[c] == AV_CELL_TOUCH) {
            /* stays with its node */
        } else if (same && m->contact[c] == AV_CELL_PASSED) {
            /* still through the mesh */
        } else if (front > m->x[j][0] + AV_CONTACT_EPS_M && !same) {
            m->contact[c] = AV_CELL_PASSED;
        } else if (front >= m->x[j][0] - AV_CONTACT_EPS_M) {
            m->contact[c] = AV_CELL_TOUCH;
            m->gap[c] = m->x[j][0] - front;
        } else {
            m->contact[c] = AV_CELL_UNDER;
        }
        m->cell_node[c] = j;
    }
    m->fx_time[AV_FX_CONTACT] += av_now() - t0;
}

int av_contact_update(av_model *m, const double *cell_force) {
    if (!m->has_net) return 0;
    double t0 = av_now();
    double L = m->scene->length_m, tiny = 1e-12 * m->force_scale;
    int changes = 0;
    for (int c = 0; c < m->n_cells; c++) {
        if (m->blocked[c]) continue;
        int j = m->cell_node[c];
        if (m->contact[c] == AV_CELL_TOUCH && cell_force[c] < -tiny) {
            m->contact[c] = AV_CELL_UNDER;
            changes++;
        } else if (m->contact[c] == AV_CELL_UNDER &&
                   L + m->u[c] + m->du[c] >= m->x[j][0] + m->dx[j][0] + AV_CONTACT_EPS_M) {
            m->contact[c] = AV_CELL_TOUCH;
            m->gap[c] = m->x[j][0] - (L + m->u[c]);
            changes++;
        }
    }
    m->fx_time[AV_FX_CONTACT] += av_now() - t0;
    return changes;
}
