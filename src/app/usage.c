/*
 * usage.c — help text and usage errors of the command line (usage.h).
 */
#include <stdarg.h>
#include <string.h>

#include "commands.h"
#include "usage.h"

/* Width of the option column: flags and their values fit in it, the help follows. */
enum { OPTION_COLUMN = 24 };

static void print_option(FILE *out, const char *flag, const char *arg, const char *help) {
    char left[128];
    snprintf(left, sizeof left, "%s%s%s", flag, arg ? " " : "", arg ? arg : "");
    if (strlen(left) + 4 > OPTION_COLUMN)
        fprintf(out, "  %s\n  %*s%s\n", left, OPTION_COLUMN - 2, "", help);
    else
        fprintf(out, "  %-*s%s\n", OPTION_COLUMN - 2, left, help);
}

void av_help_print(FILE *out, const av_command_help *h) {
    fprintf(out, "usage: avanet %s%s%s\n%s.\n", h->name, *h->synopsis ? " " : "", h->synopsis,
            h->summary);
    if (h->description) fprintf(out, "\n%s", h->description);
    fputs("\noptions:\n", out);
    for (const av_option *o = h->options; o && o->flag; o++)
        print_option(out, o->flag, o->arg, o->help);
    print_option(out, "-h, --help", NULL, "print this help and exit");
}

int av_usage_error(const av_command_help *h, const char *fmt, ...) {
    va_list ap;
    fprintf(stderr, "avanet %s: ", h->name);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, " (see 'avanet help %s')\n", h->name);
    return AV_EXIT_INPUT;
}

int av_help_asked(int argc, char **argv) {
    for (int i = 1; i < argc; i++)
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) return 1;
    return 0;
}
