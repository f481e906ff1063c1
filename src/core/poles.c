/*
 * poles.c — poles block the snow upstream of them (Nicot et al., Part I, section 3.3.1;
 * DESIGN.md section 3): every cell whose centre lies within the pole's width (at least
 * the one column under the pole's axis) and below its height, or less than a quarter of a
 * cell beyond them, has u = 0; the reaction on those cells is the snow pressure on the
 * pole.
 *
 * The no-slip condition sits on the pole's faces themselves, as it does on the ground and
 * on blocked sides (grid.c): a face between a blocked cell and a free one takes as its
 * distance the free cell's distance to the pole's side (or top) instead of the distance
 * between the two cell centres. Without it the snow would see the pole one cell narrower
 * and half a cell lower than it is (a pole one cell wide as a line), an error of the
 * first order in the cell size on the pole force.
 *
 * A free cell whose centre lies within a quarter of a cell of the pole's side (or top)
 * would need a face stiffer than any other, or one whose distance is floored, and the
 * floor was a knife edge: a pole whose side fell just outside a row of centres
 * (poles_only at 0.05 m cells, 0.1499 m wide) held 2.8 % less than one whose side fell
 * just inside them (0.1501 m), and its force did not grow at all from 0.225 to 0.25 m.
 * Such a cell is blocked with the pole, and the free cell beyond it takes its distance to
 * the side, up to 1.25 times the centre distance: the force grows with the width, within
 * 0.02 % across a row of centres and by 0.8 % where the next column joins the pole.
 */
#include <math.h>
#include <stdio.h>

#include "model.h"

/* Faces between a blocked cell of pole p and a free neighbour: the distance to the pole. */
static void pole_faces(av_model *m) {
    const av_scene *s = m->scene;
    for (int i = 0; i < m->n_faces; i++) {
        av_face *f = &m->faces[i];
        if (f->kind != AV_FACE_SIDE && f->kind != AV_FACE_UP) continue;
        int pa = m->cell_pole[f->a], pb = m->cell_pole[f->b];
        if ((pa >= 0) == (pb >= 0)) continue;
        int blocked = pa >= 0 ? f->a : f->b, open = pa >= 0 ? f->b : f->a;
        const av_pole *pole = &s->poles[pa >= 0 ? pa : pb];
        if (f->kind == AV_FACE_UP) {
            /* only the top of a pole has a free cell above a blocked one */
            double zb = av_cell_x3(m, blocked), zo = av_cell_x3(m, open);
            f->dist_m = av_wall_dist(f->dist_m, zo - pole->height_m, zo - zb);
            continue;
        }
        /* side: +1 when the open cell is the right-hand one (periodic wrap included) */
        double dir = open == f->b ? 1.0 : -1.0;
        double xb = av_cell_x2(m, blocked);
        double edge = dir * (pole->x2_m - xb) + 0.5 * pole->width_m; /* from xb to the side */
        f->dist_m = av_wall_dist(f->dist_m, m->w_e - edge, m->w_e);
    }
}

int av_poles_block(av_model *m, char *msg, size_t msg_len) {
    const av_scene *s = m->scene;
    double t0 = av_now();
    for (int p = 0; p < s->n_poles; p++) {
        const av_pole *pole = &s->poles[p];
        if (pole->x2_m < 0.0 || pole->x2_m > s->width_m) {
            snprintf(msg, msg_len, "pole %d at x2 = %g m is outside the snowpack (0..%g m)", p,
                     pole->x2_m, s->width_m);
            return AV_EINPUT;
        }
        /* the column(s) nearest the axis: both when the axis is on their common edge */
        double near = INFINITY;
        for (int j = 0; j < m->n2; j++)
            near = fmin(near, fabs((j + 0.5) * m->w_e - pole->x2_m));
        for (int j = 0; j < m->n2; j++) {
            double off = fabs((j + 0.5) * m->w_e - pole->x2_m);
            int inside = off <= 0.5 * pole->width_m + 0.25 * m->w_e + 1e-9;
            if (!inside && off > near + 1e-9) continue;
            for (int r = 0; r < m->n3 && m->row_z[r] < pole->height_m + 0.25 * m->row_h[r]; r++) {
                int c = j * m->n3 + r;
                m->blocked[c] = 1;
                m->cell_pole[c] = p;
            }
        }
    }
    pole_faces(m);
    m->fx_time[AV_FX_POLES] += av_now() - t0;
    return AV_OK;
}
