/*
 * compress.h — gzip of HTTP response bodies (RFC 9110 8.4.1.3, RFC 1952) with zlib.
 *
 * The transport compresses a body when the client accepts gzip, its type is text (JSON,
 * CSV, VTK, JavaScript, CSS, HTML, SVG) and it is larger than AV_GZIP_MIN bytes: below
 * that the gzip header and the deflate block cost about what they save.
 */
#ifndef AVANET_COMPRESS_H
#define AVANET_COMPRESS_H

#include <stddef.h>

/** Bodies of at most this many bytes are sent as they are. */
#define AV_GZIP_MIN 1024

/** Whether a Content-Type is worth compressing (text, JSON, SVG). */
int av_gzip_worth(const char *content_type);

/**
 * The gzip member of in[0..len) at level 6 into *out (malloc'd) and *out_len. Returns 0, or
 * -1 when memory ran out (nothing allocated).
 */
int av_gzip(const char *in, size_t len, char **out, size_t *out_len);

#endif
