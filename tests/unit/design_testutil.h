/*
 * design_testutil.h — reading test data files for the design, result and export tests
 * (paths are relative to the repository root, where the tests run).
 */
#ifndef AVANET_DESIGN_TESTUTIL_H
#define AVANET_DESIGN_TESTUTIL_H

#include <stdio.h>
#include <stdlib.h>

#include "avanet/design.h"

/* Whole file as a NUL-terminated string (free()), or NULL. */
static inline char *tu_slurp(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = n >= 0 ? malloc((size_t)n + 1) : NULL;
    if (buf && fread(buf, 1, (size_t)n, f) != (size_t)n) {
        free(buf);
        buf = NULL;
    }
    if (buf) buf[n] = '\0';
    fclose(f);
    if (len) *len = buf ? (size_t)n : 0;
    return buf;
}

/* Parse a JSON text (errors into e); NULL when it is not JSON. */
static inline cJSON *tu_parse_text(const char *text, av_errors *e) {
    size_t n = 0;
    while (text[n])
        n++;
    return av_json_parse(text, n, e);
}

/* Parse a JSON file; NULL when missing or not JSON. */
static inline cJSON *tu_parse_file(const char *path, av_errors *e) {
    size_t len;
    char *text = tu_slurp(path, &len);
    if (!text) return NULL;
    cJSON *root = av_json_parse(text, len, e);
    free(text);
    return root;
}

/* Read a design file into s; returns av_design_from_json()'s status, or -1 when the file
 * is missing or not JSON. Errors go to e. */
static inline int tu_load_scene(const char *path, av_scene *s, av_errors *e) {
    cJSON *root = tu_parse_file(path, e);
    if (!root) return -1;
    int rc = av_design_from_json(root, s, e);
    cJSON_Delete(root);
    return rc;
}

#endif
