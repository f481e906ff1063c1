/*
 * strbuf.h — a growing text buffer for the writers in src/io (canonical design, CSV,
 * VTK). On ENOMEM the buffer frees itself and every later call does nothing, so a
 * writer checks once at the end (s == NULL) instead of after every append.
 */
#ifndef AVANET_STRBUF_H
#define AVANET_STRBUF_H

#include <stddef.h>

typedef struct av_strbuf {
    char *s; /**< NUL-terminated text, or NULL after an allocation failure */
    size_t len, cap;
} av_strbuf;

/** Start an empty buffer (s is NULL if that allocation fails). */
void av_sb_init(av_strbuf *b);
void av_sb_put(av_strbuf *b, const char *text, size_t n);
void av_sb_puts(av_strbuf *b, const char *text);
void av_sb_printf(av_strbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/**
 * A finite number in its shortest round-trip spelling (the first of %.15g, %.16g,
 * %.17g that reads back to the same double; -0 as 0); "null" for a non-finite one.
 */
void av_sb_number(av_strbuf *b, double x);
/** Give up the text: returns b->s (the caller frees it) and empties b. */
char *av_sb_take(av_strbuf *b);

#endif
