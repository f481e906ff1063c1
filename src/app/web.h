/*
 * web.h — static files of the web page (API.md "GET / and static files"), served from one
 * directory and never from outside it.
 *
 * A request path is first checked as text (av_web_sanitize: no "..", no "." segments, no
 * hidden files, no percent escapes left after the server's decoding, no backslashes), then
 * resolved on disk (av_web_open: realpath must stay under the root, so a symlink cannot
 * lead out) and opened with O_NOFOLLOW (a symlink swapped in after realpath is refused)
 * and O_NONBLOCK (a FIFO or device cannot hold the HTTP thread in open()); the open file is
 * then checked with fstat to be a regular file. Every refusal is a plain 404: the answer
 * does not tell what exists.
 */
#ifndef AVANET_WEB_H
#define AVANET_WEB_H

#include <stddef.h>
#include <stdint.h>

/**
 * Turn a decoded URL path ("/", "/js/app.js") into a path relative to the web root
 * ("index.html", "js/app.js") in out (n bytes). A path ending in "/" names its index.html.
 * Returns 0, or -1 when the path is refused.
 */
int av_web_sanitize(const char *url_path, char *out, size_t n);

/** The Content-Type for a file name by its extension (static string). */
const char *av_web_mime(const char *name);

/** What av_web_open() found out about the file (for its validators). */
typedef struct av_web_file {
    uint64_t size;     /**< bytes */
    uint64_t mtime_ns; /**< last modification, ns since the epoch */
    uint64_t ino;      /**< inode number */
} av_web_file;

/**
 * Open root_real/rel for reading, where root_real is the realpath() of the web root.
 * On success returns 0 with an open descriptor in *fd (the caller owns it; blocking reads)
 * and the file's size, time and inode in *f; -1 when the file is missing, not a regular
 * file or resolves outside the root.
 */
int av_web_open(const char *root_real, const char *rel, int *fd, av_web_file *f);

#endif
