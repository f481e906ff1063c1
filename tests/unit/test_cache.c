/*
 * test_cache.c — the SQLite store: schema creation and version, the job life cycle, results
 * by key, re-queueing after a crash, refusing a database from a newer schema.
 */
#define _XOPEN_SOURCE 700 /* mkdtemp */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../../src/app/cache.h"

static char dir[64], db_path[128];

static int setup(void **state) {
    (void)state;
    snprintf(dir, sizeof dir, "/tmp/avanet-cache-XXXXXX");
    if (!mkdtemp(dir)) return -1;
    snprintf(db_path, sizeof db_path, "%s/t.db", dir);
    return 0;
}

static int teardown(void **state) {
    (void)state;
    char cmd[160];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd) == 0 ? 0 : -1;
}

static av_cache *open_db(void) {
    char err[256];
    av_cache *c = av_cache_open(db_path, err, sizeof err);
    if (!c) fail_msg("open: %s", err);
    return c;
}

static int pragma_int(const char *pragma) {
    sqlite3 *db = NULL;
    sqlite3_stmt *s = NULL;
    int v = -1;
    assert_int_equal(sqlite3_open(db_path, &db), SQLITE_OK);
    assert_int_equal(sqlite3_prepare_v2(db, pragma, -1, &s, NULL), SQLITE_OK);
    if (sqlite3_step(s) == SQLITE_ROW) v = sqlite3_column_int(s, 0);
    sqlite3_finalize(s);
    sqlite3_close(db);
    return v;
}

static void test_schema_and_lifecycle(void **state) {
    (void)state;
    static const char key[] = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";
    av_cache *c = open_db();
    int64_t id = 0, counts[AV_JOB_NSTATES];
    char *text = NULL;
    av_job_row row;
    assert_int_equal(pragma_int("PRAGMA user_version"), AV_CACHE_SCHEMA);

    assert_int_equal(av_cache_result_get(c, key, &text), 0);
    assert_int_equal(av_cache_job_insert(c, key, "two spans", "{\"a\":1}", AV_JOB_QUEUED, 0, &id),
                     0);
    assert_true(id > 0);
    assert_int_equal(av_cache_job_get(c, id, &row), 1);
    assert_int_equal(row.state, AV_JOB_QUEUED);
    assert_string_equal(row.name, "two spans");
    assert_string_equal(row.key, key);
    av_job_row_free(&row);
    assert_int_equal(av_cache_job_design(c, id, &text), 1);
    assert_string_equal(text, "{\"a\":1}");
    free(text);

    /* A move only happens from the stated state. */
    assert_int_equal(av_cache_job_move(c, id, AV_JOB_RUNNING, AV_JOB_DONE, 1, NULL), 0);
    assert_int_equal(av_cache_job_move(c, id, AV_JOB_QUEUED, AV_JOB_RUNNING, 0, NULL), 1);
    assert_int_equal(av_cache_job_done(c, id, key, "{\"status\":\"ok\"}", 0.5), 0);
    assert_int_equal(av_cache_result_get(c, key, &text), 1);
    assert_string_equal(text, "{\"status\":\"ok\"}");
    free(text);
    assert_int_equal(av_cache_job_get(c, id, &row), 1);
    assert_int_equal(row.state, AV_JOB_DONE);
    assert_true(row.progress == 1.0);
    av_job_row_free(&row);

    /* The result's key is a foreign key of the job: a cached job needs the result. */
    int64_t id2 = 0;
    assert_int_equal(av_cache_job_insert(c, key, "", "{}", AV_JOB_DONE, 1, &id2), 0);
    assert_int_equal(av_cache_job_insert(c, "ffff", "", "{}", AV_JOB_DONE, 1, &id2), -1);
    assert_int_equal(av_cache_counts(c, counts), 0);
    assert_true(counts[AV_JOB_DONE] == 2 && counts[AV_JOB_QUEUED] == 0);
    assert_int_equal(av_cache_job_get(c, 9999, &row), 0);
    av_cache_close(c);
}

static void collect(void *ctx, int64_t id) {
    int64_t *ids = ctx;
    ids[++ids[0]] = id;
}

static void test_requeue_after_crash(void **state) {
    (void)state;
    av_cache *c = open_db();
    int64_t a, b, d, ids[8] = {0};
    assert_int_equal(av_cache_job_insert(c, "k1", "", "{}", AV_JOB_QUEUED, 0, &a), 0);
    assert_int_equal(av_cache_job_insert(c, "k2", "", "{}", AV_JOB_QUEUED, 0, &b), 0);
    assert_int_equal(av_cache_job_insert(c, "k3", "", "{}", AV_JOB_QUEUED, 0, &d), 0);
    assert_int_equal(av_cache_job_move(c, b, AV_JOB_QUEUED, AV_JOB_RUNNING, 0.5, NULL), 1);
    assert_int_equal(av_cache_job_move(c, d, AV_JOB_QUEUED, AV_JOB_CANCELLED, 0, "x"), 1);
    av_cache_close(c); /* as if the process had died */
    c = open_db();
    assert_int_equal(av_cache_requeue(c, collect, ids), 0);
    assert_true(ids[0] == 2 && ids[1] == a && ids[2] == b);
    av_cache_close(c);
    sqlite3 *db = NULL;
    sqlite3_stmt *st = NULL;
    assert_int_equal(sqlite3_open(db_path, &db), SQLITE_OK);
    assert_int_equal(sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &st, NULL), SQLITE_OK);
    assert_int_equal(sqlite3_step(st), SQLITE_ROW);
    assert_string_equal((const char *)sqlite3_column_text(st, 0), "ok");
    sqlite3_finalize(st);
    sqlite3_close(db);
}

static void test_newer_schema_is_refused(void **state) {
    (void)state;
    sqlite3 *db = NULL;
    char err[256];
    av_cache_close(open_db());
    assert_int_equal(sqlite3_open(db_path, &db), SQLITE_OK);
    assert_int_equal(sqlite3_exec(db, "PRAGMA user_version = 99", NULL, NULL, NULL), SQLITE_OK);
    sqlite3_close(db);
    assert_null(av_cache_open(db_path, err, sizeof err));
    assert_non_null(strstr(err, "newer"));
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_schema_and_lifecycle, setup, teardown),
        cmocka_unit_test_setup_teardown(test_requeue_after_crash, setup, teardown),
        cmocka_unit_test_setup_teardown(test_newer_schema_is_refused, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
