/* neckmon batch INPUT... -o DIR [-j N] [--resume] [--no-html] [--timeout S] [--mpi] [run options]
 *
 * Every test of a series through `neckmon run`, each in its own forked child (batch_pool.c), the
 * model and tables loaded once; a test that fails is recorded with its error and the batch goes
 * on. DIR gets a run folder per test (report.json, timeseries.h5, and the stamp that lets
 * --resume skip it), summary.csv, summary.json and index.html (src/batch). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <unistd.h>

#include "cli/batch.h"

// the usage text
static void help(void)
{
    printf("usage: neckmon batch INPUT... -o DIR [-j N] [--resume] [--no-html] [--timeout S] [--mpi]\n"
           "                     [--quiet] [--mode MODE] [--model FILE] [--tables FILE] [--map FILE]\n"
           "                     [--t-end S] [--solver S] [--rtol X] [--atol-scale X]\n\n"
           "Run every test of a series as `neckmon run` does, each in isolation (a forked process):\n"
           "a test that fails (a bad file, a missing channel, a solver failure, a crash) is listed\n"
           "with its error and the batch goes on. INPUT: test folders (ISO-MME), files (MAT, HDF5,\n"
           "CSV), glob patterns, folders of tests, or @LIST (a file naming one input a line).\n\n"
           "Writes DIR/<test>/report.json and timeseries.h5 per test, DIR/summary.csv,\n"
           "DIR/summary.json (one row per test, and the comparison of Nij with the model's\n"
           "verdict) and DIR/index.html, each atomically.\n\n"
           "  -o, --output DIR  the batch folder (required)\n"
           "  -j, --jobs N      tests at once (default: the number of cores; 1 per rank with --mpi)\n"
           "  --resume          skip tests whose outputs are complete and whose input and settings\n"
           "                    are unchanged (a SHA-256 in DIR/<test>/" NM_BATCH_STAMP ")\n"
           "  --no-html         no index.html and no report.html per test\n"
           "  --timeout S       kill a test after S seconds (a failed test)\n"
           "  --mpi             share the tests among MPI ranks (mpirun -np K neckmon batch --mpi ...;\n"
           "                    a build with `make MPI=1`): rank 0 hands out the tests one at a time\n"
           "  -q, --quiet       no progress; only failed tests are printed\n"
           "  --mode, --model, --tables, --map, --t-end   as for `neckmon run`\n"
           "  --solver, --rtol, --atol-scale              as for `neckmon run`\n"
           "  --threads N       1 or 2, as for `neckmon run` (default 2 only when the jobs leave a\n"
           "                    processor to spare; 1 under --mpi)\n\n"
           "Progress: a bar with counts, failures and an ETA on a terminal, else a line per test.\n"
           "exit codes: 0 every test ran, 3 some failed, 1 failure of the batch itself (data files\n"
           "not found, the summaries not written), 2 usage error\n");
}

/* ---------------------------------------------------------------- options */

/* the options of `neckmon run` that a batch passes on, and whether each takes a value */
static const struct {
    const char *name;
    int has_value;
} RUN_OPTIONS[] = {
    {"--mode", 1}, {"--model", 1}, {"--tables", 1}, {"--map", 1}, {"--t-end", 1},
    {"--solver", 1}, {"--rtol", 1}, {"--atol-scale", 1}, {"--threads", 1},
};

static int run_option(const char *a)
{
    for (size_t i = 0; i < sizeof RUN_OPTIONS / sizeof RUN_OPTIONS[0]; i++)
        if (strcmp(a, RUN_OPTIONS[i].name) == 0)
            return (int)i;
    return -1;
}

// a positive number from text, or -1
static double positive(const char *s)
{
    double v;
    return nm_cli_number(s, &v) != 0 || v <= 0 ? -1 : v;
}

// the command line into o; run options go through nm_run_parse_args; *done when --help answered
static int parse_args(int argc, char **argv, batch_opts *o, char **run_argv, int *done)
{
    memset(o, 0, sizeof *o);
    *done = 0;
    o->html = 1;
    o->jobs = 0;
    o->args = run_argv + argc;   /* inputs after the run options, in the same buffer */
    int nrun = 0, only_inputs = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int more = i + 1 < argc, r;
        if (only_inputs || a[0] != '-' || !a[1]) {
            o->args[o->n_args++] = argv[i];
        } else if (strcmp(a, "--") == 0) {
            only_inputs = 1;
        } else if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            help();
            *done = 1;
            return NM_EXIT_OK;
        } else if (strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0) {
            if (!more)
                return nm_cli_usage("batch", "%s needs a folder", a);
            o->out_dir = argv[++i];
        } else if (strcmp(a, "-j") == 0 || strcmp(a, "--jobs") == 0) {
            double v = more ? positive(argv[++i]) : -1;
            if (v < 1 || v != floor(v) || v > 4096)
                return nm_cli_usage("batch", "%s needs a whole number of jobs from 1 to 4096", a);
            o->jobs = (int)v;
        } else if (strcmp(a, "--timeout") == 0) {
            if ((o->timeout_s = more ? positive(argv[++i]) : -1) < 0)
                return nm_cli_usage("batch", "--timeout needs a time in seconds");
        } else if (strcmp(a, "--resume") == 0) {
            o->resume = 1;
        } else if (strcmp(a, "--no-html") == 0) {
            o->html = 0;   /* no index.html, and `neckmon run --no-html`: no report.html */
            run_argv[nrun++] = argv[i];
        } else if (strcmp(a, "--mpi") == 0) {
            o->mpi = 1;
        } else if (strcmp(a, "--quiet") == 0 || strcmp(a, "-q") == 0) {
            o->quiet = 1;
        } else if ((r = run_option(a)) >= 0) {
            run_argv[nrun++] = argv[i];
            if (RUN_OPTIONS[r].has_value) {
                if (!more)
                    return nm_cli_usage("batch", "%s needs a value", a);
                run_argv[nrun++] = argv[++i];
            }
        } else {
            return nm_cli_usage("batch", "unknown option '%s'", a);
        }
    }
    if (!o->out_dir)
        return nm_cli_usage("batch", "needs an output folder (-o DIR)");
    if (o->n_args == 0)
        return nm_cli_usage("batch", "needs at least one INPUT");
    int rc = nm_run_parse_args(nrun, run_argv, 0, 0, &o->run, done);
    int cores = nm_cli_cpus(); // at least 1
    if (!o->jobs)
        o->jobs = o->mpi ? 1 : cores;
    /* a simulation's second thread only where the jobs leave processors to spare (an MPI rank
     * cannot know what else runs on its node) */
    if (!o->run.threads)
        o->run.threads = !o->mpi && cores >= 2 * o->jobs ? 2 : 1;
    return rc;
}

/* ---------------------------------------------------------------- preparing */

// the settings every test's hash includes: version, model, tables, mapping, mode, end time, html,
// the integrator (-1 / 0: the defaults)
static nm_status settings_text(const batch_opts *o, const nm_run_data *d, char *out, size_t n,
                               nm_error *err)
{
    char tables[65], map[65] = "none";
    nm_status st = nm_batch_hash_path(d->tab.path, tables, err);
    if (st == NM_OK && o->run.map)
        st = nm_batch_hash_path(o->run.map, map, err);
    if (st == NM_OK)
        snprintf(out, n, "neckmon-batch-hash-1\nversion %s\nmodel %s\ntables %s\nmap %s\n"
                         "mode %s\nt_end %.17g\nhtml %d\nsolver %d rtol %.17g atol_scale %.17g\n",
                 NM_VERSION, d->model->sha256, tables, map, o->run.mode, o->run.t_end, o->html,
                 o->run.solver, o->run.rtol, o->run.atol_scale);
    return st;
}

// the hash of one test: its input's bytes and the settings
static nm_status test_hash(const batch *b, const char *input, char hex[65], nm_error *err)
{
    char h[65], text[sizeof b->settings + 80];
    nm_status st = nm_batch_hash_path(input, h, err);
    if (st == NM_OK) {
        int k = snprintf(text, sizeof text, "%sinput %s\n", b->settings, h);
        nm_batch_hash_bytes(text, (size_t)k, hex);
    }
    return st;
}

// the run folder of test i
static void run_dir(const batch *b, int i, char *out, size_t n)
{
    snprintf(out, n, "%s/%s", b->o->out_dir, b->tests.in[i].name);
}

static void report_test(batch *b, const nm_batch_row *r, int skipped);

// a test that failed before it ran: its row says why
static void fail_early(batch *b, int i, const char *msg)
{
    nm_batch_row *r = &b->rows[i];
    r->ok = 0;
    snprintf(r->error, sizeof r->error, "%.1000s", msg);
    b->n_done++;
    b->n_failed++;
    report_test(b, r, 0);
}

// a test finished by an earlier batch with the same input and settings: its row from its report
static int resumable(const batch *b, int i, nm_batch_row *r)
{
    char dir[PATH_MAX], report[PATH_MAX + 16];
    double runtime;
    run_dir(b, i, dir, sizeof dir);
    if (!nm_batch_stamp_matches(dir, b->hash[i], &runtime))
        return 0;
    snprintf(report, sizeof report, "%s/report.json", dir);
    if (nm_batch_row_read(r, report, NULL) != NM_OK) {
        nm_batch_row_init(r, b->tests.in[i].name, b->tests.in[i].input);
        return 0;
    }
    r->runtime_s = runtime;
    return 1;
}

nm_status batch_open(batch *b, const batch_opts *o, nm_error *err)
{
    memset(b, 0, sizeof *b);
    b->o = o;
    b->bar.tty = !o->quiet && isatty(STDERR_FILENO);
    clock_gettime(CLOCK_MONOTONIC, &b->bar.start);
    nm_status st = nm_run_data_load(&o->run, &b->data, err);
    if (st == NM_OK)
        st = batch_inputs_expand(o->args, o->n_args, &b->tests, err);
    if (st != NM_OK)
        return st;
    int n = b->tests.n;
    b->rows = nm_calloc((size_t)n, sizeof *b->rows);
    b->hash = nm_calloc((size_t)n, sizeof *b->hash);
    b->todo = nm_calloc((size_t)n, 1);
    if (!b->rows || !b->hash || !b->todo)
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory for %d tests", n);
    if ((st = settings_text(o, &b->data, b->settings, sizeof b->settings, err)) != NM_OK ||
        (st = nm_mkdir_p(o->out_dir, err)) != NM_OK)
        return st;
    for (int i = 0; i < n; i++) {
        const batch_input *in = &b->tests.in[i];
        nm_batch_row_init(&b->rows[i], in->name, in->input);
        nm_error e;
        char msg[2048];
        if (in->error[0]) {
            snprintf(msg, sizeof msg, "bad input: %.900s: %.900s", in->input, in->error);
            fail_early(b, i, msg);
        } else if (test_hash(b, in->input, b->hash[i], &e) != NM_OK) {
            char buf[1800];
            snprintf(msg, sizeof msg, "%s: %s", nm_status_name(e.status),
                     nm_error_format(&e, buf, sizeof buf));
            fail_early(b, i, msg);
        } else if (o->resume && resumable(b, i, &b->rows[i])) {
            b->n_done++;
            b->n_skipped++;
            report_test(b, &b->rows[i], 1);
        } else {
            b->todo[i] = TODO_WAITING;
        }
    }
    return NM_OK;
}

void batch_close(batch *b)
{
    nm_run_data_free(&b->data);
    batch_inputs_free(&b->tests);
    free(b->rows);
    free(b->hash);
    free(b->todo);
    memset(b, 0, sizeof *b);
}

/* ---------------------------------------------------------------- a test's folder */

// the files a run writes, and their temporary names, out of a run folder (other files stay);
// the folder itself goes if it is left empty
static void clear_run_folder(const char *dir, int keep_folder)
{
    static const char *const OUTPUTS[] = {"report.json", "timeseries.h5", "report.html",
                                          "results.mat", NM_BATCH_STAMP};
    DIR *d = opendir(dir);
    if (!d)
        return;
    struct dirent *e;
    while ((e = readdir(d))) {
        int ours = strstr(e->d_name, ".tmp.") != NULL;
        for (size_t i = 0; i < sizeof OUTPUTS / sizeof OUTPUTS[0]; i++)
            ours |= strcmp(e->d_name, OUTPUTS[i]) == 0;
        char path[PATH_MAX + 256];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        if (ours)
            unlink(path);
    }
    closedir(d);
    if (!keep_folder)
        rmdir(dir);   /* fails, as it should, when other files are there */
}

int batch_take(batch *b, batch_job *job)
{
    while (b->next < b->tests.n && b->todo[b->next] != TODO_WAITING)
        b->next++;
    if (b->next >= b->tests.n)
        return 0;
    int i = b->next++;
    b->todo[i] = TODO_RUNNING;
    memset(job, 0, sizeof *job);
    job->index = i;
    snprintf(job->input, sizeof job->input, "%s", b->tests.in[i].input);
    run_dir(b, i, job->dir, sizeof job->dir);
    clear_run_folder(job->dir, 1);
    return 1;
}

/* ---------------------------------------------------------------- progress */

static void draw_bar(batch *b)
{
    batch_progress *p = &b->bar;
    if (!p->tty)
        return;
    int n = b->tests.n, ran = b->n_done - b->n_skipped;
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    double el = (double)(t.tv_sec - p->start.tv_sec) + 1e-9 * (double)(t.tv_nsec - p->start.tv_nsec);
    char eta[32] = "--:--";
    int left = b->tests.n - b->n_done;
    if (ran > 0 && left > 0) {
        int s = (int)(el / ran * left + 0.5);
        snprintf(eta, sizeof eta, "%d:%02d", s / 60, s % 60);
    } else if (left == 0) {
        snprintf(eta, sizeof eta, "0:00");
    }
    char bar[31];
    int fill = n > 0 ? 30 * b->n_done / n : 30;
    for (int i = 0; i < 30; i++)
        bar[i] = i < fill ? '#' : '.';
    bar[30] = '\0';
    fprintf(stderr, "\r\033[Kneckmon batch: [%s] %d/%d, %d failed, ETA %s", bar, b->n_done, n,
            b->n_failed, eta);
    fflush(stderr);
    p->drawn = 1;
}

static void clear_bar(batch *b)
{
    if (b->bar.drawn)
        fprintf(stderr, "\r\033[K");
    b->bar.drawn = 0;
}

// a finished test on the terminal (above the bar) or as a line of its own
static void report_test(batch *b, const nm_batch_row *r, int skipped)
{
    if (b->o->quiet || b->bar.tty) {
        clear_bar(b);
        if (!r->ok)
            fprintf(stderr, "neckmon batch: %s failed: %s\n", r->name, r->error);
        draw_bar(b);
        return;
    }
    if (skipped)
        printf("[%d/%d] %s: complete from before, skipped\n", b->n_done, b->tests.n, r->name);
    else if (r->ok)
        printf("[%d/%d] %s: ok (%.2f s)\n", b->n_done, b->tests.n, r->name, r->runtime_s);
    else
        printf("[%d/%d] %s: FAILED (%s)\n", b->n_done, b->tests.n, r->name, r->error);
    fflush(stdout);
}

void batch_tick(batch *b)
{
    draw_bar(b);
}

/* ---------------------------------------------------------------- outcomes */

void batch_finish(batch *b, const batch_outcome *out)
{
    nm_batch_row *r = &b->rows[out->index];
    if (b->todo[out->index] != TODO_RUNNING)
        return;   /* not handed out, or reported before */
    b->todo[out->index] = TODO_DONE;
    char dir[PATH_MAX], report[PATH_MAX + 16];
    run_dir(b, out->index, dir, sizeof dir);
    r->runtime_s = out->runtime_s;
    int ok = out->ok;
    nm_error e;
    nm_error_clear(&e);
    if (ok) {
        snprintf(report, sizeof report, "%s/report.json", dir);
        if (nm_batch_row_read(r, report, &e) != NM_OK ||
            nm_batch_stamp_write(dir, b->hash[out->index], r->input, out->runtime_s, &e) != NM_OK) {
            char buf[1500];
            snprintf(r->error, sizeof r->error, "%s: %s", nm_status_name(e.status),
                     nm_error_format(&e, buf, sizeof buf));
            ok = r->ok = 0;
        }
    } else {
        snprintf(r->error, sizeof r->error, "%s", out->error);
        r->ok = 0;
    }
    if (!ok)
        clear_run_folder(dir, 0);
    b->n_done++;
    b->n_failed += !ok;
    report_test(b, r, 0);
}

int batch_source_next(void *ctx, batch_job *job)
{
    return batch_take(ctx, job);
}

void batch_source_done(void *ctx, const batch_outcome *out)
{
    batch_finish(ctx, out);
}

void batch_source_tick(void *ctx)
{
    batch_tick(ctx);
}

/* ---------------------------------------------------------------- the result */

static void print_comparison(const nm_batch_comparison *c)
{
    const nm_batch_group *g = &c->group[0];
    if (g->n_compared == 0)
        printf("comparison: no test has both an Nij and a model verdict (n/a until the reports "
               "carry ligament verdicts)\n");
    else
        printf("comparison (%d tests): Nij >= 1 against a ligament past catastrophic: %d both, "
               "%d Nij only, %d model only, %d neither; past sub-catastrophic: %d both, %d Nij "
               "only, %d model only, %d neither\n",
               g->n_compared, g->catastrophic.both, g->catastrophic.nij_only,
               g->catastrophic.model_only, g->catastrophic.neither, g->subcatastrophic.both,
               g->subcatastrophic.nij_only, g->subcatastrophic.model_only,
               g->subcatastrophic.neither);
    if (isfinite(g->spearman))
        printf("Spearman rho, Nij and the neck measure: %.3f (%d tests)\n", g->spearman, g->n_ranked);
    if (isfinite(g->spearman_strain))
        printf("Spearman rho, Nij and the largest ligament strain: %.3f (%d tests)\n",
               g->spearman_strain, g->n_ranked_strain);
}

// the three summaries into the batch folder
static nm_status write_summaries(const batch *b, const nm_batch_comparison *c, nm_error *err)
{
    const batch_opts *o = b->o;
    nm_batch_info info = {o->out_dir, b->data.model_path, b->data.model->sha256,
                          b->data.tab.path, o->run.map, o->run.mode, o->run.t_end};
    char path[PATH_MAX];
    int n = b->tests.n;
    snprintf(path, sizeof path, "%s/summary.json", o->out_dir);
    nm_status st = nm_batch_write_json(path, &info, b->rows, n, c, err);
    snprintf(path, sizeof path, "%s/summary.csv", o->out_dir);
    if (st == NM_OK)
        st = nm_batch_write_csv(path, b->rows, n, err);
    snprintf(path, sizeof path, "%s/index.html", o->out_dir);
    if (st == NM_OK && o->html)
        st = nm_batch_write_html(path, &info, b->rows, n, c, err);
    return st;
}

int batch_conclude(batch *b)
{
    clear_bar(b);
    for (int i = 0; i < b->tests.n; i++)
        if (b->todo[i] != TODO_DONE) {
            fail_early(b, i, "not run: the batch stopped before this test finished");
            b->todo[i] = TODO_DONE;
        }
    nm_batch_comparison c;
    nm_error err;
    nm_error_clear(&err);
    nm_status st = nm_batch_compare(b->rows, b->tests.n, &c, &err);
    if (st == NM_OK) {
        st = write_summaries(b, &c, &err);
        if (!b->o->quiet)
            print_comparison(&c);
        nm_batch_comparison_free(&c);
    }
    if (st != NM_OK)
        return nm_cli_fail(&err);
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    double el = (double)(t.tv_sec - b->bar.start.tv_sec) +
                1e-9 * (double)(t.tv_nsec - b->bar.start.tv_nsec);
    int ran = b->n_done - b->n_skipped;
    if (!b->o->quiet) {
        printf("neckmon batch: %d tests, %d ok, %d failed", b->tests.n, b->n_done - b->n_failed,
               b->n_failed);
        if (b->n_skipped)
            printf(" (%d complete from before, skipped)", b->n_skipped);
        printf("; %.2f s", el);
        if (ran > 0 && el > 0)
            printf(", %.0f tests/min", 60.0 * ran / el);
        printf("\noutput: %s/summary.csv, summary.json%s\n", b->o->out_dir,
               b->o->html ? ", index.html" : "");
        for (int i = 0; i < b->tests.n; i++)
            if (!b->rows[i].ok)
                printf("  failed: %s: %s\n", b->rows[i].name, b->rows[i].error);
    }
    return b->n_failed ? NM_EXIT_INPUT : NM_EXIT_OK;
}

/* ---------------------------------------------------------------- the command */

int batch_run_local(const batch_opts *o)
{
    nm_error err;
    nm_error_clear(&err);
    batch b;
    int rc;
    if (batch_open(&b, o, &err) != NM_OK) {
        rc = nm_cli_fail(&err);
    } else {
        batch_source src = {batch_source_next, batch_source_done, batch_source_tick, &b};
        nm_status st = batch_pool_run(&o->run, &b.data, o->jobs, o->timeout_s, &src, &err);
        rc = batch_conclude(&b);
        if (st != NM_OK) {
            nm_cli_fail(&err);
            rc = NM_EXIT_FAIL;
        }
    }
    batch_close(&b);
    return rc;
}

int nm_cmd_batch(int argc, char **argv)
{
    char **run_argv = nm_calloc(2 * (size_t)argc + 1, sizeof *run_argv);
    if (!run_argv) {
        fprintf(stderr, "neckmon batch: out of memory\n");
        return NM_EXIT_FAIL;
    }
    batch_opts o;
    int done, rc = parse_args(argc, argv, &o, run_argv, &done);
    if (!done && rc == NM_EXIT_OK) {
        if (o.mpi)
            rc = batch_mpi_main(&o);
        else
            rc = batch_run_local(&o);
    }
    free(run_argv);
    return rc;
}
