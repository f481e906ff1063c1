/*
 * strbuf.c — growing text buffer of the src/io writers (see strbuf.h).
 */
#include "strbuf.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void av_sb_init(av_strbuf *b) {
    b->cap = 256;
    b->len = 0;
    b->s = malloc(b->cap);
    if (b->s) b->s[0] = '\0';
}

static void fail(av_strbuf *b) {
    free(b->s);
    b->s = NULL;
}

void av_sb_put(av_strbuf *b, const char *text, size_t n) {
    if (!b->s) return;
    if (b->len + n + 1 > b->cap) {
        size_t cap = b->cap * 2 + n + 1;
        char *s = realloc(b->s, cap);
        if (!s) {
            fail(b);
            return;
        }
        b->s = s;
        b->cap = cap;
    }
    memcpy(b->s + b->len, text, n);
    b->len += n;
    b->s[b->len] = '\0';
}

void av_sb_puts(av_strbuf *b, const char *text) {
    av_sb_put(b, text, strlen(text));
}

void av_sb_printf(av_strbuf *b, const char *fmt, ...) {
    char small[256];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(small, sizeof small, fmt, ap);
    va_end(ap);
    if (n < 0) {
        fail(b);
        return;
    }
    if ((size_t)n < sizeof small) {
        av_sb_put(b, small, (size_t)n);
        return;
    }
    char *big = malloc((size_t)n + 1);
    if (!big) {
        fail(b);
        return;
    }
    va_start(ap, fmt);
    vsnprintf(big, (size_t)n + 1, fmt, ap);
    va_end(ap);
    av_sb_put(b, big, (size_t)n);
    free(big);
}

void av_sb_number(av_strbuf *b, double x) {
    char tmp[40];
    if (!isfinite(x)) {
        av_sb_puts(b, "null");
        return;
    }
    if (x == 0) x = 0; /* -0 */
    for (int prec = 15; prec <= 17; prec++) {
        snprintf(tmp, sizeof tmp, "%.*g", prec, x);
        if (strtod(tmp, NULL) == x) break;
    }
    av_sb_puts(b, tmp);
}

char *av_sb_take(av_strbuf *b) {
    char *s = b->s;
    b->s = NULL;
    b->len = b->cap = 0;
    return s;
}
