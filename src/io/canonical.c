/*
 * canonical.c — the canonical form of a design and its cache key (avanet/design.h).
 *
 * The canonical text is written from the scene the reader built, not from the input
 * text, so it holds what the solver will see: defaults and presets filled in, poles
 * sorted by x2, a zero anisotropy written as "uniform", infinite viscosity and strength
 * written as null. Object keys are sorted (byte order), there is no white space, and a
 * number is written in the shortest of %.15g, %.16g, %.17g that reads back to the same
 * double (so 1e3 and 1000 both give 1000; -0 gives 0). It is itself a valid design that
 * reads back to the same canonical text.
 */
#include "avanet/design.h"

#include <math.h>
#include <openssl/evp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "design_internal.h"
#include "strbuf.h"

static void put_string(av_strbuf *b, const char *s) {
    av_sb_puts(b, "\"");
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        char esc[8];
        if (*p == '"' || *p == '\\') {
            esc[0] = '\\';
            esc[1] = (char)*p;
            av_sb_put(b, esc, 2);
        } else if (*p < 0x20) {
            snprintf(esc, sizeof esc, "\\u%04x", *p);
            av_sb_puts(b, esc);
        } else {
            av_sb_put(b, (const char *)p, 1);
        }
    }
    av_sb_puts(b, "\"");
}

static int cmp_key(const void *a, const void *b) {
    const cJSON *x = *(const cJSON *const *)a, *y = *(const cJSON *const *)b;
    return strcmp(x->string, y->string);
}

static void put_value(av_strbuf *b, const cJSON *v) {
    if (cJSON_IsNull(v)) {
        av_sb_puts(b, "null");
    } else if (cJSON_IsBool(v)) {
        av_sb_puts(b, cJSON_IsTrue(v) ? "true" : "false");
    } else if (cJSON_IsNumber(v)) {
        av_sb_number(b, v->valuedouble);
    } else if (cJSON_IsString(v)) {
        put_string(b, v->valuestring);
    } else if (cJSON_IsArray(v)) {
        av_sb_puts(b, "[");
        for (const cJSON *c = v->child; c; c = c->next) {
            if (c != v->child) av_sb_puts(b, ",");
            put_value(b, c);
        }
        av_sb_puts(b, "]");
    } else {
        int n = cJSON_GetArraySize(v), k = 0;
        const cJSON **kids = malloc((size_t)(n ? n : 1) * sizeof *kids);
        if (!kids) {
            free(av_sb_take(b));
            return;
        }
        for (const cJSON *c = v->child; c; c = c->next)
            kids[k++] = c;
        qsort(kids, (size_t)n, sizeof *kids, cmp_key);
        av_sb_puts(b, "{");
        for (int i = 0; i < n; i++) {
            if (i) av_sb_puts(b, ",");
            put_string(b, kids[i]->string);
            av_sb_puts(b, ":");
            put_value(b, kids[i]);
        }
        av_sb_puts(b, "}");
        free(kids);
    }
}

/* Text of a JSON value in the canonical spelling described above; free() it. */
static char *canonical_text(const cJSON *v) {
    av_strbuf b;
    av_sb_init(&b);
    put_value(&b, v);
    return av_sb_take(&b);
}

/* Tree building that remembers an allocation failure (cJSON's Add* fail silently). */
typedef struct tree {
    int fail;
} tree;

static cJSON *checked(tree *t, cJSON *item) {
    if (!item) t->fail = 1;
    return item;
}

static void num(tree *t, cJSON *o, const char *key, double x) {
    checked(t,
            o ? (isfinite(x) ? cJSON_AddNumberToObject(o, key, x) : cJSON_AddNullToObject(o, key))
              : NULL);
}

static void str(tree *t, cJSON *o, const char *key, const char *v) {
    checked(t, o ? cJSON_AddStringToObject(o, key, v) : NULL);
}

static cJSON *obj(tree *t, cJSON *o, const char *key) {
    return checked(t, o ? cJSON_AddObjectToObject(o, key) : NULL);
}

static cJSON *arr(tree *t, cJSON *o, const char *key) {
    return checked(t, o ? cJSON_AddArrayToObject(o, key) : NULL);
}

static void append(tree *t, cJSON *a, cJSON *item) {
    if (!a || !item || !cJSON_AddItemToArray(a, item)) {
        cJSON_Delete(item);
        t->fail = 1;
    }
}

static cJSON *layer_tree(tree *t, const av_layer *l) {
    cJSON *o = checked(t, cJSON_CreateObject());
    num(t, o, "thickness_m", l->thickness_m);
    num(t, o, "density_kg_m3", l->density_kg_m3);
    num(t, o, "coordination", l->coordination);
    num(t, o, "grain_diameter_m", l->grain_diameter_m);
    cJSON *ice = obj(t, o, "ice");
    num(t, ice, "young_pa", l->ice.young_pa);
    num(t, ice, "viscosity_pa_s", l->ice.viscosity_pa_s); /* infinite: null */
    num(t, ice, "exponent", l->ice.exponent);
    num(t, ice, "failure_stress_pa", l->ice.failure_stress_pa);
    cJSON *fabric = obj(t, o, "fabric");
    if (l->fabric_a == 0)
        str(t, fabric, "phi_density", "uniform");
    else
        num(t, obj(t, fabric, "phi_density"), "cos2_anisotropy", l->fabric_a);
    return o;
}

static void add_wire(tree *t, cJSON *net, const char *key, const av_wire_prop *w) {
    cJSON *o = obj(t, net, key);
    num(t, o, "young_pa", w->young_pa);
    num(t, o, "area_m2", w->area_m2);
    num(t, o, "breaking_load_n", w->breaking_load_n > 0 ? w->breaking_load_n : NAN);
}

static void add_structure(tree *t, cJSON *root, const av_scene *s) {
    if (s->n_poles == 0 && !s->net.present) return;
    cJSON *st = obj(t, root, "structure");
    if (s->n_poles > 0) {
        cJSON *poles = arr(t, st, "poles");
        for (int i = 0; i < s->n_poles; i++) {
            cJSON *p = checked(t, cJSON_CreateObject());
            num(t, p, "x2_m", s->poles[i].x2_m);
            num(t, p, "width_m", s->poles[i].width_m);
            num(t, p, "height_m", s->poles[i].height_m);
            append(t, poles, p);
        }
    }
    if (!s->net.present) return;
    cJSON *net = obj(t, st, "net");
    if (s->net.layout_row) {
        str(t, net, "layout", "row");
    } else {
        cJSON *panels = arr(t, net, "panels");
        for (int i = 0; i < s->net.n_panels; i++) {
            cJSON *p = checked(t, cJSON_CreateObject());
            cJSON *verts = arr(t, p, "vertices");
            for (int k = 0; k < 3; k++)
                append(t, verts, cJSON_CreateDoubleArray(s->net.panels[i].v[k], 2));
            append(t, panels, p);
        }
    }
    num(t, net, "mesh_m", s->net.mesh_m);
    num(t, net, "sag_m", s->net.sag_m);
    num(t, net, "contact_size_m", s->net.contact_size_m);
    add_wire(t, net, "wire", &s->net.wire);
    add_wire(t, net, "perimeter", &s->net.perimeter);
}

static cJSON *scene_tree(tree *t, const cJSON *root, const av_scene *s) {
    cJSON *o = checked(t, cJSON_CreateObject());
    const cJSON *name = cJSON_GetObjectItemCaseSensitive(root, "name");
    if (cJSON_IsString(name)) str(t, o, "name", name->valuestring);
    cJSON *slope = obj(t, o, "slope");
    num(t, slope, "angle_deg", s->slope_deg);
    num(t, slope, "ground_friction_deg", s->ground_friction_deg);
    str(t, slope, "ground_class", av_class_names[s->ground_class - 1]);
    cJSON *pack = obj(t, o, "snowpack");
    num(t, pack, "length_m", s->length_m);
    num(t, pack, "width_m", s->width_m);
    str(t, pack, "sides", av_sides_names[s->sides]);
    cJSON *layers = arr(t, pack, "layers");
    for (int i = 0; i < s->n_layers; i++)
        append(t, layers, layer_tree(t, &s->layers[i]));
    add_structure(t, o, s);
    cJSON *sim = obj(t, o, "simulation");
    num(t, sim, "duration_s", s->duration_s);
    str(t, sim, "accuracy", av_accuracy_names[s->accuracy]);
    str(t, sim, "integrator", av_integrator_names[s->integrator]);
    str(t, sim, "stencil", av_stencil_names[s->stencil]);
    num(t, sim, "cell_m", s->cell_m);
    num(t, sim, "time_step_s", s->time_step_s);
    int quad[2] = {s->n_theta, s->n_mu};
    cJSON *q = checked(t, cJSON_CreateIntArray(quad, 2));
    if (q && (!sim || !cJSON_AddItemToObject(sim, "quadrature", q))) {
        cJSON_Delete(q);
        t->fail = 1;
    }
    num(t, sim, "tolerance", s->tolerance);
    num(t, sim, "output_every_s", s->output_every_s);
    if (s->integrator == AV_INTEGRATOR_DYNAMIC) num(t, sim, "mass_scaling", s->mass_scaling);
    checked(t, sim ? cJSON_AddBoolToObject(sim, "error_estimate", s->error_estimate) : NULL);
    return o;
}

char *av_design_canonical_scene(const cJSON *root, const av_scene *s) {
    tree t = {0};
    cJSON *o = scene_tree(&t, root, s);
    char *text = t.fail ? NULL : canonical_text(o);
    cJSON_Delete(o);
    return text;
}

char *av_design_canonical(const cJSON *root, av_errors *e) {
    av_scene s;
    if (av_design_from_json(root, &s, e) != AV_OK) return NULL;
    char *text = av_design_canonical_scene(root, &s);
    if (!text) av_errors_add(e, "", "out of memory writing the canonical design");
    av_scene_release(&s);
    return text;
}

void av_design_key(const char *canonical, char out[65]) {
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int n = 0;
    static const char sep = '\n';
    EVP_MD_CTX *ctx = EVP_MD_CTX_new();
    out[0] = '\0';
    if (!ctx) return;
    /* The solver's version is part of the key: a new solver never serves an old result. */
    if (EVP_DigestInit_ex(ctx, EVP_sha256(), NULL) == 1 &&
        EVP_DigestUpdate(ctx, canonical, strlen(canonical)) == 1 &&
        EVP_DigestUpdate(ctx, &sep, 1) == 1 &&
        EVP_DigestUpdate(ctx, AV_SOLVER_NAME, strlen(AV_SOLVER_NAME)) == 1 &&
        EVP_DigestFinal_ex(ctx, md, &n) == 1 && n == 32) {
        for (unsigned int i = 0; i < n; i++)
            snprintf(out + 2 * i, 3, "%02x", md[i]);
    }
    EVP_MD_CTX_free(ctx);
}
