/*
 * design.h — the design JSON of API.md in and the result JSON out: the layer between
 * the solver library and the programs (CLI, HTTP service).
 */
#ifndef AVANET_DESIGN_H
#define AVANET_DESIGN_H

#include <cjson/cJSON.h>
#include <stddef.h>

#include "avanet/jsonv.h"
#include "avanet/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/**
 * Parse and validate a layer object (API.md "snowpack.layers[i]") at path into *layer.
 * Returns 1 when valid; else reports every error and returns 0.
 */
int av_layer_from_json(const cJSON *node, const char *path, av_layer *layer, av_errors *e);

/**
 * Parse and validate a whole design into *scene (presets resolved, poles sorted,
 * condition (47) checked per layer). Returns AV_OK, or AV_EINPUT with every error in e
 * (scene is then released). The caller releases the scene with av_scene_release().
 */
int av_design_from_json(const cJSON *root, av_scene *scene, av_errors *e);

/**
 * The canonical form of a valid design: defaults filled in, keys sorted, numbers in one
 * form; equal designs give equal text. Returns a string the caller frees with free(),
 * or NULL (errors in e) when the design is invalid.
 */
char *av_design_canonical(const cJSON *root, av_errors *e);

/** Estimated cost of solving a scene, in seconds of one core of the reference machine. */
double av_design_cost_s(const av_scene *scene);

/**
 * The result JSON of API.md for a solved scene. design_sha256 is the 64-hex digest of the
 * canonical design (may be NULL). Returns a new object (cJSON_Delete) or NULL on ENOMEM.
 */
cJSON *av_result_to_json(const av_scene *scene, const av_result *r, const char *design_sha256);

/** SHA-256 of canonical design text + solver version, as 64 lowercase hex + NUL. */
void av_design_key(const char *canonical, char out[65]);

/**
 * Parse, validate, solve and write one design. On AV_OK *result is the result JSON
 * (status ok or unstable inside). On AV_EINPUT errors are in e. AV_ECANCEL when hooks
 * asked to stop. Other codes: internal failure (message in e at path "").
 */
int av_run_json(const char *text, size_t len, const av_hooks *hooks, cJSON **result, av_errors *e);

#ifdef __cplusplus
}
#endif
#endif
