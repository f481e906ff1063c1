/* cmd_serve.c — avanet serve (being written: the service issue). */
#include <stdio.h>

#include "commands.h"

int av_cmd_serve(int argc, char **argv) {
    (void)argc;
    (void)argv;
    fputs("avanet serve: not in this build yet\n", stderr);
    return AV_EXIT_INTERNAL;
}
