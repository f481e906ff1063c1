/* cmd_material.c — avanet material (being written: the snow law issue). */
#include <stdio.h>

#include "commands.h"

int av_cmd_material(int argc, char **argv) {
    (void)argc;
    (void)argv;
    fputs("avanet material: not in this build yet\n", stderr);
    return AV_EXIT_INTERNAL;
}
