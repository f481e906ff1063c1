/*
 * cmd_run.c — `avanet run` and `avanet validate` (API.md "Command line").
 *
 * run: DESIGN.json [-o RESULT.json] [--vtk DIR] [--csv DIR] [--quiet]. The result JSON
 * goes to stdout (or -o), progress to stderr unless --quiet; --csv writes wires.csv,
 * fixed_points.csv and poles.csv, --vtk net.vtk and snow.vtk into DIR (created if
 * missing). Exit 0 ok, 1 unstable, 2 bad input, 3 internal or I/O error (also for a
 * result with status "failed").
 * The help of both is here, next to their option parsing (usage.h).
 * validate: DESIGN.json; exit 0 with {"valid": true, "estimated_cost_s": S} (the cost
 * estimate the daemon's budget is held against), else exit 2.
 * Bad input prints {"valid": false, "error": {"code", "message", "path"}, "errors": [...]}
 * on stdout: the code is "malformed_json" when the text is not JSON, else
 * "invalid_design".
 */
#define _DEFAULT_SOURCE /* sbrk, madvise */
#include <errno.h>
#include <malloc.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "avanet/design.h"
#include "avanet/export.h"
#include "commands.h"
#include "progress.h"

static int print_json(FILE *out, const cJSON *o) {
    char *text = cJSON_Print(o);
    if (!text) return 0;
    int ok = fputs(text, out) >= 0 && fputc('\n', out) != EOF;
    free(text);
    return ok;
}

/* The error document of API.md for bad input, on stdout. */
static int report_errors(const av_errors *e, int parsed) {
    cJSON *doc = av_errors_to_json(e);
    cJSON *err = cJSON_CreateObject();
    if (!doc || !err) {
        cJSON_Delete(doc);
        cJSON_Delete(err);
        fputs("avanet: out of memory\n", stderr);
        return AV_EXIT_INTERNAL;
    }
    cJSON_AddStringToObject(err, "code", parsed ? "invalid_design" : "malformed_json");
    cJSON_AddStringToObject(err, "message", av_errors_first_message(e));
    cJSON_AddStringToObject(err, "path", av_errors_first_path(e));
    cJSON_AddItemToObject(doc, "error", err);
    int ok = print_json(stdout, doc);
    cJSON_Delete(doc);
    return ok ? AV_EXIT_INPUT : AV_EXIT_INTERNAL;
}

static char *read_design(const char *path, size_t *len) {
    char *text = av_read_file(path, len);
    if (!text) fprintf(stderr, "avanet: cannot read %s: %s\n", path, strerror(errno));
    return text;
}

/* 1 when text is JSON at all (so errors are about the design, not the syntax). */
static int is_json(const char *text, size_t len) {
    av_errors e;
    av_errors_init(&e);
    cJSON *root = av_json_parse(text, len, &e);
    av_errors_free(&e);
    cJSON_Delete(root);
    return root != NULL;
}

const av_command_help av_help_validate = {
    .name = "validate",
    .synopsis = "DESIGN.json",
    .summary = "Check a design without solving it",
    .description =
        "Exit 0 with {\"valid\": true, \"estimated_cost_s\": S} on stdout (S: the estimated\n"
        "cost in seconds of one core, which `serve --budget-s` is held against); exit 2\n"
        "with {\"valid\": false, \"error\", \"errors\"} naming each bad field by its JSON\n"
        "Pointer. DESIGN.json may be - for standard input.\n",
    .options = (const av_option[]){{0}},
};

int av_cmd_validate(int argc, char **argv) {
    if (argc < 2) return av_usage_error(&av_help_validate, "no design file given");
    if (argc > 2) return av_usage_error(&av_help_validate, "one design file, not %d", argc - 1);
    size_t len;
    char *text = read_design(argv[1], &len);
    if (!text) return AV_EXIT_INTERNAL;
    int code = AV_EXIT_OK;
    av_errors e;
    av_errors_init(&e);
    av_scene s;
    cJSON *root = av_json_parse(text, len, &e);
    int rc = root ? av_design_from_json(root, &s, &e) : AV_EINPUT;
    if (rc == AV_OK) {
        printf("{\"valid\": true, \"estimated_cost_s\": %.6g}\n", av_design_cost_s(&s));
        av_scene_release(&s);
    } else if (rc == AV_EINPUT) {
        code = report_errors(&e, root != NULL);
    } else {
        fprintf(stderr, "avanet: %s\n", av_errors_first_message(&e));
        code = AV_EXIT_INTERNAL;
    }
    cJSON_Delete(root);
    av_errors_free(&e);
    free(text);
    return code;
}

static int write_text(const char *dir, const char *name, char *text) {
    char path[4096];
    int ok = 0;
    if (!text) {
        fprintf(stderr, "avanet: cannot export %s (malformed result or out of memory)\n", name);
        return 0;
    }
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "wb");
    if (f) {
        ok = fputs(text, f) >= 0;
        ok = fclose(f) == 0 && ok;
    }
    if (!ok) fprintf(stderr, "avanet: cannot write %s: %s\n", path, strerror(errno));
    free(text);
    return ok;
}

static int make_dir(const char *dir) {
    if (mkdir(dir, 0777) == 0 || errno == EEXIST) return 1;
    fprintf(stderr, "avanet: cannot create %s: %s\n", dir, strerror(errno));
    return 0;
}

static int exports(const cJSON *result, const char *csv_dir, const char *vtk_dir) {
    int ok = 1;
    if (csv_dir) {
        ok = make_dir(csv_dir) && ok;
        ok = ok && write_text(csv_dir, "wires.csv", av_csv_wires(result));
        ok = ok && write_text(csv_dir, "fixed_points.csv", av_csv_fixed_points(result));
        ok = ok && write_text(csv_dir, "poles.csv", av_csv_poles(result));
    }
    if (vtk_dir) {
        ok = make_dir(vtk_dir) && ok;
        ok = ok && write_text(vtk_dir, "net.vtk", av_vtk_net(result));
        ok = ok && write_text(vtk_dir, "snow.vtk", av_vtk_snow(result));
    }
    return ok;
}

/* One run's heap in 2 MB pages where the kernel offers them (transparent huge pages on
 * madvise). A run touches its memory once: the pole scene's faces, tangent and factor are
 * thousands of fresh 4 KB pages, and on a virtual machine each first touch costs several
 * microseconds (the pole scene spent about a third of its CPU time in page faults). So
 * every block comes from the heap instead of an mmap of its own, the heap grows in steps
 * of 64 MB and is never trimmed, and its first 80 MB are advised as huge pages. Without
 * transparent huge pages the advice fails and the heap stays in 4 KB pages. */
static void heap_in_huge_pages(void) {
#if defined(MADV_HUGEPAGE) && defined(M_MMAP_THRESHOLD)
    const uintptr_t huge = (uintptr_t)2 << 20;
    if (!mallopt(M_MMAP_THRESHOLD, 32 << 20) || !mallopt(M_TOP_PAD, 64 << 20) ||
        !mallopt(M_TRIM_THRESHOLD, 256 << 20))
        return;
    uintptr_t lo = (uintptr_t)sbrk(0);
    char *volatile grow = malloc(16 << 20); /* grows the heap by 16 MB and the pad */
    free(grow);
    uintptr_t hi = (uintptr_t)sbrk(0);
    lo = (lo + huge - 1) & ~(huge - 1);
    hi &= ~(huge - 1);
    if (hi > lo) madvise((void *)lo, hi - lo, MADV_HUGEPAGE);
#endif
}

/* Progress on stderr: one line per whole percent of the run's wall time (progress.h), with
 * the time left once there is an estimate. */
typedef struct run_progress {
    int last;      /* the percent printed last */
    double t0;     /* when the run started */
    double cost_s; /* the design's cost estimate */
    double shown;
} run_progress;

static int progress(void *ctx, double fraction, double eta_s) {
    run_progress *r = ctx;
    av_progress_in in = {av_progress_now_s() - r->t0, r->cost_s, fraction, eta_s};
    double eta = av_progress_update(&in, &r->shown);
    int pct = (int)(r->shown * 100.0);
    if (pct != r->last) {
        r->last = pct;
        if (eta >= 0)
            fprintf(stderr, "avanet: %3d%% done, about %.0f s left\n", pct, eta);
        else
            fprintf(stderr, "avanet: %3d%% done\n", pct);
    }
    return 0;
}

static int status_code(const cJSON *result) {
    const cJSON *st = cJSON_GetObjectItemCaseSensitive(result, "status");
    if (cJSON_IsString(st) && strcmp(st->valuestring, "ok") == 0) return AV_EXIT_OK;
    if (cJSON_IsString(st) && strcmp(st->valuestring, "unstable") == 0) return AV_EXIT_UNSTABLE;
    return AV_EXIT_INTERNAL;
}

const av_command_help av_help_run = {
    .name = "run",
    .synopsis = "DESIGN.json [-o RESULT.json] [--csv DIR] [--vtk DIR] [--quiet]",
    .summary = "Solve a design and write its result",
    .description =
        "The result JSON goes to stdout (or -o), progress and the time left to stderr.\n"
        "DESIGN.json may be - for standard input. Exit 0 for status \"ok\", 1 for\n"
        "\"unstable\" (no equilibrium), 2 for a bad design (the errors as JSON on stdout),\n"
        "3 for \"failed\" or an I/O error.\n",
    .options =
        (const av_option[]){
            {"-o", "RESULT.json", "write the result JSON there instead of to stdout"},
            {"--csv", "DIR", "also write wires.csv, fixed_points.csv, poles.csv into DIR"},
            {"--vtk", "DIR", "also write net.vtk and snow.vtk (legacy VTK) into DIR"},
            {"--quiet", NULL, "no progress lines on stderr"},
            {0},
        },
};

int av_cmd_run(int argc, char **argv) {
    const char *design = NULL, *out_path = NULL, *vtk_dir = NULL, *csv_dir = NULL;
    int quiet = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char **value = strcmp(a, "-o") == 0      ? &out_path
                             : strcmp(a, "--vtk") == 0 ? &vtk_dir
                             : strcmp(a, "--csv") == 0 ? &csv_dir
                                                       : NULL;
        if (value) {
            if (i + 1 >= argc) return av_usage_error(&av_help_run, "%s needs a value", a);
            *value = argv[++i];
        } else if (strcmp(a, "--quiet") == 0) {
            quiet = 1;
        } else if (a[0] == '-' && strcmp(a, "-") != 0) {
            return av_usage_error(&av_help_run, "unknown option %s", a);
        } else if (design) {
            return av_usage_error(&av_help_run, "one design file, not %s and %s", design, a);
        } else {
            design = a;
        }
    }
    if (!design) return av_usage_error(&av_help_run, "no design file given");
    heap_in_huge_pages();
    size_t len;
    char *text = read_design(design, &len);
    if (!text) return AV_EXIT_INTERNAL;
    int code;
    run_progress rp = {-1, av_progress_now_s(), quiet ? -1.0 : av_progress_cost_s(text), 0.0};
    av_hooks hooks = {progress, &rp};
    av_errors e;
    av_errors_init(&e);
    cJSON *result = NULL;
    int rc = av_run_json(text, len, quiet ? NULL : &hooks, &result, &e);
    if (rc == AV_EINPUT) {
        code = report_errors(&e, is_json(text, len));
        goto cleanup;
    }
    if (rc != AV_OK) {
        fprintf(stderr, "avanet: %s\n", e.count ? av_errors_first_message(&e) : "run failed");
        code = AV_EXIT_INTERNAL;
        goto cleanup;
    }
    code = status_code(result);
    FILE *out = out_path ? fopen(out_path, "wb") : stdout;
    int ok = out && print_json(out, result);
    if (out && out != stdout) ok = fclose(out) == 0 && ok;
    if (!ok) {
        fprintf(stderr, "avanet: cannot write %s: %s\n", out_path ? out_path : "stdout",
                strerror(errno));
        code = AV_EXIT_INTERNAL;
    }
    if (!exports(result, csv_dir, vtk_dir)) code = AV_EXIT_INTERNAL;
cleanup:
    cJSON_Delete(result);
    av_errors_free(&e);
    free(text);
    return code;
}
