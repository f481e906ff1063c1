/*
 * fuzz_design.c — libFuzzer target for the design parser and validator: any bytes go
 * through av_json_parse, av_design_from_json, av_design_cost_s and av_design_canonical,
 * as a POST body would.
 *
 * Besides memory and undefined-behaviour errors (the sanitizers), it traps when a contract
 * breaks: a refused design must carry at least one error with a message and a JSON Pointer
 * path; an accepted design must have a canonical form that is itself valid and canonical
 * (a second pass gives the same text), else equal designs could get different cache keys.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "avanet/design.h"

static void check_errors(const av_errors *e) {
    if (e->count <= 0 || !e->list) __builtin_trap();
    const char *path = av_errors_first_path(e), *msg = av_errors_first_message(e);
    if (!path || (path[0] != '\0' && path[0] != '/')) __builtin_trap();
    if (!msg || !msg[0]) __builtin_trap();
}

/* canon is accepted and canonicalises to itself. */
static void check_canonical(const char *canon) {
    av_errors e;
    av_scene scene = {0};
    av_errors_init(&e);
    cJSON *again = av_json_parse(canon, strlen(canon), &e);
    if (!again) __builtin_trap();
    if (av_design_from_json(again, &scene, &e) != AV_OK) __builtin_trap();
    av_scene_release(&scene);
    char *canon2 = av_design_canonical(again, &e);
    if (!canon2 || strcmp(canon, canon2) != 0) __builtin_trap();
    free(canon2);
    cJSON_Delete(again);
    av_errors_free(&e);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    av_errors e;
    av_scene scene = {0};
    av_errors_init(&e);
    cJSON *root = av_json_parse((const char *)data, size, &e);
    if (!root) {
        check_errors(&e);
        goto cleanup;
    }
    int rc = av_design_from_json(root, &scene, &e);
    if (rc != AV_OK) {
        check_errors(&e);
        goto cleanup;
    }
    double cost = av_design_cost_s(&scene);
    if (!(cost >= 0)) __builtin_trap();
    av_scene_release(&scene);
    char *canon = av_design_canonical(root, &e);
    if (!canon) __builtin_trap(); /* valid designs always have a canonical form */
    check_canonical(canon);
    free(canon);
cleanup:
    cJSON_Delete(root);
    av_errors_free(&e);
    return 0;
}
