/*
 * test_material.c — the material-point driver of API.md "Material point": its output
 * against closed forms (RVE (36), Mandel (31), elastic and Maxwell responses on a
 * piecewise-linear path), every malformed request of tests/data/material rejected with
 * the right JSON Pointer and a message naming the limit it breaks, and the exit codes of
 * `avanet material`.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "avanet/jsonv.h"
#include "avanet/material_io.h"
#include "../../src/app/commands.h"
#include "law_fixture.h"

#define DATA "tests/data/material/"

static cJSON *run_text(const char *text, av_errors *e) {
    cJSON *req = av_json_parse(text, strlen(text), e);
    if (!req) return NULL;
    cJSON *out = av_material_run(req, e);
    cJSON_Delete(req);
    return out;
}

static double item(const cJSON *o, const char *key, int i) {
    const cJSON *a = cJSON_GetObjectItemCaseSensitive(o, key);
    assert_true(cJSON_IsArray(a));
    const cJSON *v = cJSON_GetArrayItem(a, i);
    assert_true(cJSON_IsNumber(v));
    return v->valuedouble;
}

#define LAYER(visc)                                                                                \
    "{\"layer\": {\"thickness_m\": 0.6, \"density_kg_m3\": 300, \"coordination\": 3.5, "           \
    "\"grain_diameter_m\": 0.002, \"ice\": {\"young_pa\": 9e9, \"viscosity_pa_s\": " visc          \
    ", \"failure_stress_pa\": null}}, "

/* Elastic bonds on a path with a corner between steps: sigma = 2 mu eps(t). */
static void test_elastic_path_and_rve(void **state) {
    (void)state;
    av_errors e;
    av_errors_init(&e);
    cJSON *out = run_text(LAYER("null") "\"quadrature\": [8, 6], \"path\": {\"points\": "
                                        "[[10, 0, 0], [60, 4e-4, 1e-3], [110, 4e-4, -1e-3]], "
                                        "\"steps\": 8}}",
                          &e);
    assert_non_null(out);
    assert_int_equal(e.count, 0);
    double beta0 = 3.5 * 300 / 915.0, mu = beta0 * beta0 * 9e9 / 15;
    const cJSON *rve = cJSON_GetObjectItemCaseSensitive(out, "rve");
    double v = pow(0.002, 3) * M_PI_VALUE / 6 * 1000 / 3.5 * 915 / 300;
    assert_true(near(cJSON_GetObjectItem(rve, "volume_m3")->valuedouble, v, 1e-14, v));
    double r = cbrt(3 * v / (4 * M_PI_VALUE));
    assert_true(near(cJSON_GetObjectItem(rve, "radius_m")->valuedouble, r, 1e-14, r));
    assert_true(near(cJSON_GetObjectItem(rve, "beta0")->valuedouble, beta0, 1e-15, 1));
    assert_true(near(cJSON_GetObjectItem(rve, "c_h")->valuedouble, beta0 * beta0, 1e-15, 1));
    const cJSON *m = cJSON_GetObjectItemCaseSensitive(out, "matrix_m");
    assert_int_equal(cJSON_GetArraySize(m), 6);
    double m33 = cJSON_GetArrayItem(cJSON_GetArrayItem(m, 3), 3)->valuedouble;
    double m01 = cJSON_GetArrayItem(cJSON_GetArrayItem(m, 0), 1)->valuedouble;
    assert_true(near(m33, 2.0 / 15, 1e-12, 1) && near(m01, 1.0 / 15, 1e-12, 1));
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(out, "time_s")), 9);
    for (int k = 0; k <= 8; k++) {
        double t = 10 + 12.5 * k, u = t <= 60 ? (t - 10) / 50 : 1.0;
        double e12 = 4e-4 * u, e13 = t <= 60 ? 1e-3 * u : 1e-3 - 2e-3 * (t - 60) / 50;
        assert_true(near(item(out, "time_s", k), t, 1e-15, t));
        assert_true(near(item(out, "sigma12_pa", k), 2 * mu * e12, 1e-12, 2 * mu * 1e-3));
        assert_true(near(item(out, "sigma13_pa", k), 2 * mu * e13, 1e-12, 2 * mu * 1e-3));
        assert_true(item(out, "bond_fraction", k) == 1.0);
    }
    cJSON_Delete(out);
    av_errors_free(&e);
}

/* Maxwell bonds on a ramp: sigma13 = 2 (C_h eta / 15) rate (1 - e^{-t/tau}). */
static void test_maxwell_ramp(void **state) {
    (void)state;
    av_errors e;
    av_errors_init(&e);
    cJSON *out = run_text(LAYER("1e11") "\"path\": {\"points\": [[0, 0, 0], [100, 0, 1e-3]], "
                                        "\"steps\": 10}}",
                          &e);
    assert_non_null(out);
    double beta0 = 3.5 * 300 / 915.0, tau = 1e11 / 9e9, rate = 1e-5;
    double steady = 2 * beta0 * beta0 * 1e11 / 15 * rate;
    for (int k = 0; k <= 10; k++) {
        double t = 10.0 * k;
        assert_true(near(item(out, "sigma13_pa", k), steady * -expm1(-t / tau), 1e-9, steady));
    }
    cJSON_Delete(out);
    av_errors_free(&e);
}

static void test_bad_inputs_from_data(void **state) {
    (void)state;
    FILE *table = fopen(DATA "expected.tsv", "r");
    assert_non_null(table);
    char line[512];
    int checked = 0;
    while (fgets(line, sizeof line, table)) {
        if (line[0] == '#' || line[0] == '\n') continue;
        line[strcspn(line, "\n")] = '\0';
        /* file, JSON Pointer, and the limit the message must name */
        char *tab = strchr(line, '\t');
        assert_non_null(tab);
        *tab = '\0';
        char *pointer = tab + 1, *limit = strchr(pointer, '\t');
        assert_non_null(limit);
        *limit++ = '\0';
        assert_true(strlen(limit) > 0);
        char path[600];
        snprintf(path, sizeof path, DATA "%s", line);
        size_t len;
        char *text = av_read_file(path, &len);
        assert_non_null(text);
        av_errors e;
        av_errors_init(&e);
        cJSON *out = run_text(text, &e);
        const char *got = av_errors_first_path(&e), *message = av_errors_first_message(&e);
        if (out || strcmp(got, pointer) != 0 || !strstr(message, limit))
            print_message("%s: got \"%s\" (%s), want \"%s\" (... %s ...)\n", line, got, message,
                          pointer, limit);
        assert_null(out);
        assert_string_equal(got, pointer);
        assert_non_null(strstr(message, limit));
        av_errors_free(&e);
        free(text);
        checked++;
    }
    fclose(table);
    assert_true(checked >= 10);
    /* and the valid base of those files runs */
    size_t len;
    char *text = av_read_file(DATA "valid.json", &len);
    av_errors e;
    av_errors_init(&e);
    cJSON *out = run_text(text, &e);
    assert_non_null(out);
    cJSON_Delete(out);
    av_errors_free(&e);
    free(text);
}

/* Run `avanet material file` in a child with stdout to a file; returns the exit code. */
static int run_cli(const char *file, cJSON **json_out) {
    char out_path[] = "/tmp/avanet_test_material_XXXXXX";
    int fd = mkstemp(out_path);
    assert_true(fd >= 0);
    fflush(stdout);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        dup2(fd, 1);
        int null_fd = open("/dev/null", O_WRONLY);
        if (null_fd >= 0) dup2(null_fd, 2);
        char *argv[] = {"material", (char *)file, NULL};
        int rc = av_cmd_material(2, argv);
        fflush(stdout);
        _exit(rc);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    close(fd);
    size_t len;
    char *text = av_read_file(out_path, &len);
    unlink(out_path);
    *json_out = text && len ? cJSON_Parse(text) : NULL;
    free(text);
    assert_true(WIFEXITED(status));
    return WEXITSTATUS(status);
}

static void test_cli_exit_codes(void **state) {
    (void)state;
    cJSON *j = NULL;
    assert_int_equal(run_cli(DATA "valid.json", &j), 0);
    assert_non_null(cJSON_GetObjectItem(j, "sigma13_pa"));
    cJSON_Delete(j);
    assert_int_equal(run_cli(DATA "density_too_high.json", &j), 2);
    const cJSON *err = cJSON_GetObjectItem(j, "error");
    assert_string_equal(cJSON_GetObjectItem(err, "code")->valuestring, "invalid_input");
    assert_string_equal(cJSON_GetObjectItem(err, "path")->valuestring, "/layer/density_kg_m3");
    assert_non_null(strstr(cJSON_GetObjectItem(err, "message")->valuestring, "915"));
    assert_true(cJSON_GetArraySize(cJSON_GetObjectItem(j, "errors")) >= 1);
    cJSON_Delete(j);
    assert_int_equal(run_cli(DATA "malformed_json.json", &j), 2);
    cJSON_Delete(j);
    assert_int_equal(run_cli(DATA "no_such_file.json", &j), 3);
    cJSON_Delete(j);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_elastic_path_and_rve),
        cmocka_unit_test(test_maxwell_ramp),
        cmocka_unit_test(test_bad_inputs_from_data),
        cmocka_unit_test(test_cli_exit_codes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
