/*
 * result.c — the result JSON of API.md ("Result") from a solved scene.
 *
 * The writer never prints NaN or infinity: a non-finite number is written as null, the
 * first such place is named in "messages", and the status becomes "failed" (a solver
 * that produced one has failed internally, whatever it said).
 * Deliberate nulls: the utilisation of a wire whose kind has no breaking load, and
 * summary.max_utilisation when no wire has one.
 * numerics.mass_scaling is written for the dynamic integrator only.
 * numerics.accuracy is the preset the design named (or the default), even when some of
 * its knobs were overridden: expected_error says whether the preset ran unchanged. It is
 * an object per headline figure (null inside where the study did not measure the figure),
 * expected_error_worst the single number of the first API. numerics.error_estimate is
 * null unless the run driver made one (io/estimate.c); a figure's relative error is null
 * where the figure is zero or the companion did not solve.
 * summary.max_anchor_force_n is the largest resultant over fixed_points[].force_n,
 * summary.max_pole_force_n the largest of poles[].force_n (0 without any).
 */
#include "avanet/design.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "design_internal.h"

typedef struct writer {
    int fail;                /* an allocation failed */
    int non_finite;          /* how many non-finite numbers were replaced by null */
    char first[AV_PATH_MAX]; /* where the first one was */
} writer;

static cJSON *checked(writer *w, cJSON *item) {
    if (!item) w->fail = 1;
    return item;
}

static cJSON *number(writer *w, double x, const char *where) {
    if (isfinite(x)) return checked(w, cJSON_CreateNumber(x));
    if (w->non_finite++ == 0) snprintf(w->first, sizeof w->first, "%s", where);
    return checked(w, cJSON_CreateNull());
}

static void put(writer *w, cJSON *o, const char *key, cJSON *item) {
    if (!o || !item || !cJSON_AddItemToObject(o, key, item)) {
        cJSON_Delete(item);
        w->fail = 1;
    }
}

static void push(writer *w, cJSON *a, cJSON *item) {
    if (!a || !item || !cJSON_AddItemToArray(a, item)) {
        cJSON_Delete(item);
        w->fail = 1;
    }
}

static void put_num(writer *w, cJSON *o, const char *key, double x, const char *where) {
    char p[AV_PATH_MAX];
    av_path_key(p, where, key);
    put(w, o, key, number(w, x, p));
}

static cJSON *obj(writer *w, cJSON *parent, const char *key) {
    cJSON *o = checked(w, cJSON_CreateObject());
    put(w, parent, key, o);
    return o;
}

/* Element i of the array at where: its path is spelt only for a non-finite number (a
 * result has tens of thousands of numbers, and this is the writer's inner loop). */
static cJSON *element(writer *w, double x, const char *where, int i) {
    if (isfinite(x)) return checked(w, cJSON_CreateNumber(x));
    char p[AV_PATH_MAX];
    av_path_index(p, where, i);
    return number(w, x, p);
}

static cJSON *num_array(writer *w, const double *x, int n, const char *where) {
    cJSON *a = checked(w, cJSON_CreateArray());
    for (int i = 0; i < n && x; i++)
        push(w, a, element(w, x[i], where, i));
    return a;
}

static cJSON *int_array(writer *w, const int *x, int n) {
    cJSON *a = checked(w, cJSON_CreateArray());
    for (int i = 0; i < n && x; i++)
        push(w, a, checked(w, cJSON_CreateNumber(x[i])));
    return a;
}

static cJSON *vec3_array(writer *w, const double (*x)[3], int n, const char *where) {
    cJSON *a = checked(w, cJSON_CreateArray());
    for (int i = 0; i < n && x; i++) {
        char p[AV_PATH_MAX];
        av_path_index(p, where, i);
        push(w, a, num_array(w, x[i], 3, p));
    }
    return a;
}

/* A field [i2 * n3 + i3] as nested arrays [i2][i3]. */
static cJSON *field(writer *w, const double *x, int n2, int n3, const char *where) {
    cJSON *a = checked(w, cJSON_CreateArray());
    for (int i = 0; i < n2 && x; i++) {
        char p[AV_PATH_MAX];
        av_path_index(p, where, i);
        push(w, a, num_array(w, x + (size_t)i * n3, n3, p));
    }
    return a;
}

const char *const av_headline_names[AV_HEADLINES] = {"structure_force_n", "max_wire_tension_n",
                                                     "max_anchor_force_n", "max_pole_force_n",
                                                     "max_deflection_m"};

void av_result_headlines(const av_result *r, double f[AV_HEADLINES]) {
    double anchor = 0.0, pole = 0.0;
    for (int i = 0; i < r->n_fixed_points && r->fixed_points; i++) {
        const double *v = r->fixed_points[i].force_n;
        anchor = fmax(anchor, sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
    }
    for (int i = 0; i < r->n_poles && r->poles; i++)
        pole = fmax(pole, r->poles[i].force_n);
    f[AV_FIG_STRUCTURE_FORCE] = r->summary.structure_force_n;
    f[AV_FIG_MAX_WIRE_TENSION] = r->summary.max_wire_tension_n;
    f[AV_FIG_MAX_ANCHOR_FORCE] = anchor;
    f[AV_FIG_MAX_POLE_FORCE] = pole;
    f[AV_FIG_MAX_DEFLECTION] = r->summary.max_deflection_m;
}

/* A number, or null where it is NAN on purpose (unmeasured, undefined). */
static cJSON *number_or_null(writer *w, double x, const char *where) {
    return isnan(x) ? checked(w, cJSON_CreateNull()) : number(w, x, where);
}

/* numerics.expected_error: the preset's measured error per figure, and the worst of them
 * as expected_error_worst (the single number of the first API); both null when a knob
 * was overridden. */
static void add_expected(writer *w, cJSON *o, const av_scene *s) {
    double err[AV_HEADLINES];
    if (!av_scene_expected_errors(s, err)) {
        put(w, o, "expected_error", checked(w, cJSON_CreateNull()));
        put(w, o, "expected_error_worst", checked(w, cJSON_CreateNull()));
        return;
    }
    cJSON *x = obj(w, o, "expected_error");
    for (int i = 0; i < AV_HEADLINES; i++) {
        char p[AV_PATH_MAX];
        av_path_key(p, "/numerics/expected_error", av_headline_names[i]);
        put(w, x, av_headline_names[i], number_or_null(w, err[i], p));
    }
    put_num(w, o, "expected_error_worst", av_scene_expected_error(s), "/numerics");
}

/* numerics.error_estimate: {figure: {"relative", "order", "observed"}, "companion_s"}. */
static void add_estimate(writer *w, cJSON *o, const av_estimate *est) {
    if (!est || !est->made) {
        put(w, o, "error_estimate", checked(w, cJSON_CreateNull()));
        return;
    }
    cJSON *x = obj(w, o, "error_estimate");
    for (int i = 0; i < AV_HEADLINES; i++) {
        char p[AV_PATH_MAX];
        av_path_key(p, "/numerics/error_estimate", av_headline_names[i]);
        cJSON *f = obj(w, x, av_headline_names[i]);
        put(w, f, "relative", number_or_null(w, est->ok ? est->relative[i] : NAN, p));
        put_num(w, f, "order", est->order, p);
        put(w, f, "observed", checked(w, cJSON_CreateBool(est->observed)));
    }
    put_num(w, x, "companion_s", est->companion_s, "/numerics/error_estimate");
    put_num(w, x, "companion_cell_m", est->cell_m, "/numerics/error_estimate");
    put_num(w, x, "companion_time_step_s", est->time_step_s, "/numerics/error_estimate");
    put_num(w, x, "companion_ratio", est->ratio, "/numerics/error_estimate");
}

static void add_numerics(writer *w, cJSON *root, const av_scene *s, const av_result *r,
                         const av_estimate *est) {
    cJSON *o = obj(w, root, "numerics");
    int cells[2] = {r->numerics.n2, r->numerics.n3},
        quad[2] = {r->numerics.n_theta, r->numerics.n_mu};
    put(w, o, "cells", int_array(w, cells, 2));
    put(w, o, "faces", checked(w, cJSON_CreateNumber(r->numerics.faces)));
    put(w, o, "quadrature", int_array(w, quad, 2));
    put_num(w, o, "time_step_s", r->numerics.time_step_s, "/numerics");
    put(w, o, "steps", checked(w, cJSON_CreateNumber((double)r->numerics.steps)));
    put(w, o, "iterations", checked(w, cJSON_CreateNumber((double)r->numerics.iterations)));
    put_num(w, o, "max_residual", r->numerics.max_residual, "/numerics");
    put_num(w, o, "wall_s", r->numerics.wall_s, "/numerics");
    if (s) {
        unsigned a = (unsigned)s->accuracy <= AV_ACCURACY_FINE ? (unsigned)s->accuracy
                                                               : AV_ACCURACY_STANDARD;
        put(w, o, "accuracy", checked(w, cJSON_CreateString(av_accuracy_names[a])));
        put_num(w, o, "cell_m", s->cell_m, "/numerics");
        put_num(w, o, "tolerance", s->tolerance, "/numerics");
        add_expected(w, o, s);
    }
    add_estimate(w, o, est);
    if (s && s->integrator == AV_INTEGRATOR_DYNAMIC)
        put_num(w, o, "mass_scaling", r->numerics.mass_scaling, "/numerics");
}

static int any_breaking_load(const av_scene *s) {
    return s && s->net.present &&
           (s->net.wire.breaking_load_n > 0 || s->net.perimeter.breaking_load_n > 0);
}

static void add_summary(writer *w, cJSON *root, const av_scene *s, const av_result *r) {
    cJSON *o = obj(w, root, "summary");
    put_num(w, o, "structure_force_n", r->summary.structure_force_n, "/summary");
    put_num(w, o, "force_per_metre_n_m", r->summary.force_per_metre_n_m, "/summary");
    put_num(w, o, "max_wire_tension_n", r->summary.max_wire_tension_n, "/summary");
    if (s && !any_breaking_load(s))
        put(w, o, "max_utilisation", checked(w, cJSON_CreateNull()));
    else
        put_num(w, o, "max_utilisation", r->summary.max_utilisation, "/summary");
    put_num(w, o, "max_deflection_m", r->summary.max_deflection_m, "/summary");
    double f[AV_HEADLINES];
    av_result_headlines(r, f);
    put_num(w, o, "max_anchor_force_n", f[AV_FIG_MAX_ANCHOR_FORCE], "/summary");
    put_num(w, o, "max_pole_force_n", f[AV_FIG_MAX_POLE_FORCE], "/summary");
    put_num(w, o, "min_bond_fraction", r->summary.min_bond_fraction, "/summary");
    cJSON *c = obj(w, o, "classic");
    const av_classic *k = &r->summary.classic;
    put(w, c, "method", checked(w, cJSON_CreateString("Swiss guideline S'_N")));
    put_num(w, c, "creep_factor_k", k->creep_factor_k, "/summary/classic");
    put_num(w, c, "glide_factor_n", k->glide_factor_n, "/summary/classic");
    put_num(w, c, "force_per_metre_n_m", k->force_per_metre_n_m, "/summary/classic");
    put_num(w, c, "ratio", k->ratio, "/summary/classic");
}

static void add_net(writer *w, cJSON *root, const av_scene *s, const av_result *r) {
    cJSON *o = obj(w, root, "net");
    int n = r->net.n_nodes, m = r->net.n_wires;
    put(w, o, "nodes_m", vec3_array(w, (const double(*)[3])r->net.nodes_m, n, "/net/nodes_m"));
    put(w, o, "initial_nodes_m",
        vec3_array(w, (const double(*)[3])r->net.initial_nodes_m, n, "/net/initial_nodes_m"));
    put(w, o, "fixed", int_array(w, r->net.fixed, r->net.n_fixed));
    cJSON *wires = checked(w, cJSON_CreateArray()), *kind = checked(w, cJSON_CreateArray());
    cJSON *util = checked(w, cJSON_CreateArray());
    for (int i = 0; i < m && r->net.wires; i++) {
        push(w, wires, int_array(w, r->net.wires[i], 2));
        av_wire_kind k = r->net.wire_kind ? r->net.wire_kind[i] : AV_WIRE_MESH;
        push(w, kind,
             checked(w, cJSON_CreateString(k == AV_WIRE_PERIMETER ? "perimeter" : "mesh")));
        const av_wire_prop *prop =
            s ? (k == AV_WIRE_PERIMETER ? &s->net.perimeter : &s->net.wire) : NULL;
        if ((prop && !(prop->breaking_load_n > 0)) || !r->net.utilisation)
            push(w, util, checked(w, cJSON_CreateNull()));
        else
            push(w, util, element(w, r->net.utilisation[i], "/net/utilisation", i));
    }
    put(w, o, "wires", wires);
    put(w, o, "wire_kind", kind);
    put(w, o, "tension_n", num_array(w, r->net.tension_n, m, "/net/tension_n"));
    put(w, o, "utilisation", util);
    if (r->net.period_m > 0.0 && r->net.wire_wrap) {
        /* periodic row: a wire across the seam ends at its node's image */
        put(w, o, "period_m", number(w, r->net.period_m, "/net/period_m"));
        put(w, o, "wire_wrap", int_array(w, r->net.wire_wrap, m));
    }
}

static void add_fixed_and_poles(writer *w, cJSON *root, const av_result *r) {
    cJSON *fp = checked(w, cJSON_CreateArray());
    put(w, root, "fixed_points", fp);
    for (int i = 0; i < r->n_fixed_points && r->fixed_points; i++) {
        const av_fixed_point *f = &r->fixed_points[i];
        char p[AV_PATH_MAX], q[AV_PATH_MAX];
        av_path_index(p, "/fixed_points", i);
        cJSON *o = checked(w, cJSON_CreateObject());
        put(w, o, "node", checked(w, cJSON_CreateNumber(f->node)));
        av_path_key(q, p, "position_m");
        put(w, o, "position_m", num_array(w, f->position_m, 3, q));
        av_path_key(q, p, "force_n");
        put(w, o, "force_n", num_array(w, f->force_n, 3, q));
        push(w, fp, o);
    }
    cJSON *poles = checked(w, cJSON_CreateArray());
    put(w, root, "poles", poles);
    for (int i = 0; i < r->n_poles && r->poles; i++) {
        const av_pole_result *pr = &r->poles[i];
        char p[AV_PATH_MAX], q[AV_PATH_MAX];
        av_path_index(p, "/poles", i);
        cJSON *o = checked(w, cJSON_CreateObject());
        put_num(w, o, "x2_m", pr->x2_m, p);
        put_num(w, o, "force_n", pr->force_n, p);
        put_num(w, o, "line_of_action_m", pr->line_of_action_m, p);
        av_path_key(q, p, "profile_n");
        put(w, o, "profile_n", num_array(w, pr->profile_n, pr->n_profile, q));
        push(w, poles, o);
    }
}

static void add_snow_history_balance(writer *w, cJSON *root, const av_result *r) {
    cJSON *o = obj(w, root, "snow");
    int n2 = r->snow.n2, n3 = r->snow.n3;
    put(w, o, "x2_m", num_array(w, r->snow.x2_m, n2, "/snow/x2_m"));
    put(w, o, "x3_m", num_array(w, r->snow.x3_m, n3, "/snow/x3_m"));
    put(w, o, "displacement_m", field(w, r->snow.displacement_m, n2, n3, "/snow/displacement_m"));
    put(w, o, "velocity_m_s", field(w, r->snow.velocity_m_s, n2, n3, "/snow/velocity_m_s"));
    put(w, o, "bond_fraction", field(w, r->snow.bond_fraction, n2, n3, "/snow/bond_fraction"));
    cJSON *h = obj(w, root, "history");
    int n = r->history.n;
    put(w, h, "time_s", num_array(w, r->history.time_s, n, "/history/time_s"));
    put(w, h, "structure_force_n",
        num_array(w, r->history.structure_force_n, n, "/history/structure_force_n"));
    put(w, h, "max_deflection_m",
        num_array(w, r->history.max_deflection_m, n, "/history/max_deflection_m"));
    put(w, h, "base_friction_n",
        num_array(w, r->history.base_friction_n, n, "/history/base_friction_n"));
    cJSON *b = obj(w, root, "balance");
    put_num(w, b, "driving_n", r->balance.driving_n, "/balance");
    put_num(w, b, "held_n", r->balance.held_n, "/balance");
    put_num(w, b, "relative_error", r->balance.relative_error, "/balance");
}

cJSON *av_result_to_json(const av_scene *s, const av_result *r, const char *design_sha256) {
    return av_result_to_json_estimated(s, r, NULL, design_sha256);
}

cJSON *av_result_to_json_estimated(const av_scene *s, const av_result *r, const av_estimate *est,
                                   const char *design_sha256) {
    static const char *const status_names[] = {"ok", "unstable", "failed"};
    writer w = {0};
    cJSON *root = cJSON_CreateObject();
    if (!root) return NULL;
    put(&w, root, "schema", cJSON_CreateString("avanet.result/1"));
    put(&w, root, "solver", cJSON_CreateString(AV_SOLVER_NAME));
    put(&w, root, "design_sha256",
        design_sha256 ? cJSON_CreateString(design_sha256) : cJSON_CreateNull());
    /* status and messages are filled in last: the guard may change them */
    put(&w, root, "status", cJSON_CreateNull());
    cJSON *messages = checked(&w, cJSON_CreateArray());
    put(&w, root, "messages", messages);
    cJSON *effects = checked(&w, cJSON_CreateArray());
    put(&w, root, "effects", effects);
    for (int i = 0; i < r->n_effects && i < AV_MAX_EFFECTS; i++) {
        char p[AV_PATH_MAX];
        av_path_index(p, "/effects", i);
        cJSON *e = checked(&w, cJSON_CreateObject());
        put(&w, e, "name",
            checked(&w, cJSON_CreateString(r->effects[i].name ? r->effects[i].name : "")));
        put_num(&w, e, "time_s", r->effects[i].time_s, p);
        push(&w, effects, e);
    }
    add_numerics(&w, root, s, r, est);
    add_summary(&w, root, s, r);
    add_net(&w, root, s, r);
    add_fixed_and_poles(&w, root, r);
    add_snow_history_balance(&w, root, r);

    for (int i = 0; i < r->n_messages && i < AV_MAX_MESSAGES; i++)
        push(&w, messages, checked(&w, cJSON_CreateString(r->messages[i])));
    int status = (int)r->status >= 0 && (int)r->status <= 2 ? (int)r->status : AV_STATUS_FAILED;
    if (w.non_finite) {
        char msg[AV_PATH_MAX + 96];
        snprintf(msg, sizeof msg, "internal: %d non-finite numbers written as null (first at %s)",
                 w.non_finite, w.first);
        push(&w, messages, checked(&w, cJSON_CreateString(msg)));
        status = AV_STATUS_FAILED;
    }
    cJSON *st = cJSON_CreateString(status_names[status]);
    if (!st || !cJSON_ReplaceItemInObjectCaseSensitive(root, "status", st)) {
        cJSON_Delete(st);
        w.fail = 1;
    }
    if (w.fail) {
        cJSON_Delete(root);
        return NULL;
    }
    return root;
}
