/*
 * test_web.c — static files: path sanitising, MIME types, and no way out of the web root
 * (dot segments, hidden files, encoded dots, backslashes, symlinks).
 */
#define _XOPEN_SOURCE 700 /* mkdtemp, symlink, realpath */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <limits.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../../src/app/web.h"

static void test_sanitize_accepts(void **state) {
    (void)state;
    char out[256];
    assert_int_equal(av_web_sanitize("/", out, sizeof out), 0);
    assert_string_equal(out, "index.html");
    assert_int_equal(av_web_sanitize("/js/app.js", out, sizeof out), 0);
    assert_string_equal(out, "js/app.js");
    assert_int_equal(av_web_sanitize("//vendor//three.module.js", out, sizeof out), 0);
    assert_string_equal(out, "vendor/three.module.js");
    assert_int_equal(av_web_sanitize("/docs/", out, sizeof out), 0);
    assert_string_equal(out, "docs/index.html");
}

static void test_sanitize_refuses(void **state) {
    (void)state;
    static const char *const bad[] = {
        "/..",
        "/../etc/passwd",
        "/a/../../b",
        "/a/./b",
        "/.git/config",
        "/%2e%2e/x",
        "/a%2fb",
        "/a\\..\\b",
        "relative",
        "",
        "/a\x01"
        "b",
        "/c:/windows",
        "/.env",
        "/js/.hidden",
    };
    char out[256];
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
        if (av_web_sanitize(bad[i], out, sizeof out) == 0) fail_msg("accepted \"%s\"", bad[i]);
    assert_int_equal(av_web_sanitize(NULL, out, sizeof out), -1);
    /* Too long for the buffer is a refusal, not a truncation. */
    assert_int_equal(av_web_sanitize("/abcdefghij", out, 8), -1);
}

static void test_mime(void **state) {
    (void)state;
    assert_string_equal(av_web_mime("index.html"), "text/html; charset=utf-8");
    assert_string_equal(av_web_mime("js/app.js"), "text/javascript; charset=utf-8");
    assert_string_equal(av_web_mime("a.css"), "text/css; charset=utf-8");
    assert_string_equal(av_web_mime("x.svg"), "image/svg+xml");
    assert_string_equal(av_web_mime("x.json"), "application/json");
    assert_string_equal(av_web_mime("README"), "application/octet-stream");
    assert_string_equal(av_web_mime("dir.js/README"), "application/octet-stream");
}

static void write_file(const char *path, const char *text) {
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static void test_open_stays_inside(void **state) {
    (void)state;
    char base[] = "/tmp/avanet-web-XXXXXX";
    char root[PATH_MAX], p[PATH_MAX + 64], real_root[PATH_MAX];
    assert_non_null(mkdtemp(base));
    snprintf(root, sizeof root, "%s/web", base);
    assert_int_equal(mkdir(root, 0755), 0);
    snprintf(p, sizeof p, "%s/secret.txt", base);
    write_file(p, "secret");
    snprintf(p, sizeof p, "%s/index.html", root);
    write_file(p, "<html></html>");
    snprintf(p, sizeof p, "%s/out", root);
    assert_int_equal(symlink("../secret.txt", p), 0);
    snprintf(p, sizeof p, "%s/in", root);
    assert_int_equal(symlink("index.html", p), 0);
    snprintf(p, sizeof p, "%s/sub", root);
    assert_int_equal(mkdir(p, 0755), 0);
    snprintf(p, sizeof p, "%s/fifo", root);
    assert_int_equal(mkfifo(p, 0644), 0);
    assert_non_null(realpath(root, real_root));

    int fd = -1;
    av_web_file size = {0};
    assert_int_equal(av_web_open(real_root, "index.html", &fd, &size), 0);
    assert_true(fd >= 0);
    assert_true(size.size == 13 && size.mtime_ns > 0 && size.ino > 0);
    assert_int_equal(fcntl(fd, F_GETFL) & O_NONBLOCK, 0); /* reads block as usual */
    close(fd);
    assert_int_equal(av_web_open(real_root, "in", &fd, &size), 0); /* symlink inside: fine */
    close(fd);
    assert_int_equal(av_web_open(real_root, "out", &fd, &size), -1);
    assert_int_equal(fd, -1);
    assert_int_equal(av_web_open(real_root, "../secret.txt", &fd, &size), -1);
    assert_int_equal(av_web_open(real_root, "sub", &fd, &size), -1); /* not a file */
    assert_int_equal(av_web_open(real_root, "missing.js", &fd, &size), -1);
    /* A FIFO without a writer: open() would wait for one, for ever, without O_NONBLOCK. */
    assert_int_equal(av_web_open(real_root, "fifo", &fd, &size), -1);

    snprintf(p, sizeof p, "rm -rf '%s'", base);
    assert_int_equal(system(p), 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sanitize_accepts),
        cmocka_unit_test(test_sanitize_refuses),
        cmocka_unit_test(test_mime),
        cmocka_unit_test(test_open_stays_inside),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
