/*
 * snow.c — shear forces between snow elements (Nicot et al., Part I, (48)-(52);
 * DESIGN.md section 3). Each face is a material point: its strain increment over the step
 * comes from the displacement increments of the cells, its stress from the law (law.h),
 * its force is the stress times the face area (50).
 *
 * Stencils. "compact" (default): the normal component from the two cells the face
 * separates, eps = (du_b - du_a) / (2 d). "paper": the corner interpolation (49)-(52),
 * whose face strain averages the gradients at the two corners and so cannot see a
 * checkerboard (a zero-energy mode). The tangential component (eps12 at x3-faces, eps13
 * at x2-faces) is computed only on faces whose broken bonds couple the two (A_1213 != 0).
 */
#include <math.h>

#include "model.h"

/* Neighbour of cell c in column direction dj (periodic wrap where the sides are), or -1. */
static int neighbour2(const av_model *m, int c, int dj) {
    int j = c / m->n3 + dj, r = c % m->n3;
    if (j < 0 || j >= m->n2) {
        if (m->scene->sides != AV_SIDES_PERIODIC || m->n2 < 2) return -1;
        j = (j + m->n2) % m->n2;
    }
    return j * m->n3 + r;
}

static int neighbour3(const av_model *m, int c, int dr) {
    int r = c % m->n3 + dr;
    return (r < 0 || r >= m->n3) ? -1 : c + dr;
}

/* Gradient of du across the slope (along x2) at cell c. */
static double grad2(const av_model *m, int c) {
    int l = neighbour2(m, c, -1), r = neighbour2(m, c, 1);
    double ul = l >= 0 ? m->du[l] : m->du[c], ur = r >= 0 ? m->du[r] : m->du[c];
    int span = (l >= 0) + (r >= 0);
    return span ? (ur - ul) / (span * m->w_e) : 0.0;
}

/* Gradient of du normal to the slope (along x3) at cell c (ground: du = glide = 0). */
static double grad3(const av_model *m, int c) {
    int d = neighbour3(m, c, -1), u = neighbour3(m, c, 1), r = c % m->n3;
    double zd = d >= 0 ? m->row_z[r - 1] : 0.0, ud = d >= 0 ? m->du[d] : 0.0;
    double zu = u >= 0 ? m->row_z[r + 1] : m->row_z[r], uu = u >= 0 ? m->du[u] : m->du[c];
    return (uu - ud) / (zu - zd);
}

/* Difference du_b - du_a across a face, averaged over the two corners (paper stencil). */
static double corner_difference(const av_model *m, const av_face *f) {
    double own = m->du[f->b] - m->du[f->a], sum = 0.0;
    for (int side = -1; side <= 1; side += 2) {
        int na = f->kind == AV_FACE_UP ? neighbour2(m, f->a, side) : neighbour3(m, f->a, side);
        int nb = f->kind == AV_FACE_UP ? neighbour2(m, f->b, side) : neighbour3(m, f->b, side);
        sum += (na >= 0 && nb >= 0) ? 0.5 * (own + m->du[nb] - m->du[na]) : own;
    }
    return 0.5 * sum;
}

/* Normal strain increment of a face (the component that carries its force). */
static double normal_strain(const av_model *m, const av_face *f) {
    switch (f->kind) {
    case AV_FACE_UP:
    case AV_FACE_SIDE: {
        double diff = m->scene->stencil == AV_STENCIL_PAPER ? corner_difference(m, f)
                                                            : m->du[f->b] - m->du[f->a];
        return diff / (2.0 * f->dist_m);
    }
    case AV_FACE_WALL:
        return (f->wall_side < 0 ? m->du[f->a] : -m->du[f->a]) / (2.0 * f->dist_m);
    case AV_FACE_GROUND:
        break;
    }
    return 0.0;
}

/* Tangential strain increment of a coupled face: half the mean gradient of its cells. */
static double tangential_strain(const av_model *m, const av_face *f) {
    if (f->kind == AV_FACE_UP) return 0.25 * (grad2(m, f->a) + grad2(m, f->b));
    if (f->kind == AV_FACE_SIDE) return 0.25 * (grad3(m, f->a) + grad3(m, f->b));
    return 0.5 * grad3(m, f->a);
}

/* Force a face puts on its cell a (its cell b gets the opposite). */
static double face_force(const av_face *f, const double sigma[2]) {
    double s = f->kind == AV_FACE_UP ? sigma[1] : sigma[0];
    return f->kind == AV_FACE_WALL && f->wall_side < 0 ? -f->area_m2 * s : f->area_m2 * s;
}

void av_snow_forces(av_model *m, double *f) {
    double t0 = av_now(), t_nonlinear = 0.0, t_walls = 0.0, t_coupling = 0.0;
    for (int i = 0; i < m->n_faces; i++) {
        av_face *fc = &m->faces[i];
        if (fc->kind == AV_FACE_GROUND) continue;
        const av_law *law = &m->laws[fc->law];
        int timed = law->ice.exponent != 1.0 || fc->kind == AV_FACE_WALL || fc->coupled;
        double ts = timed ? av_now() : 0.0;
        double eps_n = normal_strain(m, fc), eps_t = fc->coupled ? tangential_strain(m, fc) : 0.0;
        if (fc->kind == AV_FACE_UP) {
            fc->d13 = eps_n;
            fc->d12 = eps_t;
        } else {
            fc->d12 = eps_n;
            fc->d13 = eps_t;
        }
        double sigma[2];
        av_point_trial(law, &fc->pt, fc->d12, fc->d13, m->dt, sigma, NULL);
        fc->force_n = face_force(fc, sigma);
        f[fc->a] += fc->force_n;
        if (fc->b >= 0) f[fc->b] -= fc->force_n;
        if (timed) {
            double spent = av_now() - ts;
            if (fc->kind == AV_FACE_WALL)
                t_walls += spent;
            else if (fc->coupled)
                t_coupling += spent;
            else
                t_nonlinear += spent;
        }
    }
    double total = av_now() - t0;
    m->fx_time[AV_FX_NONLINEAR] += t_nonlinear;
    m->fx_time[AV_FX_WALLS] += t_walls;
    m->fx_time[AV_FX_COUPLING] += t_coupling;
    m->fx_time[AV_FX_SNOW] += total - t_nonlinear - t_walls - t_coupling;
}

void av_snow_stiffness(av_model *m, double *k) {
    /* the paper stencil spreads a face over six cells: bound its row sum */
    double spread = m->scene->stencil == AV_STENCIL_PAPER ? 2.0 : 1.0;
    for (int i = 0; i < m->n_faces; i++) {
        av_face *fc = &m->faces[i];
        if (fc->kind == AV_FACE_GROUND) continue;
        double t[2][2], sigma[2];
        av_point_trial(&m->laws[fc->law], &fc->pt, fc->d12, fc->d13, m->dt, sigma, t);
        int n = fc->kind == AV_FACE_UP;
        double kn = fabs(t[n][n]) + (fc->coupled ? fabs(t[n][1 - n]) : 0.0);
        double kf = spread * fc->area_m2 * kn / (2.0 * fc->dist_m);
        k[fc->a] += kf;
        if (fc->b >= 0) k[fc->b] += kf;
    }
}

int av_snow_break(av_model *m) {
    double t0 = av_now();
    int broken = 0;
    for (int i = 0; i < m->n_faces; i++) {
        av_face *fc = &m->faces[i];
        int n = av_point_break(&m->laws[fc->law], &fc->pt, fc->d12, fc->d13, m->dt);
        if (n < 0) return n;
        broken += n;
        if (n > 0 && !fc->coupled &&
            fabs(fc->pt.a1213) > 1e-12 * (fabs(fc->pt.a1212) + fabs(fc->pt.a1313))) {
            fc->coupled = 1;
            m->on[AV_FX_COUPLING] = 1;
        }
    }
    m->fx_time[AV_FX_FAILURE] += av_now() - t0;
    return broken;
}

void av_snow_commit(av_model *m) {
    for (int i = 0; i < m->n_faces; i++) {
        av_face *fc = &m->faces[i];
        av_point_commit(&m->laws[fc->law], &fc->pt, fc->d12, fc->d13, m->dt, m->creep_rate);
    }
}

double av_snow_min_bond_fraction(const av_model *m, double *cell_phi) {
    double lo = 1.0;
    for (int i = 0; i < m->n_faces; i++)
        if (m->faces[i].pt.phi < lo) lo = m->faces[i].pt.phi;
    if (cell_phi) {
        for (int c = 0; c < m->n_cells; c++) {
            double sum = 0.0;
            int n = 0;
            for (int k = m->cell_face_ptr[c]; k < m->cell_face_ptr[c + 1]; k++, n++)
                sum += m->faces[m->cell_faces[k]].pt.phi;
            cell_phi[c] = n ? sum / n : 1.0;
        }
    }
    return lo;
}
