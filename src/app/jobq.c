/*
 * jobq.c — FIFO of job ids as a growable ring buffer (see jobq.h).
 */
#include "jobq.h"

#include <stdlib.h>

void av_jobq_init(av_jobq *q) {
    q->ids = NULL;
    q->cap = q->head = q->len = 0;
}

void av_jobq_free(av_jobq *q) {
    free(q->ids);
    av_jobq_init(q);
}

int av_jobq_push(av_jobq *q, int64_t id) {
    if (q->len == q->cap) {
        int ncap = q->cap ? q->cap * 2 : 16;
        int64_t *n = malloc((size_t)ncap * sizeof *n);
        if (!n) return -1;
        /* Unroll the ring so the oldest entry sits at index 0 of the new buffer. */
        for (int i = 0; i < q->len; i++)
            n[i] = q->ids[(q->head + i) % q->cap];
        free(q->ids);
        q->ids = n;
        q->cap = ncap;
        q->head = 0;
    }
    q->ids[(q->head + q->len) % q->cap] = id;
    q->len++;
    return 0;
}

int av_jobq_pop(av_jobq *q, int64_t *id) {
    if (q->len == 0) return 0;
    *id = q->ids[q->head];
    q->head = (q->head + 1) % q->cap;
    q->len--;
    return 1;
}

int av_jobq_position(const av_jobq *q, int64_t id) {
    for (int i = 0; i < q->len; i++)
        if (q->ids[(q->head + i) % q->cap] == id) return i + 1;
    return 0;
}

int av_jobq_remove(av_jobq *q, int64_t id) {
    int pos = av_jobq_position(q, id);
    if (pos == 0) return 0;
    for (int i = pos - 1; i + 1 < q->len; i++)
        q->ids[(q->head + i) % q->cap] = q->ids[(q->head + i + 1) % q->cap];
    q->len--;
    return 1;
}
