/*
 * export.c — CSV tables and legacy ASCII VTK meshes from a result JSON (avanet/export.h).
 *
 * CSV: one header line, then one line per item; a null value is an empty field.
 * Numbers are written in their shortest round-trip spelling.
 * VTK (legacy "# vtk DataFile Version 3.0", ASCII, for ParaView):
 * - net.vtk: POLYDATA, the final node positions with one LINE per wire; cell data
 *   tension_n, utilisation (-1 where no breaking load is given) and kind (0 mesh,
 *   1 perimeter); point data displacement_m (final minus initial position). On a periodic
 *   row (net.wire_wrap, net.period_m) a wire across the seam ends at an extra point, its
 *   node's image, so that no line spans the period.
 * - snow.vtk: STRUCTURED_GRID of the cell centres of the cross-section, DIMENSIONS
 *   1 n2 n3, points (0, x2, x3) with x2 varying fastest; point data displacement_m,
 *   velocity_m_s, bond_fraction.
 * A result whose arrays have the wrong shape or hold non-numbers where VTK needs
 * numbers is malformed: the functions return NULL.
 */
#include "avanet/export.h"

#include <stdlib.h>
#include <string.h>

#include "strbuf.h"

static const cJSON *get(const cJSON *o, const char *key) {
    return cJSON_GetObjectItemCaseSensitive(o, key);
}

/* Array of length n (or any length when n < 0); returns its size or -1. */
static int array_len(const cJSON *a, int n) {
    if (!cJSON_IsArray(a)) return -1;
    int len = cJSON_GetArraySize(a);
    return n < 0 || len == n ? len : -1;
}

/* A number, or null written as an empty field; 0 for anything else (malformed). */
static int csv_value(av_strbuf *b, const cJSON *v) {
    if (cJSON_IsNumber(v)) {
        av_sb_number(b, v->valuedouble);
        return 1;
    }
    return cJSON_IsNull(v);
}

/* Fixed-length numeric array written as CSV fields, each preceded by a comma. */
static int csv_numbers(av_strbuf *b, const cJSON *a, int n) {
    if (array_len(a, n) < 0) return 0;
    for (const cJSON *v = a->child; v; v = v->next) {
        av_sb_puts(b, ",");
        if (!csv_value(b, v)) return 0;
    }
    return 1;
}

static char *finish(av_strbuf *b, int ok) {
    if (!ok) {
        free(av_sb_take(b));
        return NULL;
    }
    return av_sb_take(b);
}

static int wires_table(av_strbuf *b, const cJSON *result) {
    const cJSON *net = get(result, "net");
    const cJSON *wires = get(net, "wires"), *kind = get(net, "wire_kind");
    const cJSON *tension = get(net, "tension_n"), *util = get(net, "utilisation");
    int n = array_len(wires, -1);
    if (n < 0 || array_len(kind, n) < 0 || array_len(tension, n) < 0 || array_len(util, n) < 0)
        return 0;
    av_sb_puts(b, "index,a,b,kind,tension_n,utilisation\n");
    for (int i = 0; i < n; i++) {
        const cJSON *k = cJSON_GetArrayItem(kind, i);
        if (!cJSON_IsString(k)) return 0;
        av_sb_printf(b, "%d", i);
        if (!csv_numbers(b, cJSON_GetArrayItem(wires, i), 2)) return 0;
        av_sb_printf(b, ",%s,", k->valuestring);
        if (!csv_value(b, cJSON_GetArrayItem(tension, i))) return 0;
        av_sb_puts(b, ",");
        if (!csv_value(b, cJSON_GetArrayItem(util, i))) return 0;
        av_sb_puts(b, "\n");
    }
    return 1;
}

static int fixed_points_table(av_strbuf *b, const cJSON *result) {
    const cJSON *list = get(result, "fixed_points");
    if (array_len(list, -1) < 0) return 0;
    av_sb_puts(b, "node,x1_m,x2_m,x3_m,f1_n,f2_n,f3_n\n");
    for (const cJSON *f = list->child; f; f = f->next) {
        if (!csv_value(b, get(f, "node")) || !csv_numbers(b, get(f, "position_m"), 3) ||
            !csv_numbers(b, get(f, "force_n"), 3))
            return 0;
        av_sb_puts(b, "\n");
    }
    return 1;
}

static int poles_table(av_strbuf *b, const cJSON *result) {
    const cJSON *list = get(result, "poles");
    if (array_len(list, -1) < 0) return 0;
    av_sb_puts(b, "pole,x2_m,force_n,line_of_action_m,row,profile_n\n");
    int i = 0;
    for (const cJSON *p = list->child; p; p = p->next, i++) {
        const cJSON *profile = get(p, "profile_n");
        int rows = array_len(profile, -1);
        if (rows < 0) return 0;
        /* one line per row of the profile; a pole without a profile still gets its line */
        for (int r = 0; r < (rows ? rows : 1); r++) {
            av_sb_printf(b, "%d,", i);
            if (!csv_value(b, get(p, "x2_m"))) return 0;
            av_sb_puts(b, ",");
            if (!csv_value(b, get(p, "force_n"))) return 0;
            av_sb_puts(b, ",");
            if (!csv_value(b, get(p, "line_of_action_m"))) return 0;
            if (rows) {
                av_sb_printf(b, ",%d,", r);
                if (!csv_value(b, cJSON_GetArrayItem(profile, r))) return 0;
            } else {
                av_sb_puts(b, ",,");
            }
            av_sb_puts(b, "\n");
        }
    }
    return 1;
}

static char *one_table(const cJSON *result, int (*table)(av_strbuf *, const cJSON *)) {
    av_strbuf b;
    av_sb_init(&b);
    int ok = table(&b, result);
    return finish(&b, ok && b.s);
}

char *av_csv_wires(const cJSON *result) {
    return one_table(result, wires_table);
}

char *av_csv_fixed_points(const cJSON *result) {
    return one_table(result, fixed_points_table);
}

char *av_csv_poles(const cJSON *result) {
    return one_table(result, poles_table);
}

char *av_csv_all(const cJSON *result) {
    av_strbuf b;
    av_sb_init(&b);
    av_sb_puts(&b, "# wires\n");
    int ok = wires_table(&b, result);
    av_sb_puts(&b, "\n# fixed_points\n");
    ok = ok && fixed_points_table(&b, result);
    av_sb_puts(&b, "\n# poles\n");
    ok = ok && poles_table(&b, result);
    return finish(&b, ok && b.s);
}

/* A number VTK can read (no null); 0 if v is anything else. */
static int vtk_number(av_strbuf *b, const cJSON *v, const char *sep) {
    if (!cJSON_IsNumber(v)) return 0;
    av_sb_number(b, v->valuedouble);
    av_sb_puts(b, sep);
    return 1;
}

static void vtk_header(av_strbuf *b, const char *title, const char *dataset) {
    av_sb_printf(b, "# vtk DataFile Version 3.0\n%s\nASCII\nDATASET %s\n", title, dataset);
}

/* The displacement of a node: its final position p minus its initial one q. */
static int displacement(av_strbuf *b, const cJSON *p, const cJSON *q) {
    if (array_len(q, 3) < 0) return 0;
    for (int k = 0; k < 3; k++) {
        const cJSON *a = cJSON_GetArrayItem(p, k), *c = cJSON_GetArrayItem(q, k);
        if (!cJSON_IsNumber(c)) return 0;
        av_sb_number(b, a->valuedouble - c->valuedouble);
        av_sb_puts(b, k < 2 ? " " : "\n");
    }
    return 1;
}

/* Each wire's two nodes and the periods its end 1 lies on from its node (net.wire_wrap,
 * 0 without it) into end[w]; each node's final and initial position into at[i][0..1];
 * the count of wires across the seam into *images. 0 when malformed. */
static int net_index(const cJSON *net, int n, int m, int (*end)[3], const cJSON *(*at)[2],
                     int *images) {
    const cJSON *wrap = get(net, "wire_wrap"), *period = get(net, "period_m");
    if (wrap && (array_len(wrap, m) < 0 || !cJSON_IsNumber(period))) return 0;
    const cJSON *p = get(net, "nodes_m")->child, *q = get(net, "initial_nodes_m")->child;
    for (int i = 0; i < n; i++, p = p->next, q = q->next) {
        if (array_len(p, 3) < 0) return 0;
        at[i][0] = p;
        at[i][1] = q;
    }
    const cJSON *w = get(net, "wires")->child, *k = wrap ? wrap->child : NULL;
    *images = 0;
    for (int e = 0; e < m; e++, w = w->next, k = k ? k->next : NULL) {
        if (array_len(w, 2) < 0 || (k && !cJSON_IsNumber(k))) return 0;
        for (int j = 0; j < 2; j++) {
            const cJSON *v = cJSON_GetArrayItem(w, j);
            if (!cJSON_IsNumber(v) || v->valuedouble < 0 || v->valuedouble >= n) return 0;
            end[e][j] = v->valueint;
        }
        end[e][2] = k ? k->valueint : 0;
        *images += end[e][2] != 0;
    }
    return 1;
}

static int net_vtk_from(av_strbuf *b, const cJSON *net, int n, int m, const int (*end)[3],
                        const cJSON *const (*at)[2], int images) {
    const cJSON *kind = get(net, "wire_kind"), *period = get(net, "period_m");
    const cJSON *tension = get(net, "tension_n"), *util = get(net, "utilisation");
    vtk_header(b, "avanet net: final shape, wire tension (N) and utilisation", "POLYDATA");
    av_sb_printf(b, "POINTS %d double\n", n + images);
    for (int i = 0; i < n; i++)
        for (int k = 0; k < 3; k++)
            if (!vtk_number(b, cJSON_GetArrayItem(at[i][0], k), k < 2 ? " " : "\n")) return 0;
    for (int w = 0; w < m; w++) { /* the images, in the order of their wires */
        if (!end[w][2]) continue;
        for (int k = 0; k < 3; k++) {
            double x = cJSON_GetArrayItem(at[end[w][1]][0], k)->valuedouble;
            av_sb_number(b, k == 1 ? x + end[w][2] * period->valuedouble : x);
            av_sb_puts(b, k < 2 ? " " : "\n");
        }
    }
    av_sb_printf(b, "LINES %d %d\n", m, 3 * m);
    for (int w = 0, image = n; w < m; w++)
        av_sb_printf(b, "2 %d %d\n", end[w][0], end[w][2] ? image++ : end[w][1]);
    av_sb_printf(b, "CELL_DATA %d\nSCALARS tension_n double 1\nLOOKUP_TABLE default\n", m);
    for (const cJSON *t = tension->child; t; t = t->next)
        if (!vtk_number(b, t, "\n")) return 0;
    av_sb_puts(b, "SCALARS utilisation double 1\nLOOKUP_TABLE default\n");
    for (const cJSON *u = util->child; u; u = u->next) {
        if (cJSON_IsNull(u))
            av_sb_puts(b, "-1\n");
        else if (!vtk_number(b, u, "\n"))
            return 0;
    }
    av_sb_puts(b, "SCALARS kind int 1\nLOOKUP_TABLE default\n");
    for (const cJSON *k = kind->child; k; k = k->next) {
        if (!cJSON_IsString(k)) return 0;
        av_sb_puts(b, strcmp(k->valuestring, "perimeter") == 0 ? "1\n" : "0\n");
    }
    av_sb_printf(b, "POINT_DATA %d\nVECTORS displacement_m double\n", n + images);
    for (int i = 0; i < n; i++)
        if (!displacement(b, at[i][0], at[i][1])) return 0;
    for (int w = 0; w < m; w++) /* an image moves with its node */
        if (end[w][2] && !displacement(b, at[end[w][1]][0], at[end[w][1]][1])) return 0;
    return 1;
}

static int net_vtk(av_strbuf *b, const cJSON *result) {
    const cJSON *net = get(result, "net");
    const cJSON *nodes = get(net, "nodes_m"), *initial = get(net, "initial_nodes_m");
    int n = array_len(nodes, -1), m = array_len(get(net, "wires"), -1);
    if (n < 0 || m < 0 || array_len(initial, n) < 0 || array_len(get(net, "wire_kind"), m) < 0 ||
        array_len(get(net, "tension_n"), m) < 0 || array_len(get(net, "utilisation"), m) < 0)
        return 0;
    /* the nodes and the wires' ends indexed once: cJSON_GetArrayItem walks its list */
    int(*end)[3] = malloc(sizeof *end * ((size_t)m + 1));
    const cJSON *(*at)[2] = malloc(sizeof *at * ((size_t)n + 1));
    int images = 0;
    int ok = end && at && net_index(net, n, m, end, at, &images) &&
             net_vtk_from(b, net, n, m, (const int(*)[3])end, (const cJSON *const(*)[2])at, images);
    free(end);
    free(at);
    return ok;
}

/* field[i2][i3] with the x2 index varying fastest, as VTK's structured grid wants. */
static int snow_field(av_strbuf *b, const cJSON *snow, const char *name, int n2, int n3) {
    const cJSON *f = get(snow, name);
    if (array_len(f, n2) < 0) return 0;
    for (int i2 = 0; i2 < n2; i2++)
        if (array_len(cJSON_GetArrayItem(f, i2), n3) < 0) return 0;
    av_sb_printf(b, "SCALARS %s double 1\nLOOKUP_TABLE default\n", name);
    for (int i3 = 0; i3 < n3; i3++)
        for (int i2 = 0; i2 < n2; i2++)
            if (!vtk_number(b, cJSON_GetArrayItem(cJSON_GetArrayItem(f, i2), i3), "\n")) return 0;
    return 1;
}

static int snow_vtk(av_strbuf *b, const cJSON *result) {
    const cJSON *snow = get(result, "snow");
    const cJSON *x2 = get(snow, "x2_m"), *x3 = get(snow, "x3_m");
    int n2 = array_len(x2, -1), n3 = array_len(x3, -1);
    if (n2 < 0 || n3 < 0) return 0;
    vtk_header(b, "avanet snow cross-section: cell centres (0, x2, x3)", "STRUCTURED_GRID");
    av_sb_printf(b, "DIMENSIONS 1 %d %d\nPOINTS %d double\n", n2, n3, n2 * n3);
    for (int i3 = 0; i3 < n3; i3++) {
        for (int i2 = 0; i2 < n2; i2++) {
            av_sb_puts(b, "0 ");
            if (!vtk_number(b, cJSON_GetArrayItem(x2, i2), " ") ||
                !vtk_number(b, cJSON_GetArrayItem(x3, i3), "\n"))
                return 0;
        }
    }
    av_sb_printf(b, "POINT_DATA %d\n", n2 * n3);
    return snow_field(b, snow, "displacement_m", n2, n3) &&
           snow_field(b, snow, "velocity_m_s", n2, n3) &&
           snow_field(b, snow, "bond_fraction", n2, n3);
}

char *av_vtk_net(const cJSON *result) {
    return one_table(result, net_vtk);
}

char *av_vtk_snow(const cJSON *result) {
    return one_table(result, snow_vtk);
}
