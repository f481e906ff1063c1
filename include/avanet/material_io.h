/*
 * material_io.h — the constitutive driver of API.md "Material point": one material
 * point on a prescribed strain path (avanet material, POST /api/v1/material).
 */
#ifndef AVANET_MATERIAL_IO_H
#define AVANET_MATERIAL_IO_H

#include <cjson/cJSON.h>

#include "avanet/jsonv.h"

/**
 * Run the driver on a parsed RVE request. Returns the output object of API.md (the
 * caller deletes it with cJSON_Delete), or NULL with every input error in e.
 */
cJSON *av_material_run(const cJSON *request, av_errors *e);

#endif
