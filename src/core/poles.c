/*
 * poles.c — poles block the snow upstream of them (Nicot et al., Part I, section 3.3.1;
 * DESIGN.md section 3): every cell whose centre lies within the pole's width (at least
 * the one column under the pole's axis) and below its height has u = 0; the reaction on
 * those cells is the snow pressure on the pole.
 */
#include <math.h>
#include <stdio.h>

#include "model.h"

int av_poles_block(av_model *m, char *msg, size_t msg_len) {
    const av_scene *s = m->scene;
    for (int p = 0; p < s->n_poles; p++) {
        const av_pole *pole = &s->poles[p];
        if (pole->x2_m < 0.0 || pole->x2_m > s->width_m) {
            snprintf(msg, msg_len, "pole %d at x2 = %g m is outside the snowpack (0..%g m)", p,
                     pole->x2_m, s->width_m);
            return AV_EINPUT;
        }
        int j_axis = (int)floor(pole->x2_m / m->w_e);
        if (j_axis >= m->n2) j_axis = m->n2 - 1;
        for (int j = 0; j < m->n2; j++) {
            double xc = (j + 0.5) * m->w_e;
            int inside = fabs(xc - pole->x2_m) <= 0.5 * pole->width_m + 1e-12;
            if (!inside && j != j_axis) continue;
            for (int r = 0; r < m->n3 && m->row_z[r] < pole->height_m; r++) {
                int c = j * m->n3 + r;
                m->blocked[c] = 1;
                m->cell_pole[c] = p;
            }
        }
    }
    return AV_OK;
}
