/*
 * jsonv.c — strict JSON reading with JSON Pointer errors (see avanet/jsonv.h).
 */
#include "avanet/jsonv.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void av_errors_init(av_errors *e) {
    e->list = cJSON_CreateArray();
    e->count = 0;
}

void av_errors_free(av_errors *e) {
    cJSON_Delete(e->list);
    e->list = NULL;
    e->count = 0;
}

void av_errors_add(av_errors *e, const char *path, const char *fmt, ...) {
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    e->count++;
    if (!e->list) return;
    cJSON *item = cJSON_CreateObject();
    if (!item) return;
    cJSON_AddStringToObject(item, "path", path);
    cJSON_AddStringToObject(item, "message", msg);
    cJSON_AddItemToArray(e->list, item);
}

static const char *first_field(const av_errors *e, const char *field) {
    const cJSON *first = e->list ? cJSON_GetArrayItem(e->list, 0) : NULL;
    const cJSON *v = first ? cJSON_GetObjectItemCaseSensitive(first, field) : NULL;
    return cJSON_IsString(v) ? v->valuestring : "";
}

const char *av_errors_first_path(const av_errors *e) {
    return first_field(e, "path");
}
const char *av_errors_first_message(const av_errors *e) {
    return first_field(e, "message");
}

cJSON *av_errors_to_json(const av_errors *e) {
    cJSON *root = cJSON_CreateObject();
    if (!root) return NULL;
    cJSON_AddBoolToObject(root, "valid", e->count == 0);
    cJSON *list = e->list ? cJSON_Duplicate(e->list, 1) : cJSON_CreateArray();
    cJSON_AddItemToObject(root, "errors", list);
    return root;
}

void av_path_key(char *out, const char *parent, const char *key) {
    size_t n = (size_t)snprintf(out, AV_PATH_MAX, "%s/", parent);
    for (const char *k = key; *k && n + 3 < AV_PATH_MAX; k++) {
        if (*k == '~') {
            out[n++] = '~';
            out[n++] = '0';
        } else if (*k == '/') {
            out[n++] = '~';
            out[n++] = '1';
        } else {
            out[n++] = *k;
        }
    }
    out[n < AV_PATH_MAX ? n : AV_PATH_MAX - 1] = '\0';
}

void av_path_index(char *out, const char *parent, int index) {
    snprintf(out, AV_PATH_MAX, "%s/%d", parent, index);
}

static const char *type_name(const cJSON *v) {
    if (cJSON_IsNull(v)) return "null";
    if (cJSON_IsBool(v)) return "a boolean";
    if (cJSON_IsNumber(v)) return "a number";
    if (cJSON_IsString(v)) return "a string";
    if (cJSON_IsArray(v)) return "an array";
    return "an object";
}

int av_jv_object(av_errors *e, const cJSON *node, const char *path, const char *const *allowed) {
    if (!cJSON_IsObject(node)) {
        av_errors_add(e, path, "must be an object, not %s", node ? type_name(node) : "missing");
        return 0;
    }
    const cJSON *child;
    cJSON_ArrayForEach(child, node) {
        int known = 0;
        for (const char *const *a = allowed; *a && !known; a++)
            known = strcmp(*a, child->string) == 0;
        char p[AV_PATH_MAX];
        av_path_key(p, path, child->string);
        if (!known) {
            av_errors_add(e, p, "unknown key \"%s\"", child->string);
            continue;
        }
        /* duplicate keys: the first wins in cJSON, so a second one would be ignored */
        for (const cJSON *prev = node->child; prev != child; prev = prev->next) {
            if (strcmp(prev->string, child->string) == 0) {
                av_errors_add(e, p, "duplicate key \"%s\"", child->string);
                break;
            }
        }
    }
    return 1;
}

int av_jv_has(const cJSON *obj, const char *key) {
    return cJSON_GetObjectItemCaseSensitive(obj, key) != NULL;
}

int av_jv_is_null(const cJSON *obj, const char *key) {
    return cJSON_IsNull(cJSON_GetObjectItemCaseSensitive(obj, key));
}

static void format_limit(char *buf, size_t n, const av_jv_range *r) {
    const char *lo = (r->flags & AV_JV_MIN_EXCL) ? ">" : ">=";
    const char *hi = (r->flags & AV_JV_MAX_EXCL) ? "<" : "<=";
    if (isinf(r->max))
        snprintf(buf, n, "%s %g", lo, r->min);
    else
        snprintf(buf, n, "%s %g and %s %g", lo, r->min, hi, r->max);
}

int av_jv_number(av_errors *e, const cJSON *obj, const char *path, const char *key,
                 const av_jv_range *range, double *out) {
    char p[AV_PATH_MAX], limit[96];
    av_path_key(p, path, key);
    format_limit(limit, sizeof limit, range);
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (!v) {
        if (range->flags & AV_JV_REQUIRED) {
            av_errors_add(e, p, "is required (a number %s)", limit);
            return 0;
        }
        *out = range->def;
        return 1;
    }
    if (cJSON_IsNull(v)) {
        if (range->flags & AV_JV_NULLABLE) {
            *out = range->null_value;
            return 1;
        }
        av_errors_add(e, p, "must be a number %s, not null", limit);
        return 0;
    }
    if (!cJSON_IsNumber(v)) {
        av_errors_add(e, p, "must be a number %s, not %s", limit, type_name(v));
        return 0;
    }
    double x = v->valuedouble;
    if (!isfinite(x)) {
        av_errors_add(e, p, "must be a finite number %s", limit);
        return 0;
    }
    int lo_ok = (range->flags & AV_JV_MIN_EXCL) ? x > range->min : x >= range->min;
    int hi_ok = (range->flags & AV_JV_MAX_EXCL) ? x < range->max : x <= range->max;
    if (!lo_ok || !hi_ok) {
        av_errors_add(e, p, "is %g; it must be %s", x, limit);
        return 0;
    }
    if ((range->flags & AV_JV_INTEGER) && x != floor(x)) {
        av_errors_add(e, p, "is %g; it must be a whole number %s", x, limit);
        return 0;
    }
    *out = x;
    return 1;
}

int av_jv_enum(av_errors *e, const cJSON *obj, const char *path, const char *key,
               const char *const *choices, int def, int *out) {
    char p[AV_PATH_MAX], list[256] = "";
    av_path_key(p, path, key);
    for (const char *const *c = choices; *c; c++) {
        size_t n = strlen(list);
        snprintf(list + n, sizeof list - n, "%s\"%s\"", n ? ", " : "", *c);
    }
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (!v) {
        if (def < 0) {
            av_errors_add(e, p, "is required (one of %s)", list);
            return 0;
        }
        *out = def;
        return 1;
    }
    if (cJSON_IsString(v)) {
        for (int i = 0; choices[i]; i++) {
            if (strcmp(choices[i], v->valuestring) == 0) {
                *out = i;
                return 1;
            }
        }
    }
    av_errors_add(e, p, "must be one of %s", list);
    return 0;
}

/* Returns the byte offset of the first invalid UTF-8 sequence, or -1. */
static long utf8_invalid_at(const unsigned char *s, size_t len) {
    size_t i = 0;
    while (i < len) {
        unsigned char c = s[i];
        size_t need;
        unsigned int cp;
        if (c < 0x80) {
            i++;
            continue;
        } else if ((c & 0xE0) == 0xC0) {
            need = 1;
            cp = c & 0x1F;
        } else if ((c & 0xF0) == 0xE0) {
            need = 2;
            cp = c & 0x0F;
        } else if ((c & 0xF8) == 0xF0) {
            need = 3;
            cp = c & 0x07;
        } else {
            return (long)i;
        }
        for (size_t k = 1; k <= need; k++) {
            if (i + k >= len || (s[i + k] & 0xC0) != 0x80) return (long)i;
            cp = (cp << 6) | (s[i + k] & 0x3F);
        }
        static const unsigned int min_cp[4] = {0, 0x80, 0x800, 0x10000};
        if (cp < min_cp[need] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return (long)i;
        i += need + 1;
    }
    return -1;
}

/* Where a number token starting at s[i] breaks RFC 8259's grammar (section 6), which
 * cJSON's strtod reading does not hold it to: a leading zero ("035"), a '.' without digits
 * after it ("35."), an exponent without digits ("1e"). Returns the offset and sets *why,
 * or -1; *end receives the offset after the token. */
static long number_fault_at(const char *s, size_t len, size_t i, size_t *end, const char **why) {
    size_t k = i + (s[i] == '-');
    long at = -1;
#define DIGIT(j) ((j) < len && s[j] >= '0' && s[j] <= '9')
    if (k < len && s[k] == '0' && DIGIT(k + 1)) at = (long)k, *why = "a number with a leading zero";
    while (DIGIT(k))
        k++;
    if (k < len && s[k] == '.') {
        if (!DIGIT(k + 1) && at < 0) at = (long)k, *why = "a number without digits after its '.'";
        for (k++; DIGIT(k);)
            k++;
    }
    if (k < len && (s[k] == 'e' || s[k] == 'E')) {
        size_t e = k++;
        if (k < len && (s[k] == '+' || s[k] == '-')) k++;
        if (!DIGIT(k) && at < 0) at = (long)e, *why = "a number without digits in its exponent";
        while (DIGIT(k))
            k++;
    }
#undef DIGIT
    *end = k;
    return at;
}

/* Faults of the text that cJSON would let through or misread, with the byte offset of the
 * first, or -1: a byte order mark (RFC 8259 section 8.1: not to be added), nesting deeper
 * than limit, a control character written raw inside a string (section 7 wants it
 * escaped), an escaped NUL ("\u0000": cJSON's strings end at it, so "draft\u0000junk"
 * would read as "draft"), and the number faults of number_fault_at(). */
static long lexical_fault_at(const char *s, size_t len, int limit, char *why, size_t n) {
    int depth = 0, in_string = 0;
    const char *what = NULL;
    long at = -1;
    if (len >= 3 && memcmp(s, "\xEF\xBB\xBF", 3) == 0) {
        snprintf(why, n, "a byte order mark at byte 0; JSON text must not begin with one");
        return 0;
    }
    for (size_t i = 0; i < len && at < 0; i++) {
        unsigned char c = (unsigned char)s[i];
        if (in_string) {
            if (c < 0x20) {
                at = (long)i, what = "unescaped control character in a string";
            } else if (c == '\\') {
                if (i + 5 < len && memcmp(s + i + 1, "u0000", 5) == 0)
                    at = (long)i, what = "an escaped NUL (\\u0000) in a string";
                i++;
            } else if (c == '"') {
                in_string = 0;
            }
        } else if (c == '"') {
            in_string = 1;
        } else if (c == '{' || c == '[') {
            if (++depth > limit) {
                snprintf(why, n, "nesting deeper than %d levels at byte %zu", limit, i);
                return (long)i;
            }
        } else if (c == '}' || c == ']') {
            depth--;
        } else if (c == '-' || (c >= '0' && c <= '9')) {
            size_t end = i;
            at = number_fault_at(s, len, i, &end, &what);
            i = end - 1;
        }
    }
    if (at >= 0) snprintf(why, n, "%s at byte %ld", what, at);
    return at;
}

cJSON *av_json_parse(const char *buf, size_t len, av_errors *e) {
    long at = utf8_invalid_at((const unsigned char *)buf, len);
    if (at >= 0) {
        av_errors_add(e, "", "invalid UTF-8 at byte %ld", at);
        return NULL;
    }
    char why[160];
    if (lexical_fault_at(buf, len, AV_JSON_MAX_DEPTH, why, sizeof why) >= 0) {
        av_errors_add(e, "", "%s", why);
        return NULL;
    }
    char *copy = malloc(len + 1);
    if (!copy) {
        av_errors_add(e, "", "out of memory reading %zu bytes", len);
        return NULL;
    }
    memcpy(copy, buf, len);
    copy[len] = '\0';
    if (memchr(copy, '\0', len)) {
        av_errors_add(e, "", "NUL byte inside the JSON text");
        free(copy);
        return NULL;
    }
    const char *end = NULL;
    cJSON *root = cJSON_ParseWithLengthOpts(copy, len + 1, &end, 1);
    if (!root) {
        long off = end ? (long)(end - copy) : 0;
        av_errors_add(e, "", "malformed JSON at byte %ld", off);
    }
    free(copy);
    return root;
}
