/*
 * cmd_sweep.c — `avanet sweep`: a parameter study on this machine, or spread over a batch
 * engine (API.md "Sweeps", docs/sweeps.md).
 *
 *   avanet sweep SWEEP.json [-o TABLE] [--threads N] [--quiet]
 *       solves every variant here, N at a time (default: the cores online), and writes
 *       the table (CSV; JSON when TABLE ends in ".json") to TABLE or stdout;
 *   avanet sweep SWEEP.json --emit DIR
 *       writes DIR/variant-NNNN.json, one design per variant, and the manifest
 *       DIR/sweep.json (the study and, per variant, its design and result file names);
 *   avanet sweep --collect DIR [-o TABLE]
 *       builds the table from DIR/variant-NNNN.result.json, written by
 *       `avanet run DIR/variant-NNNN.json -o DIR/variant-NNNN.result.json` on any machine.
 *
 * Every variant is checked before anything runs or is written. The three give the same
 * table for the same study (the row's status is the result's). Collecting checks that each
 * result is of its variant (its design_sha256 is the variant's key: the same design and
 * solver version); one that is not is "stale", one absent "missing". Exit 0 when every
 * variant ended ok, 1 when one was unstable, 2 bad input, 3 when a variant failed or has no
 * usable result, or on an I/O error; the table is written in every case but 2.
 */
#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "avanet/design.h"
#include "avanet/sweep.h"
#include "commands.h"

#define MANIFEST "sweep.json"
#define MANIFEST_SCHEMA "avanet.sweep/1"

const av_command_help av_help_sweep = {
    .name = "sweep",
    .synopsis = "SWEEP.json [-o TABLE] [--threads N] [--quiet] | SWEEP.json --emit DIR | "
                "--collect DIR [-o TABLE]",
    .summary = "Run a parameter study, or emit its variants and collect their results",
    .description =
        "SWEEP.json is {\"name\", \"base\": DESIGN, \"vary\": [{\"path\", \"values\"}], "
        "\"combine\"}\n"
        "(docs/sweeps.md). Every variant is validated before any runs. The table (CSV, or\n"
        "JSON when TABLE ends in .json) has one row per variant: each varied path, then the\n"
        "headline figures with their units. Exit 0 when every variant is \"ok\", 1 when one\n"
        "is \"unstable\", 2 for a bad study, 3 when one failed, is missing or stale.\n",
    .options =
        (const av_option[]){
            {"-o", "TABLE", "write the table there instead of to stdout"},
            {"--threads", "N", "variants solved at once (1-256; default: the cores)"},
            {"--quiet", NULL, "no progress lines on stderr"},
            {"--emit", "DIR", "write one design file per variant and a manifest into DIR"},
            {"--collect", "DIR", "build the table from DIR's manifest and result files"},
            {0},
        },
};

/* What each variant came to. */
typedef struct outcome {
    char key[65];
    char *design;    /* the variant's text (runs and --emit) */
    char status[16]; /* "ok", "unstable", "failed", "missing", "stale" */
    cJSON *summary;  /* the result's summary, NULL when none */
} outcome;

typedef struct study {
    av_sweep sw;
    outcome *out;
} study;

static void study_free(study *st) {
    for (int i = 0; st->out && i < st->sw.n_variants; i++) {
        free(st->out[i].design);
        cJSON_Delete(st->out[i].summary);
    }
    free(st->out);
    av_sweep_release(&st->sw);
}

/* Bad input as on `avanet validate`: the error document on stdout, exit 2. */
static int bad_input(const av_errors *e, const char *code, int variant) {
    cJSON *doc = av_errors_to_json(e);
    cJSON *err = cJSON_AddObjectToObject(doc, "error");
    cJSON_AddStringToObject(err, "code", code);
    cJSON_AddStringToObject(err, "message", av_errors_first_message(e));
    cJSON_AddStringToObject(err, "path", av_errors_first_path(e));
    if (variant >= 0) cJSON_AddNumberToObject(err, "variant", variant);
    char *text = cJSON_Print(doc);
    if (text) puts(text);
    free(text);
    cJSON_Delete(doc);
    return AV_EXIT_INPUT;
}

/* Read a study from spec and check every variant into st. Returns an exit code. */
static int study_read(const cJSON *spec, study *st) {
    av_errors e;
    int code = AV_EXIT_OK;
    memset(st, 0, sizeof *st);
    av_errors_init(&e);
    int rc = av_sweep_from_json(spec, &st->sw, &e);
    if (rc != AV_OK) {
        code = rc == AV_EINPUT ? bad_input(&e, "invalid_sweep", -1) : AV_EXIT_INTERNAL;
        goto cleanup;
    }
    if (!(st->out = calloc((size_t)st->sw.n_variants, sizeof *st->out))) {
        code = AV_EXIT_INTERNAL;
        goto cleanup;
    }
    for (int i = 0; i < st->sw.n_variants && code == AV_EXIT_OK; i++) {
        cJSON *d = NULL;
        double cost;
        rc = av_sweep_variant_check(&st->sw, i, &d, st->out[i].key, &cost, &e);
        if (rc == AV_EINPUT)
            code = bad_input(&e, "invalid_variant", i);
        else if (rc != AV_OK || !(st->out[i].design = cJSON_Print(d)))
            code = AV_EXIT_INTERNAL;
        cJSON_Delete(d);
    }
cleanup:
    if (code == AV_EXIT_INTERNAL) fputs("avanet sweep: out of memory\n", stderr);
    av_errors_free(&e);
    return code;
}

/* A JSON file into a tree; NULL (said on stderr) when it is missing or not JSON. */
static cJSON *read_json(const char *path, int quiet_if_missing) {
    size_t len = 0;
    char *text = av_read_file(path, &len);
    if (!text) {
        if (!(quiet_if_missing && errno == ENOENT))
            fprintf(stderr, "avanet sweep: cannot read %s: %s\n", path, strerror(errno));
        return NULL;
    }
    av_errors e;
    av_errors_init(&e);
    cJSON *root = av_json_parse(text, len, &e);
    if (!root) fprintf(stderr, "avanet sweep: %s: %s\n", path, av_errors_first_message(&e));
    av_errors_free(&e);
    free(text);
    return root;
}

/* Write text to path ("-" or NULL: stdout). Returns 1 when written. */
static int save(const char *path, const char *text) {
    int to_stdout = !path || strcmp(path, "-") == 0;
    FILE *f = to_stdout ? stdout : fopen(path, "wb");
    int ok = f && text && fputs(text, f) >= 0;
    if (f && !to_stdout) ok = fclose(f) == 0 && ok;
    if (!ok)
        fprintf(stderr, "avanet sweep: cannot write %s: %s\n", to_stdout ? "stdout" : path,
                text ? strerror(errno) : "out of memory");
    return ok;
}

/* Keep what the table needs of a result: its status and summary. */
static void take_result(outcome *o, cJSON *result) {
    const cJSON *st = cJSON_GetObjectItemCaseSensitive(result, "status");
    snprintf(o->status, sizeof o->status, "%s", cJSON_IsString(st) ? st->valuestring : "failed");
    o->summary = cJSON_DetachItemFromObjectCaseSensitive(result, "summary");
}

/* Write the table of st to path; returns the exit code the outcomes make. */
static int table(study *st, const char *path) {
    int n = st->sw.n_variants, code = AV_EXIT_OK, ok = 1;
    av_sweep_row *rows = calloc((size_t)n, sizeof *rows);
    cJSON *paths = av_sweep_paths(&st->sw);
    for (int i = 0; rows && i < n; i++) {
        const outcome *o = &st->out[i];
        rows[i] = (av_sweep_row){i, av_sweep_values(&st->sw, i), o->status, o->summary, 0};
        ok = ok && rows[i].values;
        if (strcmp(o->status, "unstable") == 0 && code == AV_EXIT_OK) code = AV_EXIT_UNSTABLE;
        if (strcmp(o->status, "ok") != 0 && strcmp(o->status, "unstable") != 0)
            code = AV_EXIT_INTERNAL;
    }
    av_sweep_table t = {paths, rows, n, 0};
    size_t len = path ? strlen(path) : 0;
    int json = len > 5 && strcmp(path + len - 5, ".json") == 0;
    char *text = NULL;
    if (rows && paths && ok && json) {
        cJSON *j = av_sweep_table_json(&t);
        text = j ? cJSON_Print(j) : NULL;
        cJSON_Delete(j);
    } else if (rows && paths && ok) {
        text = av_sweep_table_csv(&t);
    }
    if (!save(path, text)) code = AV_EXIT_INTERNAL;
    for (int i = 0; rows && i < n; i++)
        cJSON_Delete((cJSON *)rows[i].values);
    free(rows);
    free(text);
    cJSON_Delete(paths);
    return code;
}

/* ---- solving here ----------------------------------------------------------------------- */

typedef struct pool {
    study *st;
    pthread_mutex_t lock;
    int next, done, quiet;
} pool;

static void *worker(void *arg) {
    pool *p = arg;
    for (;;) {
        pthread_mutex_lock(&p->lock);
        int i = p->next < p->st->sw.n_variants ? p->next++ : -1;
        pthread_mutex_unlock(&p->lock);
        if (i < 0) return NULL;
        outcome *o = &p->st->out[i];
        av_errors e;
        av_errors_init(&e);
        cJSON *result = NULL;
        int rc = av_run_json(o->design, strlen(o->design), NULL, &result, &e);
        /* Through its text, as `avanet run` writes it and the service stores it: cJSON
         * prints 15 significant digits when they read back within an epsilon, so the
         * figures of a collected table are those of the text, not of the solver. */
        char *text = rc == AV_OK && result ? cJSON_PrintUnformatted(result) : NULL;
        cJSON_Delete(result);
        result = text ? cJSON_Parse(text) : NULL;
        free(text);
        if (result)
            take_result(o, result);
        else
            snprintf(o->status, sizeof o->status, "failed");
        pthread_mutex_lock(&p->lock);
        int done = ++p->done;
        if (rc != AV_OK)
            fprintf(stderr, "avanet sweep: variant %d: %s\n", i,
                    e.count ? av_errors_first_message(&e) : "the run failed");
        if (!p->quiet)
            fprintf(stderr, "avanet sweep: variant %d %s (%d of %d done)\n", i, o->status, done,
                    p->st->sw.n_variants);
        pthread_mutex_unlock(&p->lock);
        cJSON_Delete(result);
        av_errors_free(&e);
    }
}

static int run_here(study *st, int threads, int quiet, const char *out_path) {
    pool p = {.st = st, .quiet = quiet};
    pthread_t *t = calloc((size_t)threads, sizeof *t);
    int started = 0;
    if (!t) return AV_EXIT_INTERNAL;
    pthread_mutex_init(&p.lock, NULL);
    for (; started < threads && started < st->sw.n_variants; started++)
        if (pthread_create(&t[started], NULL, worker, &p) != 0) break;
    if (started == 0) worker(&p); /* no thread could start: solve them in this one */
    for (int i = 0; i < started; i++)
        pthread_join(t[i], NULL);
    pthread_mutex_destroy(&p.lock);
    free(t);
    return table(st, out_path);
}

/* ---- spreading over a batch engine ------------------------------------------------------ */

static void variant_file(char *out, size_t n, int i, const char *suffix) {
    snprintf(out, n, "variant-%04d%s", i, suffix);
}

static int emit(study *st, const cJSON *spec, const char *dir) {
    char name[64], path[4096];
    if (mkdir(dir, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "avanet sweep: cannot create %s: %s\n", dir, strerror(errno));
        return AV_EXIT_INTERNAL;
    }
    cJSON *manifest = cJSON_CreateObject();
    cJSON_AddStringToObject(manifest, "schema", MANIFEST_SCHEMA);
    cJSON_AddItemToObject(manifest, "sweep", cJSON_Duplicate(spec, 1));
    cJSON *list = cJSON_AddArrayToObject(manifest, "variants");
    int ok = list != NULL;
    for (int i = 0; ok && i < st->sw.n_variants; i++) {
        cJSON *v = cJSON_CreateObject();
        cJSON_AddItemToArray(list, v);
        cJSON_AddNumberToObject(v, "index", i);
        cJSON_AddItemToObject(v, "values", av_sweep_values(&st->sw, i));
        cJSON_AddStringToObject(v, "key", st->out[i].key);
        variant_file(name, sizeof name, i, ".json");
        cJSON_AddStringToObject(v, "design", name);
        snprintf(path, sizeof path, "%s/%s", dir, name);
        ok = save(path, st->out[i].design);
        variant_file(name, sizeof name, i, ".result.json");
        cJSON_AddStringToObject(v, "result", name);
    }
    char *text = ok ? cJSON_Print(manifest) : NULL;
    snprintf(path, sizeof path, "%s/%s", dir, MANIFEST);
    ok = ok && save(path, text);
    free(text);
    cJSON_Delete(manifest);
    if (ok)
        fprintf(stderr, "avanet sweep: %d designs and %s written to %s\n", st->sw.n_variants,
                MANIFEST, dir);
    return ok ? AV_EXIT_OK : AV_EXIT_INTERNAL;
}

/* Read one variant's result file into o. */
static void collect_one(const char *dir, int i, outcome *o) {
    char name[64], path[4096];
    variant_file(name, sizeof name, i, ".result.json");
    snprintf(path, sizeof path, "%s/%s", dir, name);
    cJSON *result = read_json(path, 1);
    const cJSON *sha = cJSON_GetObjectItemCaseSensitive(result, "design_sha256");
    if (!result) {
        snprintf(o->status, sizeof o->status, "missing");
        fprintf(stderr, "avanet sweep: variant %d: no result %s\n", i, path);
    } else if (!cJSON_IsString(sha) || strcmp(sha->valuestring, o->key) != 0) {
        snprintf(o->status, sizeof o->status, "stale");
        fprintf(stderr,
                "avanet sweep: variant %d: %s is the result of another design or solver "
                "version; run it again\n",
                i, path);
    } else {
        take_result(o, result);
    }
    cJSON_Delete(result);
}

static int collect(const char *dir, const char *out_path) {
    char path[4096];
    study st = {0};
    snprintf(path, sizeof path, "%s/%s", dir, MANIFEST);
    cJSON *manifest = read_json(path, 0);
    if (!manifest) return AV_EXIT_INPUT;
    const cJSON *schema = cJSON_GetObjectItemCaseSensitive(manifest, "schema");
    const cJSON *spec = cJSON_GetObjectItemCaseSensitive(manifest, "sweep");
    int code;
    if (!cJSON_IsString(schema) || strcmp(schema->valuestring, MANIFEST_SCHEMA) != 0 || !spec) {
        fprintf(stderr, "avanet sweep: %s is not a manifest of `avanet sweep --emit` (%s)\n", path,
                MANIFEST_SCHEMA);
        code = AV_EXIT_INPUT;
    } else if ((code = study_read(spec, &st)) == AV_EXIT_OK) {
        for (int i = 0; i < st.sw.n_variants; i++)
            collect_one(dir, i, &st.out[i]);
        code = table(&st, out_path);
    }
    study_free(&st);
    cJSON_Delete(manifest);
    return code;
}

int av_cmd_sweep(int argc, char **argv) {
    const char *spec_path = NULL, *out_path = NULL, *emit_dir = NULL, *collect_dir = NULL;
    int threads = 0, quiet = 0, bad = 0;
    for (int i = 1; i < argc && !bad; i++) {
        const char *a = argv[i];
        int has_value = i + 1 < argc;
        if (strcmp(a, "-o") == 0 && has_value)
            out_path = argv[++i];
        else if (strcmp(a, "--emit") == 0 && has_value)
            emit_dir = argv[++i];
        else if (strcmp(a, "--collect") == 0 && has_value)
            collect_dir = argv[++i];
        else if (strcmp(a, "--threads") == 0 && has_value) {
            char *end = NULL;
            long n = strtol(argv[++i], &end, 10);
            bad = *end || n < 1 || n > 256;
            threads = (int)n;
        } else if (strcmp(a, "--quiet") == 0)
            quiet = 1;
        else if (!spec_path && (a[0] != '-' || strcmp(a, "-") == 0))
            spec_path = a;
        else
            bad = 1;
    }
    /* exactly one of: a study to run or emit, a directory to collect */
    if (bad) return av_usage_error(&av_help_sweep, "an option without its value, or unknown");
    if (!spec_path == !collect_dir)
        return av_usage_error(&av_help_sweep, "give a study file or --collect DIR, not both");
    if (emit_dir && (collect_dir || out_path))
        return av_usage_error(&av_help_sweep, "--emit takes a study file and no -o");
    if (collect_dir) return collect(collect_dir, out_path);
    if (threads == 0) {
        long cores = sysconf(_SC_NPROCESSORS_ONLN);
        threads = cores > 0 ? (int)cores : 1;
    }
    cJSON *spec = read_json(spec_path, 0);
    if (!spec) return AV_EXIT_INPUT;
    study st;
    int code = study_read(spec, &st);
    if (code == AV_EXIT_OK)
        code = emit_dir ? emit(&st, spec, emit_dir) : run_here(&st, threads, quiet, out_path);
    study_free(&st);
    cJSON_Delete(spec);
    return code;
}
