/* neckmon rate TEST REF [--test-channel NAME] [--ref-channel NAME] [--t-start T] [--t-end T]
 * [--json] ...: the ISO/TS 18571 rating of one channel against a reference channel */
#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "neckmon/rate.h"

// the usage text
static void help(void)
{
    printf("usage: neckmon rate TEST REF [--test-channel NAME] [--ref-channel NAME]\n"
           "                    [--t-start T] [--t-end T] [--json] [options]\n\n"
           "The ISO/TS 18571 objective rating of a channel of TEST (the signal being rated, e.g. the\n"
           "model) against a channel of REF (the reference, e.g. a measured curve or a corridor\n"
           "mean). TEST and REF are any file neckmon reads (ISO-MME, MAT, HDF5, CSV; CSV columns\n"
           "without a unit are read as dimensionless). Prints the corridor, phase, magnitude and\n"
           "slope scores, the overall score R = 0.4 Z + 0.2 E_P + 0.2 E_M + 0.2 E_S, its grade\n"
           "(excellent > 0.94, good > 0.80, fair > 0.58, poor) and the time shift the phase step\n"
           "found (positive: TEST lags REF).\n\n"
           "Both channels are sampled at the standard's 10 kHz over the evaluation interval, by\n"
           "linear interpolation where a channel has no sample at those times.\n\n"
           "  --test-channel NAME  the channel of TEST, by ISO code, name or role (default: its only\n"
           "                       channel)\n"
           "  --ref-channel NAME   the channel of REF, the same way\n"
           "  --t-start T          start of the evaluation interval, in s (or with a unit: 20ms);\n"
           "                       default: where both channels have data\n"
           "  --t-end T            end of the evaluation interval, the same way\n"
           "  --ref-sampling       rate on the reference's own samples instead of 10 kHz\n"
           "  --test-unit U        the unit of the TEST channel when its file gives none (e.g. deg)\n"
           "  --ref-unit U         the same for the REF channel\n"
           "  --ref-scale F        multiply the REF channel by F (e.g. -1 for a curve whose sign\n"
           "                       convention is the opposite: the NBDL validation curves take\n"
           "                       +pitch as flexion, neckmon's SAE J211 axes as extension)\n"
           "  --json               the result as JSON on stdout\n\n"
           "exit codes: 0 ok, 1 failure, 2 usage error, 3 bad input\n");
}

/* ---------------------------------------------------------------- options */

typedef struct {
    const char *path[2];     /* TEST, REF */
    const char *channel[2];  /* --test-channel, --ref-channel */
    const char *unit[2];     /* --test-unit, --ref-unit */
    double ref_scale;        /* --ref-scale */
    int json;
    nm_rate_options rate;
} cli_opts;

// a time in seconds, or with a unit (ms, s) into seconds
static int parse_time(const char *s, double *t)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || errno || !isfinite(v))
        return -1;
    double scale = 1.0;
    if (*end) {
        const char *si;
        if (nm_unit_to_si(end, &scale, &si, NULL) != NM_OK || strcmp(si, "s") != 0)
            return -1;
    }
    *t = v * scale;
    return 0;
}

// the command line into options; *done when --help was answered
static int parse_args(int argc, char **argv, cli_opts *c, int *done)
{
    *done = 0;
    memset(c, 0, sizeof *c);
    nm_rate_options_default(&c->rate);
    c->ref_scale = 1.0;
    int npos = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int more = i + 1 < argc;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            help();
            *done = 1;
            return NM_EXIT_OK;
        } else if (strcmp(a, "--json") == 0) {
            c->json = 1;
        } else if (strcmp(a, "--ref-sampling") == 0) {
            c->rate.dt = 0.0;
        } else if (strcmp(a, "--test-channel") == 0 || strcmp(a, "--ref-channel") == 0 ||
                   strcmp(a, "--test-unit") == 0 || strcmp(a, "--ref-unit") == 0) {
            if (!more)
                return nm_cli_usage("rate", "%s needs a value", a);
            int k = a[2] == 'r';
            if (strstr(a, "channel"))
                c->channel[k] = argv[++i];
            else
                c->unit[k] = argv[++i];
        } else if (strcmp(a, "--ref-scale") == 0) {
            if (nm_cli_number(more ? argv[++i] : NULL, &c->ref_scale) != 0 || c->ref_scale == 0)
                return nm_cli_usage("rate", "--ref-scale needs a finite, non-zero factor");
        } else if (strcmp(a, "--t-start") == 0 || strcmp(a, "--t-end") == 0) {
            double *t = a[4] == 's' ? &c->rate.t_start : &c->rate.t_end;
            if (!more || parse_time(argv[++i], t) != 0)
                return nm_cli_usage("rate", "%s needs a time in s (0.05) or with a unit (50ms)", a);
        } else if (a[0] == '-' && a[1]) {
            return nm_cli_usage("rate", "unknown option '%s'", a);
        } else if (npos < 2) {
            c->path[npos++] = a;
        } else {
            return nm_cli_usage("rate", "too many arguments ('%s')", a);
        }
    }
    if (npos < 2)
        return nm_cli_usage("rate", "needs a TEST and a REF file");
    return NM_EXIT_OK;
}

/* ---------------------------------------------------------------- the channels */

static const char *const WHAT[2] = {"test", "reference"};
static const char *const OPTION[2] = {"--test-channel", "--ref-channel"};

// "code (role), name, ..." of a set's channels, cut at the buffer's end
static void channel_list(const nm_chset *set, char *buf, size_t n)
{
    size_t k = 0;
    buf[0] = '\0';
    for (size_t i = 0; i < set->n && k + 1 < n; i++) {
        const nm_channel *c = &set->ch[i];
        k += (size_t)snprintf(buf + k, n - k, "%s%s%s%s%s", i ? ", " : "",
                              c->code[0] ? c->code : c->name, c->role[0] ? " (" : "", c->role,
                              c->role[0] ? ")" : "");
    }
    if (k + 1 >= n && n > 4)
        memcpy(buf + n - 4, "...", 4);
}

// the channel of set chosen by ISO code, name or role; its only channel when name is NULL
static nm_status choose_channel(nm_chset *set, int k, const char *name, const char *path,
                                nm_channel **out, nm_error *err)
{
    char list[1024];
    channel_list(set, list, sizeof list);
    if (!name) {
        if (set->n == 1) {
            *out = &set->ch[0];
            return NM_OK;
        }
        return nm_error_set(err, NM_ERR_USAGE, path, 0, NULL,
                            "%zu channels: choose the %s channel with %s (by ISO code, name or "
                            "role): %s", set->n, WHAT[k], OPTION[k], list);
    }
    const nm_channel *c = nm_chset_by_code(set, name);
    if (!c)
        c = nm_chset_by_name(set, name);
    if (!c)
        c = nm_chset_by_role(set, name);
    if (!c)
        return nm_error_set(err, NM_ERR_INPUT, path, 0, name,
                            "no %s channel '%s' (by ISO code, name or role); the channels: %s",
                            WHAT[k], name, list);
    *out = &set->ch[c - set->ch];
    return NM_OK;
}

// give a channel whose file had no unit the unit the user names
static nm_status apply_unit(nm_channel *c, const char *unit, const char *path, nm_error *err)
{
    if (c->unit_in[0])
        return nm_error_set(err, NM_ERR_USAGE, path, 0, c->name,
                            "the file gives the unit '%s' already; --test-unit and --ref-unit are "
                            "for channels without one", c->unit_in);
    double scale;
    const char *si;
    nm_error uerr;
    if (nm_unit_to_si(unit, &scale, &si, &uerr) != NM_OK)
        return nm_error_set(err, NM_ERR_USAGE, path, 0, c->name, "%s", uerr.msg);
    for (size_t i = 0; i < c->n; i++)
        c->y[i] *= scale;
    snprintf(c->unit, sizeof c->unit, "%s", si);
    snprintf(c->unit_in, sizeof c->unit_in, "%.23s", unit);
    return NM_OK;
}

// read file k and choose its channel
static nm_status load(const cli_opts *o, int k, nm_chset *set, nm_channel **ch, nm_error *err)
{
    nm_status st = nm_read_channels(o->path[k], NULL, set, err);
    if (st != NM_OK)
        return st;
    if ((st = choose_channel(set, k, o->channel[k], o->path[k], ch, err)) == NM_OK && o->unit[k])
        st = apply_unit(*ch, o->unit[k], o->path[k], err);
    if (st == NM_OK && k == 1)
        for (size_t i = 0; i < (*ch)->n; i++)
            (*ch)->y[i] *= o->ref_scale;
    return st;
}

/* ---------------------------------------------------------------- output */

// "file: channel [unit]"
static void describe(const char *label, const char *path, const nm_channel *c)
{
    printf("%-10s %s: %s%s%s [%s]\n", label, path, c->code[0] ? c->code : c->name,
           c->role[0] ? " " : "", c->role, c->unit);
}

// how many inputs have warnings of their own: 1 when TEST and REF are one file
static int distinct_inputs(const cli_opts *o)
{
    return strcmp(o->path[0], o->path[1]) == 0 ? 1 : 2;
}

// the warnings of the inputs and the rating's note, one a line with a prefix
static void print_warnings(const cli_opts *o, const nm_chset set[2], const nm_rate_result *r)
{
    for (int k = 0; k < distinct_inputs(o); k++)
        for (size_t i = 0; i < set[k].n_warnings; i++)
            printf("warning: %s\n", set[k].warnings[i]);
    if (r->note[0])
        printf("warning: %s\n", r->note);
}

static void print_table(const cli_opts *o, const nm_chset set[2], nm_channel *const ch[2],
                        const nm_rate_result *r)
{
    printf("neckmon rate: ISO/TS 18571 objective rating\n");
    describe("test", o->path[0], ch[0]);
    describe("reference", o->path[1], ch[1]);
    if (o->ref_scale != 1.0)
        printf("%-10s the reference multiplied by %g\n", "", o->ref_scale);
    printf("interval   %.4f..%.4f s, %zu samples at %.4g ms%s%s\n\n", r->t_start, r->t_end, r->n,
           r->dt * 1e3, r->test_resampled ? "; test interpolated" : "",
           r->ref_resampled ? "; reference interpolated" : "");
    printf("%-16s %7s   %s\n", "score", "value", "detail");
    printf("%-16s %7.3f   corridors +/-%.4g (inner) and +/-%.4g (outer) around the reference\n",
           "corridor  Z", r->corridor, NM_RATE_A0 * r->ref_abs_max, NM_RATE_B0 * r->ref_abs_max);
    printf("%-16s %7.3f   shift %+.3f ms of at most %.3f ms, Pearson %.4f\n", "phase     E_P",
           r->phase, r->shift_s * 1e3, r->max_shift_samples * r->dt * 1e3, r->rho);
    printf("%-16s %7.3f   magnitude error %.4f (after DTW; 0 at %.2g)\n", "magnitude E_M",
           r->magnitude, r->eps_mag, NM_RATE_EPS_M);
    printf("%-16s %7.3f   slope error %.4f (0 at %.2g)\n", "slope     E_S", r->slope, r->eps_slope,
           NM_RATE_EPS_S);
    printf("%-16s %7.3f   %s\n\n", "overall   R", r->overall, nm_rate_grade_name(r->grade));
    printf("phase shift %+.3f ms: %s\n", r->shift_s * 1e3,
           r->shift_samples > 0 ? "the test lags the reference"
           : r->shift_samples < 0 ? "the test leads the reference" : "none");
    print_warnings(o, set, r);
}

// a channel's description as a JSON object
static cJSON *channel_json(const char *path, const nm_channel *c)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "file", path);
    cJSON_AddStringToObject(o, "channel", c->code[0] ? c->code : c->name);
    cJSON_AddStringToObject(o, "name", c->name);
    cJSON_AddStringToObject(o, "role", c->role);
    cJSON_AddStringToObject(o, "unit", c->unit);
    return o;
}

static cJSON *result_json(const cli_opts *o, const nm_chset set[2], nm_channel *const ch[2],
                          const nm_rate_result *r)
{
    cJSON *j = cJSON_CreateObject();
    cJSON_AddStringToObject(j, "method", "ISO/TS 18571");
    cJSON_AddItemToObject(j, "test", channel_json(o->path[0], ch[0]));
    cJSON *ref = channel_json(o->path[1], ch[1]);
    cJSON_AddNumberToObject(ref, "scale", o->ref_scale);
    cJSON_AddItemToObject(j, "reference", ref);
    cJSON *iv = cJSON_AddObjectToObject(j, "interval");
    cJSON_AddNumberToObject(iv, "t_start_s", r->t_start);
    cJSON_AddNumberToObject(iv, "t_end_s", r->t_end);
    cJSON_AddNumberToObject(iv, "samples", (double)r->n);
    cJSON_AddNumberToObject(iv, "dt_s", r->dt);
    cJSON_AddBoolToObject(iv, "test_interpolated", r->test_resampled);
    cJSON_AddBoolToObject(iv, "reference_interpolated", r->ref_resampled);
    cJSON *s = cJSON_AddObjectToObject(j, "scores");
    cJSON_AddNumberToObject(s, "corridor", r->corridor);
    cJSON_AddNumberToObject(s, "phase", r->phase);
    cJSON_AddNumberToObject(s, "magnitude", r->magnitude);
    cJSON_AddNumberToObject(s, "slope", r->slope);
    cJSON_AddNumberToObject(s, "overall", r->overall);
    cJSON_AddStringToObject(j, "grade", nm_rate_grade_name(r->grade));
    cJSON_AddNumberToObject(j, "phase_shift_ms", r->shift_s * 1e3);
    cJSON_AddNumberToObject(j, "phase_shift_samples", (double)r->shift_samples);
    cJSON_AddNumberToObject(j, "max_shift_ms", r->max_shift_samples * r->dt * 1e3);
    cJSON_AddNumberToObject(j, "pearson_at_shift", r->rho);
    cJSON_AddNumberToObject(j, "magnitude_error", r->eps_mag);
    cJSON_AddNumberToObject(j, "slope_error", r->eps_slope);
    cJSON_AddNumberToObject(j, "reference_abs_max", r->ref_abs_max);
    cJSON *w = cJSON_AddArrayToObject(j, "warnings");
    for (int k = 0; k < distinct_inputs(o); k++)
        for (size_t i = 0; i < set[k].n_warnings; i++)
            cJSON_AddItemToArray(w, cJSON_CreateString(set[k].warnings[i]));
    if (r->note[0])
        cJSON_AddItemToArray(w, cJSON_CreateString(r->note));
    return j;
}

// the result as JSON on stdout
static nm_status print_json(const cli_opts *o, const nm_chset set[2], nm_channel *const ch[2],
                            const nm_rate_result *r, nm_error *err)
{
    cJSON *j = result_json(o, set, ch, r);
    char *s = j ? cJSON_Print(j) : NULL;
    nm_status st = NM_OK;
    if (s)
        printf("%s\n", s);
    else
        st = nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory writing JSON");
    cJSON_free(s);
    cJSON_Delete(j);
    return st;
}

/* ---------------------------------------------------------------- the command */

int nm_cmd_rate(int argc, char **argv)
{
    cli_opts o;
    int done;
    int rc = parse_args(argc, argv, &o, &done);
    if (done || rc != NM_EXIT_OK)
        return rc;
    nm_error err;
    nm_error_clear(&err);
    nm_chset set[2];
    nm_channel *ch[2] = {NULL, NULL};
    nm_chset_init(&set[0]);
    nm_chset_init(&set[1]);
    nm_rate_result r;
    nm_status st = load(&o, 0, &set[0], &ch[0], &err);
    if (st == NM_OK)
        st = load(&o, 1, &set[1], &ch[1], &err);
    if (st == NM_OK)
        st = nm_rate_channels(ch[0], ch[1], &o.rate, &r, &err);
    if (st == NM_OK) {
        if (o.json)
            st = print_json(&o, set, ch, &r, &err);
        else
            print_table(&o, set, ch, &r);
    }
    nm_chset_free(&set[0]);
    nm_chset_free(&set[1]);
    return st == NM_OK ? NM_EXIT_OK : nm_cli_fail(&err);
}
