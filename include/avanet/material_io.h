/*
 * material_io.h — the constitutive driver of API.md "Material point": one material
 * point on a prescribed strain path (avanet material, POST /api/v1/material).
 */
#ifndef AVANET_MATERIAL_IO_H
#define AVANET_MATERIAL_IO_H

#include <cjson/cJSON.h>

#include "avanet/jsonv.h"

/**
 * Bounds a caller puts on one run, tighter than the request format's own (which allow
 * 10^6 steps and steps * n_theta * n_mu <= 2e8: seconds of work and an answer of tens of
 * MB). The answer holds 4 series of steps + 1 numbers, so steps bounds its size; the bond
 * updates cost steps * n_theta * n_mu.
 */
typedef struct av_material_limits {
    const char *who; /**< named in the message, e.g. "POST /api/v1/material" */
    int steps_max;
    double work_max; /**< of steps * n_theta * n_mu */
} av_material_limits;

/**
 * Run the driver on a parsed RVE request. Returns the output object of API.md (the
 * caller deletes it with cJSON_Delete), or NULL with every input error in e.
 */
cJSON *av_material_run(const cJSON *request, av_errors *e);

/** The same within the caller's limits (NULL: the format's only); past one, an error at
 *  /path/steps that names the limit. */
cJSON *av_material_run_within(const cJSON *request, const av_material_limits *lim, av_errors *e);

#endif
