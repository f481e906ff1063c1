/*
 * friction.c — the snowpack on the ground (Nicot et al., Part I, section 3.3.4; DESIGN.md
 * section 3): Coulomb friction under each base cell, with the normal force the weight of
 * the column above it (g cos psi) and the friction angle phi_s.
 *
 * The ground face sits half a base cell below the cell's centre and carries the base
 * layer's law; the ground moves only by glide. Each trial first assumes the base sticks
 * (no glide in the step); if the shear force then exceeds mu N, the base slips and the
 * friction force is mu N against the motion (a return mapping). The glide of the step
 * follows, at commit, from the face strain that carries exactly mu N. Blocked cells give
 * their whole reaction to the structure, none to the ground.
 */
#include <math.h>

#include "model.h"

static double ground_sigma(const av_model *m, av_face *fc, double d13) {
    double sigma[2];
    av_point_trial(&m->laws[fc->law], &fc->pt, 0.0, d13, m->dt, sigma, NULL);
    return sigma[1];
}

void av_friction_forces(av_model *m, double *f) {
    double t0 = av_now();
    for (int i = 0; i < m->n_faces; i++) {
        av_face *fc = &m->faces[i];
        if (fc->kind != AV_FACE_GROUND) continue;
        int c = fc->a;
        fc->slipping = 0;
        fc->d12 = 0.0;
        if (m->blocked[c]) {
            fc->d13 = 0.0;
            fc->force_n = m->ground_force[c] = 0.0;
            continue;
        }
        fc->d13 = m->du[c] / (2.0 * fc->dist_m);
        double force = -fc->area_m2 * ground_sigma(m, fc, fc->d13);
        double cap = m->mu_ground * m->column_normal[c / m->n3];
        if (fabs(force) > cap) {
            force = force > 0 ? cap : -cap;
            fc->slipping = 1;
        }
        fc->force_n = m->ground_force[c] = force;
        f[c] += force;
    }
    m->fx_time[AV_FX_FRICTION] += av_now() - t0;
}

/* Face strain whose stress is target (Pa), by Newton from the stick strain. */
static double strain_for_stress(const av_model *m, av_face *fc, double d_stick, double target) {
    double d = d_stick;
    for (int it = 0; it < 60; it++) {
        double sigma[2], t[2][2];
        av_point_trial(&m->laws[fc->law], &fc->pt, 0.0, d, m->dt, sigma, t);
        double g = sigma[1] - target;
        if (fabs(g) <= 1e-13 * (fabs(target) + fabs(sigma[1])) || t[1][1] <= 0.0) break;
        double step = g / t[1][1];
        d -= step;
        if (fabs(step) <= 1e-15 * fabs(d)) break;
    }
    return d;
}

void av_friction_commit(av_model *m) {
    double t0 = av_now();
    for (int i = 0; i < m->n_faces; i++) {
        av_face *fc = &m->faces[i];
        if (fc->kind != AV_FACE_GROUND || !fc->slipping) continue;
        int c = fc->a;
        double target = -fc->force_n / fc->area_m2;
        fc->d13 = strain_for_stress(m, fc, fc->d13, target);
        m->glide[c / m->n3] += m->du[c] - 2.0 * fc->dist_m * fc->d13;
    }
    m->fx_time[AV_FX_FRICTION] += av_now() - t0;
}
