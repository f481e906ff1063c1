/*
 * pointer.c — JSON Pointers (RFC 6901) into cJSON trees (see avanet/pointer.h).
 *
 * A pointer is "" or a sequence of "/" + token; in a token "~1" stands for "/" and "~0"
 * for "~" (any other "~" is malformed). An array index is "0" or a decimal number without
 * a leading zero.
 */
#include "avanet/pointer.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define TOKEN_MAX 256

static int say(char *why, size_t n, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static int say(char *why, size_t n, const char *fmt, ...) {
    if (why && n) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(why, n, fmt, ap);
        va_end(ap);
    }
    return -1;
}

/* Read the token at *p (just after its "/") into tok, unescaped; *p moves to the next "/"
 * or the end. Returns 0, or -1 when the token is malformed or too long. */
static int read_token(const char **p, char *tok, char *why, size_t why_len) {
    size_t n = 0;
    const char *s = *p;
    for (; *s && *s != '/'; s++) {
        char c = *s;
        if (c == '~') {
            if (s[1] != '0' && s[1] != '1')
                return say(why, why_len, "\"~\" must be followed by 0 or 1 (RFC 6901)");
            c = *++s == '0' ? '~' : '/';
        }
        if (n + 1 >= TOKEN_MAX)
            return say(why, why_len, "a token is longer than %d bytes", TOKEN_MAX);
        tok[n++] = c;
    }
    tok[n] = '\0';
    *p = s;
    return 0;
}

/* The element of array a that tok names, or NULL with the reason in why. */
static cJSON *array_item(const cJSON *a, const char *tok, const char *at, char *why,
                         size_t why_len) {
    int size = cJSON_GetArraySize(a);
    size_t len = strlen(tok);
    int ok = len > 0 && len <= 9 && strspn(tok, "0123456789") == len && (tok[0] != '0' || len == 1);
    if (!ok) {
        say(why, why_len, "%s is an array: \"%s\" is not an index (0 to %d)",
            at[0] ? at : "the root", tok, size - 1);
        return NULL;
    }
    long i = 0;
    for (size_t k = 0; k < len; k++)
        i = i * 10 + (tok[k] - '0');
    if (i >= size) {
        say(why, why_len, "%s has %d element%s: there is no element %ld", at[0] ? at : "the root",
            size, size == 1 ? "" : "s", i);
        return NULL;
    }
    return cJSON_GetArrayItem(a, (int)i);
}

/*
 * Walk pointer in root to the container of its last token, which goes into tok. Returns
 * the container, or NULL with the reason in why. at receives the pointer's prefix that
 * names the container (for messages).
 */
static cJSON *parent_of(const cJSON *root, const char *pointer, char *tok, char *at, char *why,
                        size_t why_len) {
    at[0] = '\0';
    if (!pointer || pointer[0] != '/') {
        say(why, why_len, "a pointer must start with \"/\" (the whole design cannot be varied)");
        return NULL;
    }
    if (strlen(pointer) >= TOKEN_MAX) {
        say(why, why_len, "the pointer is longer than %d bytes", TOKEN_MAX - 1);
        return NULL;
    }
    const cJSON *node = root;
    const char *p = pointer + 1;
    for (;;) {
        const char *start = p;
        if (read_token(&p, tok, why, why_len) != 0) return NULL;
        if (*p == '\0') break; /* tok is the last token */
        const cJSON *next = NULL;
        if (cJSON_IsArray(node)) {
            next = array_item(node, tok, at, why, why_len);
        } else if (cJSON_IsObject(node)) {
            next = cJSON_GetObjectItemCaseSensitive(node, tok);
            if (!next) say(why, why_len, "%s has no member \"%s\"", at[0] ? at : "the root", tok);
        } else {
            say(why, why_len, "%s is neither an object nor an array", at);
        }
        if (!next) return NULL;
        node = next;
        size_t n = strlen(at);
        snprintf(at + n, TOKEN_MAX - n, "/%.*s", (int)(p - start), start);
        p++;
    }
    if (!cJSON_IsArray(node) && !cJSON_IsObject(node)) {
        say(why, why_len, "%s is neither an object nor an array", at[0] ? at : "the root");
        return NULL;
    }
    return (cJSON *)node;
}

const cJSON *av_pointer_get(const cJSON *root, const char *pointer) {
    char tok[TOKEN_MAX], at[TOKEN_MAX];
    if (pointer && pointer[0] == '\0') return root;
    const cJSON *parent = parent_of(root, pointer, tok, at, NULL, 0);
    if (!parent) return NULL;
    if (cJSON_IsArray(parent)) return array_item(parent, tok, at, NULL, 0);
    return cJSON_GetObjectItemCaseSensitive(parent, tok);
}

int av_pointer_check(const cJSON *root, const char *pointer, char *why, size_t why_len) {
    char tok[TOKEN_MAX], at[TOKEN_MAX];
    const cJSON *parent = parent_of(root, pointer, tok, at, why, why_len);
    if (!parent) return -1;
    if (cJSON_IsArray(parent) && !array_item(parent, tok, at, why, why_len)) return -1;
    return 0;
}

int av_pointer_set(cJSON *root, const char *pointer, cJSON *value, char *why, size_t why_len) {
    char tok[TOKEN_MAX], at[TOKEN_MAX];
    cJSON *parent = parent_of(root, pointer, tok, at, why, why_len);
    if (!parent) return -1;
    if (cJSON_IsArray(parent)) {
        cJSON *old = array_item(parent, tok, at, why, why_len);
        if (!old) return -1;
        return cJSON_ReplaceItemViaPointer(parent, old, value) ? 0
                                                               : say(why, why_len, "out of memory");
    }
    /* An object member keeps its key: cJSON's by-key replacement copies it to value. */
    if (cJSON_GetObjectItemCaseSensitive(parent, tok))
        return cJSON_ReplaceItemInObjectCaseSensitive(parent, tok, value)
                   ? 0
                   : say(why, why_len, "out of memory");
    return cJSON_AddItemToObject(parent, tok, value) ? 0 : say(why, why_len, "out of memory");
}
