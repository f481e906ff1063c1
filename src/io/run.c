/*
 * run.c — one design from text to result JSON (av_run_json, avanet/design.h): parse,
 * validate, solve (the solver adds the classic comparison), then, when
 * simulation.error_estimate asks for it and the run is ok, the companion solve of the
 * error estimate (io/estimate.c), write. Shared by `avanet run` and the service's workers.
 */
#include "avanet/design.h"

#include <stdio.h>
#include <stdlib.h>

#include "design_internal.h"

int av_run_json(const char *text, size_t len, const av_hooks *hooks, cJSON **result, av_errors *e) {
    int rc = AV_OK;
    char *canonical = NULL;
    av_scene scene = {0};
    av_result r = {0};
    *result = NULL;
    cJSON *root = av_json_parse(text, len, e);
    if (!root) return AV_EINPUT;
    rc = av_design_from_json(root, &scene, e);
    if (rc != AV_OK) goto cleanup;
    canonical = av_design_canonical_scene(root, &scene);
    if (!canonical) {
        rc = AV_ENOMEM;
        av_errors_add(e, "", "out of memory writing the canonical design");
        goto cleanup;
    }
    char key[65];
    av_design_key(canonical, key);
    /* with an error estimate the run is followed by its companion (io/estimate.c); the
     * hooks see one progress over both, shared by their predicted costs */
    av_estimate est = {0};
    av_share phase[2];
    double share = 1.0;
    if (scene.error_estimate) {
        av_scene alone = scene, companion = av_estimate_companion(&scene);
        alone.error_estimate = 0; /* the run's own cost */
        double run_s = av_design_cost_s(&alone), comp_s = av_design_cost_s(&companion);
        share = run_s > 0 ? run_s / (run_s + comp_s) : 1.0;
    }
    rc = av_solve(&scene, scene.error_estimate ? av_share_hooks(&phase[0], hooks, share, 0) : hooks,
                  &r);
    if (rc == AV_OK && r.status == AV_STATUS_OK && scene.error_estimate) {
        char why[AV_MESSAGE_LEN];
        rc = av_estimate_errors(&scene, &r, av_share_hooks(&phase[1], hooks, share, 1), &est, why,
                                sizeof why);
        if (rc == AV_OK && !est.ok && r.n_messages < AV_MAX_MESSAGES)
            snprintf(r.messages[r.n_messages++], AV_MESSAGE_LEN, "%s", why);
        if (rc == AV_ENOMEM) av_errors_add(e, "", "out of memory in the error estimate");
        if (rc != AV_OK) goto cleanup;
    }
    if (rc == AV_EINPUT) {
        /* the scene passed validation but could not be built: the solver says why */
        for (int i = 0; i < r.n_messages && i < AV_MAX_MESSAGES; i++)
            av_errors_add(e, "", "%s", r.messages[i]);
        if (r.n_messages == 0) av_errors_add(e, "", "the solver could not build this scene");
        goto cleanup;
    }
    if (rc == AV_ECANCEL) goto cleanup;
    if (rc != AV_OK) {
        av_errors_add(e, "", "internal error %d in the solver%s%s", rc, r.n_messages ? ": " : "",
                      r.n_messages ? r.messages[0] : "");
        goto cleanup;
    }
    *result = av_result_to_json_estimated(&scene, &r, &est, key);
    if (!*result) {
        rc = AV_ENOMEM;
        av_errors_add(e, "", "out of memory writing the result");
    }
cleanup:
    av_result_release(&r);
    av_scene_release(&scene);
    free(canonical);
    cJSON_Delete(root);
    return rc;
}
