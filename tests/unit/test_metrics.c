/*
 * test_metrics.c — the Prometheus text: every sample has HELP and TYPE, labels and values
 * as given, and each line parses as "name{labels} value".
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

static av_metrics sample(void) {
    av_metrics m = {0};
    m.jobs[AV_JOB_QUEUED] = 3;
    m.jobs[AV_JOB_RUNNING] = 2;
    m.jobs[AV_JOB_DONE] = 41;
    m.jobs[AV_JOB_FAILED] = 1;
    m.jobs[AV_JOB_CANCELLED] = 5;
    m.queue_depth = 3;
    m.queue_limit = 64;
    m.workers = 2;
    m.busy = 2;
    m.solves = 42;
    m.solve_s = 12.5;
    m.cache_hits = 7;
    m.cache_misses = 44;
    m.responses[2] = 100;
    m.responses[4] = 9;
    m.uptime_s = 60;
    return m;
}

static void test_values(void **state) {
    (void)state;
    av_metrics m = sample();
    char *t = av_metrics_format(&m);
    assert_non_null(t);
    assert_non_null(strstr(t, "\navanet_jobs{status=\"done\"} 41\n"));
    assert_non_null(strstr(t, "\navanet_jobs{status=\"cancelled\"} 5\n"));
    assert_non_null(strstr(t, "\navanet_queue_depth 3\n"));
    assert_non_null(strstr(t, "\navanet_solve_seconds_sum 12.500000\n"));
    assert_non_null(strstr(t, "\navanet_solve_seconds_count 42\n"));
    assert_non_null(strstr(t, "\navanet_cache_hits_total 7\n"));
    assert_non_null(strstr(t, "\navanet_http_responses_total{code=\"4xx\"} 9\n"));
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
    assert_int_equal(samples, 5 + 4 + 2 + 2 + 5 + 1);
    free(t);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_values),
        cmocka_unit_test(test_shape),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
