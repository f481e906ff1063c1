/* cmd_run.c — avanet run / validate (being written: the scene solver issue). */
#include <stdio.h>

#include "commands.h"

int av_cmd_run(int argc, char **argv) {
    (void)argc;
    (void)argv;
    fputs("avanet run: not in this build yet\n", stderr);
    return AV_EXIT_INTERNAL;
}

int av_cmd_validate(int argc, char **argv) {
    (void)argc;
    (void)argv;
    fputs("avanet validate: not in this build yet\n", stderr);
    return AV_EXIT_INTERNAL;
}
