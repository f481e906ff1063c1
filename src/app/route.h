/*
 * route.h — the routing table of the HTTP API (API.md "HTTP"): method and path to handler.
 *
 * Pure: no I/O. The same table is checked against the OpenAPI document by a unit test, so
 * a route cannot be served without being documented, nor documented without being served.
 */
#ifndef AVANET_ROUTE_H
#define AVANET_ROUTE_H

#include <stdint.h>

typedef enum {
    AV_R_DESIGNS,    /* POST /api/v1/designs */
    AV_R_VALIDATE,   /* POST /api/v1/validate */
    AV_R_JOBS,       /* GET /api/v1/jobs */
    AV_R_JOB,        /* GET /api/v1/jobs/{id} */
    AV_R_JOB_CANCEL, /* DELETE /api/v1/jobs/{id} */
    AV_R_JOB_RESULT, /* GET /api/v1/jobs/{id}/result */
    AV_R_MATERIAL,   /* POST /api/v1/material */
    AV_R_EXAMPLES,   /* GET /api/v1/examples */
    AV_R_OPENAPI,    /* GET /api/v1/openapi.json */
    AV_R_HEALTH,     /* GET /api/v1/health */
    AV_R_METRICS,    /* GET /metrics */
    AV_R_INDEX,      /* GET / */
    AV_R_STATIC,     /* GET /{file}: any other path outside /api/ */
    /* parameter studies (sweeps.h); {id} is a sweep id, in av_route_hit.job */
    AV_R_SWEEPS_SUBMIT, /* POST /api/v1/sweeps */
    AV_R_SWEEPS,        /* GET /api/v1/sweeps */
    AV_R_SWEEP,         /* GET /api/v1/sweeps/{id} */
    AV_R_SWEEP_CANCEL,  /* DELETE /api/v1/sweeps/{id} */
    AV_R_SWEEP_TABLE    /* GET /api/v1/sweeps/{id}/table */
} av_route_id;

typedef struct av_route {
    const char *method;  /**< "GET", "POST", "DELETE" (GET also answers HEAD) */
    const char *pattern; /**< OpenAPI path template: "{id}" a job id, "{file}" a web path */
    av_route_id id;
} av_route;

/** The table, and its length. */
extern const av_route av_routes[];
extern const int av_n_routes;

/** What av_route_match() found. */
typedef struct av_route_match_t {
    av_route_id id;
    int64_t job;    /**< the {id} of the path, 0 when none */
    char allow[64]; /**< for 405: the methods the path accepts, "GET, HEAD" style */
} av_route_hit;

/**
 * Route method + path (the path without its query). Returns 200 and fills hit, 405 when
 * the path exists with other methods (hit->allow says which), or 404.
 */
int av_route_match(const char *method, const char *path, av_route_hit *hit);

#endif
