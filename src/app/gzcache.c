/*
 * gzcache.c — a small LRU of gzip bodies of static files by ETag (see gzcache.h).
 */
#include "gzcache.h"

#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct entry {
    char etag[96]; /* "" when free */
    char *z;
    size_t len;
    uint64_t used; /* the clock at its last use */
} entry;

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static entry entries[AV_GZCACHE_ENTRIES];
static size_t total;
static uint64_t clock_;

static void drop(entry *e) {
    total -= e->len;
    free(e->z);
    memset(e, 0, sizeof *e);
}

int av_gzcache_get(const char *etag, char **out, size_t *len) {
    int found = 0;
    pthread_mutex_lock(&lock);
    for (int i = 0; i < AV_GZCACHE_ENTRIES && !found; i++) {
        entry *e = &entries[i];
        if (!e->etag[0] || strcmp(e->etag, etag) != 0) continue;
        if ((*out = malloc(e->len ? e->len : 1))) {
            memcpy(*out, e->z, e->len);
            *len = e->len;
            e->used = ++clock_;
            found = 1;
        }
        break;
    }
    pthread_mutex_unlock(&lock);
    return found;
}

void av_gzcache_put(const char *etag, const char *z, size_t len) {
    if (len > AV_GZCACHE_BYTES || strlen(etag) >= sizeof entries[0].etag) return;
    char *copy = malloc(len ? len : 1);
    if (!copy) return;
    memcpy(copy, z, len);
    pthread_mutex_lock(&lock);
    for (int i = 0; i < AV_GZCACHE_ENTRIES; i++)
        if (entries[i].etag[0] && strcmp(entries[i].etag, etag) == 0) drop(&entries[i]);
    /* evict the least recently used until one entry is free and the bytes fit */
    for (;;) {
        entry *lru = NULL, *free_slot = NULL;
        for (int i = 0; i < AV_GZCACHE_ENTRIES; i++) {
            entry *e = &entries[i];
            if (!e->etag[0])
                free_slot = free_slot ? free_slot : e;
            else if (!lru || e->used < lru->used)
                lru = e;
        }
        if (free_slot && total + len <= AV_GZCACHE_BYTES) {
            snprintf(free_slot->etag, sizeof free_slot->etag, "%s", etag);
            free_slot->z = copy;
            free_slot->len = len;
            free_slot->used = ++clock_;
            total += len;
            break;
        }
        drop(lru); /* not NULL: a full table or too many bytes means some entry is in use */
    }
    pthread_mutex_unlock(&lock);
}

void av_gzcache_clear(void) {
    pthread_mutex_lock(&lock);
    for (int i = 0; i < AV_GZCACHE_ENTRIES; i++)
        if (entries[i].etag[0]) drop(&entries[i]);
    pthread_mutex_unlock(&lock);
}
