/*
 * jobq.h — the FIFO of job ids waiting for a worker (API.md "HTTP", POST /api/v1/designs).
 *
 * Plain data, no locking: the job pool (jobs.c) guards it with its mutex. The queue grows
 * as needed; the bound on what clients may submit (429) is the pool's business, so that a
 * restart can re-queue every job the database holds whatever the bound.
 */
#ifndef AVANET_JOBQ_H
#define AVANET_JOBQ_H

#include <stdint.h>

typedef struct av_jobq {
    int64_t *ids; /**< owned ring buffer of cap entries */
    int cap;      /**< allocated entries */
    int head;     /**< index of the oldest entry */
    int len;      /**< entries in use */
} av_jobq;

/** An empty queue (no allocation until the first push). */
void av_jobq_init(av_jobq *q);
/** Free the buffer and leave an empty queue. */
void av_jobq_free(av_jobq *q);
/** Append id at the tail. Returns 0, or -1 when memory ran out (queue unchanged). */
int av_jobq_push(av_jobq *q, int64_t id);
/** Take the oldest id into *id. Returns 1, or 0 when the queue is empty. */
int av_jobq_pop(av_jobq *q, int64_t *id);
/** Remove id wherever it is, keeping the order of the others. Returns 1 if it was there. */
int av_jobq_remove(av_jobq *q, int64_t id);
/** 1-based place of id in the queue (1 = next to run), or 0 when absent. */
int av_jobq_position(const av_jobq *q, int64_t id);

#endif
