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
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cli/run.h"
#include "cli/run_muscles.h"
#include "neckmon/criteria.h"
#include "neckmon/drive.h"
#include "neckmon/html.h"
#include "neckmon/report.h"
#include "neckmon/sim.h"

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
           "  --quiet           print nothing on success (no summary, no progress bar)\n"
           "  --json            print report.json on stdout too\n\n"
           "exit codes: 0 ok, 1 failure (solver, data files not found, writing), 2 usage error,\n"
           "3 bad input\n\nmuscles and postures:\n");
    nm_run_muscle_help();
}

/* ---------------------------------------------------------------- options */

typedef nm_run_opts run_opts;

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
} run_timing;


/* the drive of the options, integrated through the input's sample times. t1-neckload reduces
 * the load cell's moment to the condyles with the offset D the criteria used for Nij */
static nm_status simulate(const nm_run_data *d, const nm_chset *set, const nm_criteria_result *cr,
                          const run_opts *o, run_result *res, nm_error *err)
{
    const nm_model *m = d->model;
    nm_drive_options dopt;
    nm_drive_defaults(&dopt);
    nm_run_injury_apply(&d->inj, &dopt); // the limits' strain levels as root functions
    dopt.sim.dyn.progressive_rupture = o->progressive;
    dopt.mode = (nm_drive_mode)nm_drive_mode_parse(o->mode);
    dopt.t_end = o->t_end;
    if (o->solver >= 0)
        dopt.sim.solver = (nm_solver)o->solver;
    if (o->rtol > 0)
        dopt.sim.rtol = o->rtol;
    if (o->atol_scale > 0)
        dopt.sim.atol_scale = o->atol_scale;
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

static cJSON *ligaments_json(const nm_model *m, const nm_run_record *r)
{
    cJSON *arr = cJSON_CreateArray();
    for (int i = 0; i < m->nlig; i++) {
        const nm_ligament *l = &m->lig[i];
        double e, t, f;
        nm_run_ligament_peak(r, i, &e, &t, &f);
        char side[2] = {l->side, '\0'};
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "name", l->name);
        cJSON_AddStringToObject(o, "type", nm_ligament_type_name(l->type));
        cJSON_AddStringToObject(o, "level", l->level);
        cJSON_AddStringToObject(o, "side", side);
        cJSON_AddNumberToObject(o, "peak_strain", e);
        cJSON_AddNumberToObject(o, "time_s", t);
        cJSON_AddNumberToObject(o, "peak_force_N", f);
        cJSON_AddItemToArray(arr, o);
    }
    return arr;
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
    cJSON_AddStringToObject(tj, "note", "wall time of each stage in s; output is timeseries.h5 "
                            "(and results.mat with --mat); report.html and report.json are "
                            "written after");
    cJSON_AddNumberToObject(tj, "load_model_tables_s", tm->load);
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
    cJSON_AddItemToObject(root, "ligaments", ligaments_json(m, &res->rec));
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
    nm_status st = nm_model_load(d->model_path, &d->model, err);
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

// timeseries.h5 and, with --mat, results.mat: the record with the input channels, the
// criteria's histories and the ligaments' crossings; their wall time into the report's timing
static nm_status write_results(const run_opts *o, const nm_run_data *d, const char *dir,
                               run_state *s, const nm_injury_result *ir, nm_error *err)
{
    char path[PATH_MAX + 64];
    struct timespec t0;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    const nm_run_extras x = {&s->set, &s->cr, ir};
    snprintf(path, sizeof path, "%s/timeseries.h5", dir);
    nm_status st = nm_run_write_timeseries(&s->res.rec, d->model, &x, path, err);
    snprintf(path, sizeof path, "%s/results.mat", dir);
    if (st == NM_OK && o->mat)
        st = nm_run_write_results_mat(&s->res.rec, d->model, &x, path, err);
    s->tm.output = elapsed_s(&t0);
    return st;
}

/* write_results on a thread of its own, beside report.html: the two touch no common state (the
 * record, channels and criteria are only read; HDF5 and matio are used by this thread alone),
 * and on two cores the HDF5 writing and its fsync overlap the HTML */
typedef struct {
    const run_opts *o;
    const nm_run_data *d;
    const char *dir;
    run_state *s;
    const nm_injury_result *ir;
    nm_status st;
    nm_error err;
} results_job;

static void *results_thread(void *arg)
{
    results_job *w = arg;
    nm_error_clear(&w->err);
    w->st = write_results(w->o, w->d, w->dir, w->s, w->ir, &w->err);
    return NULL;
}

// report.json (last: its presence says the run is complete), the summary and --json
static nm_status write_report(const run_opts *o, const nm_run_data *d, const char *dir,
                              const run_state *s, const nm_injury_result *ir, const cJSON *report,
                              nm_error *err)
{
    char path[PATH_MAX + 64];
    char *text = cJSON_Print(report);
    if (!text)
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory writing the report");
    snprintf(path, sizeof path, "%s/report.json", dir);
    nm_status st = nm_atomic_write_text(path, text, err);
    if (st == NM_OK && !o->quiet) {
        print_summary(dir, o, d->model, &s->cr, &s->res, ir);
        nm_run_muscles_print(o, d->model, &s->res.rec);
    }
    if (st == NM_OK && o->json)
        printf("%s\n", text);
    cJSON_free(text);
    return st;
}

// the report, the injury assessment (into the report), then the files: timeseries.h5 and
// results.mat (on a thread) beside report.html, report.json last; and print them
static nm_status write_outputs(const run_opts *o, const nm_run_data *d, const char *dir,
                               run_state *s, nm_error *err)
{
    nm_status st = nm_mkdir_p(dir, err);
    if (st != NM_OK)
        return st;
    cJSON *j = report_json(o, d->model_path, d->model, &s->set, &s->cr, &d->tab, &s->res, &s->tm);
    if (!j)
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory writing the report");
    nm_injury_result ir;
    memset(&ir, 0, sizeof ir);
    st = nm_run_injury_assess(&d->inj, d->model, &s->res, j, &ir, err);
    results_job job = {o, d, dir, s, &ir, NM_OK, {0}};
    pthread_t writer;
    int threaded = 0;
    if (st == NM_OK && !o->no_html)
        threaded = pthread_create(&writer, NULL, results_thread, &job) == 0;
    if (st == NM_OK && !threaded)
        results_thread(&job);
    if (st == NM_OK && !o->no_html) {
        char path[PATH_MAX + 64];
        nm_html_sources hs = {j, &s->res.rec, d->model, &s->set, &s->cr};
        snprintf(path, sizeof path, "%s/report.html", dir);
        st = nm_html_write(&hs, path, err);
    }
    if (threaded)
        pthread_join(writer, NULL);
    if (st == NM_OK && job.st != NM_OK) {
        *err = job.err;
        st = job.st;
    }
    cJSON *out = cJSON_GetObjectItem(cJSON_GetObjectItem(j, "timing"), "output_s");
    if (out)
        cJSON_SetNumberValue(out, s->tm.output);
    if (st == NM_OK)
        st = write_report(o, d, dir, s, &ir, j, err);
    cJSON_Delete(j);
    nm_injury_result_free(&ir);
    return st;
}

nm_status nm_run_one(const nm_run_opts *o, const nm_run_data *d, const char *dir, nm_error *err)
{
    if (o->posture && strcmp(o->posture, "all") == 0) // every posture (run_muscles.c)
        return nm_run_postures(o, d, dir, err);
    run_state s;
    memset(&s, 0, sizeof s);
    s.tm.load = d->load_s;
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
        st = write_outputs(o, d, dir, &s, err);
    run_state_free(&s);
    return st;
}

int nm_cmd_run(int argc, char **argv)
{
    run_opts o;
    int done;
    int rc = nm_run_parse_args(argc, argv, 1, 1, &o, &done);
    if (done || rc != NM_EXIT_OK)
        return rc;
    char dir[PATH_MAX];
    if (o.out_dir)
        snprintf(dir, sizeof dir, "%s", o.out_dir);
    else
        nm_run_test_name(o.input, dir, sizeof dir);
    nm_error err;
    nm_error_clear(&err);
    nm_run_data d;
    nm_status st = nm_run_data_load(&o, &d, &err);
    if (st == NM_OK)
        st = nm_run_one(&o, &d, dir, &err);
    nm_run_data_free(&d);
    return st == NM_OK ? NM_EXIT_OK : nm_cli_fail(&err);
}
