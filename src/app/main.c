/*
 * main.c — build/avanet: dispatch to the sub-commands of API.md "Command line", and the
 * help of them all (`avanet --help`, `avanet help CMD`, `avanet CMD --help`: exit 0) and
 * the version (`avanet --version`, `avanet version`: exit 0). A usage error exits 2.
 */
#include <cblas.h>
#include <gsl/gsl_errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avanet/scene.h"
#include "commands.h"

static const av_command_help help_version = {
    .name = "version",
    .synopsis = "",
    .summary = "Print the solver's name and version; the version is part of every cache key",
};

static const av_command_help help_help = {
    .name = "help",
    .synopsis = "[COMMAND]",
    .summary = "Print the help of COMMAND, or of every command",
};

static int cmd_version(int argc, char **argv) {
    (void)argv;
    if (argc > 1) return av_usage_error(&help_version, "takes no arguments");
    printf("%s\n", AV_SOLVER_NAME);
    return AV_EXIT_OK;
}

static int cmd_help(int argc, char **argv);

/* OpenBLAS (pthread build) starts its worker threads when the library loads, before
 * main, and each spins on sched_yield for about 2^28 clock ticks (0.1 s of CPU) waiting
 * for work that a one-thread solve never gives it. It exports this stop of its thread
 * pool (it calls it itself before every fork); a later multi-threaded call would start
 * the pool again. Not in cblas.h, hence declared here. */
int blas_thread_shutdown_(void);

typedef struct command {
    const av_command_help *help;
    int (*run)(int argc, char **argv);
} command;

static const command commands[] = {
    {&av_help_run, av_cmd_run},
    {&av_help_validate, av_cmd_validate},
    {&av_help_material, av_cmd_material},
    {&av_help_serve, av_cmd_serve},
    {&av_help_sweep, av_cmd_sweep},
    {&help_version, cmd_version},
    {&help_help, cmd_help},
};
enum { N_COMMANDS = sizeof commands / sizeof commands[0] };

static const command *find_command(const char *name) {
    for (int i = 0; i < N_COMMANDS; i++)
        if (strcmp(commands[i].help->name, name) == 0) return &commands[i];
    return NULL;
}

/* `avanet --help`: the overview, then every command's own help. */
static void print_all_help(void) {
    printf("usage: avanet COMMAND [ARGUMENT]...\n"
           "       avanet --help | --version\n"
           "%s: the equilibrium of a flexible snow avalanche net and the creeping snowpack\n"
           "that loads it, from the command line or as an HTTP design service.\n\ncommands:\n",
           AV_SOLVER_NAME);
    for (int i = 0; i < N_COMMANDS; i++)
        printf("  %-10s%s\n", commands[i].help->name, commands[i].help->summary);
    printf("\nexit codes: 0 success; 1 the scene ran but has no equilibrium (status\n"
           "\"unstable\"); 2 bad input or usage (the message names the field or option);\n"
           "3 internal or I/O error, or a run that ended \"failed\"; 4 (serve) another\n"
           "daemon holds the SQLite file --db.\n"
           "'avanet help COMMAND' prints one command's help; 'man avanet' has them all.\n");
    for (int i = 0; i < N_COMMANDS; i++) {
        putchar('\n');
        av_help_print(stdout, commands[i].help);
    }
}

static int cmd_help(int argc, char **argv) {
    if (argc < 2) {
        print_all_help();
        return AV_EXIT_OK;
    }
    const command *c = find_command(argv[1]);
    if (argc > 2) return av_usage_error(&help_help, "takes one command, not %d", argc - 1);
    if (!c) return av_usage_error(&help_help, "unknown command \"%s\"", argv[1]);
    av_help_print(stdout, c->help);
    return AV_EXIT_OK;
}

int main(int argc, char **argv) {
    /* GSL's default handler aborts; every GSL status is checked where it is called. */
    gsl_set_error_handler_off();
    /* One BLAS thread per solve: the daemon's workers are the parallelism, and two of
     * them each running OpenBLAS's own threads would oversubscribe the cores.
     * OPENBLAS_NUM_THREADS, when set, is OpenBLAS's to honour. */
    if (!getenv("OPENBLAS_NUM_THREADS")) {
        openblas_set_num_threads(1);
        blas_thread_shutdown_();
    }
    if (argc < 2) {
        fputs("avanet: no command given (see 'avanet --help')\n", stderr);
        return AV_EXIT_INPUT;
    }
    const char *name = argv[1];
    if (strcmp(name, "--help") == 0 || strcmp(name, "-h") == 0) return cmd_help(1, argv);
    if (strcmp(name, "--version") == 0 || strcmp(name, "-V") == 0) return cmd_version(1, argv);
    const command *c = find_command(name);
    if (!c) {
        fprintf(stderr, "avanet: unknown command \"%s\" (see 'avanet --help')\n", name);
        return AV_EXIT_INPUT;
    }
    if (c->run != cmd_help && av_help_asked(argc - 1, argv + 1)) {
        av_help_print(stdout, c->help);
        return AV_EXIT_OK;
    }
    return c->run(argc - 1, argv + 1);
}
