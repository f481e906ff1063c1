/*
 * main.c — build/avanet: dispatch to the sub-commands of API.md.
 */
#include <gsl/gsl_errno.h>
#include <stdio.h>
#include <string.h>

#include "avanet/scene.h"
#include "commands.h"

static int usage(FILE *out) {
    fputs("usage:\n"
          "  avanet run DESIGN.json [-o RESULT.json] [--vtk DIR] [--csv DIR] [--quiet]\n"
          "  avanet validate DESIGN.json\n"
          "  avanet material RVE.json\n"
          "  avanet serve [--listen 127.0.0.1] [--port 8080] [--db avanet.db] [--web web]"
          " [--workers N]\n"
          "                [--token-file F] [--budget-s S] [--queue N] [--cases DIR]\n"
          "  avanet sweep SWEEP.json [-o TABLE] [--threads N] [--quiet] | --emit DIR\n"
          "  avanet sweep --collect DIR [-o TABLE]\n"
          "  avanet version\n",
          out);
    return out == stdout ? AV_EXIT_OK : AV_EXIT_INPUT;
}

int main(int argc, char **argv) {
    /* GSL's default handler aborts; every GSL status is checked where it is called. */
    gsl_set_error_handler_off();
    if (argc < 2) return usage(stderr);
    const char *cmd = argv[1];
    if (strcmp(cmd, "run") == 0) return av_cmd_run(argc - 1, argv + 1);
    if (strcmp(cmd, "validate") == 0) return av_cmd_validate(argc - 1, argv + 1);
    if (strcmp(cmd, "material") == 0) return av_cmd_material(argc - 1, argv + 1);
    if (strcmp(cmd, "serve") == 0) return av_cmd_serve(argc - 1, argv + 1);
    if (strcmp(cmd, "sweep") == 0) return av_cmd_sweep(argc - 1, argv + 1);
    if (strcmp(cmd, "version") == 0) {
        printf("%s\n", AV_SOLVER_NAME);
        return AV_EXIT_OK;
    }
    if (strcmp(cmd, "help") == 0 || strcmp(cmd, "--help") == 0 || strcmp(cmd, "-h") == 0)
        return usage(stdout);
    fprintf(stderr, "avanet: unknown command \"%s\"\n", cmd);
    return usage(stderr);
}
