/*
 * jsonv.h — strict reading of JSON objects with errors that name the field.
 *
 * Every error carries a JSON Pointer (RFC 6901) to the offending value and a message
 * that states the limit. Unknown keys are errors. Numbers must be finite. Used by the
 * design parser, the material-point driver and the HTTP API alike.
 */
#ifndef AVANET_JSONV_H
#define AVANET_JSONV_H

#include <cjson/cJSON.h>

#ifdef __cplusplus
extern "C" {
#endif

#define AV_PATH_MAX 256

/** A list of validation errors; count 0 means valid. */
typedef struct av_errors {
    cJSON *list; /**< array of {"path", "message"}; owned */
    int count;
} av_errors;

void av_errors_init(av_errors *e);
void av_errors_free(av_errors *e);
/** Append an error at a JSON Pointer (printf-style message). */
void av_errors_add(av_errors *e, const char *path, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/** Path of the first error, or "" when there is none. Borrowed. */
const char *av_errors_first_path(const av_errors *e);
const char *av_errors_first_message(const av_errors *e);
/** {"valid": false, "errors": [...]} — a new object the caller deletes with cJSON_Delete. */
cJSON *av_errors_to_json(const av_errors *e);

/** Write parent + "/" + escaped key into out (AV_PATH_MAX). */
void av_path_key(char *out, const char *parent, const char *key);
/** Write parent + "/" + index into out (AV_PATH_MAX). */
void av_path_index(char *out, const char *parent, int index);

/**
 * Check that node is an object whose keys are all in allowed (NULL-terminated).
 * Reports a type error or each unknown key. Returns 1 when node is an object.
 */
int av_jv_object(av_errors *e, const cJSON *node, const char *path, const char *const *allowed);

/** Flags for av_jv_number(). */
enum {
    AV_JV_REQUIRED = 1, /**< missing key is an error (else *out = def) */
    AV_JV_NULLABLE = 2, /**< null is accepted: *out = null_value */
    AV_JV_MIN_EXCL = 4, /**< value must be > min (else >= min) */
    AV_JV_MAX_EXCL = 8, /**< value must be < max (else <= max) */
    AV_JV_INTEGER = 16  /**< value must be a whole number */
};

/** Range and defaults of one number field. */
typedef struct av_jv_range {
    double min, max;
    int flags;
    double def;        /**< when absent and not required */
    double null_value; /**< when null and nullable */
} av_jv_range;

/**
 * Read obj[key] as a number in range. Returns 1 if a value was read (or defaulted),
 * 0 after reporting an error (then *out is left unchanged). Distinguish absence with
 * av_jv_has().
 */
int av_jv_number(av_errors *e, const cJSON *obj, const char *path, const char *key,
                 const av_jv_range *range, double *out);

/**
 * Read obj[key] as one of the strings in choices (NULL-terminated). *out is the index;
 * def is used when absent and not required (required: def < 0). Returns 1 or 0 as above.
 */
int av_jv_enum(av_errors *e, const cJSON *obj, const char *path, const char *key,
               const char *const *choices, int def, int *out);

/** 1 if obj has key (even with a null value). */
int av_jv_has(const cJSON *obj, const char *key);
/** 1 if obj has key with a null value. */
int av_jv_is_null(const cJSON *obj, const char *key);

/**
 * Parse a text buffer of len bytes (not necessarily NUL-terminated) as JSON, with a
 * nesting limit. On failure returns NULL and reports at path "" with the byte offset.
 */
cJSON *av_json_parse(const char *buf, size_t len, av_errors *e);

/** Maximum nesting depth accepted by av_json_parse(). */
#define AV_JSON_MAX_DEPTH 32

#ifdef __cplusplus
}
#endif
#endif
