/*
 * test_metrics.c — the Prometheus text: every sample has HELP and TYPE, labels and values
 * as given, and each line parses as "name{labels} value"; the solve-time histogram's
 * buckets are cumulative and end at +Inf with the count; responses by status code; the
 * process start time and the build's version.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../../src/app/metrics.h"

static int64_t codes[AV_CODE_MAX - AV_CODE_MIN + 1];

static av_metrics sample(void) {
    av_metrics m = {0};
    codes[200 - AV_CODE_MIN] = 100;
    codes[404 - AV_CODE_MIN] = 7;
    codes[429 - AV_CODE_MIN] = 2;
    m.jobs[AV_JOB_QUEUED] = 3;
    m.jobs[AV_JOB_RUNNING] = 2;
    m.jobs[AV_JOB_DONE] = 41;
    m.jobs[AV_JOB_FAILED] = 1;
    m.jobs[AV_JOB_CANCELLED] = 5;
    m.queue_depth = 3;
    m.queue_limit = 64;
    m.workers = 2;
    m.busy = 2;
    for (int i = 0; i < 40; i++)
        av_histogram_add(&m.solve, 0.3); /* 12 s */
    av_histogram_add(&m.solve, 0.05);
    av_histogram_add(&m.solve, 0.45); /* 42 solves, 12.5 s */
    m.responses = codes;
    m.start_time_s = 1797868753.25;
    m.version = "9.8.7";
    m.cache_hits = 7;
    m.cache_misses = 44;
    m.uptime_s = 60;
    return m;
}

static void test_values(void **state) {
    (void)state;
    av_metrics m = sample();
    char *t = av_metrics_format(&m);
    assert_non_null(t);
    static const char *const want[] = {
        "\navanet_jobs{status=\"done\"} 41\n",
        "\navanet_jobs{status=\"cancelled\"} 5\n",
        "\navanet_queue_depth 3\n",
        "\navanet_solve_seconds_sum 12.500000\n",
        "\navanet_solve_seconds_count 42\n",
        "\navanet_cache_hits_total 7\n",
        "\navanet_http_responses_total{code=\"404\"} 7\n",
        "\navanet_http_responses_total{code=\"429\"} 2\n",
        "# TYPE avanet_solve_seconds histogram\n",
        "\navanet_solve_seconds_bucket{le=\"0.1\"} 1\n",
        "\navanet_solve_seconds_bucket{le=\"0.25\"} 1\n",
        "\navanet_solve_seconds_bucket{le=\"0.5\"} 42\n",
        "\navanet_solve_seconds_bucket{le=\"3600\"} 42\n",
        "\navanet_solve_seconds_bucket{le=\"+Inf\"} 42\n",
        "\nprocess_start_time_seconds 1797868753.250\n",
        "\navanet_build_info{version=\"9.8.7\"} 1\n",
    };
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++)
        if (!strstr(t, want[i])) fail_msg("missing: %s", want[i]);
    assert_null(strstr(t, "code=\"500\"")); /* codes never answered are not listed */
    free(t);
}

/* Every sample line's metric family was declared by a preceding # TYPE line. */
static void test_shape(void **state) {
    (void)state;
    av_metrics m = sample();
    char *t = av_metrics_format(&m);
    char family[128] = "";
    int samples = 0;
    assert_non_null(t);
    assert_int_equal(t[strlen(t) - 1], '\n');
    for (char *line = strtok(t, "\n"); line; line = strtok(NULL, "\n")) {
        if (strncmp(line, "# HELP ", 7) == 0) continue;
        if (strncmp(line, "# TYPE ", 7) == 0) {
            assert_int_equal(sscanf(line + 7, "%127s", family), 1);
            continue;
        }
        size_t n = strlen(family);
        assert_true(n > 0);
        assert_int_equal(strncmp(line, family, n), 0);
        char *sp = strrchr(line, ' ');
        assert_non_null(sp);
        char *end = NULL;
        strtod(sp + 1, &end);
        assert_true(*end == '\0' && end != sp + 1);
        samples++;
    }
    /* jobs 5, queue and workers 4, solve buckets 13 + sum + count, cache 2, codes 3,
     * uptime, start time, build info */
    assert_int_equal(samples, 5 + 4 + (AV_SOLVE_BUCKETS + 1) + 2 + 2 + 3 + 1 + 1 + 1);
    free(t);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_values),
        cmocka_unit_test(test_shape),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
