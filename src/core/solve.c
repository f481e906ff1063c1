/*
 * solve.c — av_solve(): assemble a scene from the effects it calls for, run the chosen
 * integrator over the duration, and report the net's shape, the forces in every wire,
 * support and pole, the snow fields, the histories, the global balance along k1 and the
 * numerics (DESIGN.md sections 6-8).
 *
 * Balance: the down-slope weight of the snow and the net (driving) against what holds
 * them (held): poles, fixed points of the net, base friction and blocked side walls. For a
 * converged equilibrium the two differ by the sum of the out-of-balance forces only.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avanet/classic.h"
#include "model.h"

static const char *const effect_names[AV_FX_COUNT] = {
    "snow_creep", "base_friction", "poles",           "lateral_walls",       "net",
    "contact",    "bond_failure",  "nonlinear_bonds", "anisotropic_coupling"};

static void add_message(av_result *r, const char *text) {
    if (r->n_messages >= AV_MAX_MESSAGES) return;
    snprintf(r->messages[r->n_messages++], AV_MESSAGE_LEN, "%s", text);
}

/* Sums of what holds the snow, from the reactions of the last accepted state. */
typedef struct holding {
    double poles, fixed, friction, walls, driving;
} holding;

static holding holding_forces(const av_model *m) {
    holding h = {0};
    h.driving = av_driving_k1(m);
    for (int c = 0; c < m->n_cells; c++) {
        if (m->blocked[c] == 1) h.poles += m->reaction[c];
        if (m->blocked[c] == 2) h.fixed += m->reaction[c];
        h.friction -= m->ground_force_c[c];
    }
    h.walls = m->walls_c;
    if (m->has_net) {
        for (int j = 0; j < m->net.n_nodes; j++)
            if (m->net.fixed[j]) h.fixed += m->node_force_c[j][0];
    }
    return h;
}

static double max_deflection(const av_model *m) {
    double mx = 0.0;
    if (!m->has_net) return 0.0;
    for (int j = 0; j < m->net.n_nodes; j++) {
        double d = 0.0;
        for (int k = 0; k < 3; k++)
            d += (m->x[j][k] - m->net.x0[j][k]) * (m->x[j][k] - m->net.x0[j][k]);
        if (sqrt(d) > mx) mx = sqrt(d);
    }
    return mx;
}

static int alloc_result(av_result *r, const av_model *m, int n_history) {
    size_t nc = (size_t)m->n_cells;
    r->snow.n2 = m->n2;
    r->snow.n3 = m->n3;
    r->snow.x2_m = calloc((size_t)m->n2, sizeof(double));
    r->snow.x3_m = calloc((size_t)m->n3, sizeof(double));
    r->snow.displacement_m = calloc(nc, sizeof(double));
    r->snow.velocity_m_s = calloc(nc, sizeof(double));
    r->snow.bond_fraction = calloc(nc, sizeof(double));
    r->history.time_s = calloc((size_t)n_history, sizeof(double));
    r->history.structure_force_n = calloc((size_t)n_history, sizeof(double));
    r->history.max_deflection_m = calloc((size_t)n_history, sizeof(double));
    r->history.base_friction_n = calloc((size_t)n_history, sizeof(double));
    r->n_poles = m->scene->n_poles;
    r->poles = calloc((size_t)r->n_poles + 1, sizeof *r->poles);
    if (!r->snow.x2_m || !r->snow.x3_m || !r->snow.displacement_m || !r->snow.velocity_m_s ||
        !r->snow.bond_fraction || !r->history.time_s || !r->history.structure_force_n ||
        !r->history.max_deflection_m || !r->history.base_friction_n || !r->poles)
        return AV_ENOMEM;
    for (int p = 0; p < r->n_poles; p++) {
        r->poles[p].n_profile = m->n3;
        r->poles[p].profile_n = calloc((size_t)m->n3, sizeof(double));
        if (!r->poles[p].profile_n) return AV_ENOMEM;
    }
    if (!m->has_net) return AV_OK;
    size_t nn = (size_t)m->net.n_nodes, nw = (size_t)m->net.n_wires;
    r->net.n_nodes = m->net.n_nodes;
    r->net.n_wires = m->net.n_wires;
    r->net.nodes_m = calloc(nn, sizeof *r->net.nodes_m);
    r->net.initial_nodes_m = calloc(nn, sizeof *r->net.initial_nodes_m);
    r->net.fixed = calloc(nn, sizeof(int));
    r->net.wires = calloc(nw + 1, sizeof *r->net.wires);
    r->net.wire_kind = calloc(nw + 1, sizeof *r->net.wire_kind);
    r->net.tension_n = calloc(nw + 1, sizeof(double));
    r->net.utilisation = calloc(nw + 1, sizeof(double));
    r->net.wire_wrap = calloc(nw + 1, sizeof(int));
    r->fixed_points = calloc(nn, sizeof *r->fixed_points);
    if (!r->net.nodes_m || !r->net.initial_nodes_m || !r->net.fixed || !r->net.wires ||
        !r->net.wire_kind || !r->net.tension_n || !r->net.utilisation || !r->net.wire_wrap ||
        !r->fixed_points)
        return AV_ENOMEM;
    return AV_OK;
}

static void record_history(av_result *r, const av_model *m, double t) {
    holding h = holding_forces(m);
    int i = r->history.n++;
    r->history.time_s[i] = t;
    r->history.structure_force_n[i] = h.poles + h.fixed;
    r->history.max_deflection_m[i] = max_deflection(m);
    r->history.base_friction_n[i] = h.friction;
}

static void fill_net(av_result *r, const av_model *m) {
    const av_net *net = &m->net;
    double tmax = 0.0, umax = 0.0;
    for (int j = 0; j < net->n_nodes; j++) {
        memcpy(r->net.nodes_m[j], m->x[j], sizeof m->x[j]);
        memcpy(r->net.initial_nodes_m[j], net->x0[j], sizeof net->x0[j]);
        if (!net->fixed[j]) continue;
        av_fixed_point *fp = &r->fixed_points[r->n_fixed_points++];
        r->net.fixed[r->net.n_fixed++] = j;
        fp->node = j;
        memcpy(fp->position_m, m->x[j], sizeof fp->position_m);
        memcpy(fp->force_n, m->node_force_c[j], sizeof fp->force_n);
    }
    for (int c = 0; c < m->n_cells; c++) {
        if (m->blocked[c] != 2) continue;
        for (int k = 0; k < r->n_fixed_points; k++)
            if (r->fixed_points[k].node == m->cell_node[c])
                r->fixed_points[k].force_n[0] += m->reaction[c];
    }
    for (int w = 0; w < net->n_wires; w++) {
        r->net.wires[w][0] = net->wire[w][0];
        r->net.wires[w][1] = net->wire[w][1];
        r->net.wire_kind[w] = net->kind[w];
        r->net.wire_wrap[w] = net->wrap ? net->wrap[w] : 0;
        r->net.tension_n[w] = m->tension_c[w];
        r->net.utilisation[w] =
            net->breaking_n[w] > 0.0 ? m->tension_c[w] / net->breaking_n[w] : 0.0;
        if (m->tension_c[w] > tmax) tmax = m->tension_c[w];
        if (r->net.utilisation[w] > umax) umax = r->net.utilisation[w];
    }
    r->net.period_m = net->period_m;
    r->summary.max_wire_tension_n = tmax;
    r->summary.max_utilisation = umax;
}

static void fill_poles(av_result *r, const av_model *m) {
    for (int p = 0; p < r->n_poles; p++)
        r->poles[p].x2_m = m->scene->poles[p].x2_m;
    for (int c = 0; c < m->n_cells; c++) {
        int p = m->cell_pole[c];
        if (p < 0 || m->blocked[c] != 1) continue;
        av_pole_result *pr = &r->poles[p];
        pr->force_n += m->reaction[c];
        pr->line_of_action_m += m->reaction[c] * av_cell_x3(m, c);
        pr->profile_n[c % m->n3] += m->reaction[c];
    }
    for (int p = 0; p < r->n_poles; p++) {
        av_pole_result *pr = &r->poles[p];
        pr->line_of_action_m = pr->force_n != 0.0 ? pr->line_of_action_m / pr->force_n : 0.0;
    }
}

/* inertia: mass times acceleration along k1 summed over the scene (dynamic integrator),
 * part of what balances the driving weight; 0 for an equilibrium. stepped: the integrator
 * ran (not a scene found unstable before its first step). */
static void fill_results(av_result *r, const av_model *m, double dt_last, double inertia,
                         int stepped) {
    const av_scene *s = m->scene;
    for (int j = 0; j < m->n2; j++)
        r->snow.x2_m[j] = (j + 0.5) * m->w_e;
    for (int k = 0; k < m->n3; k++)
        r->snow.x3_m[k] = m->row_z[k];
    for (int c = 0; c < m->n_cells; c++) {
        r->snow.displacement_m[c] = m->u[c];
        r->snow.velocity_m_s[c] = dt_last > 0.0 ? m->du_last[c] / dt_last : 0.0;
    }
    r->summary.min_bond_fraction = av_snow_min_bond_fraction(m, r->snow.bond_fraction);
    fill_poles(r, m);
    if (m->has_net) fill_net(r, m);
    holding h = holding_forces(m);
    r->summary.structure_force_n = h.poles + h.fixed;
    r->summary.force_per_metre_n_m = r->summary.structure_force_n / s->width_m;
    r->summary.max_deflection_m = max_deflection(m);
    r->summary.classic = av_classic_of_scene(s, r->summary.force_per_metre_n_m);
    r->balance.driving_n = h.driving;
    r->balance.held_n = h.poles + h.fixed + h.friction + h.walls + inertia;
    r->balance.relative_error =
        h.driving != 0.0 ? fabs(h.driving - r->balance.held_n) / fabs(h.driving) : 0.0;
    /* only the effects that ran: poles block their cells as the scene is built, every other
     * effect acts within the steps */
    r->n_effects = 0;
    for (int i = 0; i < AV_FX_COUNT; i++) {
        if (!m->on[i] || (!stepped && i != AV_FX_POLES)) continue;
        r->effects[r->n_effects].name = effect_names[i];
        r->effects[r->n_effects++].time_s = m->fx_time[i];
    }
}

/* Why a scene has no equilibrium, in the words of the result's message. */
static void unstable_reason(const av_model *m, const char *detail, char *out, size_t n) {
    double phi = av_snow_min_bond_fraction(m, NULL);
    int slipping = 0;
    for (int i = 0; i < m->n_faces; i++)
        if (m->faces[i].kind == AV_FACE_GROUND && m->faces[i].slipping) slipping++;
    if (phi <= 0.0)
        snprintf(out, n, "cohesion lost: every ice bond of a face has broken (%s)", detail);
    else if (slipping > 0)
        snprintf(out, n, "glide: the snow slides on the ground and nothing holds it (%s)", detail);
    else
        snprintf(out, n, "no equilibrium (%s)", detail);
}

int av_progress_poll(const av_model *m, double within) {
    const av_progress *p = &m->progress;
    if (!p->hooks || !p->hooks->progress) return AV_OK;
    double eta = p->eta_s >= 0.0 ? fmax(p->eta_s - (av_now() - p->eta_at_s), 0.0) : -1.0;
    return p->hooks->progress(p->hooks->ctx, p->done + within * p->share, eta) ? AV_ECANCEL : AV_OK;
}

/* Progress after a step ending at t of the duration, wall time now. The seconds left are
 * scaled from the steps after the first: the first also holds the instantaneous (elastic)
 * response, often most of the run's work, and says nothing of a creep step's cost. Until a
 * second step is done there is no estimate (negative), unless the run is over. */
static void step_done(av_model *m, double t, double now, double t1, double now1, int last) {
    av_progress *p = &m->progress;
    double left = m->scene->duration_s - t;
    p->done = t / m->scene->duration_s;
    p->eta_s = last ? 0.0 : t > t1 ? (now - now1) * left / (t - t1) : -1.0;
    p->eta_at_s = now;
}

static int run_steps(av_model *m, av_work *w, const av_hooks *hooks, av_result *r,
                     double *dt_last) {
    const av_scene *s = m->scene;
    av_dynamic dyn = {0};
    int dynamic = s->integrator == AV_INTEGRATOR_DYNAMIC;
    char msg[AV_MESSAGE_LEN] = "";
    m->progress = (av_progress){hooks, 0.0, 0.0, -1.0, 0.0};
    int rc = dynamic ? av_dynamic_init(m, w, &dyn) : AV_OK;
    if (dynamic) r->numerics.mass_scaling = dyn.mass_scaling;
    double t = 0.0, next_out = s->output_every_s, t1 = 0.0, now1 = 0.0;
    long steps = (long)ceil(s->duration_s / s->time_step_s - 1e-9);
    record_history(r, m, 0.0);
    for (long k = 0; k < steps && rc == AV_OK; k++) {
        double dt = fmin(s->time_step_s, s->duration_s - t);
        av_step_stats st = {0};
        m->progress.share = dt / s->duration_s;
        rc = dynamic ? av_dynamic_advance(m, w, &dyn, dt, &st, msg, sizeof msg)
                     : av_quasistatic_step(m, w, dt, &st, msg, sizeof msg);
        r->numerics.iterations += st.iterations + st.newton;
        if (st.max_residual > r->numerics.max_residual) r->numerics.max_residual = st.max_residual;
        if (rc != AV_OK) break;
        t += dt;
        *dt_last = dt;
        r->numerics.steps++;
        if (t >= next_out - 1e-9 * s->duration_s || k + 1 == steps) {
            record_history(r, m, t);
            while (next_out <= t + 1e-9 * s->duration_s)
                next_out += s->output_every_s;
        }
        double now = av_now();
        if (k == 0) {
            t1 = t;
            now1 = now;
        }
        step_done(m, t, now, t1, now1, k + 1 == steps);
        rc = av_progress_poll(m, 0.0);
    }
    if (dynamic) {
        r->numerics.time_step_s = dyn.dt;
        av_dynamic_release(&dyn);
    }
    /* An iteration cap says nothing about the scene, only that the solver stopped: the
     * run failed, whatever the residual it stopped at, and the message says which cap.
     * Only a motion without bound is evidence that no equilibrium exists, and only where
     * one may not: on a slope flatter than the ground friction, with no face that has lost
     * all its bonds, each column can rest on its own base (its weight down the slope is
     * less than the friction its weight across it gives), so the iteration diverged. */
    if (rc == AV_EUNSTABLE &&
        (m->mu_ground <= tan(m->slope_rad) || av_snow_min_bond_fraction(m, NULL) <= 0.0)) {
        char why[AV_MESSAGE_LEN];
        unstable_reason(m, msg, why, sizeof why);
        r->status = AV_STATUS_UNSTABLE;
        add_message(r, why);
        return AV_OK;
    }
    if (rc == AV_EUNSTABLE) {
        snprintf(msg, sizeof msg,
                 "the %s diverged, although an equilibrium exists: the slope (%g deg) is flatter "
                 "than the ground friction angle (%g deg) and no face has lost all its bonds, "
                 "so each column can rest on its own base",
                 dynamic ? "explicit integration" : "equilibrium iteration", s->slope_deg,
                 s->ground_friction_deg);
        rc = AV_ENOCONV;
    }
    if (rc == AV_ENOCONV) {
        r->status = AV_STATUS_FAILED;
        add_message(r, msg);
        /* the random designs of the property test that ended here used the paper stencil
         * (quasi-static: Newton on its tangent), and the compact one solves each of them */
        if (s->stencil == AV_STENCIL_PAPER && s->integrator == AV_INTEGRATOR_QUASI_STATIC)
            add_message(r, "the paper stencil has no symmetric tangent and a zero-energy "
                           "checkerboard mode, which can keep its equilibrium from converging; "
                           "the compact stencil has neither");
        return AV_OK;
    }
    return rc;
}

/* The first step's trial from a related run's net (av_solve_from): the increments of the
 * free nodes to the positions it ended at, when it is this scene's net. quasistatic.c
 * iterates the first step from the trial the model holds. */
static void start_net(av_model *m, const av_net_start *start) {
    const av_net *net = &m->net;
    if (!start || !m->has_net || m->scene->integrator != AV_INTEGRATOR_QUASI_STATIC ||
        start->n_nodes != net->n_nodes || !start->initial_m || !start->nodes_m)
        return;
    for (int j = 0; j < net->n_nodes; j++)
        for (int k = 0; k < 3; k++)
            if (!(fabs(start->initial_m[j][k] - net->x0[j][k]) <= 1e-9) ||
                !isfinite(start->nodes_m[j][k]))
                return; /* another net */
    for (int j = 0; j < net->n_nodes; j++)
        for (int k = 0; k < 3; k++)
            m->dx[j][k] = net->fixed[j] ? 0.0 : start->nodes_m[j][k] - net->x0[j][k];
}

int av_solve(const av_scene *s, const av_hooks *hooks, av_result *r) {
    return av_solve_from(s, hooks, NULL, r);
}

int av_solve_from(const av_scene *s, const av_hooks *hooks, const av_net_start *start,
                  av_result *r) {
    double t_start = av_now(), dt_last = 0.0;
    memset(r, 0, sizeof *r);
    r->numerics.n_theta = s->n_theta;
    r->numerics.n_mu = s->n_mu;
    r->numerics.time_step_s = s->time_step_s;
    r->numerics.mass_scaling = 1.0;
    av_model m;
    av_work w = {0};
    char msg[AV_MESSAGE_LEN] = "";
    int rc = av_model_build(&m, s, msg, sizeof msg);
    if (rc == AV_OK) rc = av_work_init(&w, &m);
    if (rc != AV_OK) {
        r->status = AV_STATUS_FAILED;
        add_message(r, msg[0] ? msg : "the scene could not be built");
        goto cleanup;
    }
    r->numerics.n2 = m.n2;
    r->numerics.n3 = m.n3;
    r->numerics.faces = m.n_faces;
    long n_history = (long)ceil(s->duration_s / s->output_every_s) + 3;
    if (n_history > (long)ceil(s->duration_s / s->time_step_s) + 3)
        n_history = (long)ceil(s->duration_s / s->time_step_s) + 3;
    rc = alloc_result(r, &m, (int)n_history);
    if (rc != AV_OK) goto cleanup;
    /* a cell is under the net when its centre is in a node's section (DESIGN.md section
     * 5): the centres of cells as wide as the sections can all fall between them (or the
     * net may stand above the snow), and the net then holds no snow, which the result
     * must say */
    int net_unseen = m.has_net && av_contact_cells_under(&m) == 0;
    int held = s->n_poles > 0 || s->net.present || s->sides == AV_SIDES_BLOCKED;
    int glide = !held && m.mu_ground < tan(m.slope_rad);
    if (glide) {
        char why[AV_MESSAGE_LEN];
        snprintf(why, sizeof why,
                 "glide: the slope (%g deg) is steeper than the ground friction angle (%g deg) "
                 "and no structure holds the snow",
                 s->slope_deg, s->ground_friction_deg);
        r->status = AV_STATUS_UNSTABLE;
        add_message(r, why);
        record_history(r, &m, 0.0);
    } else {
        start_net(&m, start);
        rc = run_steps(&m, &w, hooks, r, &dt_last);
        if (rc != AV_OK) {
            if (rc != AV_ECANCEL) r->status = AV_STATUS_FAILED;
            goto cleanup;
        }
    }
    /* the dynamic state balances the driving weight with its inertia (w.r holds the last
     * step's out-of-balance forces); a quasi-static one is an equilibrium */
    double inertia = s->integrator == AV_INTEGRATOR_DYNAMIC && r->numerics.steps > 0
                         ? av_dof_sum_k1(&m, w.r)
                         : 0.0;
    fill_results(r, &m, dt_last, inertia, !glide);
    if (net_unseen) {
        char why[AV_MESSAGE_LEN];
        double h = 0.0;
        for (int k = 0; k < m.n3; k++)
            h = fmax(h, m.row_h[k]);
        snprintf(why, sizeof why,
                 "no snow cell lies under the net: none of its contact sections (%.3g m) "
                 "holds a cell a pole does not block (cells %.3g m wide, up to %.3g m high), "
                 "so it holds no snow",
                 s->net.contact_size_m, m.w_e, h);
        add_message(r, why);
    }
    if (r->status == AV_STATUS_UNSTABLE && !held) {
        /* nothing holds the snow but friction: held is the friction it can give */
        double cap = 0.0;
        for (int j = 0; j < m.n2; j++)
            cap += m.mu_ground * m.column_normal[j];
        r->balance.held_n = cap;
        r->balance.relative_error = fabs(r->balance.driving_n - cap) / r->balance.driving_n;
    }
cleanup:
    r->numerics.wall_s = av_now() - t_start;
    av_work_release(&w);
    if (m.scene) av_model_release(&m);
    return rc;
}
