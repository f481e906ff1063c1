/*
 * route.c — matching of request paths against the routing table (see route.h).
 */
#include "route.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const av_route av_routes[] = {
    {"POST", "/api/v1/designs", AV_R_DESIGNS},
    {"POST", "/api/v1/validate", AV_R_VALIDATE},
    {"GET", "/api/v1/jobs", AV_R_JOBS},
    {"GET", "/api/v1/jobs/{id}", AV_R_JOB},
    {"DELETE", "/api/v1/jobs/{id}", AV_R_JOB_CANCEL},
    {"GET", "/api/v1/jobs/{id}/result", AV_R_JOB_RESULT},
    {"POST", "/api/v1/material", AV_R_MATERIAL},
    {"GET", "/api/v1/examples", AV_R_EXAMPLES},
    {"GET", "/api/v1/openapi.json", AV_R_OPENAPI},
    {"GET", "/api/v1/health", AV_R_HEALTH},
    {"POST", "/api/v1/sweeps", AV_R_SWEEPS_SUBMIT},
    {"GET", "/api/v1/sweeps", AV_R_SWEEPS},
    {"GET", "/api/v1/sweeps/{id}", AV_R_SWEEP},
    {"DELETE", "/api/v1/sweeps/{id}", AV_R_SWEEP_CANCEL},
    {"GET", "/api/v1/sweeps/{id}/table", AV_R_SWEEP_TABLE},
    {"GET", "/metrics", AV_R_METRICS},
    {"GET", "/", AV_R_INDEX},
    {"GET", "/{file}", AV_R_STATIC},
};
const int av_n_routes = (int)(sizeof av_routes / sizeof av_routes[0]);

/* A job id: 1 to 18 decimal digits (fits int64), not 0. */
static int parse_id(const char *s, size_t n, int64_t *out) {
    if (n == 0 || n > 18) return 0;
    int64_t v = 0;
    for (size_t i = 0; i < n; i++) {
        if (s[i] < '0' || s[i] > '9') return 0;
        v = v * 10 + (s[i] - '0');
    }
    *out = v;
    return v > 0;
}

/* Web paths are everything the API and the metrics do not claim. */
static int is_web_path(const char *path) {
    return path[0] == '/' && path[1] != '\0' && strncmp(path, "/api/", 5) != 0 &&
           strcmp(path, "/api") != 0 && strcmp(path, "/metrics") != 0;
}

static int path_matches(const char *pattern, const char *path, int64_t *job) {
    if (strcmp(pattern, "/{file}") == 0) return is_web_path(path);
    const char *p = pattern, *s = path;
    while (*p && *s) {
        if (strncmp(p, "{id}", 4) == 0) {
            size_t n = strcspn(s, "/");
            if (!parse_id(s, n, job)) return 0;
            p += 4;
            s += n;
        } else if (*p++ != *s++) {
            return 0;
        }
    }
    return *p == '\0' && *s == '\0';
}

static int method_is(const char *route_method, const char *method) {
    return strcmp(route_method, method) == 0 ||
           (strcmp(method, "HEAD") == 0 && strcmp(route_method, "GET") == 0);
}

int av_route_match(const char *method, const char *path, av_route_hit *hit) {
    int path_known = 0;
    memset(hit, 0, sizeof *hit);
    for (int i = 0; i < av_n_routes; i++) {
        int64_t job = 0;
        if (!path_matches(av_routes[i].pattern, path, &job)) continue;
        if (method_is(av_routes[i].method, method)) {
            hit->id = av_routes[i].id;
            hit->job = job;
            hit->allow[0] = '\0';
            return 200;
        }
        size_t n = strlen(hit->allow);
        const char *m = av_routes[i].method;
        snprintf(hit->allow + n, sizeof hit->allow - n, "%s%s%s", n ? ", " : "", m,
                 strcmp(m, "GET") == 0 ? ", HEAD" : "");
        path_known = 1;
    }
    return path_known ? 405 : 404;
}
