/*
 * commands.h — the sub-commands of build/avanet (API.md "Command line").
 * Each returns the process exit code: 0 success, 1 unstable scene, 2 bad input,
 * 3 internal or I/O error, 4 (serve) the SQLite file is another daemon's.
 */
#ifndef AVANET_COMMANDS_H
#define AVANET_COMMANDS_H

#include <stddef.h>

#include "usage.h"

enum {
    AV_EXIT_OK = 0,
    AV_EXIT_UNSTABLE = 1,
    AV_EXIT_INPUT = 2,
    AV_EXIT_INTERNAL = 3,
    AV_EXIT_DB_IN_USE = 4
};

int av_cmd_run(int argc, char **argv);
int av_cmd_validate(int argc, char **argv);
int av_cmd_material(int argc, char **argv);
int av_cmd_serve(int argc, char **argv);
int av_cmd_sweep(int argc, char **argv);

/* Their help, next to each command's option parsing (usage.h). */
extern const av_command_help av_help_run;
extern const av_command_help av_help_validate;
extern const av_command_help av_help_material;
extern const av_command_help av_help_serve;
extern const av_command_help av_help_sweep;

/**
 * Read a whole file (or "-" for standard input) into a NUL-terminated buffer the caller
 * frees. Returns NULL and sets *len = 0 on error (errno kept).
 */
char *av_read_file(const char *path, size_t *len);

#endif
