/*
 * dblock.c — the exclusive lock of a daemon on its SQLite file (see dblock.h).
 */
#define _DEFAULT_SOURCE /* flock */
#include "dblock.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/file.h>
#include <unistd.h>

int av_dblock_take(const char *path, int *fd, char *err, int errlen) {
    *fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (*fd < 0) {
        snprintf(err, (size_t)errlen, "%s: %s", path, strerror(errno));
        return AV_DBLOCK_ERROR;
    }
    if (flock(*fd, LOCK_EX | LOCK_NB) == 0) return AV_DBLOCK_OK;
    int e = errno;
    close(*fd);
    *fd = -1;
    if (e == EWOULDBLOCK) {
        snprintf(err, (size_t)errlen,
                 "%s is in use by another avanet serve (a SQLite file serves one daemon; "
                 "share a PostgreSQL database between daemons: --db postgresql://...)",
                 path);
        return AV_DBLOCK_HELD;
    }
    snprintf(err, (size_t)errlen, "%s: lock: %s", path, strerror(e));
    return AV_DBLOCK_ERROR;
}
