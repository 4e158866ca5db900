/* neckmon: the command line. `neckmon COMMAND [options]`; see `neckmon --help`. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"

typedef struct {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *help;
} command;

static const command COMMANDS[] = {
    {"channels", nm_cmd_channels, "list the channels of a test (ISO-MME, MAT, HDF5, CSV)"},
    {"convert", nm_cmd_convert, "write a test's channels in another format"},
    {"fsu", nm_cmd_fsu, "virtual functional spinal unit tests against Panjabi 2001, Nightingale 2007"},
    {"criteria", nm_cmd_criteria, "dummy neck criteria: Nij (4 modes), peak loads, Nkm, NIC, risk"},
    {"run", nm_cmd_run, "simulate the neck driven by the test's T1 motion: report.json, timeseries.h5"},
    {"batch", nm_cmd_batch, "run a whole test series (forked per test, -j N, --resume, --mpi): summaries, Nij vs model"},
    {"rate", nm_cmd_rate, "ISO/TS 18571 objective rating of a channel against a reference curve"},
};

static void usage(FILE *fp)
{
    fprintf(fp, "neckmon %s: a simulated neck injury monitor for crash-test dummy data\n\n"
                "usage: neckmon COMMAND [options]   (neckmon COMMAND --help for its options)\n\n"
                "commands:\n", NM_VERSION);
    for (size_t i = 0; i < sizeof COMMANDS / sizeof COMMANDS[0]; i++)
        fprintf(fp, "  %-10s %s\n", COMMANDS[i].name, COMMANDS[i].help);
    fprintf(fp, "\nexit codes: 0 ok, 1 failure, 2 usage error, 3 bad input\n");
}

int nm_cli_exit_code(nm_status st)
{
    switch (st) {
    case NM_OK: return NM_EXIT_OK;
    case NM_ERR_USAGE: return NM_EXIT_USAGE;
    case NM_ERR_INPUT: return NM_EXIT_INPUT;
    default: return NM_EXIT_FAIL;
    }
}

int nm_cli_fail(const nm_error *err)
{
    char buf[2048];
    fprintf(stderr, "neckmon: %s\n", nm_error_format(err, buf, sizeof buf));
    return nm_cli_exit_code(err->status);
}

int nm_cli_usage(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "neckmon %s: ", cmd);
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, " (see 'neckmon %s --help')\n", cmd);
    va_end(ap);
    return NM_EXIT_USAGE;
}

int nm_cli_number(const char *s, double *out)
{
    if (!s)
        return -1;
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end || errno || !isfinite(v))
        return -1;
    *out = v;
    return 0;
}

int main(int argc, char **argv)
{
    nm_cli_memory_setup();
    if (argc < 2) {
        usage(stderr);
        return NM_EXIT_USAGE;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "help") == 0) {
        usage(stdout);
        return NM_EXIT_OK;
    }
    if (strcmp(argv[1], "--version") == 0) {
        printf("neckmon %s\n", NM_VERSION);
        return NM_EXIT_OK;
    }
    for (size_t i = 0; i < sizeof COMMANDS / sizeof COMMANDS[0]; i++)
        if (strcmp(argv[1], COMMANDS[i].name) == 0)
            return COMMANDS[i].run(argc - 1, argv + 1);
    fprintf(stderr, "neckmon: unknown command '%s'\n\n", argv[1]);
    usage(stderr);
    return NM_EXIT_USAGE;
}
