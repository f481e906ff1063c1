/*
 * sweeps.c — the HTTP handlers of parameter studies (see sweeps.h; API.md "Sweeps").
 *
 * A study is stored as its varied paths and one row per variant pointing to a job
 * (sweep_store.h); each variant's job is an ordinary job (GET /api/v1/jobs/{id} and its
 * result work as for a design submitted alone). Submission order: check the study and
 * every variant, look each key up in the cache, hold the estimated cost of the rest
 * against the budget, insert the jobs, record the study, queue its jobs all at once; a
 * refusal from the queue (429, 503) removes what was inserted.
 *
 * A variant's "status" is its job's state; when the job row is gone, "done" if its figures
 * were recorded, else "missing" (counts.missing counts both). The table's
 * status column is the result's status ("ok", "unstable", "failed") once there is one.
 * The study's status: "queued" until a variant starts or ends, "running" while any waits
 * or runs, then "cancelled" if any was cancelled, else "done".
 */
#include "sweeps.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avanet/design.h"
#include "avanet/sweep.h"
#include "cache.h"
#include "sweep_store.h"

/* The store, when it keeps parameter studies (SQLite only, docs/storage.md); else answers
 * 500 or 501 and returns NULL. */
static av_cache *db_of(av_server *s, av_response *resp) {
    av_cache *db = av_cache_thread(s->cfg.db_path);
    if (!db) {
        av_api_error(resp, 500, "internal", "", "the database cannot be opened");
    } else if (!av_cache_sqlite(db)) {
        av_api_error(resp, 501, "not_implemented", "",
                     "parameter studies need the SQLite store; this daemon uses %s",
                     av_cache_storage(db));
        db = NULL;
    }
    return db;
}

/* 422 with every error in e (the first one's path); variant >= 0 names the variant. */
static void reject(av_response *resp, const char *code, const av_errors *e, int variant) {
    cJSON *root = cJSON_CreateObject();
    cJSON *err = cJSON_AddObjectToObject(root, "error");
    cJSON_AddStringToObject(err, "code", code);
    cJSON_AddStringToObject(err, "message", av_errors_first_message(e));
    cJSON_AddStringToObject(err, "path", av_errors_first_path(e));
    if (variant >= 0) cJSON_AddNumberToObject(err, "variant", variant);
    if (e->list) cJSON_AddItemToObject(root, "errors", cJSON_Duplicate(e->list, 1));
    av_api_reply_json(resp, 422, root);
}

/* ---- submission ----------------------------------------------------------------------- */

typedef struct planned {
    char *design; /* the variant's text */
    char *values; /* JSON array of its values */
    char key[65];
    int same_as; /* an earlier variant with the same design, or -1 */
    int cached;
    av_job_state state; /* a cached variant's: the state its stored result ends a job in */
    char *message;      /* and that result's message, or NULL */
    int64_t job;        /* 0 until inserted */
} planned;

typedef struct submission {
    av_sweep sw;
    planned *v;
    int64_t *queue; /* the jobs to solve */
    int n_queue, n_cached;
    double cost_s; /* of the variants to solve */
    int64_t id;    /* the study, once recorded */
} submission;

static void submission_free(submission *u) {
    for (int i = 0; u->v && i < u->sw.n_variants; i++) {
        free(u->v[i].design);
        free(u->v[i].values);
        free(u->v[i].message);
    }
    free(u->v);
    free(u->queue);
    av_sweep_release(&u->sw);
}

/* Remove the jobs and the study a refused submission inserted. */
static void undo(av_cache *db, submission *u) {
    if (u->id) av_sweep_store_delete(db, u->id);
    for (int i = 0; i < u->sw.n_variants; i++)
        if (u->v[i].same_as < 0 && u->v[i].job) av_cache_job_delete(db, u->v[i].job);
}

/* Check variant i and plan its job. Returns 0, or answers (422, 500) and returns -1. */
static int plan(av_cache *db, submission *u, int i, av_response *resp) {
    av_errors e;
    cJSON *design = NULL;
    double cost = 0;
    planned *p = &u->v[i];
    av_errors_init(&e);
    int rc = av_sweep_variant_check(&u->sw, i, &design, p->key, &cost, &e);
    if (rc == AV_EINPUT) {
        reject(resp, "invalid_variant", &e, i);
    } else if (rc != AV_OK) {
        av_api_error(resp, 500, "internal", "", "out of memory checking variant %d", i);
    } else {
        cJSON *values = av_sweep_values(&u->sw, i);
        p->design = cJSON_PrintUnformatted(design);
        p->values = values ? cJSON_PrintUnformatted(values) : NULL;
        cJSON_Delete(values);
        if (!p->design || !p->values) rc = AV_ENOMEM;
        p->same_as = -1;
        for (int j = 0; j < i && p->same_as < 0; j++)
            if (strcmp(u->v[j].key, p->key) == 0) p->same_as = j;
        if (rc == AV_OK && p->same_as < 0) {
            int has = av_cache_result_state(db, p->key, &p->state, &p->message);
            if (has < 0) rc = AV_ENOMEM;
            p->cached = has == 1;
            if (!p->cached) u->cost_s += cost;
        }
        if (rc != AV_OK) av_api_error(resp, 500, "internal", "", "variant %d cannot be planned", i);
    }
    cJSON_Delete(design);
    av_errors_free(&e);
    return rc == AV_OK ? 0 : -1;
}

/* Insert the jobs and record the study. Returns 0, or answers 500 and returns -1. */
static int store(av_cache *db, submission *u, av_response *resp) {
    int n = u->sw.n_variants, rc = 0;
    char name[AV_SWEEP_NAME_LEN + 32];
    for (int i = 0; i < n && rc == 0; i++) {
        planned *p = &u->v[i];
        if (p->same_as >= 0) {
            p->job = u->v[p->same_as].job;
            continue;
        }
        snprintf(name, sizeof name, "%s [%d]", u->sw.name[0] ? u->sw.name : "sweep", i);
        av_job_new job = {p->key,
                          name,
                          p->cached ? NULL : p->design,
                          p->cached ? p->state : AV_JOB_QUEUED,
                          p->cached,
                          p->message};
        rc = av_cache_job_insert(db, &job, &p->job);
        if (rc == 0 && p->cached) u->n_cached++;
        if (rc == 0 && !p->cached) u->queue[u->n_queue++] = p->job;
    }
    av_sweep_var *vars = rc == 0 ? calloc((size_t)n, sizeof *vars) : NULL;
    cJSON *paths = vars ? av_sweep_paths(&u->sw) : NULL;
    char *paths_text = paths ? cJSON_PrintUnformatted(paths) : NULL;
    cJSON_Delete(paths);
    if (paths_text) {
        for (int i = 0; i < n; i++)
            vars[i] = (av_sweep_var){.index = i, .job = u->v[i].job, .values = u->v[i].values};
        av_sweep_rec rec = {.name = (char *)u->sw.name,
                            .paths = paths_text,
                            .combine = u->sw.combine == AV_COMBINE_ZIP ? "zip" : "product",
                            .variants = n};
        rc = av_sweep_store_insert(db, &rec, vars, n, &u->id);
        if (rc != 0) u->id = 0;
    } else {
        rc = -1;
    }
    free(paths_text);
    free(vars); /* its strings belong to u */
    if (rc != 0) av_api_error(resp, 500, "internal", "", "the study cannot be stored");
    return rc;
}

static void refused(av_server *s, int rc, av_response *resp) {
    av_jobs_stats st;
    av_jobs_stats_get(s->jobs, &st);
    if (rc == AV_SUBMIT_FULL)
        av_api_error(resp, 429, "queue_full", "",
                     "%d jobs are waiting (the limit); retry when one has started", st.queue_depth);
    else if (rc == AV_SUBMIT_STOPPING)
        av_api_error(resp, 503, "shutting_down", "", "the service is shutting down");
    else
        av_api_error(resp, 500, "internal", "", "out of memory");
}

static void av_api_sweep_submit(av_server *s, const av_request *req, av_response *resp) {
    av_errors e;
    submission u = {0};
    av_cache *db = NULL;
    av_errors_init(&e);
    cJSON *root = av_json_parse(req->body ? req->body : "", req->body_len, &e);
    if (!root) {
        av_api_error(resp, 400, "malformed_json", "", "%s",
                     e.count ? av_errors_first_message(&e) : "the body is not JSON");
        goto cleanup;
    }
    int rc = av_sweep_from_json(root, &u.sw, &e);
    if (rc != AV_OK) {
        if (rc == AV_EINPUT)
            reject(resp, "invalid_sweep", &e, -1);
        else
            av_api_error(resp, 500, "internal", "", "out of memory");
        goto cleanup;
    }
    int n = u.sw.n_variants;
    if (!(db = db_of(s, resp))) goto cleanup;
    u.v = calloc((size_t)n, sizeof *u.v);
    u.queue = calloc((size_t)n, sizeof *u.queue);
    if (!u.v || !u.queue) {
        av_api_error(resp, 500, "internal", "", "out of memory");
        goto cleanup;
    }
    for (int i = 0; i < n; i++)
        if (plan(db, &u, i, resp) != 0) goto cleanup;
    if (!(u.cost_s <= s->cfg.budget_s)) {
        av_api_error(resp, 422, "too_expensive", "",
                     "the variants to solve are estimated at %.3g s together, over the budget "
                     "of %.3g s (--budget-s); %d variants, %d of them new",
                     u.cost_s, s->cfg.budget_s, n, n - u.n_cached);
        goto cleanup;
    }
    if (store(db, &u, resp) != 0) {
        undo(db, &u);
        goto cleanup;
    }
    rc = u.n_queue ? av_jobs_submit_all(s->jobs, u.queue, u.n_queue) : AV_SUBMIT_OK;
    if (rc != AV_SUBMIT_OK) {
        undo(db, &u);
        refused(s, rc, resp);
        goto cleanup;
    }
    atomic_fetch_add(&s->cache_hits, u.n_cached);
    atomic_fetch_add(&s->cache_misses, u.n_queue);
    cJSON *out = cJSON_CreateObject();
    cJSON_AddNumberToObject(out, "sweep", (double)u.id);
    cJSON_AddStringToObject(out, "name", u.sw.name);
    cJSON_AddNumberToObject(out, "variants", n);
    cJSON *jobs = cJSON_AddArrayToObject(out, "jobs");
    for (int i = 0; i < n; i++)
        cJSON_AddItemToArray(jobs, cJSON_CreateNumber((double)u.v[i].job));
    cJSON_AddNumberToObject(out, "queued", u.n_queue);
    cJSON_AddNumberToObject(out, "cached", u.n_cached);
    cJSON_AddNumberToObject(out, "estimated_cost_s", u.cost_s);
    cJSON_AddStringToObject(out, "status", u.n_queue ? "queued" : "done");
    snprintf(resp->location, sizeof resp->location, "/api/v1/sweeps/%lld", (long long)u.id);
    av_api_reply_json(resp, 202, out);
cleanup:
    submission_free(&u);
    cJSON_Delete(root);
    av_errors_free(&e);
}

/* ---- reading a study ------------------------------------------------------------------ */

enum { MISSING = -1 }; /* a variant whose job row is gone */

typedef struct view {
    av_sweep_rec rec;
    av_sweep_var *vars;
    int n;
    int *state;       /* av_job_state of each variant's job, or MISSING */
    double *progress; /* 0..1 */
    cJSON *paths;     /* the varied paths */
    int counts[AV_JOB_NSTATES + 1], missing;
    double progress_all;
} view;

static void view_free(view *w) {
    av_sweep_rec_free(&w->rec);
    av_sweep_vars_free(w->vars, w->n);
    free(w->state);
    free(w->progress);
    cJSON_Delete(w->paths);
    memset(w, 0, sizeof *w);
}

/* Read the outcome and summary of a finished variant's result into v (marked fresh). */
static void read_outcome(av_cache *db, const char *key, av_sweep_var *v) {
    char *text = NULL;
    if (av_cache_result_get(db, key, &text) != 1) return;
    cJSON *r = cJSON_Parse(text);
    free(text);
    const cJSON *st = cJSON_GetObjectItemCaseSensitive(r, "status");
    const cJSON *sum = cJSON_GetObjectItemCaseSensitive(r, "summary");
    if (cJSON_IsString(st) && cJSON_IsObject(sum)) {
        v->outcome = strdup(st->valuestring);
        v->summary = cJSON_PrintUnformatted(sum);
        v->fresh = v->outcome && v->summary;
    }
    cJSON_Delete(r);
}

/* The variants' jobs: state, progress, and the outcomes not yet recorded. */
static int read_jobs(av_server *s, av_cache *db, view *w) {
    for (int i = 0; i < w->n; i++) {
        av_sweep_var *v = &w->vars[i];
        av_job_row row;
        int rc = av_cache_job_get(db, v->job, &row);
        if (rc < 0) return -1;
        w->state[i] = rc == 1 ? (int)row.state : MISSING;
        if (rc == 1 && row.state == AV_JOB_DONE && !v->outcome) read_outcome(db, row.key, v);
        if (rc == 1) av_job_row_free(&row);
        double eta = 0;
        int st = w->state[i];
        w->progress[i] = st == AV_JOB_QUEUED ? 0.0 : 1.0;
        if (st == AV_JOB_RUNNING && !av_jobs_progress(s->jobs, v->job, &w->progress[i], &eta))
            w->progress[i] = 0.0;
        if (st == MISSING)
            w->missing++;
        else
            w->counts[st]++;
        w->progress_all += w->progress[i] / w->n;
    }
    /* Not recording them only costs a re-read next time (the error is logged). */
    av_sweep_store_outcomes(db, w->rec.id, w->vars, w->n);
    return 0;
}

/* Load study id into *w; answers 404 or 500 and returns 0 when it cannot. */
static int load(av_server *s, int64_t id, av_response *resp, view *w) {
    memset(w, 0, sizeof *w);
    av_cache *db = db_of(s, resp);
    if (!db) return 0;
    int rc = av_sweep_store_get(db, id, &w->rec);
    if (rc == 0) {
        av_api_error(resp, 404, "not_found", "", "no sweep %lld", (long long)id);
        return 0;
    }
    if (rc == 1 && av_sweep_store_variants(db, id, &w->vars, &w->n) == 0 &&
        (w->state = calloc((size_t)w->n + 1, sizeof *w->state)) &&
        (w->progress = calloc((size_t)w->n + 1, sizeof *w->progress)) &&
        (w->paths = cJSON_Parse(w->rec.paths)) && read_jobs(s, db, w) == 0)
        return 1;
    av_api_error(resp, 500, "internal", "", "sweep %lld cannot be read", (long long)id);
    view_free(w);
    return 0;
}

static const char *variant_status(const view *w, int i) {
    if (w->state[i] != MISSING) return av_job_state_name((av_job_state)w->state[i]);
    return w->vars[i].outcome ? "done" : "missing";
}

static const char *sweep_status(const view *w) {
    const int *c = w->counts;
    int waiting = c[AV_JOB_QUEUED] + c[AV_JOB_RUNNING];
    if (waiting == w->n) return c[AV_JOB_RUNNING] ? "running" : "queued";
    if (waiting) return "running";
    return c[AV_JOB_CANCELLED] ? "cancelled" : "done";
}

/* The study without its variants (the list) or with them. */
static cJSON *sweep_json(const view *w, int with_variants) {
    cJSON *o = cJSON_CreateObject();
    cJSON_AddNumberToObject(o, "sweep", (double)w->rec.id);
    cJSON_AddStringToObject(o, "name", w->rec.name);
    cJSON_AddStringToObject(o, "combine", w->rec.combine);
    cJSON_AddItemToObject(o, "paths", cJSON_Duplicate(w->paths, 1));
    cJSON_AddNumberToObject(o, "created_s", w->rec.created_s);
    cJSON_AddStringToObject(o, "status", sweep_status(w));
    cJSON_AddNumberToObject(o, "progress", w->progress_all);
    cJSON_AddNumberToObject(o, "variants", w->n);
    cJSON *counts = cJSON_AddObjectToObject(o, "counts");
    for (int st = 0; st < AV_JOB_NSTATES; st++)
        cJSON_AddNumberToObject(counts, av_job_state_name((av_job_state)st), w->counts[st]);
    cJSON_AddNumberToObject(counts, "missing", w->missing);
    if (!with_variants) return o;
    cJSON *list = cJSON_AddArrayToObject(o, "variants");
    for (int i = 0; i < w->n; i++) {
        const av_sweep_var *v = &w->vars[i];
        cJSON *row = cJSON_CreateObject();
        cJSON_AddItemToArray(list, row);
        cJSON_AddNumberToObject(row, "index", v->index);
        cJSON *values = cJSON_AddObjectToObject(row, "values");
        cJSON *vals = cJSON_Parse(v->values);
        const cJSON *p = w->paths ? w->paths->child : NULL;
        for (cJSON *x = vals ? vals->child : NULL; p && x; p = p->next, x = x->next)
            cJSON_AddItemToObject(values, p->valuestring, cJSON_Duplicate(x, 1));
        cJSON_Delete(vals);
        cJSON_AddNumberToObject(row, "job", (double)v->job);
        cJSON_AddStringToObject(row, "status", variant_status(w, i));
        cJSON_AddNumberToObject(row, "progress", w->progress[i]);
        if (v->outcome)
            cJSON_AddStringToObject(row, "result_status", v->outcome);
        else
            cJSON_AddNullToObject(row, "result_status");
        cJSON *sum = v->summary ? cJSON_Parse(v->summary) : NULL;
        cJSON_AddItemToObject(row, "summary", sum ? sum : cJSON_CreateNull());
    }
    return o;
}

static void av_api_sweep_get(av_server *s, const av_request *req, av_response *resp) {
    view w;
    if (!load(s, req->hit.job, resp, &w)) return;
    av_api_reply_json(resp, 200, sweep_json(&w, 1));
    view_free(&w);
}

static void av_api_sweep_table(av_server *s, const av_request *req, av_response *resp) {
    const char *format = req->format ? req->format : "json";
    int csv = strcmp(format, "csv") == 0;
    if (!csv && strcmp(format, "json") != 0) {
        av_api_error(resp, 400, "bad_query", "", "format must be json or csv");
        return;
    }
    view w;
    if (!load(s, req->hit.job, resp, &w)) return;
    av_sweep_row *rows = calloc((size_t)w.n + 1, sizeof *rows);
    cJSON **values = calloc((size_t)w.n + 1, sizeof *values);
    cJSON **sums = calloc((size_t)w.n + 1, sizeof *sums);
    int ok = rows && values && sums;
    for (int i = 0; ok && i < w.n; i++) {
        const av_sweep_var *v = &w.vars[i];
        values[i] = cJSON_Parse(v->values);
        sums[i] = v->summary ? cJSON_Parse(v->summary) : NULL;
        rows[i] = (av_sweep_row){v->index, values[i],
                                 v->outcome ? v->outcome : variant_status(&w, i), sums[i], v->job};
    }
    av_sweep_table t = {w.paths, rows, w.n, 1};
    if (ok && csv) {
        char *text = av_sweep_table_csv(&t);
        if (text) {
            resp->status = 200;
            resp->type = "text/csv; charset=utf-8";
            resp->body = text;
            resp->len = strlen(text);
            snprintf(resp->disposition, sizeof resp->disposition,
                     "attachment; filename=\"avanet-sweep-%lld.csv\"", (long long)w.rec.id);
        }
        ok = text != NULL;
    } else if (ok) {
        av_api_reply_json(resp, 200, av_sweep_table_json(&t));
    }
    if (!ok) av_api_error(resp, 500, "internal", "", "out of memory");
    for (int i = 0; values && sums && i < w.n; i++) {
        cJSON_Delete(values[i]);
        cJSON_Delete(sums[i]);
    }
    free(rows);
    free(values);
    free(sums);
    view_free(&w);
}

static void av_api_sweep_cancel(av_server *s, const av_request *req, av_response *resp) {
    view w;
    if (!load(s, req->hit.job, resp, &w)) return;
    av_cache *db = av_cache_thread(s->cfg.db_path);
    int cancelled = 0;
    char note[64];
    snprintf(note, sizeof note, "cancelled with sweep %lld", (long long)w.rec.id);
    for (int i = 0; i < w.n; i++) {
        int64_t job = w.vars[i].job;
        int seen = 0;
        for (int j = 0; j < i && !seen; j++)
            seen = w.vars[j].job == job;
        if (seen || w.state[i] != AV_JOB_QUEUED) continue;
        /* A job a worker claimed since it was read is told to stop at its first step. */
        if (av_jobs_cancel(s->jobs, job) == AV_CANCEL_SIGNALLED ||
            av_cache_job_move(db, job, AV_JOB_QUEUED, AV_JOB_CANCELLED, 0.0, note) == 1)
            cancelled++;
    }
    int64_t id = w.rec.id;
    int running = w.counts[AV_JOB_RUNNING];
    view_free(&w);
    if (!cancelled) {
        av_api_error(resp, 409, "conflict", "",
                     "sweep %lld has no variant waiting to run (%d running, which finish)",
                     (long long)id, running);
        return;
    }
    if (!load(s, id, resp, &w)) return;
    cJSON *o = sweep_json(&w, 1);
    cJSON_AddNumberToObject(o, "cancelled", cancelled);
    av_api_reply_json(resp, 200, o);
    view_free(&w);
}

static void av_api_sweeps_list(av_server *s, const av_request *req, av_response *resp) {
    long limit = 20;
    if (!av_api_limit(req, resp, 100, &limit)) return;
    int64_t ids[100];
    int n = 0;
    av_cache *db = db_of(s, resp);
    if (!db) return;
    if (av_sweep_store_recent(db, (int)limit, ids, &n) != 0) {
        av_api_error(resp, 500, "internal", "", "the sweeps cannot be read");
        return;
    }
    cJSON *out = cJSON_CreateObject();
    cJSON *list = cJSON_AddArrayToObject(out, "sweeps");
    for (int i = 0; i < n; i++) {
        view w;
        if (!load(s, ids[i], resp, &w)) {
            cJSON_Delete(out);
            return;
        }
        cJSON_AddItemToArray(list, sweep_json(&w, 0));
        view_free(&w);
    }
    av_api_reply_json(resp, 200, out);
}

typedef void (*handler)(av_server *s, const av_request *req, av_response *resp);

static const struct {
    av_route_id id;
    handler fn;
} routes[] = {
    {AV_R_SWEEPS_SUBMIT, av_api_sweep_submit},
    {AV_R_SWEEPS, av_api_sweeps_list},
    {AV_R_SWEEP, av_api_sweep_get},
    {AV_R_SWEEP_CANCEL, av_api_sweep_cancel},
    {AV_R_SWEEP_TABLE, av_api_sweep_table},
};

void av_api_sweeps_handle(av_server *s, const av_request *req, av_response *resp) {
    for (size_t i = 0; i < sizeof routes / sizeof routes[0]; i++)
        if (routes[i].id == req->hit.id) routes[i].fn(s, req, resp);
}
