/*
 * sweep.c — parameter studies: reading a study, expanding its variants, and its table
 * (see avanet/sweep.h; the contract is API.md "Sweeps").
 *
 * Variant i of a product study is the mixed-radix number i over the lengths of the value
 * lists, the last path the fastest digit; of a zip study, the i-th value of each list.
 */
#include "avanet/sweep.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avanet/design.h"
#include "avanet/pointer.h"
#include "design_internal.h"
#include "strbuf.h"

static const char *const combine_names[] = {"product", "zip", NULL};

static const char *const spec_keys[] = {"name", "base", "vary", "combine", NULL};
static const char *const vary_keys[] = {"path", "values", NULL};

/* 1 when pointer b lies inside pointer a ("/x/0" inside "/x"). */
static int inside(const char *a, const char *b) {
    size_t n = strlen(a);
    return strncmp(a, b, n) == 0 && b[n] == '/';
}

/* Read vary[k] into s; reports errors and returns 0 when it is malformed. */
static int read_vary(const cJSON *item, int k, av_sweep *s, av_errors *e) {
    char at[AV_PATH_MAX], p[AV_PATH_MAX], why[AV_PATH_MAX + 128];
    av_path_index(at, "/vary", k);
    if (!av_jv_object(e, item, at, vary_keys)) return 0;
    const cJSON *path = cJSON_GetObjectItemCaseSensitive(item, "path");
    const cJSON *values = cJSON_GetObjectItemCaseSensitive(item, "values");
    int ok = 1;
    av_path_key(p, at, "path");
    if (!cJSON_IsString(path)) {
        av_errors_add(e, p,
                      "must be a JSON Pointer string such as \"/snowpack/layers/0/thickness_m\"");
        ok = 0;
    } else if (av_pointer_check(s->base, path->valuestring, why, sizeof why) != 0) {
        av_errors_add(e, p, "\"%s\" cannot be set in the base design: %s", path->valuestring, why);
        ok = 0;
    }
    av_path_key(p, at, "values");
    if (!cJSON_IsArray(values) || cJSON_GetArraySize(values) == 0) {
        av_errors_add(e, p, "must be a non-empty array of values");
        ok = 0;
    } else if (cJSON_GetArraySize(values) > AV_SWEEP_MAX_VARIANTS) {
        av_errors_add(e, p, "has %d values; at most %d", cJSON_GetArraySize(values),
                      AV_SWEEP_MAX_VARIANTS);
        ok = 0;
    }
    if (!ok) return 0;
    s->paths[k] = path->valuestring;
    s->values[k] = values;
    s->n_values[k] = cJSON_GetArraySize(values);
    return 1;
}

/* Paths that repeat or nest would make a variant depend on the order they are set in. */
static int check_overlaps(const av_sweep *s, av_errors *e) {
    int ok = 1;
    for (int k = 1; k < s->n_vary; k++)
        for (int j = 0; j < k; j++) {
            char at[AV_PATH_MAX], p[AV_PATH_MAX];
            av_path_index(at, "/vary", k);
            av_path_key(p, at, "path");
            const char *a = s->paths[j], *b = s->paths[k];
            if (strcmp(a, b) == 0) {
                av_errors_add(e, p, "\"%s\" repeats /vary/%d/path", b, j);
                ok = 0;
            } else if (inside(a, b) || inside(b, a)) {
                av_errors_add(
                    e, p, "\"%s\" and \"%s\" (/vary/%d/path) overlap: one lies inside the other", b,
                    a, j);
                ok = 0;
            }
        }
    return ok;
}

static int count_variants(av_sweep *s, av_errors *e) {
    if (s->combine == AV_COMBINE_ZIP) {
        for (int k = 1; k < s->n_vary; k++)
            if (s->n_values[k] != s->n_values[0]) {
                char at[AV_PATH_MAX], p[AV_PATH_MAX];
                av_path_index(at, "/vary", k);
                av_path_key(p, at, "values");
                av_errors_add(e, p,
                              "has %d values where /vary/0/values has %d: \"zip\" pairs lists of "
                              "one length",
                              s->n_values[k], s->n_values[0]);
                return 0;
            }
        s->n_variants = s->n_values[0];
        return 1;
    }
    double n = 1;
    for (int k = 0; k < s->n_vary; k++)
        n *= s->n_values[k];
    if (n > AV_SWEEP_MAX_VARIANTS) {
        av_errors_add(e, "/vary", "the product of the value lists has %.0f variants; at most %d", n,
                      AV_SWEEP_MAX_VARIANTS);
        return 0;
    }
    s->n_variants = (int)n;
    return 1;
}

int av_sweep_from_json(const cJSON *spec, av_sweep *s, av_errors *e) {
    int before = e->count;
    memset(s, 0, sizeof *s);
    if (!av_jv_object(e, spec, "", spec_keys)) return AV_EINPUT;
    if (!(s->spec = cJSON_Duplicate(spec, 1))) {
        av_errors_add(e, "", "out of memory reading the study");
        return AV_ENOMEM;
    }
    const cJSON *name = cJSON_GetObjectItemCaseSensitive(s->spec, "name");
    s->name = "";
    if (name && (!cJSON_IsString(name) || strlen(name->valuestring) > AV_SWEEP_NAME_LEN))
        av_errors_add(e, "/name", "must be a string of at most %d bytes", AV_SWEEP_NAME_LEN);
    else if (name)
        s->name = name->valuestring;
    s->base = cJSON_GetObjectItemCaseSensitive(s->spec, "base");
    if (!cJSON_IsObject(s->base)) av_errors_add(e, "/base", "must be a design object");
    int combine = 0;
    if (av_jv_enum(e, s->spec, "", "combine", combine_names, AV_COMBINE_PRODUCT, &combine))
        s->combine = (av_combine)combine;
    const cJSON *vary = cJSON_GetObjectItemCaseSensitive(s->spec, "vary");
    int n = cJSON_IsArray(vary) ? cJSON_GetArraySize(vary) : 0;
    if (n < 1 || n > AV_SWEEP_MAX_VARY) {
        av_errors_add(e, "/vary", "must be an array of 1 to %d {\"path\", \"values\"} objects",
                      AV_SWEEP_MAX_VARY);
    } else if (cJSON_IsObject(s->base)) {
        int ok = 1;
        for (int k = 0; k < n; k++)
            ok = read_vary(cJSON_GetArrayItem(vary, k), k, s, e) && ok;
        s->n_vary = n;
        if (ok && check_overlaps(s, e)) count_variants(s, e);
    }
    if (e->count > before) {
        av_sweep_release(s);
        return AV_EINPUT;
    }
    return AV_OK;
}

void av_sweep_release(av_sweep *s) {
    cJSON_Delete(s->spec);
    memset(s, 0, sizeof *s);
}

const cJSON *av_sweep_value(const av_sweep *s, int i, int k) {
    int digit = i;
    if (s->combine == AV_COMBINE_PRODUCT) {
        for (int j = s->n_vary - 1; j > k; j--)
            digit /= s->n_values[j];
        digit %= s->n_values[k];
    }
    return cJSON_GetArrayItem(s->values[k], digit);
}

cJSON *av_sweep_values(const av_sweep *s, int i) {
    cJSON *a = cJSON_CreateArray();
    for (int k = 0; a && k < s->n_vary; k++) {
        cJSON *v = cJSON_Duplicate(av_sweep_value(s, i, k), 1);
        if (!v || !cJSON_AddItemToArray(a, v)) {
            cJSON_Delete(v);
            cJSON_Delete(a);
            return NULL;
        }
    }
    return a;
}

cJSON *av_sweep_paths(const av_sweep *s) {
    return cJSON_CreateStringArray(s->paths, s->n_vary);
}

/* "variant 3 (/a = 1.5, /b = \"x\")", cut to fit out. */
static void label(const av_sweep *s, int i, char *out, size_t n) {
    size_t len = (size_t)snprintf(out, n, "variant %d (", i);
    for (int k = 0; k < s->n_vary && len < n; k++) {
        char *v = cJSON_PrintUnformatted(av_sweep_value(s, i, k));
        len += (size_t)snprintf(out + len, n - len, "%s%s = %.40s", k ? ", " : "", s->paths[k],
                                v ? v : "?");
        free(v);
    }
    if (len < n) snprintf(out + len, n - len, ")");
}

cJSON *av_sweep_variant(const av_sweep *s, int i, av_errors *e) {
    char why[AV_PATH_MAX + 128], what[256];
    cJSON *d = cJSON_Duplicate(s->base, 1);
    if (!d) {
        av_errors_add(e, "", "out of memory building variant %d", i);
        return NULL;
    }
    for (int k = 0; k < s->n_vary; k++) {
        cJSON *v = cJSON_Duplicate(av_sweep_value(s, i, k), 1);
        if (!v || av_pointer_set(d, s->paths[k], v, why, sizeof why) != 0) {
            label(s, i, what, sizeof what);
            av_errors_add(e, s->paths[k], "%s: %s", what, v ? why : "out of memory");
            cJSON_Delete(v);
            cJSON_Delete(d);
            return NULL;
        }
    }
    return d;
}

int av_sweep_variant_check(const av_sweep *s, int i, cJSON **design, char key[65], double *cost_s,
                           av_errors *e) {
    av_errors sub;
    av_scene scene;
    char what[256];
    int rc = AV_OK;
    *design = av_sweep_variant(s, i, e);
    if (!*design) return AV_EINPUT;
    av_errors_init(&sub);
    rc = av_design_from_json(*design, &scene, &sub);
    if (rc != AV_OK) {
        label(s, i, what, sizeof what);
        for (const cJSON *x = sub.list ? sub.list->child : NULL; x; x = x->next) {
            const cJSON *p = cJSON_GetObjectItemCaseSensitive(x, "path");
            const cJSON *m = cJSON_GetObjectItemCaseSensitive(x, "message");
            av_errors_add(e, cJSON_IsString(p) ? p->valuestring : "", "%s: %s", what,
                          cJSON_IsString(m) ? m->valuestring : "invalid");
        }
        if (!sub.count || !sub.list) av_errors_add(e, "", "%s: invalid design", what);
    } else {
        *cost_s = av_design_cost_s(&scene);
        char *canon = av_design_canonical_scene(*design, &scene);
        if (canon) {
            av_design_key(canon, key);
            free(canon);
        } else {
            rc = AV_ENOMEM;
            av_errors_add(e, "", "out of memory writing variant %d", i);
        }
        av_scene_release(&scene);
    }
    av_errors_free(&sub);
    if (rc != AV_OK) {
        cJSON_Delete(*design);
        *design = NULL;
    }
    return rc;
}

/* ---- the table ------------------------------------------------------------------------ */

const av_sweep_figure av_sweep_figures[] = {
    {"structure_force_n", "/structure_force_n", "N", "force on the structure"},
    {"force_per_metre_n_m", "/force_per_metre_n_m", "N/m", "force per metre of structure"},
    {"classic_force_per_metre_n_m", "/classic/force_per_metre_n_m", "N/m",
     "classic S'_N (Swiss guideline)"},
    {"classic_ratio", "/classic/ratio", "1", "force per metre over S'_N"},
    {"max_wire_tension_n", "/max_wire_tension_n", "N", "largest wire tension"},
    {"max_utilisation", "/max_utilisation", "1", "largest wire utilisation"},
    {"max_anchor_force_n", "/max_anchor_force_n", "N", "largest anchor force"},
    {"max_pole_force_n", "/max_pole_force_n", "N", "largest pole force"},
    {"max_deflection_m", "/max_deflection_m", "m", "largest deflection of the net"},
    {"min_bond_fraction", "/min_bond_fraction", "1", "smallest bond fraction"},
    {NULL, NULL, NULL, NULL},
};

/* The unit a key's suffix names (API.md: every dimensioned key says it), "" when none. */
static const char *unit_of(const char *pointer) {
    static const char *const suffixes[][2] = {
        {"_kg_m3", "kg/m3"}, {"_pa_s", "Pa s"}, {"_n_m", "N/m"}, {"_m2", "m2"}, {"_deg", "deg"},
        {"_pa", "Pa"},       {"_m", "m"},       {"_s", "s"},     {"_n", "N"},
    };
    const char *slash = strrchr(pointer, '/');
    const char *key = slash ? slash + 1 : pointer;
    size_t n = strlen(key);
    for (size_t i = 0; i < sizeof suffixes / sizeof suffixes[0]; i++) {
        size_t m = strlen(suffixes[i][0]);
        if (n > m && strcmp(key + n - m, suffixes[i][0]) == 0) return suffixes[i][1];
    }
    return "";
}

/* A CSV field: quoted (with doubled quotes) when it holds a comma, quote or line break. */
static void csv_text(av_strbuf *b, const char *s) {
    if (!strpbrk(s, ",\"\r\n")) {
        av_sb_puts(b, s);
        return;
    }
    av_sb_puts(b, "\"");
    for (; *s; s++) {
        if (*s == '"') av_sb_put(b, "\"", 1);
        av_sb_put(b, s, 1);
    }
    av_sb_puts(b, "\"");
}

static void csv_value(av_strbuf *b, const cJSON *v) {
    if (!v || cJSON_IsNull(v)) return;
    if (cJSON_IsNumber(v)) {
        av_sb_number(b, v->valuedouble);
    } else if (cJSON_IsString(v)) {
        csv_text(b, v->valuestring);
    } else {
        char *text = cJSON_PrintUnformatted(v);
        csv_text(b, text ? text : "");
        free(text);
    }
}

char *av_sweep_table_csv(const av_sweep_table *t) {
    av_strbuf b;
    av_sb_init(&b);
    av_sb_puts(&b, "index");
    for (const cJSON *p = t->paths ? t->paths->child : NULL; p; p = p->next) {
        av_sb_puts(&b, ",");
        csv_text(&b, cJSON_IsString(p) ? p->valuestring : "");
    }
    av_sb_puts(&b, t->with_job ? ",job,status" : ",status");
    for (const av_sweep_figure *f = av_sweep_figures; f->column; f++)
        av_sb_printf(&b, ",%s", f->column);
    av_sb_puts(&b, "\n");
    for (int r = 0; r < t->n_rows; r++) {
        const av_sweep_row *row = &t->rows[r];
        av_sb_printf(&b, "%d", row->index);
        for (const cJSON *v = row->values ? row->values->child : NULL; v; v = v->next) {
            av_sb_puts(&b, ",");
            csv_value(&b, v);
        }
        if (t->with_job) av_sb_printf(&b, ",%lld", (long long)row->job);
        av_sb_puts(&b, ",");
        csv_text(&b, row->status ? row->status : "");
        for (const av_sweep_figure *f = av_sweep_figures; f->column; f++) {
            av_sb_puts(&b, ",");
            csv_value(&b, row->summary ? av_pointer_get(row->summary, f->pointer) : NULL);
        }
        av_sb_puts(&b, "\n");
    }
    return av_sb_take(&b);
}

/* Append {"name", "unit", "label"} to columns; 0 on ENOMEM. */
static int column(cJSON *columns, const char *name, const char *unit, const char *lbl) {
    cJSON *c = cJSON_CreateObject();
    if (!c || !cJSON_AddItemToArray(columns, c)) {
        cJSON_Delete(c);
        return 0;
    }
    return cJSON_AddStringToObject(c, "name", name) && cJSON_AddStringToObject(c, "unit", unit) &&
           cJSON_AddStringToObject(c, "label", lbl);
}

/* The cells of one row; NULL on ENOMEM. */
static cJSON *row_json(const av_sweep_table *t, const av_sweep_row *row) {
    cJSON *a = cJSON_CreateArray();
    int ok = a && cJSON_AddItemToArray(a, cJSON_CreateNumber(row->index));
    for (const cJSON *v = row->values ? row->values->child : NULL; ok && v; v = v->next)
        ok = cJSON_AddItemToArray(a, cJSON_Duplicate(v, 1));
    if (ok && t->with_job) ok = cJSON_AddItemToArray(a, cJSON_CreateNumber((double)row->job));
    if (ok) ok = cJSON_AddItemToArray(a, cJSON_CreateString(row->status ? row->status : ""));
    for (const av_sweep_figure *f = av_sweep_figures; ok && f->column; f++) {
        const cJSON *v = row->summary ? av_pointer_get(row->summary, f->pointer) : NULL;
        ok =
            cJSON_AddItemToArray(a, cJSON_IsNumber(v) ? cJSON_Duplicate(v, 0) : cJSON_CreateNull());
    }
    if (!ok) {
        cJSON_Delete(a);
        return NULL;
    }
    return a;
}

cJSON *av_sweep_table_json(const av_sweep_table *t) {
    cJSON *out = cJSON_CreateObject();
    cJSON *columns = out ? cJSON_AddArrayToObject(out, "columns") : NULL;
    cJSON *rows = out ? cJSON_AddArrayToObject(out, "rows") : NULL;
    int ok = columns && rows && column(columns, "index", "", "variant");
    for (const cJSON *p = t->paths ? t->paths->child : NULL; ok && p; p = p->next) {
        const char *path = cJSON_IsString(p) ? p->valuestring : "";
        ok = column(columns, path, unit_of(path), "varied value");
    }
    if (ok && t->with_job) ok = column(columns, "job", "", "job of the service");
    if (ok) ok = column(columns, "status", "", "status");
    for (const av_sweep_figure *f = av_sweep_figures; ok && f->column; f++)
        ok = column(columns, f->column, f->unit, f->label);
    for (int r = 0; ok && r < t->n_rows; r++) {
        cJSON *row = row_json(t, &t->rows[r]);
        ok = row && cJSON_AddItemToArray(rows, row);
        if (!ok) cJSON_Delete(row);
    }
    if (!ok) {
        cJSON_Delete(out);
        return NULL;
    }
    return out;
}
