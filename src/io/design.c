/*
 * design.c — the design JSON of API.md into an av_scene: every field checked against its
 * range, unknown keys refused, every error reported with its JSON Pointer, then the
 * checks that involve several fields (poles and panels inside the width, the row layout,
 * condition (47) of the paper per layer, size limits), presets resolved, poles sorted.
 *
 * Required: slope.angle_deg (0 < x < 90), slope.ground_friction_deg (0 <= x < 90),
 * snowpack.length_m and width_m (0 < x <= 1000), snowpack.layers (1..32), and in a net
 * mesh_m, sag_m (>= 0), contact_size_m, wire and perimeter {young_pa, area_m2}.
 * Defaults: ground_class "III", sides "free", accuracy "standard", integrator
 * "quasi-static", stencil "compact", mass_scaling 1, breaking_load_n none (no
 * utilisation); cell_m, time_step_s, quadrature and tolerance from the preset;
 * error_estimate true except at draft.
 *
 * Choices where the specs are silent:
 * - "structure": absent, null and {} all mean no structure.
 * - A pole occupies [x2 - width/2, x2 + width/2]; that interval must lie in [0, w] and
 *   must not touch its neighbour's.
 * - The row layout's outer triangles reach half a spacing beyond the end poles (the
 *   spacing to their only neighbour); that reach must stay inside [0, w].
 * - "output_every_s" absent or null: every time step.
 * - "mass_scaling" is accepted only with the dynamic integrator.
 * - A preset time step longer than the duration is cut to the duration.
 * - Condition (47) and the cell limit are checked on the grid the solver builds: rows
 *   from avanet/cells.h, columns from av_scene_columns().
 */
#include "avanet/design.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "avanet/cells.h"
#include "avanet/net.h"
#include "design_internal.h"
#include "preset_errors.h"

/*
 * {cell_m, time_step_s, n_theta, n_mu, tolerance} of each preset, chosen from the accuracy
 * study (bench/accuracy.md), then its measured errors from preset_errors.h, which
 * bench/accuracy.py writes (make bench-accuracy; never copied by hand): the worst over every
 * figure (expected_error; the snow's displacement and bond fraction count too) and one per
 * headline figure (figure_error; NAN, written as null, where no reference scene moves it).
 * The knobs were chosen on the first six reference scenes, where only the cell size moved
 * the figures (linear intact bonds: time step, quadrature and tolerance under 2e-6): worst
 * error 12 % at 0.2 m cells, 1.2 % at 0.1 m, 0.8 % at 0.05 m, 0.26 % at 0.0125 m, the finest
 * cell condition (47) allows there. The step halves with each preset because a net's
 * contacts are renewed once a step, an error first order in it. The loaded nets of
 * cases/reference/deep_row and free_row show what those scenes could not: on the largest
 * tension and anchor force draft, standard and fine were 13 %, 5.7 % and 1.6 % off, and
 * time step and quadrature count too where bonds fail (docs/accuracy.md). Each preset has
 * two quadratures: one for scenes whose bonds are all linear, where directions cost only
 * where bonds fail, and a coarser one where some are non-linear (av_preset_quadrature).
 */
static const av_preset k_presets[3] = {
    {0.10, 3600.0, 8, 6, 16, 12, 1e-3, AV_PRESET_ERRORS_DRAFT},
    {0.05, 1800.0, 12, 8, 24, 16, 1e-4, AV_PRESET_ERRORS_STANDARD},
    {0.0125, 900.0, 16, 12, 32, 24, 1e-5, AV_PRESET_ERRORS_FINE},
};

const av_preset *av_accuracy_preset(av_accuracy accuracy) {
    if ((int)accuracy < 0 || (int)accuracy > 2) accuracy = AV_ACCURACY_STANDARD;
    return &k_presets[accuracy];
}

/* Linear bonds that fail: cases/reference/free_row's largest tension at draft is 12 % off
 * with [8, 6], 7.9 % with [16, 12], for 1 % more time; at standard 5.5 % with [12, 8],
 * 4.6 % with [24, 16], for 3 % more (docs/accuracy.md). */
void av_preset_quadrature(const av_preset *p, const av_scene *s, int q[2]) {
    int linear = s->n_layers > 0;
    for (int i = 0; i < s->n_layers; i++)
        linear &= s->layers[i].ice.exponent == 1.0;
    q[0] = linear ? p->n_theta_linear : p->n_theta;
    q[1] = linear ? p->n_mu_linear : p->n_mu;
}

double av_scene_expected_error(const av_scene *s) {
    const av_preset *p = av_accuracy_preset(s->accuracy);
    int same_step = s->time_step_s == p->time_step_s ||
                    (s->time_step_s == s->duration_s && s->duration_s < p->time_step_s);
    int q[2];
    av_preset_quadrature(p, s, q);
    if (s->cell_m == p->cell_m && same_step && s->n_theta == q[0] && s->n_mu == q[1] &&
        s->tolerance == p->tolerance)
        return p->expected_error;
    return -1.0;
}

int av_scene_expected_errors(const av_scene *s, double err[AV_HEADLINES]) {
    if (av_scene_expected_error(s) < 0) return 0;
    const av_preset *p = av_accuracy_preset(s->accuracy);
    for (int i = 0; i < AV_HEADLINES; i++)
        err[i] = p->figure_error[i];
    return 1;
}

const char *const av_sides_names[] = {"free", "blocked", "periodic", NULL};
const char *const av_class_names[] = {"I", "II", "III", "IV", NULL};
const char *const av_accuracy_names[] = {"draft", "standard", "fine", NULL};
const char *const av_integrator_names[] = {"quasi-static", "dynamic", NULL};
const char *const av_stencil_names[] = {"compact", "paper", NULL};

/* Which parts parsed cleanly: the cross-field checks run only on those. */
typedef struct parse_state {
    int snowpack_ok, poles_ok, net_ok, sim_ok;
    int *pole_index; /* original index of each sorted pole, for messages */
    double *rve_m;   /* r_e of each layer */
    int cell_given;  /* cell_m given explicitly */
    int step_given;  /* time_step_s given explicitly */
    int nomem;
} parse_state;

static void add_path_error_nomem(av_errors *e, parse_state *ps) {
    if (!ps->nomem) av_errors_add(e, "", "out of memory while reading the design");
    ps->nomem = 1;
}

/* obj[key] checked as an object with the allowed keys; a missing one is reported as
 * required. Returns it, or NULL after an error. */
static const cJSON *section(av_errors *e, const cJSON *obj, const char *path, const char *key,
                            const char *const *allowed) {
    char p[AV_PATH_MAX];
    av_path_key(p, path, key);
    const cJSON *o = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (!o) {
        av_errors_add(e, p, "is required (an object)");
        return NULL;
    }
    return av_jv_object(e, o, p, allowed) ? o : NULL;
}

static void parse_slope(const cJSON *root, av_scene *s, av_errors *e) {
    static const char *const keys[] = {"angle_deg", "ground_friction_deg", "ground_class", NULL};
    const cJSON *o = section(e, root, "", "slope", keys);
    if (!o) return;
    static const av_jv_range angle = {0, 90, AV_JV_REQUIRED | AV_JV_MIN_EXCL | AV_JV_MAX_EXCL, 0,
                                      0};
    static const av_jv_range friction = {0, 90, AV_JV_REQUIRED | AV_JV_MAX_EXCL, 0, 0};
    av_jv_number(e, o, "/slope", "angle_deg", &angle, &s->slope_deg);
    av_jv_number(e, o, "/slope", "ground_friction_deg", &friction, &s->ground_friction_deg);
    int cls = 2;
    if (av_jv_enum(e, o, "/slope", "ground_class", av_class_names, 2, &cls))
        s->ground_class = cls + 1;
}

static void parse_snowpack(const cJSON *root, av_scene *s, av_errors *e, parse_state *ps) {
    static const char *const keys[] = {"length_m", "width_m", "sides", "layers", NULL};
    const cJSON *o = section(e, root, "", "snowpack", keys);
    if (!o) return;
    int before = e->count;
    static const av_jv_range size = {0, AV_MAX_SIZE_M, AV_JV_REQUIRED | AV_JV_MIN_EXCL, 0, 0};
    av_jv_number(e, o, "/snowpack", "length_m", &size, &s->length_m);
    av_jv_number(e, o, "/snowpack", "width_m", &size, &s->width_m);
    int sides = 0;
    if (av_jv_enum(e, o, "/snowpack", "sides", av_sides_names, 0, &sides))
        s->sides = (av_sides)sides;
    const cJSON *layers = cJSON_GetObjectItemCaseSensitive(o, "layers");
    int n = cJSON_GetArraySize(layers);
    if (!cJSON_IsArray(layers) || n < 1 || n > AV_MAX_LAYERS) {
        av_errors_add(e, "/snowpack/layers", "must be an array of 1 to %d layers (ground first)",
                      AV_MAX_LAYERS);
        return;
    }
    s->layers = calloc((size_t)n, sizeof *s->layers);
    ps->rve_m = calloc((size_t)n, sizeof *ps->rve_m);
    if (!s->layers || !ps->rve_m) {
        add_path_error_nomem(e, ps);
        return;
    }
    s->n_layers = n;
    for (int i = 0; i < n; i++) {
        char p[AV_PATH_MAX];
        av_path_index(p, "/snowpack/layers", i);
        if (av_layer_from_json(cJSON_GetArrayItem(layers, i), p, &s->layers[i], e))
            ps->rve_m[i] = av_rve_radius_m(&s->layers[i]);
    }
    ps->snowpack_ok = e->count == before;
}

static void parse_wire(const cJSON *net, const char *key, av_wire_prop *w, av_errors *e) {
    static const char *const keys[] = {"young_pa", "area_m2", "breaking_load_n", NULL};
    char p[AV_PATH_MAX];
    av_path_key(p, "/structure/net", key);
    const cJSON *o = section(e, net, "/structure/net", key, keys);
    if (!o) return;
    static const av_jv_range young = {0, 1e13, AV_JV_REQUIRED | AV_JV_MIN_EXCL, 0, 0};
    static const av_jv_range area = {0, 1.0, AV_JV_REQUIRED | AV_JV_MIN_EXCL, 0, 0};
    /* absent or null: no breaking load given, so no utilisation */
    static const av_jv_range brk = {0, 1e10, AV_JV_MIN_EXCL | AV_JV_NULLABLE, 0, 0};
    av_jv_number(e, o, p, "young_pa", &young, &w->young_pa);
    av_jv_number(e, o, p, "area_m2", &area, &w->area_m2);
    av_jv_number(e, o, p, "breaking_load_n", &brk, &w->breaking_load_n);
}

/* Read one vertex [x2, x3] at path; returns 1 when it is a pair of numbers. */
static int parse_vertex(const cJSON *v, const char *path, double out[2], av_errors *e) {
    if (!cJSON_IsArray(v) || cJSON_GetArraySize(v) != 2 ||
        !cJSON_IsNumber(cJSON_GetArrayItem(v, 0)) || !cJSON_IsNumber(cJSON_GetArrayItem(v, 1))) {
        av_errors_add(e, path, "must be a pair of numbers [x2_m, x3_m]");
        return 0;
    }
    for (int k = 0; k < 2; k++) {
        out[k] = cJSON_GetArrayItem(v, k)->valuedouble;
        if (!isfinite(out[k])) {
            char p[AV_PATH_MAX];
            av_path_index(p, path, k);
            av_errors_add(e, p, "must be a finite number");
            return 0;
        }
    }
    return 1;
}

static void parse_panels(const cJSON *list, av_scene *s, av_errors *e, parse_state *ps) {
    static const char *const keys[] = {"vertices", NULL};
    int n = cJSON_GetArraySize(list);
    if (!cJSON_IsArray(list) || n < 1 || n > AV_MAX_PANELS) {
        av_errors_add(e, "/structure/net/panels", "must be an array of 1 to %d panels",
                      AV_MAX_PANELS);
        return;
    }
    s->net.panels = calloc((size_t)n, sizeof *s->net.panels);
    if (!s->net.panels) {
        add_path_error_nomem(e, ps);
        return;
    }
    s->net.n_panels = n;
    for (int i = 0; i < n; i++) {
        char p[AV_PATH_MAX], pv[AV_PATH_MAX];
        av_path_index(p, "/structure/net/panels", i);
        const cJSON *panel = cJSON_GetArrayItem(list, i);
        if (!av_jv_object(e, panel, p, keys)) continue;
        av_path_key(pv, p, "vertices");
        const cJSON *verts = cJSON_GetObjectItemCaseSensitive(panel, "vertices");
        if (!cJSON_IsArray(verts) || cJSON_GetArraySize(verts) != 3) {
            av_errors_add(e, pv, "must be an array of three vertices [x2_m, x3_m]");
            continue;
        }
        for (int k = 0; k < 3; k++) {
            char pk[AV_PATH_MAX];
            av_path_index(pk, pv, k);
            parse_vertex(cJSON_GetArrayItem(verts, k), pk, s->net.panels[i].v[k], e);
        }
    }
}

static void parse_net(const cJSON *st, av_scene *s, av_errors *e, parse_state *ps) {
    static const char *const keys[] = {"layout",         "panels", "mesh_m",    "sag_m",
                                       "contact_size_m", "wire",   "perimeter", NULL};
    static const char *const layouts[] = {"row", NULL};
    const cJSON *o = cJSON_GetObjectItemCaseSensitive(st, "net");
    if (!o || cJSON_IsNull(o)) return;
    int before = e->count;
    if (!av_jv_object(e, o, "/structure/net", keys)) return;
    s->net.present = 1;
    int has_layout = av_jv_has(o, "layout"), has_panels = av_jv_has(o, "panels");
    if (has_layout && has_panels) {
        av_errors_add(e, "/structure/net/panels", "give either \"layout\" or \"panels\", not both");
    } else if (!has_layout && !has_panels) {
        av_errors_add(e, "/structure/net",
                      "needs \"layout\": \"row\" or a list of \"panels\" (triangles)");
    } else if (has_layout) {
        int k = 0;
        if (av_jv_enum(e, o, "/structure/net", "layout", layouts, -1, &k)) s->net.layout_row = 1;
    } else {
        parse_panels(cJSON_GetObjectItemCaseSensitive(o, "panels"), s, e, ps);
    }
    static const av_jv_range mesh = {0, 100, AV_JV_REQUIRED | AV_JV_MIN_EXCL, 0, 0};
    static const av_jv_range sag = {0, 100, AV_JV_REQUIRED, 0, 0};
    static const av_jv_range contact = {0, 100, AV_JV_REQUIRED | AV_JV_MIN_EXCL, 0, 0};
    av_jv_number(e, o, "/structure/net", "mesh_m", &mesh, &s->net.mesh_m);
    av_jv_number(e, o, "/structure/net", "sag_m", &sag, &s->net.sag_m);
    av_jv_number(e, o, "/structure/net", "contact_size_m", &contact, &s->net.contact_size_m);
    parse_wire(o, "wire", &s->net.wire, e);
    parse_wire(o, "perimeter", &s->net.perimeter, e);
    ps->net_ok = e->count == before;
}

static int cmp_pole(const void *a, const void *b) {
    const av_pole *pa = a, *pb = b;
    return (pa->x2_m > pb->x2_m) - (pa->x2_m < pb->x2_m);
}

static void parse_poles(const cJSON *st, av_scene *s, av_errors *e, parse_state *ps) {
    static const char *const keys[] = {"x2_m", "width_m", "height_m", NULL};
    const cJSON *list = cJSON_GetObjectItemCaseSensitive(st, "poles");
    if (!list || cJSON_IsNull(list)) {
        ps->poles_ok = 1;
        return;
    }
    int n = cJSON_GetArraySize(list);
    if (!cJSON_IsArray(list) || n > AV_MAX_POLES) {
        av_errors_add(e, "/structure/poles", "must be an array of at most %d poles", AV_MAX_POLES);
        return;
    }
    if (n == 0) {
        ps->poles_ok = 1;
        return;
    }
    int before = e->count;
    s->poles = calloc((size_t)n, sizeof *s->poles);
    ps->pole_index = calloc((size_t)n, sizeof *ps->pole_index);
    if (!s->poles || !ps->pole_index) {
        add_path_error_nomem(e, ps);
        return;
    }
    s->n_poles = n;
    static const av_jv_range x2 = {-AV_MAX_SIZE_M, AV_MAX_SIZE_M, AV_JV_REQUIRED, 0, 0};
    static const av_jv_range width = {0, 100, AV_JV_REQUIRED | AV_JV_MIN_EXCL, 0, 0};
    static const av_jv_range height = {0, 100, AV_JV_REQUIRED | AV_JV_MIN_EXCL, 0, 0};
    for (int i = 0; i < n; i++) {
        char p[AV_PATH_MAX];
        av_path_index(p, "/structure/poles", i);
        const cJSON *pole = cJSON_GetArrayItem(list, i);
        if (!av_jv_object(e, pole, p, keys)) continue;
        av_jv_number(e, pole, p, "x2_m", &x2, &s->poles[i].x2_m);
        av_jv_number(e, pole, p, "width_m", &width, &s->poles[i].width_m);
        av_jv_number(e, pole, p, "height_m", &height, &s->poles[i].height_m);
    }
    ps->poles_ok = e->count == before;
    if (!ps->poles_ok) return;
    /* Sort by x2 and remember where each came from: messages name the given index. The
     * insertion keeps equal positions in their given order. */
    for (int i = 0; i < n; i++)
        ps->pole_index[i] = i;
    for (int i = 1; i < n; i++) {
        av_pole p = s->poles[i];
        int idx = ps->pole_index[i], j = i - 1;
        while (j >= 0 && cmp_pole(&s->poles[j], &p) > 0) {
            s->poles[j + 1] = s->poles[j];
            ps->pole_index[j + 1] = ps->pole_index[j];
            j--;
        }
        s->poles[j + 1] = p;
        ps->pole_index[j + 1] = idx;
    }
}

static void parse_structure(const cJSON *root, av_scene *s, av_errors *e, parse_state *ps) {
    static const char *const keys[] = {"poles", "net", NULL};
    const cJSON *o = cJSON_GetObjectItemCaseSensitive(root, "structure");
    ps->poles_ok = ps->net_ok = 1;
    if (!o || cJSON_IsNull(o)) return;
    ps->poles_ok = ps->net_ok = 0;
    if (!av_jv_object(e, o, "/structure", keys)) return;
    ps->net_ok = 1;
    parse_poles(o, s, e, ps);
    parse_net(o, s, e, ps);
}

static void parse_quadrature(const cJSON *sim, av_scene *s, av_errors *e, int *given) {
    const cJSON *q = cJSON_GetObjectItemCaseSensitive(sim, "quadrature");
    *given = 0;
    if (!q || cJSON_IsNull(q)) return;
    if (!cJSON_IsArray(q) || cJSON_GetArraySize(q) != 2) {
        av_errors_add(e, "/simulation/quadrature",
                      "must be null or [n_theta, n_mu], two whole numbers from 2 to %d",
                      AV_MAX_QUADRATURE);
        return;
    }
    int v[2], ok = 1;
    for (int k = 0; k < 2; k++) {
        const cJSON *x = cJSON_GetArrayItem(q, k);
        char p[AV_PATH_MAX];
        av_path_index(p, "/simulation/quadrature", k);
        if (!cJSON_IsNumber(x) || !(x->valuedouble >= 2) ||
            !(x->valuedouble <= AV_MAX_QUADRATURE) || x->valuedouble != floor(x->valuedouble)) {
            av_errors_add(e, p, "must be a whole number from 2 to %d", AV_MAX_QUADRATURE);
            ok = 0;
            continue;
        }
        v[k] = (int)x->valuedouble;
    }
    if (!ok) return;
    s->n_theta = v[0];
    s->n_mu = v[1];
    *given = 1;
}

static void parse_simulation(const cJSON *root, av_scene *s, av_errors *e, parse_state *ps) {
    static const char *const keys[] = {"duration_s",   "accuracy",       "integrator",
                                       "stencil",      "cell_m",         "time_step_s",
                                       "quadrature",   "tolerance",      "output_every_s",
                                       "mass_scaling", "error_estimate", NULL};
    const cJSON *o = section(e, root, "", "simulation", keys);
    if (!o) return;
    int before = e->count, k = 0;
    static const av_jv_range duration = {0, AV_MAX_DURATION_S, AV_JV_REQUIRED | AV_JV_MIN_EXCL, 0,
                                         0};
    av_jv_number(e, o, "/simulation", "duration_s", &duration, &s->duration_s);
    s->accuracy = AV_ACCURACY_STANDARD;
    if (av_jv_enum(e, o, "/simulation", "accuracy", av_accuracy_names, 1, &k))
        s->accuracy = (av_accuracy)k;
    k = 0;
    if (av_jv_enum(e, o, "/simulation", "integrator", av_integrator_names, 0, &k))
        s->integrator = (av_integrator)k;
    k = 0;
    if (av_jv_enum(e, o, "/simulation", "stencil", av_stencil_names, 0, &k))
        s->stencil = (av_stencil)k;
    /* NAN marks "from the preset" */
    static const av_jv_range cell = {0, 10, AV_JV_MIN_EXCL | AV_JV_NULLABLE, NAN, NAN};
    static const av_jv_range step = {0, AV_MAX_DURATION_S, AV_JV_MIN_EXCL | AV_JV_NULLABLE, NAN,
                                     NAN};
    /* Below 1e-12 a relative residual is under the round-off of the forces it is made of
     * (about 1e-16 times the number of terms summed): the iteration cannot reach it and
     * runs to its cap (1e-300 ran 8 to 60 times longer and failed). */
    static const av_jv_range tol = {AV_MIN_TOLERANCE, 0.1, AV_JV_NULLABLE, NAN, NAN};
    static const av_jv_range every = {0, AV_MAX_DURATION_S, AV_JV_MIN_EXCL | AV_JV_NULLABLE, NAN,
                                      NAN};
    static const av_jv_range scaling = {1, 1e8, AV_JV_NULLABLE, 1, 1};
    double cell_m = NAN, dt = NAN, tolerance = NAN, every_s = NAN;
    int quad_given = 0;
    av_jv_number(e, o, "/simulation", "cell_m", &cell, &cell_m);
    av_jv_number(e, o, "/simulation", "time_step_s", &step, &dt);
    parse_quadrature(o, s, e, &quad_given);
    av_jv_number(e, o, "/simulation", "tolerance", &tol, &tolerance);
    av_jv_number(e, o, "/simulation", "output_every_s", &every, &every_s);
    s->mass_scaling = 1.0;
    if (av_jv_number(e, o, "/simulation", "mass_scaling", &scaling, &s->mass_scaling) &&
        av_jv_has(o, "mass_scaling") && !av_jv_is_null(o, "mass_scaling") &&
        s->integrator != AV_INTEGRATOR_DYNAMIC)
        av_errors_add(e, "/simulation/mass_scaling",
                      "applies to the \"dynamic\" integrator only (integrator is \"%s\")",
                      av_integrator_names[s->integrator]);
    /* a companion solve costs about an eighth of the run: on by default where the run is
     * worth its error bar (standard, fine), off at draft */
    s->error_estimate = s->accuracy != AV_ACCURACY_DRAFT;
    const cJSON *est = cJSON_GetObjectItemCaseSensitive(o, "error_estimate");
    if (cJSON_IsBool(est))
        s->error_estimate = cJSON_IsTrue(est);
    else if (est && !cJSON_IsNull(est))
        av_errors_add(e, "/simulation/error_estimate",
                      "must be true or false (null: the preset's default, true except at "
                      "draft)");
    if (e->count != before) return;

    const av_preset *pre = av_accuracy_preset(s->accuracy);
    ps->cell_given = !isnan(cell_m);
    ps->step_given = !isnan(dt);
    s->cell_m = ps->cell_given ? cell_m : pre->cell_m;
    s->time_step_s = ps->step_given ? dt : fmin(pre->time_step_s, s->duration_s);
    if (!quad_given) {
        int q[2];
        av_preset_quadrature(pre, s, q);
        s->n_theta = q[0];
        s->n_mu = q[1];
    }
    s->tolerance = isnan(tolerance) ? pre->tolerance : tolerance;
    s->output_every_s = isnan(every_s) ? s->time_step_s : every_s;
    if (s->time_step_s > s->duration_s) {
        av_errors_add(e, "/simulation/time_step_s",
                      "is %g s, longer than duration_s (%g s); it must be <= duration_s",
                      s->time_step_s, s->duration_s);
        return;
    }
    double steps = ceil(s->duration_s / s->time_step_s * (1 - 1e-12));
    if (steps > AV_MAX_STEPS) {
        av_errors_add(e, ps->step_given ? "/simulation/time_step_s" : "/simulation/duration_s",
                      "duration_s / time_step_s gives %.0f time steps; the limit is %d", steps,
                      AV_MAX_STEPS);
        return;
    }
    double outputs = s->duration_s / s->output_every_s;
    if (outputs > AV_MAX_OUTPUTS) {
        av_errors_add(e, "/simulation/output_every_s",
                      "gives %.0f history samples over duration_s; the limit is %d (use >= %g s)",
                      outputs, AV_MAX_OUTPUTS, s->duration_s / AV_MAX_OUTPUTS);
        return;
    }
    ps->sim_ok = 1;
}

/* The panels of the row layout (av_net_row_panels(), periodic when the sides are): a new
 * array, its count in *n; NULL when there are too few poles (2, or 1 on periodic sides) or
 * memory ran out. */
av_panel *av_design_row_panels(const av_scene *s, int *n) {
    *n = 0;
    if (s->n_poles < (s->sides == AV_SIDES_PERIODIC ? 1 : 2)) return NULL;
    av_panel *p = calloc((size_t)(2 * s->n_poles), sizeof *p);
    if (!p) return NULL;
    *n = av_net_row_panels(s->poles, s->n_poles, s->sides == AV_SIDES_PERIODIC ? s->width_m : 0.0,
                           p);
    return p;
}

static double edge_len(const av_panel *p, int a, int b) {
    return hypot(p->v[a][0] - p->v[b][0], p->v[a][1] - p->v[b][1]);
}

/* Nodes of the regular subdivision of a panel into m parts per edge, m from the longest
 * edge and the mesh opening: (m + 1)(m + 2) / 2 (shared edges counted twice, so this
 * bounds the net from above). */
static double panel_nodes(const av_panel *p, double mesh_m) {
    double longest = fmax(edge_len(p, 0, 1), fmax(edge_len(p, 1, 2), edge_len(p, 2, 0)));
    double m = ceil(longest / mesh_m * (1 - 1e-12));
    if (m < 1) m = 1;
    return (m + 1) * (m + 2) / 2;
}

double av_design_net_nodes(const av_scene *s) {
    if (!s->net.present || !(s->net.mesh_m > 0)) return 0;
    int n = s->net.n_panels;
    const av_panel *panels = s->net.panels;
    av_panel *row = NULL;
    if (s->net.layout_row) {
        row = av_design_row_panels(s, &n);
        panels = row;
    }
    double nodes = 0;
    for (int i = 0; i < n && panels; i++)
        nodes += panel_nodes(&panels[i], s->net.mesh_m);
    free(row);
    return nodes;
}

static double panel_area(const av_panel *p) {
    return 0.5 * fabs((p->v[1][0] - p->v[0][0]) * (p->v[2][1] - p->v[0][1]) -
                      (p->v[2][0] - p->v[0][0]) * (p->v[1][1] - p->v[0][1]));
}

static void check_poles(const av_scene *s, av_errors *e, const parse_state *ps) {
    for (int i = 0; i < s->n_poles; i++) {
        const av_pole *p = &s->poles[i];
        char path[AV_PATH_MAX];
        av_path_index(path, "/structure/poles", ps->pole_index[i]);
        double lo = p->x2_m - p->width_m / 2, hi = p->x2_m + p->width_m / 2;
        if (lo < 0 || hi > s->width_m)
            av_errors_add(e, path, "pole spans x2 = %g..%g m, outside the snowpack's width 0..%g m",
                          lo, hi, s->width_m);
        if (i > 0) {
            const av_pole *q = &s->poles[i - 1];
            if (lo <= q->x2_m + q->width_m / 2)
                av_errors_add(e, path, "pole spans x2 = %g..%g m and overlaps pole %d (%g..%g m)",
                              lo, hi, ps->pole_index[i - 1], q->x2_m - q->width_m / 2,
                              q->x2_m + q->width_m / 2);
        }
    }
}

static void check_net(const av_scene *s, av_errors *e, const parse_state *ps) {
    int before = e->count;
    const double slack = 1e-9 * fmax(1.0, s->width_m);
    if (s->net.layout_row) {
        int least = s->sides == AV_SIDES_PERIODIC ? 1 : 2;
        if (s->n_poles < least) {
            av_errors_add(e, "/structure/net/layout",
                          "\"row\" needs at least %d pole%s in /structure/poles (there are "
                          "%d)%s",
                          least, least > 1 ? "s" : "", s->n_poles,
                          least > 1 ? "; periodic sides accept one" : "");
            return;
        }
        int n = 0;
        av_panel *row = av_design_row_panels(s, &n);
        if (!row) {
            av_errors_add(e, "", "out of memory while checking the net");
            return;
        }
        /* vertices: head, then the base's ends; on periodic sides the row wraps instead */
        double left = row[0].v[1][0], right = row[n - 1].v[2][0];
        free(row);
        if (s->sides == AV_SIDES_PERIODIC) left = 0.0, right = s->width_m;
        if (left < -slack) {
            char path[AV_PATH_MAX];
            av_path_index(path, "/structure/poles", ps->pole_index[0]);
            av_errors_add(e, path,
                          "the row net around this first pole reaches x2 = %g m, outside the "
                          "snowpack's width 0..%g m (half a spacing before it)",
                          left, s->width_m);
        }
        if (right > s->width_m + slack) {
            char path[AV_PATH_MAX];
            av_path_index(path, "/structure/poles", ps->pole_index[s->n_poles - 1]);
            av_errors_add(e, path,
                          "the row net around this last pole reaches x2 = %g m, outside the "
                          "snowpack's width 0..%g m (half a spacing after it)",
                          right, s->width_m);
        }
    }
    for (int i = 0; i < s->net.n_panels; i++) {
        const av_panel *p = &s->net.panels[i];
        char path[AV_PATH_MAX], pv[AV_PATH_MAX];
        av_path_index(path, "/structure/net/panels", i);
        av_path_key(pv, path, "vertices");
        for (int k = 0; k < 3; k++) {
            char pk[AV_PATH_MAX];
            av_path_index(pk, pv, k);
            if (p->v[k][0] < 0 || p->v[k][0] > s->width_m)
                av_errors_add(e, pk, "x2 = %g m is outside the snowpack's width 0..%g m",
                              p->v[k][0], s->width_m);
            if (p->v[k][1] < 0 || p->v[k][1] > AV_MAX_SIZE_M)
                av_errors_add(e, pk, "x3 = %g m must be >= 0 and <= %g m", p->v[k][1],
                              AV_MAX_SIZE_M);
        }
        double longest = fmax(edge_len(p, 0, 1), fmax(edge_len(p, 1, 2), edge_len(p, 2, 0)));
        if (!(panel_area(p) > 1e-9 * longest * longest) || !(longest > 0))
            av_errors_add(e, pv, "the three vertices are on one line: the panel has no area");
    }
    if (e->count != before) return;
    double nodes = av_design_net_nodes(s);
    if (nodes > AV_MAX_NET_NODES)
        av_errors_add(e, "/structure/net/mesh_m",
                      "mesh_m %g m gives about %.0f net nodes; the limit is %d", s->net.mesh_m,
                      nodes, AV_MAX_NET_NODES);
}

/* Condition (47) per layer and the cell count (DESIGN.md section 3, avanet/cells.h): the
 * number of violations, each also added to e unless e is NULL. */
static int check_cells(const av_scene *s, av_errors *e, const parse_state *ps) {
    const char *cell_path = ps->cell_given ? "/simulation/cell_m" : "/simulation/accuracy";
    int n2 = av_scene_columns(s); /* the grid's own rule: one column when nothing varies */
    double w_e = s->width_m / n2;
    double rows = 0;
    int bad = 0;
    for (int i = 0; i < s->n_layers; i++) {
        const av_layer *l = &s->layers[i];
        int n = av_layer_rows(l->thickness_m, s->cell_m, ps->rve_m[i]);
        double h_e = l->thickness_m / n;
        rows += n;
        if (fmin(h_e, w_e) > ps->rve_m[i]) continue;
        bad++;
        if (!e) continue;
        char path[AV_PATH_MAX];
        av_path_index(path, "/snowpack/layers", i);
        av_errors_add(e, path,
                      "condition (47): cells of this layer are %g m high (%d rows) and %g m "
                      "wide; min(h_e, w_e) must exceed the RVE radius r_e = %g m (cell_m "
                      "%g m; make cells or the layer larger)",
                      h_e, n, w_e, ps->rve_m[i], s->cell_m);
    }
    double cells = rows * n2;
    if (cells > AV_MAX_CELLS) {
        bad++;
        if (e)
            av_errors_add(e, cell_path,
                          "cell_m %g m gives %d x %.0f = %.0f snow cells; the limit is %d",
                          s->cell_m, n2, rows, cells, AV_MAX_CELLS);
    }
    return bad;
}

/* A preset's cells are a target, not a demand: where they are smaller than a layer's RVE
 * (condition 47) or too many for the cell limit, they are doubled until the grid is valid
 * (at most AV_PRESET_COARSEN times). The result then reports the cells it used and no
 * expected error, since the preset's was measured with its own cells. */
#define AV_PRESET_COARSEN 6
static void coarsen_preset_cells(av_scene *s, const parse_state *ps) {
    if (ps->cell_given) return;
    for (int k = 0; k < AV_PRESET_COARSEN && check_cells(s, NULL, ps) > 0; k++)
        s->cell_m *= 2.0;
}

int av_design_from_json(const cJSON *root, av_scene *s, av_errors *e) {
    static const char *const keys[] = {"name",      "slope",      "snowpack",
                                       "structure", "simulation", NULL};
    int before = e->count;
    parse_state ps = {0};
    memset(s, 0, sizeof *s);
    s->ground_class = 3;
    if (!av_jv_object(e, root, "", keys)) goto cleanup;
    const cJSON *name = cJSON_GetObjectItemCaseSensitive(root, "name");
    if (name && (!cJSON_IsString(name) || strlen(name->valuestring) > AV_MAX_NAME_LEN))
        av_errors_add(e, "/name", "must be a string of at most %d bytes", AV_MAX_NAME_LEN);
    parse_slope(root, s, e);
    parse_snowpack(root, s, e, &ps);
    parse_structure(root, s, e, &ps);
    parse_simulation(root, s, e, &ps);
    if (ps.nomem) goto cleanup;
    if (ps.snowpack_ok && ps.poles_ok) check_poles(s, e, &ps);
    if (ps.snowpack_ok && ps.poles_ok && ps.net_ok && s->net.present) check_net(s, e, &ps);
    if (ps.snowpack_ok && ps.sim_ok) {
        coarsen_preset_cells(s, &ps);
        check_cells(s, e, &ps);
    }
cleanup:
    free(ps.pole_index);
    free(ps.rve_m);
    if (e->count != before) {
        av_scene_release(s);
        return ps.nomem ? AV_ENOMEM : AV_EINPUT;
    }
    return AV_OK;
}

/* Bonds that keep a state per direction: non-linear ones (a stress each, its flow rule
 * solved per direction) and any that can fail (checked one by one against sigma_f once
 * near it; whether they get there is not known before solving, so any finite failure
 * stress counts). Elastic bonds (no viscosity) of any exponent never flow: their
 * directions are summed without a solve, as failing ones are. 0: linear, never failing. */
enum { BONDS_PLAIN = 0, BONDS_FAILING, BONDS_NONLINEAR };
static int bond_kind(const av_layer *l) {
    if (l->ice.exponent != 1.0)
        return isinf(l->ice.viscosity_pa_s) ? BONDS_FAILING : BONDS_NONLINEAR;
    return isinf(l->ice.failure_stress_pa) ? BONDS_PLAIN : BONDS_FAILING;
}

/* Seconds per unit of each term (include/avanet/design.h), fitted by bench/cost.py. */
const double av_cost_coef_s[AV_COST_TERMS] = {
    [AV_COST_T_FLOOR] = AV_COST_FLOOR_S,
    [AV_COST_T_SETUP] = AV_COST_SETUP_S,
    [AV_COST_T_STEP] = AV_COST_STEP_S,
    [AV_COST_T_STEP_NET] = AV_COST_STEP_NET_S,
    [AV_COST_T_STEP_FAIL] = AV_COST_STEP_FAIL_S,
    [AV_COST_T_NODE] = AV_COST_NODE_S,
    [AV_COST_T_DIR_FAIL] = AV_COST_DIR_FAIL_S,
    [AV_COST_T_DIR_NL] = AV_COST_DIR_NL_S,
    [AV_COST_T_DIR_NL_NET] = AV_COST_DIR_NL_NET_S,
    [AV_COST_T_NET_SETTLE] = AV_COST_NET_SETTLE_S,
    [AV_COST_T_DIR_NL_STIFF] = AV_COST_DIR_NL_STIFF_S,
    [AV_COST_T_STEP_PAPER] = AV_COST_STEP_PAPER_S,
    [AV_COST_T_NET_SAG] = AV_COST_NET_SAG_S,
    [AV_COST_T_NET_CREEP] = AV_COST_NET_CREEP_S,
    [AV_COST_T_EXPLICIT] = AV_COST_EXPLICIT_S,
    [AV_COST_T_EXPLICIT_DIR_FAIL] = AV_COST_EXPLICIT_DIR_FAIL_S,
    [AV_COST_T_EXPLICIT_DIR_NL] = AV_COST_EXPLICIT_DIR_NL_S,
};

void av_design_cost_terms(const av_scene *s, double t[AV_COST_TERMS]) {
    memset(t, 0, sizeof(double) * AV_COST_TERMS);
    int n2 = av_scene_columns(s), periodic = s->sides == AV_SIDES_PERIODIC && n2 > 1;
    int blocked = s->sides == AV_SIDES_BLOCKED, failing = 0;
    /* faces of a row as grid.c lays them out: below each cell (ground or up), between
     * neighbouring columns (and across periodic sides), to blocked walls */
    double row_faces = n2 + (n2 - 1) + periodic + 2 * blocked;
    double rows = 0, dir_faces[3] = {0, 0, 0}, stiff_faces = 0, basal = 0, eta_min = INFINITY;
    for (int i = 0; i < s->n_layers; i++) {
        const av_layer *l = &s->layers[i];
        int n = av_layer_rows(l->thickness_m, s->cell_m, av_rve_radius_m(l));
        rows += n;
        dir_faces[bond_kind(l)] += n * row_faces;
        if (bond_kind(l) == BONDS_NONLINEAR) {
            /* decades of the Maxwell time a step spans (none for elastic bonds) */
            double decades = log10(1.0 + s->time_step_s * l->ice.young_pa / l->ice.viscosity_pa_s);
            stiff_faces += n * row_faces * fabs(l->ice.exponent - 1.0) * decades;
        }
        failing |= !isinf(l->ice.failure_stress_pa);
        basal += l->density_kg_m3 * l->thickness_m;
        eta_min = fmin(eta_min, l->ice.viscosity_pa_s);
    }
    /* the creep strain a step takes, in units of the ice's: the basal shear stress of the
     * pack over the softest layer's ice viscosity, times the step (0 for elastic bonds) */
    double creep =
        basal * AV_G_M_S2 * sin(s->slope_deg * (3.14159265358979323846 / 180.0)) / eta_min;
    double nodes = av_design_net_nodes(s), size = rows * n2 + nodes;
    double dir_work = dir_faces[BONDS_FAILING] * s->n_theta * s->n_mu;
    double nl_work = dir_faces[BONDS_NONLINEAR] * s->n_theta * s->n_mu;
    t[AV_COST_T_FLOOR] = 1.0;
    t[AV_COST_T_SETUP] = size;
    if (s->integrator == AV_INTEGRATOR_DYNAMIC) {
        double step_s, explicit_steps;
        /* a scene that cannot be built stops there: set-up only */
        if (av_dynamic_plan(s, &step_s, &explicit_steps) != AV_OK) return;
        t[AV_COST_T_EXPLICIT] = explicit_steps * size;
        t[AV_COST_T_EXPLICIT_DIR_FAIL] = explicit_steps * dir_work;
        t[AV_COST_T_EXPLICIT_DIR_NL] = explicit_steps * nl_work;
        return;
    }
    double steps = fmax(ceil(s->duration_s / s->time_step_s * (1 - 1e-12)), 1.0);
    double net = s->net.present ? 1.0 : 0.0;
    t[AV_COST_T_STEP] = steps * size;
    t[AV_COST_T_STEP_NET] = steps * size * net;
    t[AV_COST_T_STEP_FAIL] = steps * size * failing;
    t[AV_COST_T_NODE] = steps * nodes;
    t[AV_COST_T_DIR_FAIL] = steps * dir_work;
    t[AV_COST_T_DIR_NL] = steps * nl_work;
    t[AV_COST_T_DIR_NL_NET] = steps * nl_work * net;
    t[AV_COST_T_NET_SETTLE] = net * size * nodes / s->width_m;
    t[AV_COST_T_DIR_NL_STIFF] = steps * stiff_faces * s->n_theta * s->n_mu;
    t[AV_COST_T_STEP_PAPER] = steps * size * (s->stencil == AV_STENCIL_PAPER);
    t[AV_COST_T_NET_SAG] =
        t[AV_COST_T_NET_SETTLE] * (net > 0.0 ? s->net.sag_m / s->net.mesh_m : 0.0);
    /* the net's first two steps settle it onto the pack (NET_SETTLE): a run of one or two
     * steps of fast creep (stiff_net_5cm_mesh, net_folds_onto_itself) costs no more */
    t[AV_COST_T_NET_CREEP] = fmax(steps - 2.0, 0.0) * size * net * creep * s->time_step_s;
}

double av_design_cost_s(const av_scene *s) {
    double t[AV_COST_TERMS], cost = 0.0;
    av_design_cost_terms(s, t);
    for (int i = 0; i < AV_COST_TERMS; i++)
        cost += av_cost_coef_s[i] * t[i];
    if (s->error_estimate && av_estimate_ratio(s) >= AV_ESTIMATE_MIN_RATIO) {
        av_scene companion = av_estimate_companion(s); /* has no estimate of its own */
        cost += av_design_cost_s(&companion);
    }
    return cost;
}
