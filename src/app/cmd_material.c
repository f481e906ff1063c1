/*
 * cmd_material.c — `avanet material RVE.json`: the constitutive driver of API.md
 * "Material point". Output JSON on stdout; exit 0, 2 (bad input: the error object on
 * stdout), or 3 (the file cannot be read, or the run failed for lack of memory).
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avanet/jsonv.h"
#include "avanet/material_io.h"
#include "commands.h"

/* {"error": {"code", "message", "path"}, "errors": [...]} of the first error. */
static void print_input_errors(const av_errors *e) {
    cJSON *root = cJSON_CreateObject();
    cJSON *err = root ? cJSON_AddObjectToObject(root, "error") : NULL;
    char *text = NULL;
    if (!err) goto cleanup;
    cJSON_AddStringToObject(err, "code", "invalid_input");
    cJSON_AddStringToObject(err, "message", av_errors_first_message(e));
    cJSON_AddStringToObject(err, "path", av_errors_first_path(e));
    cJSON_AddItemToObject(root, "errors", cJSON_Duplicate(e->list, 1));
    text = cJSON_Print(root);
    if (text) printf("%s\n", text);
cleanup:
    free(text);
    cJSON_Delete(root);
}

const av_command_help av_help_material = {
    .name = "material",
    .synopsis = "RVE.json",
    .summary = "Drive one snow material point along a strain path (API.md \"Material point\")",
    .description =
        "RVE.json holds a layer, a quadrature and a shear-strain path (see\n"
        "cases/material/example_rve.json); the RVE's size, its matrix (27) and the shear\n"
        "stresses and bond fraction at each step go to stdout as JSON. At most 10^6 steps\n"
        "and steps x n_theta x n_mu <= 2e8.\n"
        "RVE.json may be - for standard input. Exit 2 for bad input (the error as JSON).\n",
    .options = (const av_option[]){{0}},
};

int av_cmd_material(int argc, char **argv) {
    int rc = AV_EXIT_OK;
    size_t len = 0;
    char *buf = NULL, *text = NULL;
    cJSON *req = NULL, *out = NULL;
    av_errors e;
    av_errors_init(&e);
    if (argc != 2) {
        rc = argc < 2 ? av_usage_error(&av_help_material, "no RVE file given")
                      : av_usage_error(&av_help_material, "one RVE file, not %d", argc - 1);
        goto cleanup;
    }
    buf = av_read_file(argv[1], &len);
    if (!buf) {
        fprintf(stderr, "avanet material: cannot read %s: %s\n", argv[1], strerror(errno));
        rc = AV_EXIT_INTERNAL;
        goto cleanup;
    }
    req = av_json_parse(buf, len, &e);
    if (req) out = av_material_run(req, &e);
    if (!out) {
        /* the driver reports a lack of memory at the root with no input error before it */
        int nomem = e.count > 0 && strncmp(av_errors_first_message(&e), "out of memory", 13) == 0;
        print_input_errors(&e);
        rc = nomem ? AV_EXIT_INTERNAL : AV_EXIT_INPUT;
        goto cleanup;
    }
    text = cJSON_PrintUnformatted(out);
    if (!text || printf("%s\n", text) < 0 || fflush(stdout) != 0) rc = AV_EXIT_INTERNAL;
cleanup:
    free(text);
    cJSON_Delete(out);
    cJSON_Delete(req);
    free(buf);
    av_errors_free(&e);
    return rc;
}
