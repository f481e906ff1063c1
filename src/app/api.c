/*
 * api.c — the handlers of the HTTP API (API.md "HTTP"). Handlers never solve: they
 * validate, look up the cache, queue and answer; the worker pool (jobs.c) does the work.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "avanet/design.h"
#include "avanet/export.h"
#include "avanet/material_io.h"
#include "cache.h"
#include "logline.h"
#include "metrics.h"
#include "request.h"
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

/* Answer the error root (deleted here); its text, or the fixed out-of-memory error. */
static void error_reply(av_response *resp, unsigned status, cJSON *root) {
    char *text = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    free(resp->body);
    resp->body = NULL;
    if (!text)
        text = strdup("{\"error\":{\"code\":\"internal\",\"message\":\"out of memory\","
                      "\"path\":\"\"}}");
    reply_text(resp, status, JSON_TYPE, text);
}

static cJSON *error_root(const char *code, const char *path, const char *message) {
    cJSON *root = cJSON_CreateObject();
    cJSON *err = cJSON_AddObjectToObject(root, "error");
    cJSON_AddStringToObject(err, "code", code);
    cJSON_AddStringToObject(err, "message", message);
    cJSON_AddStringToObject(err, "path", path ? path : "");
    return root;
}

static void error_fill(av_response *resp, unsigned status, const char *code, const char *path,
                       const char *message, const av_errors *all) {
    cJSON *root = error_root(code, path, message);
    /* Validation answers carry every error, not just the first. */
    if (all && all->list) cJSON_AddItemToObject(root, "errors", cJSON_Duplicate(all->list, 1));
    error_reply(resp, status, root);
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

/* Answer 422 too_expensive, with the estimate and the budget beside the error, when cost is
 * over the budget; returns 1 then. */
static int over_budget(const av_server *s, double cost, av_response *resp) {
    if (cost <= s->cfg.budget_s) return 0;
    char msg[160];
    snprintf(msg, sizeof msg, "estimated cost %.3g s exceeds the budget of %.3g s (--budget-s)",
             cost, s->cfg.budget_s);
    cJSON *root = error_root("too_expensive", "", msg);
    cJSON_AddNumberToObject(root, "estimated_cost_s", cost);
    cJSON_AddNumberToObject(root, "budget_s", s->cfg.budget_s);
    error_reply(resp, 422, root);
    return 1;
}

/* The retention runs once every this many stored submissions (and at start). */
#define AV_PRUNE_EVERY 32

static void prune(av_server *s, av_cache *db) {
    int64_t removed = 0;
    if (av_cache_prune(db, s->cfg.keep_jobs, s->cfg.keep_days * 86400.0, &removed) == 0 &&
        removed > 0)
        av_log_line("retention: %lld finished job(s) removed", (long long)removed);
}

/* Whether a new solve may be stored and queued; answers 429, 503 or 507 when not. */
static int room_for_solve(av_server *s, av_cache *db, av_response *resp) {
    int64_t bytes = 0;
    int rc = av_jobs_room(s->jobs);
    if (rc == AV_SUBMIT_FULL) {
        av_jobs_stats st;
        av_jobs_stats_get(s->jobs, &st);
        av_api_error(resp, 429, "queue_full", "",
                     "%d jobs are waiting (the limit); retry when one has started", st.queue_depth);
        resp->retry_after_s = AV_RETRY_QUEUE_S;
        return 0;
    }
    if (rc == AV_SUBMIT_STOPPING) {
        av_api_error(resp, 503, "shutting_down", "", "the service is shutting down");
        resp->retry_after_s = AV_RETRY_STOPPING_S;
        return 0;
    }
    if (s->cfg.max_db_mb > 0 && av_cache_size(db, &bytes) == 0 &&
        (double)bytes > s->cfg.max_db_mb * 1048576.0) {
        prune(s, db); /* the retention may free enough */
        if (av_cache_size(db, &bytes) == 0 && (double)bytes > s->cfg.max_db_mb * 1048576.0) {
            av_api_error(resp, 507, "storage_full", "",
                         "the store holds %.1f MB, over its limit of %g MB (--max-db-mb)",
                         (double)bytes / 1048576.0, s->cfg.max_db_mb);
            resp->retry_after_s = AV_RETRY_STORAGE_S;
            return 0;
        }
    }
    return 1;
}

/* The per-client submission rate; answers 429 with Retry-After when it is exceeded. */
static int within_rate(av_server *s, const av_request *req, av_response *resp) {
    double wait =
        s->rate ? av_ratelimit_take(s->rate, req->client ? req->client : "", av_mono_s()) : 0.0;
    if (wait <= 0) return 1;
    av_api_error(resp, 429, "rate_limited", "",
                 "more than %g submissions a minute from this client (--rate-per-min); retry in "
                 "%.0f s",
                 s->cfg.rate_per_min, ceil(wait));
    resp->retry_after_s = (int)ceil(wait);
    return 0;
}

static void submit_design(av_server *s, const av_request *req, av_response *resp) {
    av_errors e;
    char *canon = NULL, *design = NULL, *message = NULL;
    char key[65];
    int64_t id = 0;
    double cost = 0;
    av_errors_init(&e);
    cJSON *root = within_rate(s, req, resp) ? read_design(req, resp, &cost) : NULL;
    if (!root || over_budget(s, cost, resp)) goto cleanup;
    if (!(canon = av_design_canonical(root, &e))) {
        invalid(resp, "invalid_design", &e);
        goto cleanup;
    }
    av_design_key(canon, key);
    av_cache *db = db_or_fail(s, resp);
    if (!db) goto cleanup;
    const cJSON *name = cJSON_GetObjectItemCaseSensitive(root, "name");
    av_job_new job = {key, cJSON_IsString(name) ? name->valuestring : "", NULL, AV_JOB_QUEUED, 0,
                      NULL};
    int found = av_cache_result_state(db, key, &job.state, &message);
    if (found < 0) {
        av_api_error(resp, 500, "internal", "", "the cache cannot be read");
        goto cleanup;
    }
    job.cached = found;
    job.message = message;
    /* The design is kept once per key, as parsed: white space and padding are not stored. */
    if (!found && (!room_for_solve(s, db, resp) || !(design = cJSON_PrintUnformatted(root)))) {
        if (!resp->status) av_api_error(resp, 500, "internal", "", "out of memory");
        goto cleanup;
    }
    job.design = design;
    if (av_cache_job_insert(db, &job, &id) != 0) {
        av_api_error(resp, 500, "internal", "", "the job cannot be stored");
        goto cleanup;
    }
    if (atomic_fetch_add(&s->submissions, 1) % AV_PRUNE_EVERY == AV_PRUNE_EVERY - 1) prune(s, db);
    if (!found) {
        int rc = av_jobs_submit(s->jobs, id);
        if (rc != AV_SUBMIT_OK) { /* the queue filled since room_for_solve() */
            av_cache_job_delete(db, id);
            av_api_error(resp,
                         rc == AV_SUBMIT_FULL       ? 429
                         : rc == AV_SUBMIT_STOPPING ? 503
                                                    : 500,
                         rc == AV_SUBMIT_NOMEM      ? "internal"
                         : rc == AV_SUBMIT_STOPPING ? "shutting_down"
                                                    : "queue_full",
                         "", "the job could not be queued; retry later");
            resp->retry_after_s = AV_RETRY_QUEUE_S;
            goto cleanup;
        }
        atomic_fetch_add(&s->cache_misses, 1);
    } else {
        atomic_fetch_add(&s->cache_hits, 1);
    }
    cJSON *out = cJSON_CreateObject();
    cJSON_AddNumberToObject(out, "job", (double)id);
    cJSON_AddStringToObject(out, "status", av_job_state_name(job.state));
    cJSON_AddBoolToObject(out, "cached", found);
    cJSON_AddStringToObject(out, "key", key);
    snprintf(resp->location, sizeof resp->location, "/api/v1/jobs/%lld", (long long)id);
    reply_json(resp, found ? 200 : 202, out);
cleanup:
    free(canon);
    free(design);
    free(message);
    cJSON_Delete(root);
    av_errors_free(&e);
}

static void validate_design(av_server *s, const av_request *req, av_response *resp) {
    double cost = 0;
    cJSON *root = read_design(req, resp, &cost);
    if (!root) return;
    cJSON_Delete(root);
    if (over_budget(s, cost, resp)) return;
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
        } else if (av_cache_shared(db) &&
                   av_cache_job_move(db, id, AV_JOB_RUNNING, AV_JOB_CANCELLED, 0.0,
                                     "cancelled on request") == 1) {
            status = 202; /* another daemon runs it: it stops when it next renews its lease */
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

/* Results never change (their key names the design and the solver version). */
#define AV_IMMUTABLE "private, max-age=31536000, immutable"

/* Answer 304 when the request's validators match those already set in resp (etag,
 * last_modified); returns 1 then. */
static int not_modified(const av_request *req, av_response *resp) {
    if (!av_http_fresh(req->if_none_match, req->if_modified_since, resp->etag, resp->last_modified))
        return 0;
    resp->status = 304;
    resp->type = NULL;
    return 1;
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
    if (!row.has_result) {
        if (row.state == AV_JOB_FAILED || row.state == AV_JOB_CANCELLED)
            av_api_error(resp, 409, "no_result", "", "job %lld ended %s without a result: %s",
                         (long long)row.id, av_job_state_name(row.state), row.message);
        else
            av_api_error(resp, 409, "not_done", "",
                         "job %lld is %s; the result exists once it is done", (long long)row.id,
                         av_job_state_name(row.state));
        goto cleanup;
    }
    snprintf(resp->etag, sizeof resp->etag, "\"%s%s\"", row.key, csv ? "-csv" : vtk ? "-vtk" : "");
    resp->cache = AV_IMMUTABLE;
    if (not_modified(req, resp)) goto cleanup;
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
    if (resp->status >= 400) {
        resp->etag[0] = '\0';
        resp->cache = NULL;
    }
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
    av_cache *db = av_cache_thread(s->cfg.db_path);
    cJSON_AddStringToObject(o, "storage", db ? av_cache_storage(db) : "unavailable");
    cJSON_AddStringToObject(o, "daemon", av_cache_daemon());
    reply_json(resp, stopping ? 503 : 200, o);
    if (stopping) resp->retry_after_s = AV_RETRY_STOPPING_S;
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
    m.solve = st.solve;
    m.cache_hits = atomic_load(&s->cache_hits);
    m.cache_misses = atomic_load(&s->cache_misses);
    int64_t codes[AV_CODE_MAX - AV_CODE_MIN + 1];
    for (int i = 0; i <= AV_CODE_MAX - AV_CODE_MIN; i++)
        codes[i] = atomic_load(&s->responses[i]);
    m.responses = codes;
    m.uptime_s = av_mono_s() - s->started_s;
    m.start_time_s = s->started_wall_s;
    m.version = AV_VERSION;
    m.storage = av_cache_storage(db);
    m.daemon = av_cache_daemon();
    char *text = av_metrics_format(&m);
    if (!text)
        av_api_error(resp, 500, "internal", "", "out of memory");
    else
        reply_text(resp, 200, "text/plain; version=0.0.4; charset=utf-8", text);
}

static void web_file(av_server *s, const av_request *req, av_response *resp) {
    char rel[PATH_MAX];
    int fd = -1;
    av_web_file f;
    if (!s->web_root[0] || av_web_sanitize(req->path, rel, sizeof rel) != 0 ||
        av_web_open(s->web_root, rel, &fd, &f) != 0) {
        av_api_error(resp, 404, "not_found", "", "not found");
        return;
    }
    /* The page's files are not versioned by name: the browser keeps them and asks each
     * time whether they changed (304 when not). */
    snprintf(resp->etag, sizeof resp->etag, "\"%llx-%llx-%llx\"", (unsigned long long)f.ino,
             (unsigned long long)f.size, (unsigned long long)f.mtime_ns);
    resp->last_modified = f.mtime_ns / 1000000000;
    resp->cache = "no-cache";
    resp->type = av_web_mime(rel);
    if (not_modified(req, resp)) {
        close(fd);
        return;
    }
    resp->status = 200;
    resp->fd = fd;
    resp->fd_size = f.size;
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
