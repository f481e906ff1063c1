/*
 * material.c — the constitutive driver of API.md "Material point": one snow material
 * point (DESIGN.md section 2) driven along a prescribed shear-strain path.
 *
 * Request: {"layer": {...}, "quadrature": [n_theta, n_mu], "path": {"points":
 * [[t_s, eps12, eps13], ...], "steps": N}}.
 *   quadrature  optional, default [16, 12]; each entry a whole number 1..128.
 *   points      2..10000 points; times finite, >= 0 and strictly increasing; strains
 *               (tensor components) finite with |eps| <= 1; the first point must have
 *               zero strain: the point starts unstressed and intact at it.
 *   steps       a whole number 1..1e6; the path from the first to the last time is cut
 *               into steps equal time steps; the macro strain is linear between points
 *               and each step's increment is spread evenly over it.
 *   work        steps * n_theta * n_mu <= 2e8 (a bound on the cost of one request).
 *   A caller may bound steps and the work tighter (av_material_run_within): the HTTP
 *   service does, since it answers inside its own threads.
 * Each step breaks the bonds that fail in it (av_point_break) and is then accepted.
 * Output: rve {volume_m3, radius_m, beta0, c_h} of the initial fabric, matrix_m (27) of
 * the initial fabric, and time_s, sigma12_pa, sigma13_pa, bond_fraction (steps + 1 each).
 */
#include <math.h>
#include <stdlib.h>

#include "avanet/design.h"
#include "avanet/law.h"
#include "avanet/material_io.h"

#define QUAD_MAX 128
#define POINTS_MAX 10000
#define STEPS_MAX 1000000
#define WORK_MAX 2e8

typedef struct path {
    int n;
    double (*pt)[3]; /* t_s, eps12, eps13 */
    int steps;
} path;

static void read_quadrature(const cJSON *root, int quad[2], av_errors *e) {
    static const char *const names[2] = {"n_theta", "n_mu"};
    const cJSON *q = cJSON_GetObjectItemCaseSensitive(root, "quadrature");
    quad[0] = 16;
    quad[1] = 12;
    if (!q || cJSON_IsNull(q)) return;
    if (!cJSON_IsArray(q) || cJSON_GetArraySize(q) != 2) {
        av_errors_add(e, "/quadrature",
                      "must be an array [n_theta, n_mu] of two whole numbers "
                      ">= 1 and <= %d",
                      QUAD_MAX);
        return;
    }
    for (int i = 0; i < 2; i++) {
        const cJSON *v = cJSON_GetArrayItem(q, i);
        char p[AV_PATH_MAX];
        av_path_index(p, "/quadrature", i);
        double x = cJSON_IsNumber(v) ? v->valuedouble : NAN;
        if (!(x >= 1 && x <= QUAD_MAX) || x != floor(x))
            av_errors_add(e, p, "%s must be a whole number >= 1 and <= %d", names[i], QUAD_MAX);
        else
            quad[i] = (int)x;
    }
}

static void read_points(const cJSON *pts, path *pa, av_errors *e) {
    static const char *const what[3] = {"t_s", "eps12", "eps13"};
    const char *base = "/path/points";
    if (!cJSON_IsArray(pts)) {
        av_errors_add(e, base, "%s (an array of [t_s, eps12, eps13], 2 to %d of them)",
                      pts ? "must be an array" : "is required", POINTS_MAX);
        return;
    }
    int n = cJSON_GetArraySize(pts);
    if (n < 2 || n > POINTS_MAX) {
        av_errors_add(e, base, "has %d points; it must have >= 2 and <= %d", n, POINTS_MAX);
        return;
    }
    pa->pt = malloc((size_t)n * sizeof *pa->pt);
    if (!pa->pt) {
        av_errors_add(e, "", "out of memory reading %d points", n);
        return;
    }
    pa->n = n;
    int i = 0;
    const cJSON *row;
    cJSON_ArrayForEach(row, pts) {
        char p[AV_PATH_MAX];
        av_path_index(p, base, i);
        if (!cJSON_IsArray(row) || cJSON_GetArraySize(row) != 3) {
            av_errors_add(e, p, "must be an array [t_s, eps12, eps13] of three numbers");
            pa->pt[i][0] = pa->pt[i][1] = pa->pt[i][2] = NAN;
            i++;
            continue;
        }
        for (int j = 0; j < 3; j++) {
            const cJSON *v = cJSON_GetArrayItem(row, j);
            char pj[AV_PATH_MAX];
            av_path_index(pj, p, j);
            double x = cJSON_IsNumber(v) ? v->valuedouble : NAN;
            pa->pt[i][j] = x;
            if (!isfinite(x))
                av_errors_add(e, pj, "%s must be a finite number", what[j]);
            else if (j == 0 && x < 0)
                av_errors_add(e, pj, "t_s is %g; it must be >= 0", x);
            else if (j == 0 && i > 0 && isfinite(pa->pt[i - 1][0]) && !(x > pa->pt[i - 1][0]))
                av_errors_add(e, pj, "t_s is %g; times must increase strictly (previous %g)", x,
                              pa->pt[i - 1][0]);
            else if (j > 0 && fabs(x) > 1)
                av_errors_add(e, pj, "%s is %g; it must be >= -1 and <= 1", what[j], x);
            else if (j > 0 && i == 0 && x != 0)
                av_errors_add(e, pj,
                              "%s is %g; the path must start from zero strain (the unstressed "
                              "state)",
                              what[j], x);
        }
        i++;
    }
}

static void read_path(const cJSON *root, path *pa, av_errors *e) {
    static const char *const keys[] = {"points", "steps", NULL};
    static const av_jv_range steps = {1, STEPS_MAX, AV_JV_REQUIRED | AV_JV_INTEGER, 0, 0};
    const cJSON *node = cJSON_GetObjectItemCaseSensitive(root, "path");
    if (!node) {
        av_errors_add(e, "/path", "is required (an object with points and steps)");
        return;
    }
    if (!av_jv_object(e, node, "/path", keys)) return;
    read_points(cJSON_GetObjectItemCaseSensitive(node, "points"), pa, e);
    double s = 0;
    if (av_jv_number(e, node, "/path", "steps", &steps, &s)) pa->steps = (int)s;
}

/* Macro strain at time t on the piecewise-linear path; *seg is a search hint. */
static void strain_at(const path *pa, double t, int *seg, double eps[2]) {
    while (*seg < pa->n - 2 && t > pa->pt[*seg + 1][0])
        (*seg)++;
    const double *a = pa->pt[*seg], *b = pa->pt[*seg + 1];
    double u = (t - a[0]) / (b[0] - a[0]);
    u = u < 0 ? 0 : u > 1 ? 1 : u;
    eps[0] = a[1] + u * (b[1] - a[1]);
    eps[1] = a[2] + u * (b[2] - a[2]);
}

static cJSON *add_array(cJSON *obj, const char *key, const double *v, int n) {
    cJSON *a = cJSON_CreateDoubleArray(v, n);
    if (a) cJSON_AddItemToObject(obj, key, a);
    return a;
}

/* Drive the point along the path; fills the four series (steps + 1 entries each). */
static int drive(const av_law *law, const path *pa, double *t, double *s12, double *s13,
                 double *phi) {
    av_point p;
    int rc = av_point_init(law, &p);
    if (rc != AV_OK) return rc;
    double t0 = pa->pt[0][0], t1 = pa->pt[pa->n - 1][0], prev[2] = {0, 0};
    int seg = 0;
    t[0] = t0;
    s12[0] = s13[0] = 0;
    phi[0] = p.phi;
    for (int k = 1; k <= pa->steps; k++) {
        /* time from the index, not by accumulation, so the last step ends on t1 */
        t[k] = k == pa->steps ? t1 : t0 + (t1 - t0) * k / pa->steps;
        double eps[2], dt = t[k] - t[k - 1];
        strain_at(pa, t[k], &seg, eps);
        double d12 = eps[0] - prev[0], d13 = eps[1] - prev[1];
        int nb = av_point_break(law, &p, d12, d13, dt);
        if (nb < 0) {
            rc = -nb;
            goto cleanup;
        }
        av_point_commit(law, &p, d12, d13, dt, 0);
        prev[0] = eps[0];
        prev[1] = eps[1];
        s12[k] = p.sigma12_pa;
        s13[k] = p.sigma13_pa;
        phi[k] = p.phi;
    }
cleanup:
    av_point_release(&p);
    return rc;
}

static cJSON *build_output(const av_layer *layer, const av_law *law, const av_quad *quad,
                           const path *pa, av_errors *e) {
    int n = pa->steps + 1;
    cJSON *out = NULL;
    double *buf = malloc(4 * (size_t)n * sizeof *buf);
    if (!buf) goto nomem;
    double *t = buf, *s12 = buf + n, *s13 = buf + 2 * n, *phi = buf + 3 * n;
    if (drive(law, pa, t, s12, s13, phi) != AV_OK) goto nomem;
    out = cJSON_CreateObject();
    cJSON *rve = out ? cJSON_AddObjectToObject(out, "rve") : NULL;
    if (!rve) goto nomem;
    cJSON_AddNumberToObject(rve, "volume_m3", av_rve_volume_m3(layer));
    cJSON_AddNumberToObject(rve, "radius_m", av_rve_radius_m(layer));
    cJSON_AddNumberToObject(rve, "beta0", law->beta0);
    cJSON_AddNumberToObject(rve, "c_h", law->beta0 * law->beta0);
    double m[6][6];
    av_mandel_matrix(quad, NULL, m);
    cJSON *rows = cJSON_AddArrayToObject(out, "matrix_m");
    if (!rows) goto nomem;
    for (int i = 0; i < 6; i++) {
        cJSON *row = cJSON_CreateDoubleArray(m[i], 6);
        if (!row) goto nomem;
        cJSON_AddItemToArray(rows, row);
    }
    if (!add_array(out, "time_s", t, n) || !add_array(out, "sigma12_pa", s12, n) ||
        !add_array(out, "sigma13_pa", s13, n) || !add_array(out, "bond_fraction", phi, n))
        goto nomem;
    free(buf);
    return out;
nomem:
    free(buf);
    cJSON_Delete(out);
    av_errors_add(e, "", "out of memory running %d steps", pa->steps);
    return NULL;
}

/* The format's bound on the work, then the caller's tighter ones. */
static void check_work(const path *pa, const int quad_n[2], const av_material_limits *lim,
                       av_errors *e) {
    int dirs = quad_n[0] * quad_n[1];
    double work = (double)pa->steps * dirs;
    if (work > WORK_MAX) {
        av_errors_add(e, "/path/steps",
                      "is %d; steps * n_theta * n_mu must be <= %g (here n_theta * n_mu = %d)",
                      pa->steps, WORK_MAX, dirs);
    } else if (lim && pa->steps > lim->steps_max) {
        av_errors_add(e, "/path/steps",
                      "is %d; %s answers at most %d steps (the answer holds 4 series of "
                      "steps + 1 numbers); run avanet material for longer paths",
                      pa->steps, lim->who, lim->steps_max);
    } else if (lim && work > lim->work_max) {
        av_errors_add(e, "/path/steps",
                      "is %d; %s takes steps * n_theta * n_mu <= %g (here %d * %d = %g); "
                      "fewer steps or a coarser quadrature, or run avanet material",
                      pa->steps, lim->who, lim->work_max, pa->steps, dirs, work);
    }
}

cJSON *av_material_run(const cJSON *request, av_errors *e) {
    return av_material_run_within(request, NULL, e);
}

cJSON *av_material_run_within(const cJSON *request, const av_material_limits *lim, av_errors *e) {
    static const char *const keys[] = {"layer", "quadrature", "path", NULL};
    path pa = {0, NULL, 0};
    av_quad *quad = NULL;
    cJSON *out = NULL;
    av_layer layer;
    av_law law;
    int quad_n[2], before = e->count;
    if (!av_jv_object(e, request, "", keys)) goto cleanup;
    const cJSON *layer_node = cJSON_GetObjectItemCaseSensitive(request, "layer");
    if (layer_node)
        av_layer_from_json(layer_node, "/layer", &layer, e);
    else
        av_errors_add(e, "/layer", "is required (a layer object of the design)");
    read_quadrature(request, quad_n, e);
    read_path(request, &pa, e);
    if (e->count == before) check_work(&pa, quad_n, lim, e);
    if (e->count != before) goto cleanup;
    quad = av_quad_new(quad_n[0], quad_n[1], layer.fabric_a);
    if (!quad) {
        av_errors_add(e, "", "out of memory building the quadrature");
        goto cleanup;
    }
    if (av_law_init(&law, &layer, quad) != AV_OK) {
        av_errors_add(e, "/layer", "parameters outside the range of the law");
        goto cleanup;
    }
    out = build_output(&layer, &law, quad, &pa, e);
cleanup:
    free(pa.pt);
    av_quad_free(quad);
    return out;
}
