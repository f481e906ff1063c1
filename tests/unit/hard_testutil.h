/*
 * hard_testutil.h — what every solved scene must show whatever the design (the hard-case
 * suite and the property tests): numbers finite everywhere, a documented status, a
 * message on every run that is not ok, and no iteration cap passed over in silence.
 *
 * The checks return a description of the first violation (static storage) or NULL, so
 * the caller can print the design that broke them before failing.
 */
#ifndef AVANET_HARD_TESTUTIL_H
#define AVANET_HARD_TESTUTIL_H

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "avanet/design.h"

/* Parse and solve a design. *parse_rc gets the parser's code; on AV_OK the scene and the
 * result are the caller's to release, and av_solve()'s code is returned. */
static inline int ht_solve(const cJSON *design, av_scene *s, av_result *r, int *parse_rc, char *err,
                           size_t err_len) {
    av_errors e;
    av_errors_init(&e);
    memset(r, 0, sizeof *r);
    *parse_rc = av_design_from_json(design, s, &e);
    if (*parse_rc != AV_OK) {
        snprintf(err, err_len, "%s: %s", av_errors_first_path(&e), av_errors_first_message(&e));
        av_errors_free(&e);
        return *parse_rc;
    }
    av_errors_free(&e);
    err[0] = '\0';
    return av_solve(s, NULL, r);
}

static inline int ht_all_finite(const double *v, long n) {
    for (long i = 0; i < n; i++)
        if (!isfinite(v[i])) return 0;
    return 1;
}

/* First non-finite figure of a result, or NULL. */
static inline const char *ht_nonfinite(const av_result *r) {
    long nc = (long)r->snow.n2 * r->snow.n3;
    if (!ht_all_finite(r->snow.displacement_m, nc)) return "snow displacement";
    if (!ht_all_finite(r->snow.velocity_m_s, nc)) return "snow velocity";
    if (!ht_all_finite(r->snow.bond_fraction, nc)) return "bond fraction";
    if (r->net.n_wires > 0 && !ht_all_finite(r->net.tension_n, r->net.n_wires)) return "tension";
    if (r->net.n_wires > 0 && !ht_all_finite(r->net.utilisation, r->net.n_wires))
        return "utilisation";
    if (r->net.n_nodes > 0 && !ht_all_finite(&r->net.nodes_m[0][0], 3L * r->net.n_nodes))
        return "net nodes";
    for (int i = 0; i < r->n_fixed_points; i++)
        if (!ht_all_finite(r->fixed_points[i].force_n, 3)) return "fixed point force";
    for (int p = 0; p < r->n_poles; p++) {
        if (!isfinite(r->poles[p].force_n) || !isfinite(r->poles[p].line_of_action_m))
            return "pole force";
        if (!ht_all_finite(r->poles[p].profile_n, r->poles[p].n_profile)) return "pole profile";
    }
    const double *h[] = {r->history.time_s, r->history.structure_force_n,
                         r->history.max_deflection_m, r->history.base_friction_n};
    for (int k = 0; k < 4; k++)
        if (r->history.n > 0 && !ht_all_finite(h[k], r->history.n)) return "history";
    const double sum[] = {r->summary.structure_force_n,  r->summary.force_per_metre_n_m,
                          r->summary.max_wire_tension_n, r->summary.max_utilisation,
                          r->summary.max_deflection_m,   r->summary.min_bond_fraction,
                          r->balance.driving_n,          r->balance.held_n,
                          r->balance.relative_error,     r->numerics.max_residual};
    if (!ht_all_finite(sum, (long)(sizeof sum / sizeof *sum))) return "summary or balance";
    return NULL;
}

/* 1 when a message says an iteration ran into its cap. */
static inline int ht_cap_message(const av_result *r) {
    for (int i = 0; i < r->n_messages; i++)
        if (strstr(r->messages[i], "not reached") || strstr(r->messages[i], "still changing"))
            return 1;
    return 0;
}

/* The largest out-of-balance force a dynamic ok run may end with, in units of the largest
 * cell's weight along the slope (numerics.max_residual). An explicit run does not iterate to
 * a tolerance: what is left is the inertia m a of its unknowns. An unknown that still
 * accelerates with more than a whole cell's driving weight at the end rings or diverges
 * (a stable step that is not, a damping of the wrong sign); the transients of the hard
 * cases end at 0.25 and 0.39. */
#define HT_DYNAMIC_RESIDUAL 1.0

/*
 * The invariants of any solved scene s: finite figures, a documented status, a message
 * when not ok (and, quasi-static, the balance of the last equilibrium it reports), and
 * for an ok result no cap message, the global balance within 1e-6 and
 * (quasi-static) every step's largest residual within the tolerance, which is what an
 * equilibrium iteration stopped by its cap without saying so would break, or (dynamic)
 * within HT_DYNAMIC_RESIDUAL.
 */
static inline const char *ht_invariants(const av_scene *s, const av_result *r) {
    static char why[AV_MESSAGE_LEN + 64];
    const char *bad = ht_nonfinite(r);
    if (bad) {
        snprintf(why, sizeof why, "non-finite %s", bad);
        return why;
    }
    if (r->status != AV_STATUS_OK && r->status != AV_STATUS_UNSTABLE &&
        r->status != AV_STATUS_FAILED)
        return "status outside ok|unstable|failed";
    if (r->status != AV_STATUS_OK) {
        if (r->n_messages < 1) return "not ok and no message";
        /* its figures are those of its last equilibrium, once a quasi-static step is done
         * (an unheld pack that glides reports the friction it can give instead) */
        int held = s->n_poles > 0 || s->net.present || s->sides == AV_SIDES_BLOCKED;
        if (s->integrator == AV_INTEGRATOR_QUASI_STATIC && r->numerics.steps >= 1 &&
            (held || r->status == AV_STATUS_FAILED) && !(r->balance.relative_error < 1e-6)) {
            snprintf(why, sizeof why,
                     "%s after %ld steps, but the balance of its last "
                     "equilibrium is %.3g",
                     r->status == AV_STATUS_FAILED ? "failed" : "unstable", r->numerics.steps,
                     r->balance.relative_error);
            return why;
        }
        return NULL;
    }
    if (ht_cap_message(r)) {
        snprintf(why, sizeof why, "ok with a cap message: %s", r->messages[0]);
        return why;
    }
    if (!(r->balance.relative_error < 1e-6)) {
        snprintf(why, sizeof why, "ok but global balance %.3g (driving %.6g N, held %.6g N)",
                 r->balance.relative_error, r->balance.driving_n, r->balance.held_n);
        return why;
    }
    if (s->integrator == AV_INTEGRATOR_QUASI_STATIC &&
        !(r->numerics.max_residual <= s->tolerance * (1.0 + 1e-9))) {
        snprintf(why, sizeof why, "ok but largest residual %.3g above the tolerance %.3g",
                 r->numerics.max_residual, s->tolerance);
        return why;
    }
    if (s->integrator == AV_INTEGRATOR_DYNAMIC &&
        !(r->numerics.max_residual <= HT_DYNAMIC_RESIDUAL)) {
        snprintf(why, sizeof why, "dynamic, ok but largest residual %.3g above %.3g",
                 r->numerics.max_residual, HT_DYNAMIC_RESIDUAL);
        return why;
    }
    if (r->numerics.steps < 1) return "ok but no step taken";
    return NULL;
}

#endif
