/*
 * logline.c — timestamps, escaping and writing of the service's log lines (see logline.h).
 */
#include "logline.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

double av_wall_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void av_log_time(double t, char *out, size_t n) {
    long long total_ms = llround(t * 1e3);
    time_t sec = (time_t)(total_ms / 1000);
    int ms = (int)(total_ms % 1000);
    struct tm tm;
    gmtime_r(&sec, &tm);
    snprintf(out, n, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
             tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
}

void av_log_escape(const char *in, char *out, size_t n, int kind) {
    size_t w = 0;
    if (n == 0) return;
    for (const unsigned char *p = (const unsigned char *)in; *p; p++) {
        int plain = (*p > 0x20 || (*p == 0x20 && kind == AV_LOG_TEXT)) && *p < 0x7f && *p != '\\';
        size_t need = plain ? 1 : 4;
        if (w + need + 4 > n) { /* room for "..." and the NUL */
            if (w + 4 <= n) memcpy(out + w, "...", 3), w += 3;
            break;
        }
        if (plain)
            out[w++] = (char)*p;
        else
            w += (size_t)snprintf(out + w, n - w, "\\x%02x", *p);
    }
    out[w] = '\0';
}

void av_log_line(const char *fmt, ...) {
    char line[2048], when[32];
    av_log_time(av_wall_s(), when, sizeof when);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    fprintf(stderr, "%s %s\n", when, line);
}
