/*
 * usage.h — the command line's help and usage errors (API.md "Command line"): each
 * sub-command describes its arguments and options in one table, from which `avanet help
 * CMD`, `avanet CMD --help` and `avanet --help` print, and a usage error is one line on
 * stderr with a hint where the help is, exit code 2.
 */
#ifndef AVANET_USAGE_H
#define AVANET_USAGE_H

#include <stdio.h>

/** One option of a sub-command, as its help lists it. */
typedef struct av_option {
    const char *flag; /**< "--port", or "-o"; NULL ends a list */
    const char *arg;  /**< the value's placeholder, "N"; NULL for a switch */
    const char *help; /**< what it does and its default, one line */
} av_option;

/** A sub-command's help: everything `avanet help NAME` prints. */
typedef struct av_command_help {
    const char *name;         /**< "serve" */
    const char *synopsis;     /**< the arguments after the name, "[OPTION]..." */
    const char *summary;      /**< one line: what the command does */
    const char *description;  /**< more lines, each ending in '\n'; may be NULL */
    const av_option *options; /**< terminated by a row whose flag is NULL */
} av_command_help;

/** Print h's usage line, description and every option (then -h, --help) to out. */
void av_help_print(FILE *out, const av_command_help *h);

/**
 * Report a usage error of h: "avanet NAME: MESSAGE (see 'avanet help NAME')", one line on
 * stderr. Returns 2, the exit code of bad input.
 */
int av_usage_error(const av_command_help *h, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

/** 1 when one of argv[1..argc-1] is -h or --help. */
int av_help_asked(int argc, char **argv);

#endif
