/* neckmon run INPUT [-o DIR] [--model FILE] [--t-end S] [--mat] [--quiet] [--json]: the main job.
 *
 * Import the test, compute the dummy's criteria, drive the neck deck by the mode's channels
 * (src/drive: T1; T1 and the head; or T1 and the upper-neck load), integrate with outputs at the
 * input's sample times, judge the ligaments, and write DIR/timeseries.h5 (DIR/results.mat with
 * --mat), DIR/report.html and DIR/report.json (each atomically, report.json last).
 * DESIGN.md "Drive modes". */
#include <cjson/cJSON.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cli/run.h"
#include "cli/run_muscles.h"
#include "core/json.h"
#include "core/spin.h"
#include "neckmon/criteria.h"
#include "neckmon/drive.h"
#include "neckmon/html.h"
#include "neckmon/report.h"
#include "neckmon/sim.h"
#include "report/layout.h"

#define REPORT_SCHEMA "neckmon-report-1"
#define PI 3.14159265358979323846
#define RAD2DEG (180.0 / PI)

// the usage text
static void help(void)
{
    printf("usage: neckmon run INPUT [-o DIR] [--mode MODE] [--model FILE] [--t-end S] [--mat] [--quiet] [--json]\n\n"
           "Simulate the neck in the test INPUT (any supported format): T1 is driven by the measured\n"
           "T1 motion (sensors, or film-type displacement and angle) and C1-C7 move freely under the\n"
           "model (its muscles passive unless --muscles says otherwise); the drive mode says what\n"
           "else the data prescribe.\n"
           "Writes DIR/report.json (criteria, head peaks,\n"
           "every ligament's peak strain and force, solver statistics, warnings) and\n"
           "DIR/timeseries.h5 (bodies, ligaments, joints, the input channels, the criteria's time\n"
           "histories and each ligament's limit crossings), and prints a summary.\n\n"
           "  -o, --output DIR  output folder (default: ./<test name>, the input's basename)\n"
           "  --mode MODE       drive mode (what the measured channels prescribe):\n"
           "                      t1          T1; the head moves freely (default)\n"
           "                      t1-head     T1 and the head (head.* channels), the measured head\n"
           "                                  motion applied from the model's neutral head pose\n"
           "                      t1-neckload T1 and the upper-neck load cell (neckup.fx .fz .my,\n"
           "                                  J211 signs) on C1 at the condyles; no head body\n"
           "  --model FILE      model deck (default neckmodel/male50.json)\n"
           "  --tables FILE     criteria tables (default injury/nij.json)\n"
           "  --limits FILE     ligament and joint limits (default injury/ligament_limits.json)\n"
           "  --rupture MODE    report (default): failures are reported, the ligament keeps its\n"
           "                    peak stress; progressive: a ligament that reaches its failure\n"
           "                    strain stops carrying load and the simulation goes on without it\n"
           "  --no-html         no report.html\n"
           "  --mat             DIR/results.mat too: timeseries.h5's content for MATLAB (v7.3)\n"
           "  --map FILE        a JSON mapping file giving roles to other channel names\n"
           "  --t-end S         simulate to S seconds (default: the end of the record)\n"
           "  --solver S        integrator: bdf-schur (default), bdf-dense-aj, bdf-dense,\n"
           "                    bdf-band, adams (README \"Speed\")\n"
           "  --rtol X          relative tolerance (default 1e-4)\n"
           "  --atol-scale X    absolute tolerances' scale (default 0.2: 0.2 um, 2e-5 m/s, ...)\n"
           "  --threads N       1, or 2: the simulation's outputs evaluated on a second thread\n"
           "                    beside the integration (the same numbers; default 2 when there\n"
           "                    are two processors or more)\n"
           "  --quiet           print nothing on success (no summary, no progress bar)\n"
           "  --json            print report.json on stdout too\n\n"
           "exit codes: 0 ok, 1 failure (solver, data files not found, writing), 2 usage error,\n"
           "3 bad input\n\nmuscles and postures:\n");
    nm_run_muscle_help();
}

/* ---------------------------------------------------------------- options */

typedef nm_run_opts run_opts;

/* `neckmon run` of one test ends the process with the run (o.exiting; a batch's child, which
 * leaves by _exit after its test, does the same: batch_pool.c): its results, the model and the
 * report tree are not freed one block at a time (0.5 ms of frees) and the process leaves by
 * _exit once its files are on disk and its output flushed (HDF5's exit handler would close a
 * library that has nothing open any more: another 0.5 ms). Its cJSON allocations come from an
 * arena that is never freed (json_arena.c: the report's tree no longer takes the heap's lock
 * in turn with the results writer's HDF5). Under AddressSanitizer, whose leak check runs at
 * exit, everything is freed (NM_RUN_EXIT_UNFREED, run.h). */

// the command line into options; *done when --help was answered
int nm_run_parse_args(int argc, char **argv, int first, int need_input, nm_run_opts *o, int *done)
{
    *done = 0;
    memset(o, 0, sizeof *o);
    o->t_end = NAN;
    o->solver = -1;
    nm_run_muscle_defaults(o);
    int mrc;
    o->mode = "t1";
    for (int i = first; i < argc; i++) {
        const char *a = argv[i];
        int more = i + 1 < argc;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            help();
            *done = 1;
            return NM_EXIT_OK;
        } else if (strcmp(a, "--quiet") == 0 || strcmp(a, "-q") == 0) {
            o->quiet = 1;
        } else if (strcmp(a, "--json") == 0) {
            o->json = 1;
        } else if (strcmp(a, "--no-html") == 0) {
            o->no_html = 1;
        } else if (strcmp(a, "--mat") == 0) {
            o->mat = 1;
        } else if (strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0 || strcmp(a, "--model") == 0 ||
                   strcmp(a, "--tables") == 0 || strcmp(a, "--map") == 0 || strcmp(a, "--mode") == 0 ||
                   strcmp(a, "--limits") == 0 || strcmp(a, "--rupture") == 0) {
            if (!more)
                return nm_cli_usage("run", "%s needs a value", a);
            const char *v = argv[++i];
            if (strcmp(a, "--model") == 0) o->model = v;
            else if (strcmp(a, "--mode") == 0) o->mode = v;
            else if (strcmp(a, "--tables") == 0) o->tables = v;
            else if (strcmp(a, "--limits") == 0) o->limits = v;
            else if (strcmp(a, "--rupture") == 0) {
                if (strcmp(v, "progressive") && strcmp(v, "report"))
                    return nm_cli_usage("run", "--rupture is 'report' or 'progressive', not '%s'", v);
                o->progressive = strcmp(v, "progressive") == 0;
            }
            else if (strcmp(a, "--map") == 0) o->map = v;
            else o->out_dir = v;
        } else if (strcmp(a, "--t-end") == 0) {
            if (nm_cli_number(more ? argv[++i] : NULL, &o->t_end) != 0)
                return nm_cli_usage("run", "--t-end needs a time in seconds");
        } else if (strcmp(a, "--rtol") == 0) {
            if (nm_cli_number(more ? argv[++i] : NULL, &o->rtol) != 0 || !(o->rtol > 0) ||
                o->rtol >= 1)
                return nm_cli_usage("run", "--rtol needs a number between 0 and 1");
        } else if (strcmp(a, "--atol-scale") == 0) {
            if (nm_cli_number(more ? argv[++i] : NULL, &o->atol_scale) != 0 || !(o->atol_scale > 0))
                return nm_cli_usage("run", "--atol-scale needs a positive number");
        } else if (strcmp(a, "--threads") == 0) {
            double v;
            if (nm_cli_number(more ? argv[++i] : NULL, &v) != 0 || (v != 1 && v != 2))
                return nm_cli_usage("run", "--threads is 1 or 2");
            o->threads = (int)v;
        } else if (strcmp(a, "--solver") == 0) {
            if (!more || (o->solver = nm_solver_parse(argv[++i])) < 0)
                return nm_cli_usage("run", "--solver is bdf-schur, bdf-dense-aj, bdf-dense, bdf-band or adams");
        } else if (nm_run_muscle_option(argc, argv, &i, o, &mrc)) { // run_muscles.c
            if (mrc != NM_EXIT_OK)
                return mrc;
        } else if (a[0] == '-' && a[1]) {
            return nm_cli_usage("run", "unknown option '%s'", a);
        } else if (!o->input) {
            o->input = a;
        } else {
            return nm_cli_usage("run", "too many arguments ('%s')", a);
        }
    }
    if (!o->input && need_input)
        return nm_cli_usage("run", "needs an INPUT test");
    if (nm_drive_mode_parse(o->mode) < 0)
        return nm_cli_usage("run", "unknown drive mode '%s' (t1, t1-head, t1-neckload)", o->mode);
    return NM_EXIT_OK;
}

// the test's name: the input's basename without extension (trailing slashes ignored)
void nm_run_test_name(const char *input, char *out, size_t n)
{
    char buf[PATH_MAX];
    snprintf(buf, sizeof buf, "%s", input);
    size_t len = strlen(buf);
    while (len > 1 && buf[len - 1] == '/')
        buf[--len] = '\0';
    const char *base = strrchr(buf, '/');
    base = base ? base + 1 : buf;
    snprintf(out, n, "%s", base);
    char *dot = strrchr(out, '.');
    if (dot && dot != out)
        *dot = '\0';
    if (!out[0] || strcmp(out, ".") == 0 || strcmp(out, "..") == 0)
        snprintf(out, n, "neckmon_run");
}

/* ---------------------------------------------------------------- progress on stderr */

typedef struct {
    int show;            /* stderr is a terminal and not --quiet */
    int drawn;           /* the bar is on screen */
    int last_pct;
    struct timespec start;
} progress_bar;

static double elapsed_s(const struct timespec *t0)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)(t.tv_sec - t0->tv_sec) + 1e-9 * (double)(t.tv_nsec - t0->tv_nsec);
}

// a bar once the run has taken more than a second, redrawn each percent
static void progress(void *ctx, size_t k, size_t n, double t)
{
    progress_bar *c = ctx;
    if (!c->show)
        return;
    int pct = (int)(100.0 * (double)(k + 1) / (double)n);
    if (pct == c->last_pct || (!c->drawn && elapsed_s(&c->start) < 1.0))
        return;
    c->last_pct = pct;
    c->drawn = 1;
    char bar[41];
    int fill = pct * 40 / 100;
    for (int i = 0; i < 40; i++)
        bar[i] = i < fill ? '#' : '.';
    bar[40] = '\0';
    fprintf(stderr, "\rneckmon run: [%s] %3d%% t = %.3f s", bar, pct, t);
    fflush(stderr);
}

typedef nm_drive_result run_result;

/* wall time of each stage, s */
typedef struct {
    double load, import, criteria, kinematics, simulation, output;
    nm_run_model_cache model_cache; /* nm_run_data's */
} run_timing;


/* the drive of the options, integrated through the input's sample times. t1-neckload reduces
 * the load cell's moment to the condyles with the offset D the criteria used for Nij */
static nm_status simulate(const nm_run_data *d, const nm_chset *set, const nm_criteria_result *cr,
                          const run_opts *o, run_result *res, nm_error *err)
{
    const nm_model *m = d->model;
    nm_drive_options dopt;
    nm_drive_defaults(&dopt);
    nm_run_injury_apply(&d->inj, &dopt); // the limits' strain levels, watched by the sim
    dopt.sim.dyn.progressive_rupture = o->progressive;
    dopt.mode = (nm_drive_mode)nm_drive_mode_parse(o->mode);
    dopt.t_end = o->t_end;
    if (o->solver >= 0)
        dopt.sim.solver = (nm_solver)o->solver;
    if (o->rtol > 0)
        dopt.sim.rtol = o->rtol;
    if (o->atol_scale > 0)
        dopt.sim.atol_scale = o->atol_scale;
    dopt.sim.output_thread = o->threads ? o->threads == 2 : nm_cli_cpus() >= 2;
    double D = cr->dummy.condyle_offset_m.value;
    if (dopt.mode == NM_DRIVE_T1_NECKLOAD && !cr->loads_from_head && isfinite(D))
        dopt.condyle_offset_m = D;
    progress_bar bar = {!o->quiet && isatty(STDERR_FILENO), 0, -1, {0, 0}};
    clock_gettime(CLOCK_MONOTONIC, &bar.start);
    nm_run_muscles rm; // the muscles' excitation and the posture (run_muscles.c)
    nm_status st = nm_run_muscles_setup(o, m, &rm, err);
    if (st != NM_OK)
        return st;
    nm_run_muscles_apply(&rm, &dopt);
    st = nm_drive_run(m, set, &dopt, progress, &bar, res, err);
    nm_run_muscles_free(&rm);
    if (bar.drawn)
        fprintf(stderr, "\n");
    return st;
}

/* ---------------------------------------------------------------- report.json */

// the drive's use of a channel ("t1-drive", "head-drive", "neckload-drive"), NULL if none
static const char *drive_use(const char *role, const run_result *res)
{
    static const char *HEAD_FILM[] = {"x", "y", "z", "rx", "ry", "rz", NULL};
    static const char *HEAD_SENSORS[] = {"ax", "ay", "az", "wx", "wy", "wz", "alx", "aly", "alz", NULL};
    if (strncmp(role, "t1.", 3) == 0)
        return "t1-drive";
    if (res->neckload.n && strncmp(role, "neckup.", 7) == 0)
        return "neckload-drive";
    if (res->head.n && strncmp(role, "head.", 5) == 0)
        for (const char **k = res->head.film ? HEAD_FILM : HEAD_SENSORS; *k; k++)
            if (strcmp(role + 5, *k) == 0)
                return "head-drive";
    return NULL;
}

// the channels that entered the run: the drive and the criteria
static void add_channels(cJSON *input, const nm_chset *set, const nm_criteria_result *cr,
                         const run_result *res)
{
    cJSON *arr = cJSON_AddArrayToObject(input, "channels_used");
    for (size_t i = 0; i < set->n; i++) {
        const nm_channel *c = &set->ch[i];
        const char *use = drive_use(c->role, res);
        if (!use)
            continue;
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "role", c->role);
        cJSON_AddStringToObject(o, "name", c->name);
        cJSON_AddStringToObject(o, "unit", c->unit);
        cJSON_AddStringToObject(o, "use", use);
        cJSON_AddNumberToObject(o, "cfc_in", c->cfc);
        cJSON_AddItemToArray(arr, o);
    }
    for (size_t i = 0; i < cr->n_channels; i++) {
        const nm_crit_channel *c = &cr->channels[i];
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "role", c->role);
        cJSON_AddStringToObject(o, "name", c->name);
        cJSON_AddStringToObject(o, "use", c->use);
        cJSON_AddNumberToObject(o, "cfc_in", c->cfc_in);
        cJSON_AddNumberToObject(o, "cfc", c->cfc);
        cJSON_AddItemToArray(arr, o);
    }
}

typedef struct {
    double flex_deg, t_flex, ext_deg, t_ext;
} head_peaks;

// the head's pitch relative to T1: largest flexion (as a positive angle) and extension; NAN
// when the run has no head (t1-neckload)
static head_peaks find_head_peaks(const nm_run_record *r)
{
    head_peaks h = {0, r->t[0], 0, r->t[0]};
    if (r->n && isnan(nm_run_head_pitch(r, 0)))
        return (head_peaks){NAN, NAN, NAN, NAN};
    for (size_t k = 0; k < r->n; k++) {
        double p = nm_run_head_pitch(r, k) * RAD2DEG;
        if (-p > h.flex_deg) {
            h.flex_deg = -p;
            h.t_flex = r->t[k];
        }
        if (p > h.ext_deg) {
            h.ext_deg = p;
            h.t_ext = r->t[k];
        }
    }
    return h;
}

static cJSON *solver_json(const run_result *res)
{
    cJSON *s = cJSON_CreateObject();
    cJSON_AddStringToObject(s, "name", nm_solver_name(res->opt.solver));
    cJSON_AddNumberToObject(s, "rtol", res->opt.rtol);
    cJSON_AddNumberToObject(s, "atol_scale", res->opt.atol_scale);
    cJSON *st = cJSON_AddObjectToObject(s, "stats");
    cJSON_AddNumberToObject(st, "steps", (double)res->stats.steps);
    cJSON_AddNumberToObject(st, "rhs_evals", (double)res->stats.rhs_evals);
    cJSON_AddNumberToObject(st, "jac_evals", (double)res->stats.jac_evals);
    cJSON_AddNumberToObject(st, "lin_setups", (double)res->stats.lin_setups);
    cJSON_AddNumberToObject(st, "nonlin_iters", (double)res->stats.nonlin_iters);
    cJSON_AddNumberToObject(st, "err_test_fails", (double)res->stats.err_test_fails);
    cJSON_AddNumberToObject(st, "root_evals", (double)res->stats.root_evals);
    cJSON_AddNumberToObject(st, "root_returns", (double)res->stats.root_returns);
    cJSON_AddNumberToObject(st, "quat_drift", res->stats.quat_drift);
    cJSON_AddNumberToObject(s, "wall_s", res->wall_s);
    return s;
}

// the whole report; NULL if out of memory
static cJSON *report_json(const run_opts *o, const char *model_path, const nm_model *m,
                          const nm_chset *set, const nm_criteria_result *cr,
                          const nm_criteria_tables *tab, const run_result *res,
                          const run_timing *tm)
{
    cJSON *root = cJSON_CreateObject();
    if (!root)
        return NULL;
    cJSON_AddStringToObject(root, "schema", REPORT_SCHEMA);
    cJSON_AddStringToObject(root, "neckmon_version", NM_VERSION);
    cJSON *in = cJSON_AddObjectToObject(root, "input");
    cJSON_AddStringToObject(in, "file", o->input);
    cJSON_AddStringToObject(in, "format", set->format);
    cJSON_AddStringToObject(in, "dummy", set->dummy);
    add_channels(in, set, cr, res);
    cJSON_AddStringToObject(root, "mode", o->mode);
    cJSON *mo = cJSON_AddObjectToObject(root, "model");
    cJSON_AddStringToObject(mo, "file", model_path);
    cJSON_AddStringToObject(mo, "name", m->name);
    cJSON_AddStringToObject(mo, "sha256", m->sha256);
    cJSON_AddItemToObject(root, "solver", solver_json(res));
    cJSON *tj = cJSON_AddObjectToObject(root, "timing");
    cJSON_AddStringToObject(tj, "note", "wall time of each stage in s; output is from the end "
                            "of the simulation until timeseries.h5 (and results.mat with --mat) "
                            "are written, report.html meanwhile; report.json is written after, "
                            "then the three files are synced to disk together; model_cache: the "
                            "model deck parsed (off: no cache; miss: then cached) or taken from "
                            "the cache of loaded models (hit)");
    cJSON_AddNumberToObject(tj, "load_model_tables_s", tm->load);
    static const char *CACHE[] = {[NM_MODEL_CACHE_OFF] = "off", [NM_MODEL_CACHE_MISS] = "miss",
                                  [NM_MODEL_CACHE_HIT] = "hit"};
    cJSON_AddStringToObject(tj, "model_cache", CACHE[tm->model_cache]);
    cJSON_AddNumberToObject(tj, "import_s", tm->import);
    cJSON_AddNumberToObject(tj, "filter_criteria_s", tm->criteria);
    cJSON_AddNumberToObject(tj, "kinematics_s", tm->kinematics);
    cJSON_AddNumberToObject(tj, "simulation_s", tm->simulation);
    cJSON_AddNumberToObject(tj, "output_s", tm->output);
    cJSON *sim = cJSON_AddObjectToObject(root, "simulation");
    cJSON_AddNumberToObject(sim, "t_start_s", res->rec.t[0]);
    cJSON_AddNumberToObject(sim, "t_end_s", res->rec.t[res->rec.n - 1]);
    cJSON_AddNumberToObject(sim, "samples", (double)res->rec.n);
    cJSON_AddStringToObject(sim, "timeseries", "timeseries.h5");
    cJSON_AddItemToObject(root, "criteria", nm_criteria_json(cr, tab));
    head_peaks h = find_head_peaks(&res->rec);
    cJSON *hd = cJSON_AddObjectToObject(root, "head");
    cJSON_AddStringToObject(hd, "angle", "pitch of the head relative to T1 (SAE: + extension)");
    cJSON_AddNumberToObject(hd, "peak_flexion_deg", h.flex_deg);
    cJSON_AddNumberToObject(hd, "t_peak_flexion_s", h.t_flex);
    cJSON_AddNumberToObject(hd, "peak_extension_deg", h.ext_deg);
    cJSON_AddNumberToObject(hd, "t_peak_extension_s", h.t_ext);
    /* the ligaments, joints and neck sections: the injury assessment's (nm_injury_json_add,
     * every run; they come after "posture") */
    cJSON *w = cJSON_AddArrayToObject(root, "warnings");
    for (size_t i = 0; i < set->n_warnings; i++)
        cJSON_AddItemToArray(w, cJSON_CreateString(set->warnings[i]));
    if (res->notes[0])
        cJSON_AddItemToArray(w, cJSON_CreateString(res->notes));
    cJSON_AddItemToArray(w, cJSON_CreateString(nm_run_muscles_warning(o, m)));
    cJSON *mus = nm_run_muscles_json(o, m, &res->rec); // run_muscles.c
    if (mus)
        cJSON_AddItemToObject(root, "muscles", mus);
    cJSON_AddStringToObject(root, "posture", o->posture ? o->posture : "NP");
    return root;
}

/* ---------------------------------------------------------------- the summary */

static int cmp_strain_desc(const void *a, const void *b)
{
    const double *x = a, *y = b;
    return (x[0] < y[0]) - (x[0] > y[0]);
}

static void print_summary(const char *dir, const run_opts *o, const nm_model *m,
                          const nm_criteria_result *cr, const run_result *res,
                          const nm_injury_result *ir)
{
    const char *mode = o->mode;
    const nm_run_record *r = &res->rec;
    head_peaks h = find_head_peaks(r);
    printf("neckmon run: mode %s, %zu samples %.1f..%.1f ms, %s, %ld steps, %.2f s\n", mode, r->n,
           r->t[0] * 1e3, r->t[r->n - 1] * 1e3, nm_solver_name(res->opt.solver), res->stats.steps,
           res->wall_s);
    printf("output: %s/report.json, %s/timeseries.h5", dir, dir);
    if (o->mat)
        printf(", %s/results.mat", dir);
    if (!o->no_html)
        printf(", %s/report.html", dir);
    printf("\n");
    if (isnan(h.flex_deg))
        printf("head: not simulated (mode %s: the measured upper-neck load acts on C1)\n", mode);
    else
        printf("head relative to T1%s: peak flexion %.1f deg at %.1f ms, peak extension %.1f deg "
               "at %.1f ms\n", res->head.n ? " (prescribed)" : "", h.flex_deg, h.t_flex * 1e3,
               h.ext_deg, h.t_ext * 1e3);
    double *peaks = nm_calloc(m->nlig > 0 ? (size_t)m->nlig : 1, 3 * sizeof(double));
    if (peaks && m->nlig > 0) {
        for (int i = 0; i < m->nlig; i++) {
            double f;
            nm_run_ligament_peak(r, i, &peaks[3 * i], &peaks[3 * i + 1], &f);
            peaks[3 * i + 2] = i;
        }
        qsort(peaks, (size_t)m->nlig, 3 * sizeof(double), cmp_strain_desc);
        printf("highest ligament strains:\n");
        for (int i = 0; i < m->nlig && i < 5; i++)
            printf("  %-16s %8.1f %%  at %6.1f ms\n", m->lig[(int)peaks[3 * i + 2]].name,
                   peaks[3 * i] * 100, peaks[3 * i + 1] * 1e3);
    }
    free(peaks);
    if (cr->nij.max.computed)
        printf("Nij (dummy criteria%s): %.3f %s (%s) at %.1f ms\n",
               cr->loads_from_head ? ", loads by inverse dynamics of the head" : "",
               cr->nij.max.value, nm_nij_mode_name((nm_nij_mode)cr->nij.mode),
               nm_nij_mode_words((nm_nij_mode)cr->nij.mode), cr->nij.max.time_s * 1e3);
    else
        printf("Nij: %s\n", cr->nij.max.note[0] ? cr->nij.max.note : "not computed");
    if (ir->lig) {
        const nm_injury_group *n = &ir->neck;
        printf("neck (model): %s", nm_injury_verdict_name(n->worst));
        if (n->worst_lig >= 0)
            printf(" (worst %s)", m->lig[n->worst_lig].name);
        if (isfinite(n->p_cat_max))
            printf(", largest P(catastrophic) %.3f (%s)", n->p_cat_max, m->lig[n->p_cat_lig].name);
        printf(", %d ligaments past sub-catastrophic\n", ir->n_past_sub);
    }
}

/* ---------------------------------------------------------------- the command */

void nm_run_data_free(nm_run_data *d)
{
    if (d->have_tab)
        nm_criteria_tables_free(&d->tab);
    nm_run_injury_free(&d->inj);
    nm_model_free(d->model);
    memset(d, 0, sizeof *d);
}

nm_status nm_run_data_load(const nm_run_opts *o, nm_run_data *d, nm_error *err)
{
    memset(d, 0, sizeof *d);
    char tpath[PATH_MAX + 64], tried[4096];
    if (nm_cli_find_data("neckmodel", "male50.json", o->model, d->model_path, sizeof d->model_path,
                         tried, sizeof tried) != 0)
        return nm_error_set(err, o->model ? NM_ERR_USAGE : NM_ERR_IO, o->model, 0, NULL,
                            "model deck not found (tried %s; set NECKMON_DATA or give --model)", tried);
    if (nm_cli_find_data("injury", "nij.json", o->tables, tpath, sizeof tpath, tried, sizeof tried) != 0)
        return nm_error_set(err, o->tables ? NM_ERR_USAGE : NM_ERR_IO, o->tables, 0, NULL,
                            "criteria tables not found (tried %s; set NECKMON_DATA or give --tables)",
                            tried);
    struct timespec t0;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    char cache[PATH_MAX];
    const char *cache_dir = nm_cli_cache_dir(cache, sizeof cache);
    int cached = 0;
    nm_status st = nm_model_load_cached(d->model_path, cache_dir, &d->model, &cached, err);
    d->model_cache = cached ? NM_MODEL_CACHE_HIT : cache_dir ? NM_MODEL_CACHE_MISS
                                                   : NM_MODEL_CACHE_OFF;
    if (st == NM_OK && (st = nm_criteria_tables_load(tpath, &d->tab, err)) == NM_OK)
        d->have_tab = 1;
    if (st == NM_OK)
        st = nm_run_injury_load(o->limits, d->model, &d->inj, err);
    d->load_s = elapsed_s(&t0);
    return st;
}

typedef struct {
    nm_chset set;
    nm_criteria_result cr;
    run_result res;
    int have_set, have_cr;
    run_timing tm;
} run_state;

static void run_state_free(run_state *s)
{
    if (s->have_cr)
        nm_criteria_result_free(&s->cr);
    if (s->have_set)
        nm_chset_free(&s->set);
    nm_drive_result_free(&s->res);
}

/* ---------------------------------------------------------------- the results writer */

/* timeseries.h5 and, with --mat, results.mat are written by a thread of their own, which owns
 * HDF5 (matio calls it too) for the run: the library is not thread-safe. The thread sets HDF5
 * up while the run loads, sleeps through the simulation, writes the record's part of the file
 * as soon as the simulation is done and the rest once the injury assessment is, then both
 * files, while the main thread writes report.html. The main thread moves it through the stages
 * below; every run ends it (writer_end) before its data go. */
typedef enum {
    WRITER_SETUP,  /* the run loads and simulates */
    WRITER_RECORD, /* the record, channels and criteria are final and the folder exists */
    WRITER_INJURY, /* the injury result is final too */
    WRITER_CANCEL  /* the run failed: nothing is written */
} writer_stage;

typedef struct {
    pthread_mutex_t lock;
    pthread_cond_t go;     /* stage moved on */
    pthread_cond_t ready;  /* set_up or done became 1 */
    writer_stage stage;    /* under lock */
    atomic_int done;       /* set under lock: the writer's work is over (its thread may still
                              be leaving): the outcome below is final */
    int set_up;            /* under lock: HDF5 is set up, the thread leaves it alone until
                              WRITER_RECORD (the importers may call it meanwhile) */
    pthread_t thread;
    int threaded;          /* the thread runs (else writer_end does the work itself) */
    int ended, released;
    char h5_path[PATH_MAX + 64];
    /* published with the stage that makes them final */
    const run_opts *o;
    const nm_run_data *d;
    const char *dir;
    const run_state *s;
    const nm_injury_result *ir;
    struct timespec t_sim_end; /* output_s counts from here */
    /* the outcome, read once done */
    nm_status st;
    nm_error err;
    nm_atomic_file h5;     /* timeseries.h5 written under its temporary name, not yet synced */
    int h5_written;
    double output_s;       /* the simulation's end to both files written, s (results.mat is
                              synced by then; timeseries.h5 is synced with report.json) */
} results_writer;

// the main thread: the writer may go on to stage
static void writer_move(results_writer *w, writer_stage stage)
{
    pthread_mutex_lock(&w->lock);
    w->stage = stage;
    pthread_cond_signal(&w->go);
    pthread_mutex_unlock(&w->lock);
}

// the writer: block until the main thread moves past stage `past`; the stage it is at
static writer_stage writer_wait(results_writer *w, writer_stage past)
{
    pthread_mutex_lock(&w->lock);
    if (!w->set_up) {
        w->set_up = 1;
        pthread_cond_signal(&w->ready);
    }
    while (w->stage <= past)
        pthread_cond_wait(&w->go, &w->lock);
    writer_stage stage = w->stage;
    pthread_mutex_unlock(&w->lock);
    return stage;
}

// the writer's whole job: HDF5 set up, the record, the rest, both files
static void writer_run(results_writer *w)
{
    nm_timeseries_file *ts = NULL;
    w->st = nm_timeseries_begin(w->h5_path, &ts, &w->err);
    writer_stage stage = writer_wait(w, WRITER_SETUP);
    nm_run_extras x = {NULL, NULL, NULL};
    if (stage != WRITER_CANCEL && w->st == NM_OK) {
        x.set = &w->s->set;
        x.criteria = &w->s->cr;
        w->st = nm_timeseries_add(ts, &w->s->res.rec, w->d->model, &x, NM_LAYOUT_BEFORE_INJURY,
                                  &w->err);
    }
    if (stage != WRITER_CANCEL)
        stage = writer_wait(w, WRITER_RECORD);
    if (stage != WRITER_CANCEL && w->st == NM_OK) {
        x.injury = w->ir;
        w->st = nm_timeseries_add(ts, &w->s->res.rec, w->d->model, &x, NM_LAYOUT_FROM_INJURY,
                                  &w->err);
    }
    if (stage == WRITER_CANCEL || w->st != NM_OK) {
        nm_timeseries_discard(ts);
        return;
    }
    w->st = nm_timeseries_finish_unsynced(ts, &w->h5, &w->err);
    w->h5_written = w->st == NM_OK;
    if (w->st == NM_OK && w->o->mat) {
        char path[PATH_MAX + 64];
        snprintf(path, sizeof path, "%s/results.mat", w->dir);
        w->st = nm_run_write_results_mat(&w->s->res.rec, w->d->model, &x, path, &w->err);
    }
    w->output_s = elapsed_s(&w->t_sim_end);
}

static void *writer_thread(void *arg)
{
    results_writer *w = arg;
    writer_run(w);
    pthread_mutex_lock(&w->lock);
    atomic_store(&w->done, 1);
    pthread_cond_signal(&w->ready);
    pthread_mutex_unlock(&w->lock);
    return NULL;
}

// a writer for dir's files, its thread setting HDF5 up at once; without a thread, writer_end
// does all the work when the results are there
static void writer_start(results_writer *w, const char *dir)
{
    memset(w, 0, sizeof *w);
    pthread_mutex_init(&w->lock, NULL);
    pthread_cond_init(&w->go, NULL);
    pthread_cond_init(&w->ready, NULL);
    w->stage = WRITER_SETUP;
    w->dir = dir;
    snprintf(w->h5_path, sizeof w->h5_path, "%s/timeseries.h5", dir);
    w->threaded = pthread_create(&w->thread, NULL, writer_thread, w) == 0;
}

// the main thread, before it calls HDF5 itself: wait until the writer has set HDF5 up
static void writer_wait_setup(results_writer *w)
{
    pthread_mutex_lock(&w->lock);
    while (w->threaded && !w->set_up)
        pthread_cond_wait(&w->ready, &w->lock);
    pthread_mutex_unlock(&w->lock);
}

// the simulation is done (at t_sim_end) and the folder exists: the writer starts on the record
static void writer_record(results_writer *w, const run_opts *o, const nm_run_data *d,
                          const run_state *s, const struct timespec *t_sim_end)
{
    w->o = o;
    w->d = d;
    w->s = s;
    w->t_sim_end = *t_sim_end;
    writer_move(w, WRITER_RECORD);
}

// the injury result is final: the writer finishes the files
static void writer_injury(results_writer *w, const nm_injury_result *ir)
{
    w->ir = ir;
    writer_move(w, WRITER_INJURY);
}

static int writer_done(void *arg)
{
    return atomic_load(&((results_writer *)arg)->done);
}

/* the writer's end: with the injury result published, wait for both files and return its
 * status (its error in *err); before that the run has failed, and the writer is cancelled
 * without writing anything. It waits for the writer's work, not for its thread to leave
 * (writer_release joins it). Once ended, a call does nothing and returns NM_OK */
static nm_status writer_end(results_writer *w, nm_error *err)
{
    if (w->ended)
        return NM_OK;
    w->ended = 1;
    int complete = w->stage == WRITER_INJURY; // only the main thread moves the stage
    if (!complete)
        writer_move(w, WRITER_CANCEL);
    if (w->threaded) { // the writer is at work on the other processor: watched, then slept on
        if (complete) // cancelled, it stops at once
            nm_spin_until(writer_done, w, 3e-3);
        pthread_mutex_lock(&w->lock);
        while (!atomic_load(&w->done))
            pthread_cond_wait(&w->ready, &w->lock);
        pthread_mutex_unlock(&w->lock);
    } else if (complete) {
        writer_run(w);
    }
    if (!complete || w->st == NM_OK)
        return NM_OK;
    if (err)
        *err = w->err;
    return w->st;
}

/* the ended writer's thread joined and its lock and conditions destroyed; a process that ends
 * right after the run leaves that to its end (the thread is leaving by then) */
static void writer_release(results_writer *w)
{
    if (w->released)
        return;
    w->released = 1;
    writer_end(w, NULL);
    if (w->threaded)
        pthread_join(w->thread, NULL);
    pthread_cond_destroy(&w->ready);
    pthread_cond_destroy(&w->go);
    pthread_mutex_destroy(&w->lock);
}

/* report.json's text, printed while the writer still works, with its timing's output_s (known
 * once the writer is done) put in as json_print (cJSON_Print) prints the number: the same text
 * as printing the report afterwards. text is json_print's; the result is cJSON_malloc's, both
 * freed with cJSON_free, or NULL out of memory (text freed) */
static char *with_output_s(char *text, double output_s)
{
    char *t = strstr(text, "\"timing\":"), *k = t ? strstr(t, "\"output_s\":") : NULL;
    if (!k)
        return text;
    char *a = k + strlen("\"output_s\":");
    a += strspn(a, " \t");
    size_t old = strcspn(a, ",\n}");
    cJSON *num = cJSON_CreateNumber(output_s);
    char *nt = num ? json_print(num) : NULL;
    cJSON_Delete(num);
    size_t head = (size_t)(a - text), ln = nt ? strlen(nt) : 0, tail = strlen(a + old);
    char *out = nt ? cJSON_malloc(head + ln + tail + 1) : NULL;
    if (out) {
        memcpy(out, text, head);
        memcpy(out + head, nt, ln);
        memcpy(out + head + ln, a + old, tail + 1);
    }
    cJSON_free(nt);
    cJSON_free(text);
    return out;
}

/* the files: the writer starts on timeseries.h5 (and results.mat) as soon as the simulation is
 * done, while this thread builds the report and assesses the injuries; the injury result goes
 * to the writer (the ligaments' crossings in the files) before its verdicts go into the report,
 * then this thread writes report.html and prints report.json while the writer finishes (the
 * two threads share one heap: where the process ends with the run, the report's cJSON nodes
 * come from an arena, json_arena.c, and leave the heap's lock to the writer). report.html,
 * timeseries.h5 and report.json are written under temporary names, then synced together and
 * renamed in that order: report.json last, its presence says the run is complete (three syncs
 * one after the other cost the disk's latency three times over, each beside other writes). The
 * writer is ended (its work done) before the injury result goes */
static nm_status write_outputs(const run_opts *o, const nm_run_data *d, const char *dir,
                               run_state *s, results_writer *w, nm_error *err)
{
    struct timespec t_sim_end;
    clock_gettime(CLOCK_MONOTONIC, &t_sim_end);
    nm_status st = nm_mkdir_p(dir, err);
    if (st != NM_OK)
        return st;
    writer_record(w, o, d, s, &t_sim_end);
    cJSON *j = report_json(o, d->model_path, d->model, &s->set, &s->cr, &d->tab, &s->res, &s->tm);
    if (!j)
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory writing the report");
    nm_injury_result ir;
    memset(&ir, 0, sizeof ir);
    st = nm_run_injury_assess(&d->inj, d->model, &s->res, &ir, err);
    if (st == NM_OK) { // the writer goes on (the crossings first) while the verdicts go into j
        writer_injury(w, &ir);
        st = nm_injury_json_add(j, d->model, &ir, err);
    }
    nm_atomic_file html, json, *files[3];
    int nfiles = 0, have_html = 0;
    if (st == NM_OK && !o->no_html) {
        char path[PATH_MAX + 64];
        nm_html_sources hs = {j, &s->res.rec, d->model, &s->set, &s->cr};
        snprintf(path, sizeof path, "%s/report.html", dir);
        have_html = (st = nm_html_write_unsynced(&hs, path, &html, err)) == NM_OK;
    }
    char *text = NULL;
    if (st == NM_OK && !(text = json_print(j)))
        st = nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory writing the report");
    nm_error werr;
    nm_status wst = writer_end(w, &werr);
    if (st == NM_OK && wst != NM_OK) {
        *err = werr;
        st = wst;
    }
    s->tm.output = w->output_s;
    if (st == NM_OK && !(text = with_output_s(text, s->tm.output)))
        st = nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory writing the report");
    int have_json = 0;
    if (st == NM_OK) {
        char path[PATH_MAX + 64];
        snprintf(path, sizeof path, "%s/report.json", dir);
        have_json = (st = nm_atomic_write_text_unsynced(&json, path, text, err)) == NM_OK;
    }
    if (have_html)
        files[nfiles++] = &html;
    if (w->h5_written)
        files[nfiles++] = &w->h5;
    if (have_json)
        files[nfiles++] = &json;
    if (st == NM_OK) {
        st = nm_atomic_place_all(files, nfiles, err);
    } else {
        for (int i = 0; i < nfiles; i++)
            nm_atomic_abort(files[i]);
    }
    if (st == NM_OK && !o->quiet) {
        print_summary(dir, o, d->model, &s->cr, &s->res, &ir);
        nm_run_muscles_print(o, d->model, &s->res.rec);
    }
    if (st == NM_OK && o->json)
        printf("%s\n", text);
    cJSON_free(text);
    if (!o->exiting) {
        cJSON_Delete(j);
        nm_injury_result_free(&ir);
    }
    return st;
}

// the test o->input, its results writer w already started; w is ended on every path
static nm_status run_test(const nm_run_opts *o, const nm_run_data *d, const char *dir,
                          results_writer *w, nm_error *err)
{
    run_state s;
    memset(&s, 0, sizeof s);
    s.tm.load = d->load_s;
    s.tm.model_cache = d->model_cache;
    /* the HDF5 and MAT importers call HDF5, which the writer may still be setting up: they
     * wait for it. The ISO-MME and CSV readers (a folder, .mme, .chn, .001 ..., .csv, .txt:
     * nm_read_channels picks the reader by the path) and everything after them on this thread
     * leave HDF5 to the writer, so those runs go on while HDF5 starts up */
    nm_format fmt = nm_format_from_path(o->input);
    if (fmt != NM_FMT_ISOMME && fmt != NM_FMT_CSV)
        writer_wait_setup(w);
    struct timespec t0;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    nm_status st = nm_read_channels(o->input, o->map, &s.set, err);
    if (st == NM_OK)
        s.have_set = 1;
    s.tm.import = elapsed_s(&t0);
    if (st == NM_OK) {
        nm_criteria_options copt;
        nm_criteria_options_default(&copt);
        copt.keep_histories = 1; // timeseries.h5 and report.html carry Nij, Fz, My_oc ... over time
        clock_gettime(CLOCK_MONOTONIC, &t0);
        if ((st = nm_criteria_compute(&s.set, &d->tab, &copt, &s.cr, err)) == NM_OK)
            s.have_cr = 1;
        s.tm.criteria = elapsed_s(&t0);
    }
    if (st == NM_OK) {
        clock_gettime(CLOCK_MONOTONIC, &t0);
        st = simulate(d, &s.set, &s.cr, o, &s.res, err);
        s.tm.simulation = s.res.wall_s;
        s.tm.kinematics = elapsed_s(&t0) - s.res.wall_s; // trajectories, sled frame, set-up
    }
    if (st == NM_OK)
        st = write_outputs(o, d, dir, &s, w, err);
    writer_end(w, NULL); // a run that stopped early: cancelled, nothing written
    if (!o->exiting) {
        writer_release(w);
        run_state_free(&s);
    }
    return st;
}

// --posture all: every posture of the deck, each its own run (run_muscles.c)
static int posture_sweep(const nm_run_opts *o)
{
    return o->posture && strcmp(o->posture, "all") == 0;
}

nm_status nm_run_one(const nm_run_opts *o, const nm_run_data *d, const char *dir, nm_error *err)
{
    if (posture_sweep(o))
        return nm_run_postures(o, d, dir, err);
    results_writer w;
    writer_start(&w, dir);
    return run_test(o, d, dir, &w, err);
}

int nm_cmd_run(int argc, char **argv)
{
    run_opts o;
    int done;
    int rc = nm_run_parse_args(argc, argv, 1, 1, &o, &done);
    if (done || rc != NM_EXIT_OK)
        return rc;
    if (o.threads != 1) // the heap a run of a 300 ms, 2 kHz test touches, while the model loads
        nm_cli_memory_prefault((size_t)12 << 20);
    char dir[PATH_MAX];
    if (o.out_dir)
        snprintf(dir, sizeof dir, "%s", o.out_dir);
    else
        nm_run_test_name(o.input, dir, sizeof dir);
    nm_error err;
    nm_error_clear(&err);
    /* one test: its writer sets HDF5 up beside the loading of the model (a posture sweep
     * starts one writer per posture, in nm_run_one) */
    int sweep = posture_sweep(&o);
    results_writer w;
    if (!sweep)
        writer_start(&w, dir);
    o.exiting = !sweep && NM_RUN_EXIT_UNFREED;
    if (o.exiting)
        nm_cli_json_arena_start();
    nm_run_data d;
    nm_status st = nm_run_data_load(&o, &d, &err);
    if (st == NM_OK)
        st = sweep ? nm_run_one(&o, &d, dir, &err) : run_test(&o, &d, dir, &w, &err);
    else if (!sweep && !o.exiting)
        writer_release(&w);
    else if (!sweep)
        writer_end(&w, NULL);
    int code = st == NM_OK ? NM_EXIT_OK : nm_cli_fail(&err);
    if (o.exiting) { // every file is closed and on disk: nothing is left to an exit handler
        fflush(stdout);
        fflush(stderr);
#ifdef NM_PROFILE_GEN
        exit(code); // the profile-guided build's instrumented binary writes its counts at exit
#else
        _exit(code);
#endif
    }
    nm_run_data_free(&d);
    return code;
}
