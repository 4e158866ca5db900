/* Benchmark: the whole `neckmon run` on an NBDL 12 g volunteer test, import to report.
 *
 * Runs build/neckmon run INPUT -o TMP --quiet REPEATS times as a child process (what a user
 * waits for, process start-up and library loading included), twice: with the model taken from
 * the cache of loaded models (src/model/cache.c; a first run, not counted, fills it: what every
 * run after the first sees) and with NECKMON_CACHE=off (the deck parsed every time: a first
 * run's figure, less the entry's writing). For each it prints the median wall time
 * and the median of each stage neckmon reports in report.json "timing" (import, filter and
 * criteria, kinematics, simulation, output; loading the model deck and tables before them), with the solver's statistics of the last run.
 * Usage: bench_run [INPUT] [REPEATS] [NECKMON] [--threads N] (passed on to the run) */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "neckmon/core.h"

#define MAXREP 200
#define NSTAGE 6

static const char *STAGE[NSTAGE] = {"load_model_tables_s", "import_s", "filter_criteria_s", "kinematics_s",
                                    "simulation_s", "output_s"};

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static const char *threads; /* --threads N for the runs, or NULL */

// one run as a child process; wall seconds, or -1
static double run_once(const char *bin, const char *input, const char *dir)
{
    double t0 = now();
    pid_t pid = fork();
    if (pid < 0)
        return -1;
    if (pid == 0) {
        if (threads)
            execl(bin, bin, "run", input, "-o", dir, "--quiet", "--threads", threads, (char *)NULL);
        else
            execl(bin, bin, "run", input, "-o", dir, "--quiet", (char *)NULL);
        _exit(127);
    }
    int status;
    if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
        return -1;
    return now() - t0;
}

/* rep runs into dir, their medians printed under label; cache: NECKMON_CACHE for the runs (a
 * folder, filled by one run first that is not counted, or "off"). 1 if a run failed */
static int bench(const char *bin, const char *input, const char *dir, int rep, const char *cache,
                 const char *label)
{
    char report[96];
    snprintf(report, sizeof report, "%s/report.json", dir);
    setenv("NECKMON_CACHE", cache, 1);
    int warm = strcmp(cache, "off") != 0;
    if (warm && run_once(bin, input, dir) < 0) { // the cache's entry
        fprintf(stderr, "bench_run: '%s run %s' failed\n", bin, input);
        return 1;
    }
    static double wall[MAXREP], stage[NSTAGE][MAXREP];
    cJSON *last = NULL;
    for (int r = 0; r < rep; r++) {
        if ((wall[r] = run_once(bin, input, dir)) < 0) {
            fprintf(stderr, "bench_run: '%s run %s' failed\n", bin, input);
            return 1;
        }
        size_t len;
        char *text;
        nm_error err;
        if (nm_read_file(report, 1 << 24, &text, &len, &err) != NM_OK) {
            fprintf(stderr, "bench_run: %s: %s\n", report, err.msg);
            return 1;
        }
        cJSON_Delete(last);
        last = cJSON_Parse(text);
        free(text);
        const cJSON *tm = cJSON_GetObjectItem(last, "timing");
        for (int s = 0; s < NSTAGE; s++) {
            const cJSON *v = cJSON_GetObjectItem(tm, STAGE[s]);
            if (!cJSON_IsNumber(v)) {
                fprintf(stderr, "bench_run: %s has no timing.%s\n", report, STAGE[s]);
                return 1;
            }
            stage[s][r] = v->valuedouble;
        }
        const cJSON *mc = cJSON_GetObjectItem(tm, "model_cache");
        if (!cJSON_IsString(mc) || strcmp(mc->valuestring, warm ? "hit" : "off") != 0) {
            fprintf(stderr, "bench_run: run %d: model_cache %s, expected %s\n", r,
                    cJSON_IsString(mc) ? mc->valuestring : "missing", warm ? "hit" : "off");
            return 1;
        }
    }
    printf("neckmon run %s, %s: median of %d runs as a child process\n", input, label, rep);
    printf("  %-22s %8.1f ms\n", "whole run (wall)", 1e3 * median(wall, rep));
    double sum = 0;
    for (int s = 0; s < NSTAGE; s++) {
        double m = median(stage[s], rep);
        sum += m;
        printf("  %-22s %8.1f ms\n", STAGE[s], 1e3 * m);
    }
    printf("  %-22s %8.1f ms (start-up, library loading, report.json, exit)\n", "rest",
           1e3 * (median(wall, rep) - sum));
    const cJSON *st = cJSON_GetObjectItem(cJSON_GetObjectItem(last, "solver"), "stats");
    static const char *STAT[] = {"steps", "rhs_evals", "jac_evals", "lin_setups", "err_test_fails"};
    printf("  solver (last run):");
    for (size_t i = 0; i < sizeof STAT / sizeof STAT[0]; i++) {
        const cJSON *v = cJSON_GetObjectItem(st, STAT[i]);
        printf(" %s %.0f", STAT[i], cJSON_IsNumber(v) ? v->valuedouble : -1.0);
    }
    printf("\n");
    cJSON_Delete(last);
    return 0;
}

int main(int argc, char **argv)
{
    const char *input = argc > 1 ? argv[1] : "dummy_inputs/isomme/NBDL_12g_1607";
    int rep = argc > 2 ? atoi(argv[2]) : 31;
    const char *bin = argc > 3 ? argv[3] : "build/neckmon";
    if (argc > 5 && strcmp(argv[4], "--threads") == 0)
        threads = argv[5];
    if (rep < 1 || rep > MAXREP)
        rep = 31;
    char dir[] = "/tmp/nm_bench_run_XXXXXX", cache[64], cmd[96];
    if (!mkdtemp(dir)) {
        perror("mkdtemp");
        return 1;
    }
    snprintf(cache, sizeof cache, "%s/cache", dir);
    int rc = bench(bin, input, dir, rep, cache, "model from the cache (every run after the first)") ||
             bench(bin, input, dir, rep, "off", "without the model cache (NECKMON_CACHE=off)");
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    return system(cmd) != 0 || rc;
}
