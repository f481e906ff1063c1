/*
 * dblock.h — one daemon per SQLite file (API.md "Additions, second round", Storage).
 *
 * SQLite's own locks keep a file consistent between processes, not a job queue: a second
 * daemon's start-up requeue would take the jobs the first is running. So `avanet serve`
 * holds an exclusive flock(2) on the database file itself for as long as it runs. flock
 * locks are separate from the fcntl(2) byte-range locks SQLite takes, so the two do not
 * interfere; the kernel drops the lock when the process dies, however it dies.
 */
#ifndef AVANET_DBLOCK_H
#define AVANET_DBLOCK_H

/** Results of av_dblock_take(). */
enum { AV_DBLOCK_OK = 0, AV_DBLOCK_HELD = 1, AV_DBLOCK_ERROR = -1 };

/**
 * Open (creating it empty if absent) the file at path and take an exclusive lock on it
 * without waiting. AV_DBLOCK_OK with the open descriptor in *fd (closing it releases the
 * lock), AV_DBLOCK_HELD when another process holds it, AV_DBLOCK_ERROR with a message in err.
 */
int av_dblock_take(const char *path, int *fd, char *err, int errlen);

#endif
