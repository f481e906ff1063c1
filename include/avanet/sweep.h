/*
 * sweep.h — parameter studies (API.md "Sweeps"): a base design, the JSON Pointers to vary
 * with their values, combined as a product or a zip and expanded into variant designs;
 * and the table of a study, one row per variant with its values and headline figures.
 *
 * Pure: no I/O, no threads. The HTTP service (src/app/sweeps.c) and `avanet sweep`
 * (src/app/cmd_sweep.c) both build on it, so they expand the same variants in the same
 * order and write the same tables.
 *
 * The request:
 *   { "name": "snow height", "base": { …design… },
 *     "vary": [ { "path": "/snowpack/layers/0/thickness_m", "values": [1.0, 1.5, 2.0] } ],
 *     "combine": "product" | "zip" }
 * "product" (the default) takes every combination, the first path varying slowest (as
 * nested loops in the order of "vary"); "zip" takes the i-th value of every path for
 * variant i, and needs lists of one length. Paths follow avanet/pointer.h: each must be
 * settable in the base (a missing array element is an error), no path may repeat or lie
 * inside another. A variant is the base with its values set; its name stays the base's,
 * so that a variant and the same design submitted alone share one cache key.
 */
#ifndef AVANET_SWEEP_H
#define AVANET_SWEEP_H

#include <cjson/cJSON.h>
#include <stdint.h>

#include "avanet/jsonv.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AV_SWEEP_MAX_VARIANTS 1000 /**< variants of one study */
#define AV_SWEEP_MAX_VARY 16       /**< varied paths of one study */
#define AV_SWEEP_NAME_LEN 200      /**< bytes of "name" */

typedef enum { AV_COMBINE_PRODUCT = 0, AV_COMBINE_ZIP = 1 } av_combine;

/** A study read from its request; everything borrowed points into spec. */
typedef struct av_sweep {
    cJSON *spec;      /**< owned copy of the request */
    const char *name; /**< "" when none */
    const cJSON *base;
    int n_vary;
    const char *paths[AV_SWEEP_MAX_VARY];
    const cJSON *values[AV_SWEEP_MAX_VARY]; /**< the "values" arrays */
    int n_values[AV_SWEEP_MAX_VARY];
    av_combine combine;
    int n_variants; /**< 1 to AV_SWEEP_MAX_VARIANTS */
} av_sweep;

/**
 * Read and check a request (the shape above; the variants themselves are checked by
 * av_sweep_variant_check()). Returns AV_OK with *s filled (release it), AV_EINPUT with
 * every error in e (paths into the request, e.g. "/vary/1/path"), or AV_ENOMEM.
 */
int av_sweep_from_json(const cJSON *spec, av_sweep *s, av_errors *e);
/** Free what s owns and zero it. */
void av_sweep_release(av_sweep *s);

/** The value of varied path k in variant i (borrowed from s->spec). */
const cJSON *av_sweep_value(const av_sweep *s, int i, int k);
/** The values of variant i, one per varied path in order: a new array, NULL on ENOMEM. */
cJSON *av_sweep_values(const av_sweep *s, int i);
/** The varied paths as a new JSON array of strings, NULL on ENOMEM. */
cJSON *av_sweep_paths(const av_sweep *s);

/**
 * Variant i as a new design tree (the caller deletes it), or NULL with the reason in e at
 * the varied path ("variant 3: …").
 */
cJSON *av_sweep_variant(const av_sweep *s, int i, av_errors *e);

/**
 * Variant i as a validated design: *design the tree (owned by the caller), key the cache
 * key of its canonical form (avanet/design.h av_design_key), *cost_s its cost estimate
 * (av_design_cost_s). Returns AV_OK, or AV_EINPUT / AV_ENOMEM with the errors in e, whose
 * paths are the design's fields (the message starts "variant i (path = value, …): ").
 */
int av_sweep_variant_check(const av_sweep *s, int i, cJSON **design, char key[65], double *cost_s,
                           av_errors *e);

/** One row of a study's table. Borrowed. */
typedef struct av_sweep_row {
    int index;
    const cJSON *values;  /**< array: the row's value of each varied path */
    const char *status;   /**< the result's status, or the job's while it has none */
    const cJSON *summary; /**< the result's "summary", NULL while there is none */
    int64_t job;          /**< the service's job (written when the table has a job column) */
} av_sweep_row;

/** A study's table: paths[n_paths] as in the request, rows[n_rows]. Borrowed. */
typedef struct av_sweep_table {
    const cJSON *paths; /**< array of the varied paths (strings) */
    const av_sweep_row *rows;
    int n_rows;
    int with_job; /**< a "job" column after the values */
} av_sweep_table;

/** The headline figures of the table, in column order; NULL-terminated. */
typedef struct av_sweep_figure {
    const char *column;  /**< column name, with the unit suffix of API.md */
    const char *pointer; /**< where it is in a result's "summary" */
    const char *unit;    /**< "N", "N/m", "m", "1" */
    const char *label;   /**< for people */
} av_sweep_figure;
extern const av_sweep_figure av_sweep_figures[];

/**
 * The table as CSV: a header line "index,<path>…[,job],status,<figure>…", then one line
 * per row. Numbers in their shortest round-trip spelling, a missing figure an empty field,
 * a string value quoted when it must be, any other JSON value as its compact text, quoted.
 * Returns a string the caller frees, or NULL on ENOMEM.
 */
char *av_sweep_table_csv(const av_sweep_table *t);

/**
 * The table as JSON: {"columns": [{"name", "unit", "label"}…], "rows": [[…]…]}, each
 * row's cells in column order (null for a missing figure). A new object, NULL on ENOMEM.
 */
cJSON *av_sweep_table_json(const av_sweep_table *t);

#ifdef __cplusplus
}
#endif
#endif
