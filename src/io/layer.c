/*
 * layer.c — strict reading of one snow layer object (API.md "snowpack.layers[i]",
 * also the "layer" of the material-point driver) into an av_layer.
 *
 * Ranges (each stated in the error message) are those of seasonal snow and of ice bonds,
 * wide enough for any engineering study and narrow enough to catch unit mistakes:
 *   thickness_m       > 0 and <= 20 (m)
 *   density_kg_m3     >= 50 and <= 915 (the ice density of the model: beta0 and (36))
 *   coordination      > 0 and <= 16 (bonds per grain)
 *   grain_diameter_m  >= 1e-5 and <= 0.05 (m)
 *   ice.young_pa      >= 1e3 and <= 1e12 (Pa)
 *   ice.viscosity_pa_s  >= 1e3 and <= 1e20 (Pa s), or null: purely elastic bonds
 *   ice.exponent      >= 0.2 and <= 10; optional, default 1 (linear Maxwell bonds)
 *   ice.failure_stress_pa  > 0 and <= 1e10 (Pa), or null: bonds never fail
 *   fabric            optional, default {"phi_density": "uniform"}
 *   fabric.phi_density  "uniform" or {"cos2_anisotropy": a} with -1 < a < 1
 * viscosity_pa_s and failure_stress_pa are required (null is the explicit way to leave
 * the effect out), so that a forgotten parameter never silently changes the physics.
 */
#include <math.h>
#include <string.h>

#include "avanet/design.h"
#include "avanet/law.h"

/* A number that may be null: a wrong type is told what null means. */
static void read_nullable(av_errors *e, const cJSON *node, const char *path, const char *key,
                          const av_jv_range *range, const char *null_means, double *out) {
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(node, key);
    if (v && !cJSON_IsNull(v) && !cJSON_IsNumber(v)) {
        char p[AV_PATH_MAX];
        av_path_key(p, path, key);
        av_errors_add(e, p, "must be a number %s %g and <= %g, or null (%s)",
                      (range->flags & AV_JV_MIN_EXCL) ? ">" : ">=", range->min, range->max,
                      null_means);
        return;
    }
    av_jv_number(e, node, path, key, range, out);
}

static int read_ice(const cJSON *node, const char *path, av_ice *ice, av_errors *e) {
    static const char *const keys[] = {"young_pa", "viscosity_pa_s", "exponent",
                                       "failure_stress_pa", NULL};
    static const av_jv_range young = {1e3, 1e12, AV_JV_REQUIRED, 0, 0};
    static const av_jv_range viscosity = {1e3, 1e20, AV_JV_REQUIRED | AV_JV_NULLABLE, 0, INFINITY};
    static const av_jv_range exponent = {0.2, 10.0, 0, 1.0, 0};
    static const av_jv_range failure = {0, 1e10, AV_JV_REQUIRED | AV_JV_NULLABLE | AV_JV_MIN_EXCL,
                                        0, INFINITY};
    int before = e->count;
    if (!av_jv_object(e, node, path, keys)) return 0;
    av_jv_number(e, node, path, "young_pa", &young, &ice->young_pa);
    read_nullable(e, node, path, "viscosity_pa_s", &viscosity, "purely elastic bonds",
                  &ice->viscosity_pa_s);
    av_jv_number(e, node, path, "exponent", &exponent, &ice->exponent);
    read_nullable(e, node, path, "failure_stress_pa", &failure, "bonds that never fail",
                  &ice->failure_stress_pa);
    return e->count == before;
}

static int read_fabric(const cJSON *node, const char *path, double *a, av_errors *e) {
    static const char *const keys[] = {"phi_density", NULL};
    static const char *const aniso_keys[] = {"cos2_anisotropy", NULL};
    static const av_jv_range aniso = {-1.0, 1.0, AV_JV_REQUIRED | AV_JV_MIN_EXCL | AV_JV_MAX_EXCL,
                                      0, 0};
    int before = e->count;
    *a = 0.0;
    if (!av_jv_object(e, node, path, keys)) return 0;
    const cJSON *density = cJSON_GetObjectItemCaseSensitive(node, "phi_density");
    char p[AV_PATH_MAX];
    av_path_key(p, path, "phi_density");
    if (!density) return e->count == before;
    if (cJSON_IsString(density)) {
        if (strcmp(density->valuestring, "uniform") != 0)
            av_errors_add(e, p, "must be \"uniform\" or {\"cos2_anisotropy\": a} with -1 < a < 1");
    } else if (cJSON_IsObject(density)) {
        if (av_jv_object(e, density, p, aniso_keys))
            av_jv_number(e, density, p, "cos2_anisotropy", &aniso, a);
    } else {
        av_errors_add(e, p, "must be \"uniform\" or {\"cos2_anisotropy\": a} with -1 < a < 1");
    }
    return e->count == before;
}

int av_layer_from_json(const cJSON *node, const char *path, av_layer *layer, av_errors *e) {
    static const char *const keys[] = {
        "thickness_m", "density_kg_m3", "coordination", "grain_diameter_m", "ice", "fabric", NULL};
    static const av_jv_range thickness = {0, 20.0, AV_JV_REQUIRED | AV_JV_MIN_EXCL, 0, 0};
    static const av_jv_range density = {50.0, AV_RHO_ICE_KG_M3, AV_JV_REQUIRED, 0, 0};
    static const av_jv_range coordination = {0, 16.0, AV_JV_REQUIRED | AV_JV_MIN_EXCL, 0, 0};
    static const av_jv_range grain = {1e-5, 0.05, AV_JV_REQUIRED, 0, 0};
    int before = e->count;
    memset(layer, 0, sizeof *layer);
    layer->ice.exponent = 1.0;
    if (!av_jv_object(e, node, path, keys)) return 0;
    av_jv_number(e, node, path, "thickness_m", &thickness, &layer->thickness_m);
    av_jv_number(e, node, path, "density_kg_m3", &density, &layer->density_kg_m3);
    av_jv_number(e, node, path, "coordination", &coordination, &layer->coordination);
    av_jv_number(e, node, path, "grain_diameter_m", &grain, &layer->grain_diameter_m);
    char p[AV_PATH_MAX];
    av_path_key(p, path, "ice");
    const cJSON *ice = cJSON_GetObjectItemCaseSensitive(node, "ice");
    if (ice)
        read_ice(ice, p, &layer->ice, e);
    else
        av_errors_add(e, p,
                      "is required (an object with young_pa, viscosity_pa_s, exponent, "
                      "failure_stress_pa)");
    const cJSON *fabric = cJSON_GetObjectItemCaseSensitive(node, "fabric");
    av_path_key(p, path, "fabric");
    if (fabric) read_fabric(fabric, p, &layer->fabric_a, e);
    return e->count == before;
}
