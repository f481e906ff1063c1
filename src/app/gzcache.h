/*
 * gzcache.h — gzip bodies of static files kept in memory, keyed by the file's ETag (inode,
 * size and modification time: a changed file has another), so that a page's large scripts
 * are compressed once rather than on each first load of each browser (three.core.js,
 * 1.47 MB: 89 ms a time at level 6).
 *
 * A fixed number of entries holding at most a fixed number of bytes in all; the entry used
 * longest ago gives way. Thread-safe; lookups hand out copies, so an entry may be replaced
 * while its copy is still being sent.
 */
#ifndef AVANET_GZCACHE_H
#define AVANET_GZCACHE_H

#include <stddef.h>

#define AV_GZCACHE_ENTRIES 32
#define AV_GZCACHE_BYTES (32u * 1024 * 1024)

/** A copy of the gzip body stored under etag into *out (malloc'd), *len. 1 found, 0 not. */
int av_gzcache_get(const char *etag, char **out, size_t *len);

/** Store a copy of the gzip body z[0..len) under etag (nothing when it does not fit). */
void av_gzcache_put(const char *etag, const char *z, size_t len);

/** Drop every entry (the end of the process, and tests). */
void av_gzcache_clear(void);

#endif
