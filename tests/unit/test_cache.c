/*
 * test_cache.c — the SQLite store: schema creation and version, the job life cycle, results
 * by key, re-queueing after a crash, refusing a database from a newer schema, a design kept
 * once per key, failed results, retention, and the migration of a schema 1 file.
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

static int64_t scalar(const char *sql) {
    sqlite3 *db = NULL;
    sqlite3_stmt *s = NULL;
    int64_t v = -1;
    assert_int_equal(sqlite3_open(db_path, &db), SQLITE_OK);
    assert_int_equal(sqlite3_prepare_v2(db, sql, -1, &s, NULL), SQLITE_OK);
    if (sqlite3_step(s) == SQLITE_ROW) v = sqlite3_column_int64(s, 0);
    sqlite3_finalize(s);
    sqlite3_close(db);
    return v;
}

static int pragma_int(const char *pragma) {
    return (int)scalar(pragma);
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
    av_job_new job = {key, "two spans", "{\"a\":1}", AV_JOB_QUEUED, 0, NULL};
    assert_int_equal(av_cache_job_insert(c, &job, &id), 0);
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
    av_result_new done = {key, "{\"status\":\"ok\"}", 0.5, AV_JOB_DONE, NULL, 1};
    assert_int_equal(av_cache_job_finish(c, id, &done), 0);
    assert_int_equal(av_cache_result_get(c, key, &text), 1);
    assert_string_equal(text, "{\"status\":\"ok\"}");
    free(text);
    assert_int_equal(av_cache_job_get(c, id, &row), 1);
    assert_int_equal(row.state, AV_JOB_DONE);
    assert_true(row.progress == 1.0);
    av_job_row_free(&row);

    /* The result's key is a foreign key of the job: a cached job needs the result. */
    int64_t id2 = 0;
    av_job_new hit = {key, "", NULL, AV_JOB_DONE, 1, NULL},
               miss = {"ffff", "", NULL, AV_JOB_DONE, 1, NULL};
    assert_int_equal(av_cache_job_insert(c, &hit, &id2), 0);
    assert_int_equal(av_cache_job_insert(c, &miss, &id2), -1);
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
    av_job_new j1 = {"k1", "", "{}", AV_JOB_QUEUED, 0, NULL}, j2 = j1, j3 = j1;
    j2.key = "k2";
    j3.key = "k3";
    assert_int_equal(av_cache_job_insert(c, &j1, &a), 0);
    assert_int_equal(av_cache_job_insert(c, &j2, &b), 0);
    assert_int_equal(av_cache_job_insert(c, &j3, &d), 0);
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

static int finish_failed(av_cache *c, int64_t id) {
    av_result_new r = {"k",           "{\"status\":\"failed\"}",           1,
                       AV_JOB_FAILED, "diverged; use the compact stencil", 1};
    if (av_cache_job_move(c, id, AV_JOB_QUEUED, AV_JOB_RUNNING, 0, NULL) != 1) return -1;
    return av_cache_job_finish(c, id, &r);
}

/* Resubmitting one design stores its text once; a failed result is served and answers a
 * resubmission as failed, unless it was stored not to be reused. */
static void test_design_once_and_failed_results(void **state) {
    (void)state;
    av_cache *c = open_db();
    int64_t id = 0;
    char *msg = NULL;
    av_job_state st = AV_JOB_QUEUED;
    av_job_new job = {"k", "n", "{\"design\":1}", AV_JOB_QUEUED, 0, NULL};
    for (int i = 0; i < 5; i++)
        assert_int_equal(av_cache_job_insert(c, &job, &id), 0);
    assert_true(scalar("SELECT count(*) FROM designs") == 1);
    assert_true(scalar("SELECT count(*) FROM jobs") == 5);
    assert_int_equal(finish_failed(c, id), 0);
    assert_int_equal(av_cache_result_state(c, "k", &st, &msg), 1);
    assert_int_equal(st, AV_JOB_FAILED);
    assert_string_equal(msg, "diverged; use the compact stencil");
    free(msg);
    av_job_row row;
    assert_int_equal(av_cache_job_get(c, id, &row), 1);
    assert_true(row.state == AV_JOB_FAILED && row.has_result);
    assert_string_equal(row.message, "diverged; use the compact stencil");
    av_job_row_free(&row);
    /* a run stopped by a cap is served for its job but is no answer for the next one */
    av_result_new capped = {"k", "{}", 1, AV_JOB_FAILED, "cap", 0};
    assert_int_equal(av_cache_job_finish(c, id - 1, &capped), 0);
    assert_int_equal(av_cache_result_state(c, "k", &st, &msg), 0);
    av_cache_close(c);
}

/* Retention by count and by age; designs and results go with their last job. */
static void test_retention(void **state) {
    (void)state;
    av_cache *c = open_db();
    int64_t id = 0, removed = 0, before = 0, after = 0;
    char key[16], design[20000];
    memset(design, ' ', sizeof design - 3); /* 20 kB a design: pages the deletions free */
    memcpy(design + sizeof design - 3, "{}", 3);
    for (int i = 0; i < 10; i++) {
        snprintf(key, sizeof key, "k%d", i);
        av_job_new job = {key, "", design, AV_JOB_QUEUED, 0, NULL};
        assert_int_equal(av_cache_job_insert(c, &job, &id), 0);
        if (i < 9) { /* the newest stays queued: never pruned */
            av_result_new r = {key, "{\"status\":\"ok\"}", 1, AV_JOB_DONE, NULL, 1};
            assert_int_equal(av_cache_job_finish(c, id, &r), 0);
        }
    }
    assert_int_equal(av_cache_size(c, &before), 0);
    assert_true(before > 0);
    /* the newest 4 are kept; results no job points to stay as the cache while young */
    assert_int_equal(av_cache_prune(c, 4, 86400, &removed), 0);
    assert_true(removed == 6);
    assert_true(scalar("SELECT count(*) FROM jobs") == 4);
    assert_true(scalar("SELECT count(*) FROM designs") == 4);
    assert_true(scalar("SELECT count(*) FROM results") == 9);
    /* age 0: every finished job goes, and every result with it; the queued job stays */
    assert_int_equal(av_cache_prune(c, 1000, -1, &removed), 0);
    assert_true(removed == 3);
    assert_true(scalar("SELECT count(*) FROM jobs WHERE state = 'queued'") == 1);
    assert_true(scalar("SELECT count(*) FROM jobs") == 1);
    assert_true(scalar("SELECT count(*) FROM results") == 0);
    assert_true(scalar("SELECT count(*) FROM designs") == 1);
    assert_int_equal(av_cache_size(c, &after), 0);
    assert_true(after < before);
    av_cache_close(c);
}

/* A schema 1 file (designs inside job rows) is migrated: each design once, results done. */
static void test_migration_from_schema_1(void **state) {
    (void)state;
    sqlite3 *db = NULL;
    assert_int_equal(sqlite3_open(db_path, &db), SQLITE_OK);
    const char *v1 =
        "CREATE TABLE results(key TEXT PRIMARY KEY, result TEXT NOT NULL, solve_s REAL NOT NULL,"
        " created_s REAL NOT NULL);"
        "CREATE TABLE jobs(id INTEGER PRIMARY KEY AUTOINCREMENT, key TEXT NOT NULL,"
        " name TEXT NOT NULL DEFAULT '', design TEXT NOT NULL, state TEXT NOT NULL"
        " CHECK (state IN ('queued','running','done','failed','cancelled')),"
        " progress REAL NOT NULL DEFAULT 0, message TEXT NOT NULL DEFAULT '',"
        " cached INTEGER NOT NULL DEFAULT 0, result_key TEXT REFERENCES results(key),"
        " created_s REAL NOT NULL, updated_s REAL NOT NULL);"
        "CREATE INDEX jobs_state ON jobs(state, id); CREATE INDEX jobs_key ON jobs(key);"
        "INSERT INTO results VALUES ('a', '{}', 1, 0);"
        "INSERT INTO jobs(key, design, state, result_key, created_s, updated_s) VALUES"
        " ('a', '{\"x\": 1}', 'done', 'a', 0, 0), ('a', '{ \"x\": 1 }', 'done', 'a', 0, 0),"
        " ('b', '{\"y\": 2}', 'queued', NULL, 0, 0);"
        "PRAGMA user_version = 1;";
    assert_int_equal(sqlite3_exec(db, v1, NULL, NULL, NULL), SQLITE_OK);
    sqlite3_close(db);
    av_cache *c = open_db();
    char *text = NULL, *msg = NULL;
    av_job_state st;
    assert_int_equal(pragma_int("PRAGMA user_version"), AV_CACHE_SCHEMA);
    assert_true(scalar("SELECT count(*) FROM designs") == 2);
    assert_int_equal(av_cache_job_design(c, 3, &text), 1);
    assert_string_equal(text, "{\"y\": 2}");
    free(text);
    assert_int_equal(av_cache_result_state(c, "a", &st, &msg), 1);
    assert_int_equal(st, AV_JOB_DONE);
    free(msg);
    av_cache_close(c);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_schema_and_lifecycle, setup, teardown),
        cmocka_unit_test_setup_teardown(test_requeue_after_crash, setup, teardown),
        cmocka_unit_test_setup_teardown(test_newer_schema_is_refused, setup, teardown),
        cmocka_unit_test_setup_teardown(test_design_once_and_failed_results, setup, teardown),
        cmocka_unit_test_setup_teardown(test_retention, setup, teardown),
        cmocka_unit_test_setup_teardown(test_migration_from_schema_1, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
