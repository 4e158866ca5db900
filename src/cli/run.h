/* neckmon run, as a function the batch can call once per test (src/cli/cmd_run.c) */
#ifndef NM_CLI_RUN_H
#define NM_CLI_RUN_H

#include <limits.h>

#include "cli/cli.h"
#include "cli/run_injury.h"

typedef struct {
    const char *input, *out_dir, *model, *tables, *map, *mode;
    double t_end;     /* NAN: the end of the record */
    int quiet, json;
    const char *limits;  /* --limits FILE: ligament limits (default injury/ligament_limits.json) */
    int progressive;     /* --rupture progressive: a failed ligament stops carrying load */
    int no_html;      /* --no-html: no report.html */
    int mat;          /* --mat: results.mat (MATLAB 7.3) beside timeseries.h5 */
    /* muscles and posture (src/cli/run_muscles.c): "passive" (default), "active" or a schedule
     * file; a posture of the deck's posture file or "all" (NULL: the deck, NP) */
    const char *muscles, *posture;
    double muscle_level, muscle_onset_ms, muscle_duration_ms, extensor_ratio;
    /* the integrator (--solver, --rtol, --atol-scale): -1 / 0 keep sim's defaults */
    int solver;
    double rtol, atol_scale;
    int threads;      /* --threads N: 2 = the simulation's outputs evaluated on a second thread
                         (sim.h output_thread), 1 = one thread; 0: 2 when the process may run on
                         two processors or more (nm_cli_cpus; a batch sets 1 when its jobs fill
                         them) */
    int exiting;      /* `neckmon run` of one test, or a batch's child: the process ends with
                         the run, so the run's results are left for the kernel to take back
                         with the heap, and its cJSON allocations come from an arena
                         (NM_RUN_EXIT_UNFREED, cmd_run.c, json_arena.c) */
} nm_run_opts;

/* 1 where a process that ends with its run leaves its memory to the kernel; 0 under
 * AddressSanitizer, whose leak check at exit wants everything freed */
#if defined(__SANITIZE_ADDRESS__)
#define NM_RUN_EXIT_UNFREED 0
#else
#define NM_RUN_EXIT_UNFREED 1
#endif

/* the run options in argv[first..argc-1] (INPUT optional when need_input is 0); *done when
 * --help was answered; the usage error's exit code otherwise */
int nm_run_parse_args(int argc, char **argv, int first, int need_input, nm_run_opts *o, int *done);

/* how a run's model was loaded: parsed without a cache, parsed and cached, or from the cache
 * (report.json timing.model_cache: "off", "miss", "hit") */
typedef enum { NM_MODEL_CACHE_OFF, NM_MODEL_CACHE_MISS, NM_MODEL_CACHE_HIT } nm_run_model_cache;

/* the read-only data of every run: the model deck, the criteria tables, the ligament limits */
typedef struct {
    nm_model *model;
    nm_criteria_tables tab;
    int have_tab;
    nm_run_injury inj; /* the ligament limits and the strain levels every run watches */
    double load_s;     /* wall time of loading them, s */
    nm_run_model_cache model_cache; /* how the model was loaded (nm_model_load_cached) */
    char model_path[PATH_MAX + 64];
} nm_run_data;

nm_status nm_run_data_load(const nm_run_opts *o, nm_run_data *d, nm_error *err);
void nm_run_data_free(nm_run_data *d);

/* the test o->input: read, criteria, drive, simulate, judge the ligaments, write
 * dir/timeseries.h5, dir/results.mat (with o->mat), dir/report.html (unless o->no_html) and
 * dir/report.json last, each atomically; print the summary unless o->quiet */
nm_status nm_run_one(const nm_run_opts *o, const nm_run_data *d, const char *dir, nm_error *err);

/* the default output folder of an input: its basename without extension */
void nm_run_test_name(const char *input, char *out, size_t n);

#endif
