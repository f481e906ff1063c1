/*
 * sweep_store.c — the tables of parameter studies (see sweep_store.h).
 *
 * The tables are created with IF NOT EXISTS apart from the jobs and results migrations of
 * cache.c, so that their schema versions and this one never step on each other. Statements
 * are prepared per call: a study is read or written a few times a second at most.
 */
#include "sweep_store.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const char schema[] = "CREATE TABLE IF NOT EXISTS sweeps("
                             " id INTEGER PRIMARY KEY AUTOINCREMENT,"
                             " name TEXT NOT NULL DEFAULT '',"
                             " paths TEXT NOT NULL,"
                             " combine TEXT NOT NULL,"
                             " variants INTEGER NOT NULL,"
                             " created_s REAL NOT NULL);"
                             /* job is a jobs.id without a foreign key: a job may be
                              * pruned while the study keeps its recorded figures */
                             "CREATE TABLE IF NOT EXISTS sweep_variants("
                             " sweep INTEGER NOT NULL REFERENCES sweeps(id) ON DELETE CASCADE,"
                             " idx INTEGER NOT NULL,"
                             " job INTEGER NOT NULL,"
                             " vals TEXT NOT NULL,"
                             " outcome TEXT,"
                             " summary TEXT,"
                             " PRIMARY KEY (sweep, idx));";

int av_sweep_store_schema(sqlite3 *db, char *err, int errlen) {
    char *msg = NULL;
    if (sqlite3_exec(db, schema, NULL, NULL, &msg) == SQLITE_OK) return 0;
    snprintf(err, (size_t)errlen, "sweep tables: %s", msg ? msg : sqlite3_errmsg(db));
    sqlite3_free(msg);
    return -1;
}

static int fail(sqlite3 *db, const char *what) {
    fprintf(stderr, "avanet serve: sqlite: %s: %s\n", what, sqlite3_errmsg(db));
    return -1;
}

static sqlite3_stmt *prepare(sqlite3 *db, const char *sql) {
    sqlite3_stmt *s = NULL;
    if (sqlite3_prepare_v2(db, sql, -1, &s, NULL) != SQLITE_OK) {
        fail(db, sql);
        sqlite3_finalize(s);
        return NULL;
    }
    return s;
}

static char *column_dup(sqlite3_stmt *s, int col) {
    const unsigned char *t = sqlite3_column_text(s, col);
    return t ? strdup((const char *)t) : NULL;
}

void av_sweep_rec_free(av_sweep_rec *r) {
    free(r->name);
    free(r->paths);
    free(r->combine);
    r->name = r->paths = r->combine = NULL;
}

void av_sweep_vars_free(av_sweep_var *v, int n) {
    for (int i = 0; v && i < n; i++) {
        free(v[i].values);
        free(v[i].outcome);
        free(v[i].summary);
    }
    free(v);
}

int av_sweep_store_insert(av_cache *c, const av_sweep_rec *rec, const av_sweep_var *vars, int n,
                          int64_t *id) {
    sqlite3 *db = av_cache_sqlite(c);
    sqlite3_stmt *s = NULL, *v = NULL;
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    int ok = 0;
    if (av_cache_begin(c) != 0) return -1;
    s = prepare(db, "INSERT INTO sweeps(name, paths, combine, variants, created_s)"
                    " VALUES (?1, ?2, ?3, ?4, ?5)");
    v = prepare(db, "INSERT INTO sweep_variants(sweep, idx, job, vals) VALUES (?1, ?2, ?3, ?4)");
    if (!s || !v) goto cleanup;
    sqlite3_bind_text(s, 1, rec->name ? rec->name : "", -1, SQLITE_STATIC);
    sqlite3_bind_text(s, 2, rec->paths, -1, SQLITE_STATIC);
    sqlite3_bind_text(s, 3, rec->combine, -1, SQLITE_STATIC);
    sqlite3_bind_int(s, 4, rec->variants);
    sqlite3_bind_double(s, 5, (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec);
    if (sqlite3_step(s) != SQLITE_DONE) {
        fail(db, "sweep insert");
        goto cleanup;
    }
    *id = sqlite3_last_insert_rowid(db);
    for (int i = 0; i < n; i++) {
        sqlite3_reset(v);
        sqlite3_bind_int64(v, 1, *id);
        sqlite3_bind_int(v, 2, vars[i].index);
        sqlite3_bind_int64(v, 3, vars[i].job);
        sqlite3_bind_text(v, 4, vars[i].values, -1, SQLITE_STATIC);
        if (sqlite3_step(v) != SQLITE_DONE) {
            fail(db, "sweep variant insert");
            goto cleanup;
        }
    }
    ok = 1;
cleanup:
    sqlite3_finalize(s);
    sqlite3_finalize(v);
    return av_cache_end(c, ok);
}

int av_sweep_store_get(av_cache *c, int64_t id, av_sweep_rec *rec) {
    sqlite3 *db = av_cache_sqlite(c);
    sqlite3_stmt *s = prepare(db, "SELECT id, name, paths, combine, variants, created_s"
                                  " FROM sweeps WHERE id = ?1");
    if (!s) return -1;
    sqlite3_bind_int64(s, 1, id);
    int rc = sqlite3_step(s), out = 0;
    memset(rec, 0, sizeof *rec);
    if (rc == SQLITE_ROW) {
        rec->id = sqlite3_column_int64(s, 0);
        rec->name = column_dup(s, 1);
        rec->paths = column_dup(s, 2);
        rec->combine = column_dup(s, 3);
        rec->variants = sqlite3_column_int(s, 4);
        rec->created_s = sqlite3_column_double(s, 5);
        out = rec->name && rec->paths && rec->combine ? 1 : -1;
        if (out < 0) av_sweep_rec_free(rec);
    } else if (rc != SQLITE_DONE) {
        out = fail(db, "sweep get");
    }
    sqlite3_finalize(s);
    return out;
}

int av_sweep_store_variants(av_cache *c, int64_t id, av_sweep_var **vars, int *n) {
    sqlite3 *db = av_cache_sqlite(c);
    sqlite3_stmt *s = prepare(db, "SELECT idx, job, vals, outcome, summary FROM sweep_variants"
                                  " WHERE sweep = ?1 ORDER BY idx");
    *vars = NULL;
    *n = 0;
    if (!s) return -1;
    sqlite3_bind_int64(s, 1, id);
    int rc, cap = 0, out = 0;
    while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
        if (*n == cap) {
            cap = cap ? 2 * cap : 16;
            av_sweep_var *grown = realloc(*vars, (size_t)cap * sizeof **vars);
            if (!grown) {
                out = -1;
                break;
            }
            *vars = grown;
        }
        av_sweep_var *v = &(*vars)[(*n)++];
        memset(v, 0, sizeof *v);
        v->index = sqlite3_column_int(s, 0);
        v->job = sqlite3_column_int64(s, 1);
        v->values = column_dup(s, 2);
        v->outcome = column_dup(s, 3);
        v->summary = column_dup(s, 4);
        if (!v->values) {
            out = -1;
            break;
        }
    }
    if (out == 0 && rc != SQLITE_DONE && rc != SQLITE_ROW) out = fail(db, "sweep variants");
    sqlite3_finalize(s);
    if (out != 0) {
        av_sweep_vars_free(*vars, *n);
        *vars = NULL;
        *n = 0;
    }
    return out;
}

int av_sweep_store_outcomes(av_cache *c, int64_t id, const av_sweep_var *vars, int n) {
    int fresh = 0;
    for (int i = 0; i < n; i++)
        fresh += vars[i].fresh;
    if (!fresh) return 0;
    sqlite3 *db = av_cache_sqlite(c);
    int ok = 0;
    if (av_cache_begin(c) != 0) return -1;
    sqlite3_stmt *s = prepare(db, "UPDATE sweep_variants SET outcome = ?3, summary = ?4"
                                  " WHERE sweep = ?1 AND idx = ?2");
    for (int i = 0; s && i < n; i++) {
        if (!vars[i].fresh) continue;
        sqlite3_reset(s);
        sqlite3_bind_int64(s, 1, id);
        sqlite3_bind_int(s, 2, vars[i].index);
        sqlite3_bind_text(s, 3, vars[i].outcome, -1, SQLITE_STATIC);
        sqlite3_bind_text(s, 4, vars[i].summary, -1, SQLITE_STATIC);
        if (sqlite3_step(s) != SQLITE_DONE) {
            fail(db, "sweep outcome");
            goto cleanup;
        }
    }
    ok = s != NULL;
cleanup:
    sqlite3_finalize(s);
    return av_cache_end(c, ok);
}

int av_sweep_store_recent(av_cache *c, int limit, int64_t *ids, int *n) {
    sqlite3 *db = av_cache_sqlite(c);
    sqlite3_stmt *s = prepare(db, "SELECT id FROM sweeps ORDER BY id DESC LIMIT ?1");
    *n = 0;
    if (!s) return -1;
    sqlite3_bind_int(s, 1, limit);
    int rc;
    while ((rc = sqlite3_step(s)) == SQLITE_ROW && *n < limit)
        ids[(*n)++] = sqlite3_column_int64(s, 0);
    sqlite3_finalize(s);
    return rc == SQLITE_DONE || rc == SQLITE_ROW ? 0 : fail(db, "sweeps recent");
}

int av_sweep_store_delete(av_cache *c, int64_t id) {
    sqlite3 *db = av_cache_sqlite(c);
    if (av_cache_begin(c) != 0) return -1;
    sqlite3_stmt *s = prepare(db, "DELETE FROM sweeps WHERE id = ?1");
    int ok = 0;
    if (s) {
        sqlite3_bind_int64(s, 1, id);
        ok = sqlite3_step(s) == SQLITE_DONE;
        if (!ok) fail(db, "sweep delete");
    }
    sqlite3_finalize(s);
    return av_cache_end(c, ok);
}
