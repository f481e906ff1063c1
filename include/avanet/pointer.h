/*
 * pointer.h — JSON Pointers (RFC 6901) into cJSON trees: look a value up, or set one.
 *
 * Setting is strict, as a parameter study needs it (API.md "Sweeps"): every token but the
 * last must name a member or element that exists, and the last must name a member of an
 * object (replaced, or added when absent) or an element of an array that exists (replaced).
 * A pointer past the end of an array, "-" (RFC 6902's "append") and an empty pointer (the
 * whole document) are errors, never a silent no-op or an append.
 */
#ifndef AVANET_POINTER_H
#define AVANET_POINTER_H

#include <cjson/cJSON.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/**
 * The value pointer designates in root (borrowed), or NULL when it designates nothing or
 * is malformed. The empty pointer designates root.
 */
const cJSON *av_pointer_get(const cJSON *root, const char *pointer);

/**
 * Whether pointer can be set in root under the rules above, without changing root.
 * Returns 0, or -1 with the reason in why (why_len bytes, NUL-terminated; it names the
 * token that fails and, for an array, its length).
 */
int av_pointer_check(const cJSON *root, const char *pointer, char *why, size_t why_len);

/**
 * Set the value pointer designates in root to value, which root then owns. Returns 0, or
 * -1 with the reason in why (as av_pointer_check()); on -1 root is unchanged and value
 * is still the caller's.
 */
int av_pointer_set(cJSON *root, const char *pointer, cJSON *value, char *why, size_t why_len);

#ifdef __cplusplus
}
#endif
#endif
