/*
 * ratelimit.c — token buckets per client address in a fixed table (see ratelimit.h).
 */
#include "ratelimit.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct bucket {
    char client[48]; /* "" when free; an IPv6 address fits in 46 bytes */
    double tokens, at_s;
} bucket;

struct av_ratelimit {
    pthread_mutex_t lock;
    double per_min;
    int n;
    bucket *b;
};

av_ratelimit *av_ratelimit_new(double per_min, int slots) {
    av_ratelimit *r = calloc(1, sizeof *r);
    if (!r || !(r->b = calloc((size_t)slots, sizeof *r->b))) {
        free(r);
        return NULL;
    }
    pthread_mutex_init(&r->lock, NULL);
    r->per_min = per_min;
    r->n = slots;
    return r;
}

void av_ratelimit_free(av_ratelimit *r) {
    if (!r) return;
    pthread_mutex_destroy(&r->lock);
    free(r->b);
    free(r);
}

/* The client's bucket, or the least recently used one, reset full for it. */
static bucket *find(av_ratelimit *r, const char *client, double now_s) {
    bucket *oldest = &r->b[0];
    for (int i = 0; i < r->n; i++) {
        if (strcmp(r->b[i].client, client) == 0) return &r->b[i];
        if (!r->b[i].client[0] || r->b[i].at_s < oldest->at_s) oldest = &r->b[i];
        if (!r->b[i].client[0]) break;
    }
    snprintf(oldest->client, sizeof oldest->client, "%s", client);
    oldest->tokens = r->per_min;
    oldest->at_s = now_s;
    return oldest;
}

double av_ratelimit_take(av_ratelimit *r, const char *client, double now_s) {
    double wait = 0.0, rate = r->per_min / 60.0;
    pthread_mutex_lock(&r->lock);
    bucket *b = find(r, client, now_s);
    if (now_s > b->at_s) b->tokens += (now_s - b->at_s) * rate;
    if (b->tokens > r->per_min) b->tokens = r->per_min;
    b->at_s = now_s;
    if (b->tokens >= 1.0)
        b->tokens -= 1.0;
    else
        wait = (1.0 - b->tokens) / rate;
    pthread_mutex_unlock(&r->lock);
    return wait;
}
