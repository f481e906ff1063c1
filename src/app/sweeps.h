/*
 * sweeps.h — the HTTP handlers of parameter studies (API.md "Sweeps"), routed by api.c.
 *
 * POST /api/v1/sweeps checks the study and every variant before anything is stored or
 * queued, answers variants solved before from the cache, gives variants with one design
 * one job, and holds the study's estimated cost (the variants it must solve) against the
 * service's budget. A study's state is read from its variants' jobs at each request.
 */
#ifndef AVANET_SWEEPS_H
#define AVANET_SWEEPS_H

#include "serve.h"

/**
 * Answer a request routed to one of the studies' routes (AV_R_SWEEPS_SUBMIT ..
 * AV_R_SWEEP_TABLE in route.h); any other leaves resp untouched.
 *   POST /api/v1/sweeps: 202 {"sweep", "variants", "jobs", ...}; 400, 422, 429, 503
 *   GET /api/v1/sweeps/{id}: the study, its status, progress and one row per variant
 *   GET /api/v1/sweeps/{id}/table?format=csv|json: the table (avanet/sweep.h)
 *   DELETE /api/v1/sweeps/{id}: cancel the variants still queued (running ones finish)
 *   GET /api/v1/sweeps?limit=N: recent studies, newest first, without their variants
 */
void av_api_sweeps_handle(av_server *s, const av_request *req, av_response *resp);

#endif
