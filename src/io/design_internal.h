/*
 * design_internal.h — what the design reader, the canonical writer and the run driver
 * share inside src/io (not a public interface).
 */
#ifndef AVANET_DESIGN_INTERNAL_H
#define AVANET_DESIGN_INTERNAL_H

#include <cjson/cJSON.h>

#include "avanet/scene.h"

/* Names of the enumerations, in the order of their enum values, NULL-terminated. */
extern const char *const av_sides_names[];
extern const char *const av_class_names[];
extern const char *const av_accuracy_names[];
extern const char *const av_integrator_names[];
extern const char *const av_stencil_names[];

/** The panels of the "row" layout (2 n_poles - 1 of them in *n); free() the array. */
av_panel *av_design_row_panels(const av_scene *s, int *n);

/** Upper estimate of the number of net nodes of a scene (0 without a net). */
double av_design_net_nodes(const av_scene *s);

/**
 * Canonical text of a design already read into s (root gives the name). A string the
 * caller frees, or NULL on ENOMEM.
 */
char *av_design_canonical_scene(const cJSON *root, const av_scene *s);

#endif
