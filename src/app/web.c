/*
 * web.c — path sanitising, MIME types and safe opening of web files (see web.h).
 */
#define _XOPEN_SOURCE 700 /* realpath */
#include "web.h"

#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int av_web_sanitize(const char *url_path, char *out, size_t n) {
    size_t len = 0;
    if (!url_path || url_path[0] != '/' || n == 0) return -1;
    const char *s = url_path;
    while (*s) {
        while (*s == '/')
            s++;
        size_t seg = strcspn(s, "/");
        if (seg == 0) break;
        /* "." and ".." move around the tree; other dot names are hidden files (.git). */
        if (s[0] == '.') return -1;
        for (size_t i = 0; i < seg; i++) {
            unsigned char c = (unsigned char)s[i];
            /* '%' left after decoding means a double-encoded name such as %252e%252e. */
            if (c < 0x20 || c == 0x7f || c == '\\' || c == '%' || c == ':') return -1;
        }
        if (len + seg + 2 > n) return -1;
        if (len) out[len++] = '/';
        memcpy(out + len, s, seg);
        len += seg;
        s += seg;
    }
    size_t total = strlen(url_path);
    if (len == 0 || url_path[total - 1] == '/') {
        const char *idx = len ? "/index.html" : "index.html";
        if (len + strlen(idx) + 1 > n) return -1;
        memcpy(out + len, idx, strlen(idx));
        len += strlen(idx);
    }
    out[len] = '\0';
    return 0;
}

const char *av_web_mime(const char *name) {
    static const char *const types[][2] = {
        {".html", "text/html; charset=utf-8"},
        {".js", "text/javascript; charset=utf-8"},
        {".mjs", "text/javascript; charset=utf-8"},
        {".css", "text/css; charset=utf-8"},
        {".json", "application/json"},
        {".map", "application/json"},
        {".svg", "image/svg+xml"},
        {".png", "image/png"},
        {".jpg", "image/jpeg"},
        {".jpeg", "image/jpeg"},
        {".gif", "image/gif"},
        {".ico", "image/x-icon"},
        {".webp", "image/webp"},
        {".woff2", "font/woff2"},
        {".woff", "font/woff"},
        {".wasm", "application/wasm"},
        {".txt", "text/plain; charset=utf-8"},
        {".csv", "text/csv; charset=utf-8"},
        {".vtk", "text/plain; charset=utf-8"},
    };
    const char *dot = strrchr(name, '.');
    const char *slash = strrchr(name, '/');
    if (dot && (!slash || dot > slash))
        for (size_t i = 0; i < sizeof types / sizeof types[0]; i++)
            if (strcmp(dot, types[i][0]) == 0) return types[i][1];
    return "application/octet-stream";
}

int av_web_open(const char *root_real, const char *rel, int *fd, av_web_file *file) {
    char full[PATH_MAX], real[PATH_MAX];
    struct stat st;
    size_t root_len = strlen(root_real);
    *fd = -1;
    if ((size_t)snprintf(full, sizeof full, "%s/%s", root_real, rel) >= sizeof full) return -1;
    if (!realpath(full, real)) return -1;
    if (strncmp(real, root_real, root_len) != 0 || real[root_len] != '/') return -1;
    int f = open(real, O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
    if (f < 0) return -1;
    int flags = fcntl(f, F_GETFL);
    if (fstat(f, &st) != 0 || !S_ISREG(st.st_mode) || flags < 0 ||
        fcntl(f, F_SETFL, flags & ~O_NONBLOCK) != 0) {
        close(f);
        return -1;
    }
    *fd = f;
    file->size = (uint64_t)st.st_size;
    file->mtime_ns = (uint64_t)st.st_mtim.tv_sec * 1000000000u + (uint64_t)st.st_mtim.tv_nsec;
    file->ino = (uint64_t)st.st_ino;
    return 0;
}
