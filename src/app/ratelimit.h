/*
 * ratelimit.h — the per-client submission rate limit of avanet serve (--rate-per-min,
 * docs/api-additions.md "Storage and limits"): a token bucket per client address holding
 * at most per_min tokens, refilled at per_min a minute; a submission takes one, and with
 * none left it is refused (429) with the seconds until the next one (Retry-After).
 *
 * The buckets live in a fixed table (clients beyond it take the slot of the client seen
 * longest ago, which then starts full again), so memory stays bounded whatever the number
 * of addresses. Thread-safe. Time is passed in, so the limiter is tested without a clock.
 */
#ifndef AVANET_RATELIMIT_H
#define AVANET_RATELIMIT_H

typedef struct av_ratelimit av_ratelimit;

/** A limiter of per_min submissions a minute per client over slots clients; NULL on ENOMEM. */
av_ratelimit *av_ratelimit_new(double per_min, int slots);
void av_ratelimit_free(av_ratelimit *r);

/**
 * Take one token for client (an address as text) at time now_s (any monotonic clock, s).
 * Returns 0 when allowed, else the seconds until a token is there (> 0).
 */
double av_ratelimit_take(av_ratelimit *r, const char *client, double now_s);

#endif
