/*
 * api.c — the handlers of the HTTP API (API.md "HTTP"). Handlers never solve: they
 * validate, look up the cache, queue and answer; the worker pool (jobs.c) does the work.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "avanet/design.h"
#include "avanet/export.h"
#include "avanet/material_io.h"
#include "cache.h"
#include "metrics.h"
#include "serve.h"
#include "sweeps.h"
#include "web.h"

#define JSON_TYPE "application/json"

double av_mono_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void reply_text(av_response *resp, unsigned status, const char *type, char *text) {
    resp->status = status;
    resp->type = type;
    resp->body = text;
    resp->len = text ? strlen(text) : 0;
}

/* Answer with a JSON object (deleted here); 500 when it cannot be printed. */
static void reply_json(av_response *resp, unsigned status, cJSON *obj) {
    char *text = obj ? cJSON_PrintUnformatted(obj) : NULL;
    cJSON_Delete(obj);
    if (!text) {
        av_api_error(resp, 500, "internal", "", "out of memory");
        return;
    }
    reply_text(resp, status, JSON_TYPE, text);
}

static void error_fill(av_response *resp, unsigned status, const char *code, const char *path,
                       const char *message, const av_errors *all) {
    cJSON *root = cJSON_CreateObject();
    cJSON *err = cJSON_AddObjectToObject(root, "error");
    cJSON_AddStringToObject(err, "code", code);
    cJSON_AddStringToObject(err, "message", message);
    cJSON_AddStringToObject(err, "path", path ? path : "");
    /* Validation answers carry every error, not just the first. */
    if (all && all->list) cJSON_AddItemToObject(root, "errors", cJSON_Duplicate(all->list, 1));
    char *text = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    free(resp->body);
    resp->body = NULL;
    if (!text)
        text = strdup("{\"error\":{\"code\":\"internal\",\"message\":\"out of memory\","
                      "\"path\":\"\"}}");
    reply_text(resp, status, JSON_TYPE, text);
}

void av_api_error(av_response *resp, unsigned status, const char *code, const char *path,
                  const char *fmt, ...) {
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    error_fill(resp, status, code, path, msg, NULL);
}

static void invalid(av_response *resp, const char *code, const av_errors *e) {
    error_fill(resp, 422, code, av_errors_first_path(e), av_errors_first_message(e), e);
}

/* Parse the body as JSON; on failure answer 400 and return NULL. */
static cJSON *parse_body(const av_request *req, av_response *resp) {
    av_errors e;
    av_errors_init(&e);
    cJSON *root = av_json_parse(req->body ? req->body : "", req->body_len, &e);
    if (!root)
        error_fill(resp, 400, "malformed_json", "",
                   e.count ? av_errors_first_message(&e) : "the body is not JSON", NULL);
    av_errors_free(&e);
    return root;
}

static av_cache *db_or_fail(av_server *s, av_response *resp) {
    av_cache *db = av_cache_thread(s->cfg.db_path);
    if (!db) av_api_error(resp, 500, "internal", "", "the database cannot be opened");
    return db;
}

/* Parse and validate the body as a design and estimate its cost; on failure answer 400 or
 * 422 and return NULL. The caller deletes the returned tree. */
static cJSON *read_design(const av_request *req, av_response *resp, double *cost_s) {
    av_errors e;
    av_scene scene = {0};
    av_errors_init(&e);
    cJSON *root = parse_body(req, resp);
    if (root && av_design_from_json(root, &scene, &e) != AV_OK) {
        invalid(resp, "invalid_design", &e);
        cJSON_Delete(root);
        root = NULL;
    } else if (root) {
        *cost_s = av_design_cost_s(&scene);
        av_scene_release(&scene);
    }
    av_errors_free(&e);
    return root;
}

static void submit_design(av_server *s, const av_request *req, av_response *resp) {
    av_errors e;
    char *canon = NULL, *cached = NULL;
    char key[65];
    int64_t id = 0;
    double cost = 0;
    av_errors_init(&e);
    cJSON *root = read_design(req, resp, &cost);
    if (!root) goto cleanup;
    if (!(cost <= s->cfg.budget_s)) {
        av_api_error(resp, 422, "too_expensive", "",
                     "estimated cost %.3g s exceeds the budget of %.3g s (--budget-s)", cost,
                     s->cfg.budget_s);
        goto cleanup;
    }
    if (!(canon = av_design_canonical(root, &e))) {
        invalid(resp, "invalid_design", &e);
        goto cleanup;
    }
    av_design_key(canon, key);
    av_cache *db = db_or_fail(s, resp);
    if (!db) goto cleanup;
    const cJSON *name = cJSON_GetObjectItemCaseSensitive(root, "name");
    const char *nm = cJSON_IsString(name) ? name->valuestring : "";
    int found = av_cache_result_get(db, key, &cached);
    if (found < 0) {
        av_api_error(resp, 500, "internal", "", "the cache cannot be read");
        goto cleanup;
    }
    av_job_state st = found ? AV_JOB_DONE : AV_JOB_QUEUED;
    if (av_cache_job_insert(db, key, nm, req->body, st, found, &id) != 0) {
        av_api_error(resp, 500, "internal", "", "the job cannot be stored");
        goto cleanup;
    }
    if (!found) {
        int rc = av_jobs_submit(s->jobs, id);
        if (rc != AV_SUBMIT_OK) {
            av_cache_job_delete(db, id);
            av_jobs_stats st2;
            av_jobs_stats_get(s->jobs, &st2);
            if (rc == AV_SUBMIT_FULL)
                av_api_error(resp, 429, "queue_full", "",
                             "%d jobs are waiting (the limit); retry when one has started",
                             st2.queue_depth);
            else if (rc == AV_SUBMIT_STOPPING)
                av_api_error(resp, 503, "shutting_down", "", "the service is shutting down");
            else
                av_api_error(resp, 500, "internal", "", "out of memory");
            goto cleanup;
        }
        atomic_fetch_add(&s->cache_misses, 1);
    } else {
        atomic_fetch_add(&s->cache_hits, 1);
    }
    cJSON *out = cJSON_CreateObject();
    cJSON_AddNumberToObject(out, "job", (double)id);
    cJSON_AddStringToObject(out, "status", av_job_state_name(st));
    cJSON_AddBoolToObject(out, "cached", found);
    cJSON_AddStringToObject(out, "key", key);
    snprintf(resp->location, sizeof resp->location, "/api/v1/jobs/%lld", (long long)id);
    reply_json(resp, found ? 200 : 202, out);
cleanup:
    free(canon);
    free(cached);
    cJSON_Delete(root);
    av_errors_free(&e);
}

static void validate_design(av_server *s, const av_request *req, av_response *resp) {
    double cost = 0;
    cJSON *root = read_design(req, resp, &cost);
    if (!root) return;
    cJSON_Delete(root);
    cJSON *out = cJSON_CreateObject();
    cJSON_AddBoolToObject(out, "valid", 1);
    cJSON_AddNumberToObject(out, "estimated_cost_s", cost);
    cJSON_AddNumberToObject(out, "budget_s", s->cfg.budget_s);
    reply_json(resp, 200, out);
}

static cJSON *job_json(av_server *s, const av_job_row *row) {
    double progress = row->progress, eta = row->eta_s;
    if (row->state == AV_JOB_RUNNING) av_jobs_progress(s->jobs, row->id, &progress, &eta);
    cJSON *o = cJSON_CreateObject();
    cJSON_AddNumberToObject(o, "job", (double)row->id);
    cJSON_AddStringToObject(o, "status", av_job_state_name(row->state));
    cJSON_AddNumberToObject(o, "progress", progress);
    if (eta >= 0)
        cJSON_AddNumberToObject(o, "eta_s", eta);
    else
        cJSON_AddNullToObject(o, "eta_s");
    cJSON_AddStringToObject(o, "message", row->message);
    cJSON_AddStringToObject(o, "name", row->name);
    cJSON_AddBoolToObject(o, "cached", row->cached);
    cJSON_AddStringToObject(o, "key", row->key);
    cJSON_AddNumberToObject(o, "created_s", row->created_s);
    cJSON_AddNumberToObject(o, "updated_s", row->updated_s);
    return o;
}

/* Load job req->hit.job into *row; answers 404/500 and returns 0 when it cannot. */
static int load_job(av_server *s, const av_request *req, av_response *resp, av_cache **db,
                    av_job_row *row) {
    if (!(*db = db_or_fail(s, resp))) return 0;
    int rc = av_cache_job_get(*db, req->hit.job, row);
    if (rc == 0)
        av_api_error(resp, 404, "not_found", "", "no job %lld", (long long)req->hit.job);
    else if (rc < 0)
        av_api_error(resp, 500, "internal", "", "the job cannot be read");
    return rc == 1;
}

static void get_job(av_server *s, const av_request *req, av_response *resp) {
    av_cache *db;
    av_job_row row;
    if (!load_job(s, req, resp, &db, &row)) return;
    reply_json(resp, 200, job_json(s, &row));
    av_job_row_free(&row);
}

static void cancel_job(av_server *s, const av_request *req, av_response *resp) {
    av_cache *db;
    av_job_row row;
    if (!load_job(s, req, resp, &db, &row)) return;
    int64_t id = row.id;
    unsigned status = 409;
    if (row.state == AV_JOB_QUEUED || row.state == AV_JOB_RUNNING) {
        int rc = av_jobs_cancel(s->jobs, id);
        if (rc == AV_CANCEL_SIGNALLED) {
            status = 202; /* the worker records "cancelled" at the solver's next step */
        } else if (av_cache_job_move(db, id, AV_JOB_QUEUED, AV_JOB_CANCELLED, 0.0,
                                     "cancelled on request") == 1) {
            status = 200;
        }
        av_job_row_free(&row);
        if (av_cache_job_get(db, id, &row) != 1) {
            av_api_error(resp, 500, "internal", "", "the job cannot be read");
            return;
        }
    }
    if (status == 409) {
        av_api_error(resp, 409, "conflict", "", "job %lld is already %s", (long long)id,
                     av_job_state_name(row.state));
    } else {
        cJSON *o = job_json(s, &row);
        if (status == 202) {
            cJSON_ReplaceItemInObjectCaseSensitive(
                o, "message",
                cJSON_CreateString("cancel requested: the solve stops at its "
                                   "next step"));
        }
        reply_json(resp, status, o);
    }
    av_job_row_free(&row);
}

typedef struct list_ctx {
    av_server *s;
    cJSON *array;
} list_ctx;

static void list_one(void *ctx, const av_job_row *row) {
    list_ctx *l = ctx;
    cJSON_AddItemToArray(l->array, job_json(l->s, row));
}

int av_api_limit(const av_request *req, av_response *resp, long max, long *limit) {
    if (!req->limit) return 1;
    char *end = NULL;
    long v = strtol(req->limit, &end, 10);
    if (!*req->limit || *end || v < 1 || v > max) {
        av_api_error(resp, 400, "bad_query", "", "limit must be a whole number in 1..%ld", max);
        return 0;
    }
    *limit = v;
    return 1;
}

static void list_jobs(av_server *s, const av_request *req, av_response *resp) {
    long limit = 20;
    if (!av_api_limit(req, resp, 1000, &limit)) return;
    av_cache *db = db_or_fail(s, resp);
    if (!db) return;
    cJSON *out = cJSON_CreateObject();
    list_ctx l = {s, cJSON_AddArrayToObject(out, "jobs")};
    if (av_cache_jobs_recent(db, (int)limit, list_one, &l) != 0) {
        cJSON_Delete(out);
        av_api_error(resp, 500, "internal", "", "the jobs cannot be read");
        return;
    }
    reply_json(resp, 200, out);
}

static void job_result(av_server *s, const av_request *req, av_response *resp) {
    av_cache *db;
    av_job_row row;
    char *text = NULL;
    cJSON *result = NULL;
    const char *format = req->format ? req->format : "json";
    int csv = strcmp(format, "csv") == 0, vtk = strcmp(format, "vtk") == 0;
    if (!csv && !vtk && strcmp(format, "json") != 0) {
        av_api_error(resp, 400, "bad_query", "", "format must be json, csv or vtk");
        return;
    }
    if (!load_job(s, req, resp, &db, &row)) return;
    if (row.state != AV_JOB_DONE) {
        av_api_error(resp, 409, "not_done", "", "job %lld is %s; the result exists once it is done",
                     (long long)row.id, av_job_state_name(row.state));
        goto cleanup;
    }
    if (av_cache_result_get(db, row.key, &text) != 1) {
        av_api_error(resp, 500, "internal", "", "the result of job %lld is missing",
                     (long long)row.id);
        goto cleanup;
    }
    if (!csv && !vtk) {
        reply_text(resp, 200, JSON_TYPE, text);
        text = NULL;
        goto cleanup;
    }
    result = cJSON_Parse(text);
    char *out = result ? (csv ? av_csv_all(result) : av_vtk_net(result)) : NULL;
    if (!out) {
        av_api_error(resp, 500, "internal", "", "the result cannot be exported");
        goto cleanup;
    }
    snprintf(resp->disposition, sizeof resp->disposition,
             "attachment; filename=\"avanet-job-%lld%s\"", (long long)row.id,
             csv ? ".csv" : "-net.vtk");
    reply_text(resp, 200, csv ? "text/csv; charset=utf-8" : "text/plain; charset=utf-8", out);
cleanup:
    cJSON_Delete(result);
    free(text);
    av_job_row_free(&row);
}

/*
 * The material driver runs inside the HTTP thread (it is answered at once), so while it
 * runs that thread answers nobody else. Its limits here are tighter than those of
 * `avanet material`: steps * n_theta * n_mu <= 2e6 (the bond updates, about 0.05 s of one
 * core) and 10 000 steps (the answer holds 4 x 10 001 numbers of at most 25 bytes, 1 MB;
 * the per-step work and printing take about 0.04 s). At the format's own limits, 10^6
 * steps on a 16 x 12 quadrature, one request took 5 s and answered 71 MB.
 */
static const av_material_limits http_material = {"POST /api/v1/material", 10000, 2e6};

static void material(av_server *s, const av_request *req, av_response *resp) {
    (void)s;
    av_errors e;
    av_errors_init(&e);
    cJSON *root = parse_body(req, resp);
    if (root) {
        cJSON *out = av_material_run_within(root, &http_material, &e);
        if (out)
            reply_json(resp, 200, out);
        else if (e.count)
            invalid(resp, "invalid_request", &e);
        else
            av_api_error(resp, 500, "internal", "", "the material driver failed");
    }
    cJSON_Delete(root);
    av_errors_free(&e);
}

static void health(av_server *s, const av_request *req, av_response *resp) {
    (void)req;
    av_jobs_stats st;
    av_jobs_stats_get(s->jobs, &st);
    int stopping = atomic_load(&s->stopping);
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "status", stopping ? "stopping" : "ok");
    cJSON_AddStringToObject(o, "version", AV_VERSION);
    cJSON_AddStringToObject(o, "solver", AV_SOLVER_NAME);
    cJSON_AddNumberToObject(o, "queue", st.queue_depth);
    cJSON_AddNumberToObject(o, "queue_limit", st.queue_limit);
    cJSON_AddNumberToObject(o, "workers", st.workers);
    cJSON_AddNumberToObject(o, "busy", st.busy);
    reply_json(resp, stopping ? 503 : 200, o);
}

static void metrics(av_server *s, const av_request *req, av_response *resp) {
    (void)req;
    av_metrics m = {0};
    av_jobs_stats st;
    av_cache *db = db_or_fail(s, resp);
    if (!db) return;
    if (av_cache_counts(db, m.jobs) != 0) {
        av_api_error(resp, 500, "internal", "", "the jobs cannot be counted");
        return;
    }
    av_jobs_stats_get(s->jobs, &st);
    m.queue_depth = st.queue_depth;
    m.queue_limit = st.queue_limit;
    m.workers = st.workers;
    m.busy = st.busy;
    m.solves = st.solves;
    m.solve_s = st.solve_s;
    m.cache_hits = atomic_load(&s->cache_hits);
    m.cache_misses = atomic_load(&s->cache_misses);
    for (int i = 0; i < 6; i++)
        m.responses[i] = atomic_load(&s->responses[i]);
    m.uptime_s = av_mono_s() - s->started_s;
    char *text = av_metrics_format(&m);
    if (!text)
        av_api_error(resp, 500, "internal", "", "out of memory");
    else
        reply_text(resp, 200, "text/plain; version=0.0.4; charset=utf-8", text);
}

static void web_file(av_server *s, const av_request *req, av_response *resp) {
    char rel[PATH_MAX];
    int fd = -1;
    uint64_t size = 0;
    if (!s->web_root[0] || av_web_sanitize(req->path, rel, sizeof rel) != 0 ||
        av_web_open(s->web_root, rel, &fd, &size) != 0) {
        av_api_error(resp, 404, "not_found", "", "not found");
        return;
    }
    resp->status = 200;
    resp->type = av_web_mime(rel);
    resp->fd = fd;
    resp->fd_size = size;
}

static void examples(av_server *s, const av_request *req, av_response *resp) {
    (void)req;
    reply_text(resp, 200, JSON_TYPE, strdup(s->examples ? s->examples : "{\"examples\":[]}"));
}

static void openapi(av_server *s, const av_request *req, av_response *resp) {
    (void)s;
    (void)req;
    reply_text(resp, 200, JSON_TYPE, strdup(av_openapi_text()));
}

void av_api_reply_json(av_response *resp, unsigned status, cJSON *obj) {
    reply_json(resp, status, obj);
}

typedef void (*handler)(av_server *s, const av_request *req, av_response *resp);

/* Indexed by av_route_id. */
static const handler handlers[] = {
    [AV_R_DESIGNS] = submit_design, [AV_R_VALIDATE] = validate_design,
    [AV_R_JOBS] = list_jobs,        [AV_R_JOB] = get_job,
    [AV_R_JOB_CANCEL] = cancel_job, [AV_R_JOB_RESULT] = job_result,
    [AV_R_MATERIAL] = material,     [AV_R_EXAMPLES] = examples,
    [AV_R_OPENAPI] = openapi,       [AV_R_HEALTH] = health,
    [AV_R_METRICS] = metrics,       [AV_R_INDEX] = web_file,
    [AV_R_STATIC] = web_file,
};

void av_api_handle(av_server *s, const av_request *req, av_response *resp) {
    unsigned id = (unsigned)req->hit.id;
    if (id < sizeof handlers / sizeof handlers[0] && handlers[id])
        handlers[id](s, req, resp);
    else
        av_api_sweeps_handle(s, req, resp); /* the parameter studies' routes (sweeps.c) */
    if (!resp->status) av_api_error(resp, 500, "internal", "", "no answer");
}
