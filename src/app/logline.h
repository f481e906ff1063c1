/*
 * logline.h — the service's log lines on stderr (docs/api-additions.md "Access log"): one
 * line per HTTP request,
 *     2026-12-21T17:59:13.123Z 127.0.0.1 GET /path?query 200 1234 B 0.4 ms
 * and one per job event ("job 12 started", "job 12 done 3.4 s", "job 12 failed: …"),
 * each written by one call so that lines from several threads never interleave.
 *
 * Anything a client or a design controls is escaped first: bytes below 0x20, 0x7f and
 * above, and the backslash become \xHH, and so does the space in a field (the request
 * target), so that no request can write a line break or a field separator into the log and
 * forge a line. A message that ends its line keeps its spaces.
 */
#ifndef AVANET_LOGLINE_H
#define AVANET_LOGLINE_H

#include <stddef.h>

/** UTC time t (Unix seconds) as 2026-12-21T17:59:13.123Z into out (at least 32 bytes). */
void av_log_time(double t, char *out, size_t n);

/** av_log_escape() of a field (spaces escaped) or of the text ending a line (kept). */
enum { AV_LOG_FIELD = 0, AV_LOG_TEXT = 1 };

/** Escape in (NUL-terminated) into out (n bytes), cutting it short with "..." if needed. */
void av_log_escape(const char *in, char *out, size_t n, int kind);

/** Print "<now> " and the formatted text (escaped by the caller) as one line on stderr. */
void av_log_line(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/** Wall-clock time, Unix seconds. */
double av_wall_s(void);

#endif
