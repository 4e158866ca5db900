/* neckmon run: muscles and postures (see run_muscles.h) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/run_muscles.h"

#define EXCITE_FILE_MAX ((size_t)64 << 20)
#define CL_LEVELS 8

void nm_run_muscle_help(void)
{
    printf("  --muscles M       the deck's muscles: passive (default; cadaver-like, activation 0),\n"
           "                    active (the seed 003 scheme: flexors and extensors excited from\n"
           "                    --muscle-onset for --muscle-duration, extensors at --extensor-ratio\n"
           "                    of the flexors' --muscle-level), or a schedule FILE (CSV: time_ms\n"
           "                    and one column per group, flexor/extensor, or muscle; values 0..1)\n"
           "  --muscle-level X  the flexors' excitation in the active scheme, 0..1 (default 1)\n"
           "  --muscle-onset MS the excitation's start after t = 0, ms (default 74)\n"
           "  --muscle-duration MS  how long it lasts, ms (default 100)\n"
           "  --extensor-ratio R    extensors' level over the flexors' (default 0.7)\n"
           "  --posture P       a posture of the deck's posture file (NP, TL, HF, HF/TL), or all:\n"
           "                    every posture into DIR/<posture>, side by side in DIR/postures.json\n");
}

void nm_run_muscle_defaults(nm_run_opts *o)
{
    nm_excitation s = nm_excitation_seed003();
    o->muscles = "passive";
    o->posture = NULL;
    o->muscle_level = s.level;
    o->muscle_onset_ms = 1e3 * s.onset;
    o->muscle_duration_ms = 1e3 * s.duration;
    o->extensor_ratio = s.extensor_ratio;
}

int nm_run_muscle_option(int argc, char **argv, int *i, nm_run_opts *o, int *rc)
{
    static const char *NUM[] = {"--muscle-level", "--muscle-onset", "--muscle-duration",
                                "--extensor-ratio"};
    const char *a = argv[*i];
    *rc = NM_EXIT_OK;
    int num = -1;
    for (int k = 0; k < 4; k++)
        if (strcmp(a, NUM[k]) == 0)
            num = k;
    if (num < 0 && strcmp(a, "--muscles") != 0 && strcmp(a, "--posture") != 0)
        return 0;
    if (*i + 1 >= argc) {
        *rc = nm_cli_usage("run", "%s needs a value", a);
        return 1;
    }
    const char *v = argv[++*i];
    if (num < 0) {
        if (strcmp(a, "--muscles") == 0)
            o->muscles = v;
        else
            o->posture = v;
        return 1;
    }
    double x = NAN, lo[4] = {0, -1e6, 0, 0}, hi[4] = {1, 1e6, 1e6, 1};
    if (nm_cli_number(v, &x) != 0 || x < lo[num] || x > hi[num]) {
        *rc = nm_cli_usage("run", "%s needs a number%s", a,
                           num == 0 || num == 3 ? " from 0 to 1" : num == 2 ? " of ms >= 0" : " of ms");
        return 1;
    }
    double *dst[4] = {&o->muscle_level, &o->muscle_onset_ms, &o->muscle_duration_ms,
                      &o->extensor_ratio};
    *dst[num] = x;
    return 1;
}

// ---------------------------------------------------------------- set-up for the drive

// the deck's posture file: postures_<deck file name> beside it
static void posture_path(const char *deck, char *out, size_t n)
{
    const char *slash = strrchr(deck, '/');
    if (slash)
        snprintf(out, n, "%.*s/postures_%s", (int)(slash - deck), deck, slash + 1);
    else
        snprintf(out, n, "postures_%s", deck);
}

nm_status nm_run_muscles_setup(const nm_run_opts *o, const nm_model *m, nm_run_muscles *rm,
                               nm_error *err)
{
    memset(rm, 0, sizeof *rm);
    const char *mus = o->muscles ? o->muscles : "passive";
    nm_status st = NM_OK;
    if (strcmp(mus, "passive") == 0) {
        rm->ex.kind = NM_EXCITE_PASSIVE;
    } else if (strcmp(mus, "active") == 0) {
        rm->ex = nm_excitation_seed003();
        rm->ex.level = o->muscle_level;
        rm->ex.onset = 1e-3 * o->muscle_onset_ms;
        rm->ex.duration = 1e-3 * o->muscle_duration_ms;
        rm->ex.extensor_ratio = o->extensor_ratio;
    } else {
        char *text = NULL;
        size_t len = 0;
        if ((st = nm_read_file(mus, EXCITE_FILE_MAX, &text, &len, err)) != NM_OK)
            return nm_error_set(err, NM_ERR_USAGE, mus, 0, "--muscles", "not passive, active or "
                                "a readable schedule file: %s", err->msg);
        st = nm_excitation_parse(text, len, mus, &rm->ex, err);
        free(text);
        if (st != NM_OK)
            return st;
    }
    if (o->posture && strcmp(o->posture, "NP") != 0) {
        char path[1200];
        posture_path(m->path, path, sizeof path);
        if ((st = nm_posture_load(path, &rm->postures, err)) != NM_OK) {
            nm_run_muscles_free(rm);
            return st;
        }
        rm->posture = nm_posture_find(&rm->postures, o->posture);
        if (!rm->posture) {
            nm_run_muscles_free(rm);
            return nm_error_set(err, NM_ERR_USAGE, path, 0, "--posture", "no posture '%s' in the "
                                "deck's posture file", o->posture);
        }
    }
    return NM_OK;
}

void nm_run_muscles_apply(const nm_run_muscles *rm, nm_drive_options *dopt)
{
    dopt->muscles = rm->ex;
    dopt->posture = rm->posture;
}

void nm_run_muscles_free(nm_run_muscles *rm)
{
    if (rm->ex.kind == NM_EXCITE_TABLE)
        nm_excitation_free(&rm->ex);
    memset(rm, 0, sizeof *rm);
}

// ---------------------------------------------------------------- report and summary

static const char *scheme_name(const nm_run_opts *o)
{
    const char *m = o->muscles ? o->muscles : "passive";
    return strcmp(m, "passive") == 0 || strcmp(m, "active") == 0 ? m : "schedule";
}

cJSON *nm_run_muscles_json(const nm_run_opts *o, const nm_model *m, const nm_run_record *r)
{
    if (m->nmus == 0 || r->nmus != m->nmus)
        return NULL;
    cJSON *j = cJSON_CreateObject();
    cJSON_AddStringToObject(j, "file", m->muscles_path);
    cJSON_AddStringToObject(j, "sha256", m->muscles_sha256);
    cJSON_AddStringToObject(j, "scheme", scheme_name(o));
    if (strcmp(scheme_name(o), "active") == 0) {
        cJSON_AddNumberToObject(j, "flexor_level", o->muscle_level);
        cJSON_AddNumberToObject(j, "extensor_ratio", o->extensor_ratio);
        cJSON_AddNumberToObject(j, "onset_ms", o->muscle_onset_ms);
        cJSON_AddNumberToObject(j, "duration_ms", o->muscle_duration_ms);
    } else if (strcmp(scheme_name(o), "schedule") == 0) {
        cJSON_AddStringToObject(j, "schedule", o->muscles);
    }
    cJSON_AddNumberToObject(j, "tau_act_ms", 1e3 * m->mlaw.tau_act);
    cJSON_AddNumberToObject(j, "tau_deact_ms", 1e3 * m->mlaw.tau_deact);
    cJSON *arr = cJSON_AddArrayToObject(j, "peaks");
    for (int i = 0; i < m->nmus; i++) {
        double f, t, a;
        nm_run_muscle_peak(r, i, &f, &t, &a);
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "name", m->mus[i].name);
        cJSON_AddStringToObject(e, "group", nm_muscle_group_name(m->mus[i].group));
        cJSON_AddNumberToObject(e, "peak_force_N", f);
        cJSON_AddNumberToObject(e, "time_s", t);
        cJSON_AddNumberToObject(e, "peak_activation", a);
        cJSON_AddNumberToObject(e, "f_max_N", m->mus[i].f_max);
        cJSON_AddItemToArray(arr, e);
    }
    return j;
}

const char *nm_run_muscles_warning(const nm_run_opts *o, const nm_model *m)
{
    if (m->nmus == 0)
        return "passive model: the deck has no muscles; the head is expected to over-rotate in a "
               "volunteer test";
    if (strcmp(scheme_name(o), "passive") == 0)
        return "muscles passive (cadaver-like: activation 0); the head is expected to over-rotate "
               "in a volunteer test (--muscles active)";
    return "muscles active: the excitation is prescribed (no reflex feedback); muscle lines run "
           "straight between their via points (no wrapping surfaces)";
}

void nm_run_muscles_print(const nm_run_opts *o, const nm_model *m, const nm_run_record *r)
{
    if (m->nmus == 0 || r->nmus != m->nmus)
        return;
    int best[3] = {-1, -1, -1};
    double peak[3] = {-1, -1, -1};
    for (int i = 0; i < m->nmus; i++) {
        double f, t, a;
        nm_run_muscle_peak(r, i, &f, &t, &a);
        for (int k = 0; k < 3; k++)
            if (f > peak[k]) {
                for (int l = 2; l > k; l--) {
                    peak[l] = peak[l - 1];
                    best[l] = best[l - 1];
                }
                peak[k] = f;
                best[k] = i;
                break;
            }
    }
    printf("muscles %s (%d): largest tensions", scheme_name(o), m->nmus);
    for (int k = 0; k < 3 && best[k] >= 0; k++)
        printf("%s %s %.0f N", k ? "," : "", m->mus[best[k]].name, peak[k]);
    printf("\n");
}

// ---------------------------------------------------------------- every posture

// a posture's folder name: '/' becomes '_' (HF/TL -> HF_TL)
static void posture_dir(const char *dir, const char *name, char *out, size_t n)
{
    char nm[16];
    snprintf(nm, sizeof nm, "%s", name);
    for (char *p = nm; *p; p++)
        if (*p == '/')
            *p = '_';
    snprintf(out, n, "%s/%s", dir, nm);
}

static const char *CL_LEVEL[CL_LEVELS] = {"C0-C1", "C1-C2", "C2-C3", "C3-C4",
                                          "C4-C5", "C5-C6", "C6-C7", "C7-T1"};

// the head peaks and the peak capsular strain per level (%) of a run's report.json
static nm_status read_back(const char *rdir, cJSON *row, nm_error *err)
{
    char path[PATH_MAX + 32], *text = NULL;
    size_t len;
    snprintf(path, sizeof path, "%s/report.json", rdir);
    nm_status st = nm_read_file(path, EXCITE_FILE_MAX, &text, &len, err);
    if (st != NM_OK)
        return st;
    cJSON *rep = cJSON_ParseWithLength(text, len);
    free(text);
    if (!rep)
        return nm_error_set(err, NM_ERR_INTERNAL, path, 0, NULL, "not valid JSON");
    cJSON *head = cJSON_GetObjectItemCaseSensitive(rep, "head");
    cJSON_AddItemToObject(row, "head", cJSON_Duplicate(head, 1));
    double cl[CL_LEVELS];
    for (int k = 0; k < CL_LEVELS; k++)
        cl[k] = NAN;
    const cJSON *ligs = cJSON_GetObjectItemCaseSensitive(rep, "ligaments"), *l;
    cJSON_ArrayForEach(l, ligs)
    {
        const cJSON *ty = cJSON_GetObjectItemCaseSensitive(l, "type");
        const cJSON *lv = cJSON_GetObjectItemCaseSensitive(l, "level");
        const cJSON *e = cJSON_GetObjectItemCaseSensitive(l, "peak_strain");
        if (!cJSON_IsString(ty) || strcmp(ty->valuestring, "CL") != 0 || !cJSON_IsString(lv) ||
            !cJSON_IsNumber(e))
            continue;
        for (int k = 0; k < CL_LEVELS; k++)
            if (strcmp(lv->valuestring, CL_LEVEL[k]) == 0 &&
                (isnan(cl[k]) || 100 * e->valuedouble > cl[k]))
                cl[k] = 100 * e->valuedouble;
    }
    cJSON *o = cJSON_AddObjectToObject(row, "cl_peak_strain_pct");
    for (int k = 0; k < CL_LEVELS; k++)
        if (isfinite(cl[k]))
            cJSON_AddNumberToObject(o, CL_LEVEL[k], cl[k]);
    cJSON_Delete(rep);
    return NM_OK;
}

// the side-by-side table on stdout
static void print_postures(const cJSON *rows)
{
    printf("postures side by side: head peaks relative to T1 from each posture's start (deg; start:\n"
           "the posture's own head flexion) and peak capsular strain per level (%%)\n");
    printf("%-6s %6s %8s %8s", "", "start", "flex", "ext");
    for (int k = 0; k < CL_LEVELS; k++)
        printf(" %6s", CL_LEVEL[k]);
    printf("\n");
    const cJSON *r;
    cJSON_ArrayForEach(r, rows)
    {
        const cJSON *h = cJSON_GetObjectItemCaseSensitive(r, "head");
        const cJSON *cl = cJSON_GetObjectItemCaseSensitive(r, "cl_peak_strain_pct");
        const cJSON *f = cJSON_GetObjectItemCaseSensitive(h, "peak_flexion_deg");
        const cJSON *e = cJSON_GetObjectItemCaseSensitive(h, "peak_extension_deg");
        const cJSON *st = cJSON_GetObjectItemCaseSensitive(r, "head_flexion_at_start_deg");
        printf("%-6s %6.1f %8.1f %8.1f", cJSON_GetObjectItemCaseSensitive(r, "posture")->valuestring,
               st->valuedouble, cJSON_IsNumber(f) ? f->valuedouble : NAN,
               cJSON_IsNumber(e) ? e->valuedouble : NAN);
        for (int k = 0; k < CL_LEVELS; k++) {
            const cJSON *v = cJSON_GetObjectItemCaseSensitive(cl, CL_LEVEL[k]);
            printf(" %6.1f", cJSON_IsNumber(v) ? v->valuedouble : NAN);
        }
        printf("\n");
    }
}

nm_status nm_run_postures(const nm_run_opts *o, const nm_run_data *d, const char *dir,
                          nm_error *err)
{
    char path[1200];
    posture_path(d->model->path, path, sizeof path);
    nm_posture_set set;
    nm_status st = nm_posture_load(path, &set, err);
    if (st == NM_OK)
        st = nm_mkdir_p(dir, err);
    if (st != NM_OK)
        return st;
    cJSON *root = cJSON_CreateObject(), *rows = cJSON_AddArrayToObject(root, "postures");
    cJSON_AddStringToObject(root, "input", o->input);
    cJSON_AddStringToObject(root, "posture_file", path);
    cJSON_AddStringToObject(root, "muscles", scheme_name(o));
    cJSON_AddStringToObject(root, "note", "head angles of each run are relative to T1 from the "
                            "posture's own start (HF starts flexed by head_flexion_at_start_deg); "
                            "CL strains against the rest lengths, which the posture keeps");
    for (int i = 0; i < set.n && st == NM_OK; i++) {
        nm_run_opts po = *o;
        char pdir[PATH_MAX];
        po.posture = set.p[i].name;
        posture_dir(dir, set.p[i].name, pdir, sizeof pdir);
        if (!o->quiet)
            printf("== posture %s\n", set.p[i].name);
        if ((st = nm_run_one(&po, d, pdir, err)) != NM_OK)
            break;
        cJSON *row = cJSON_CreateObject();
        double start = 0;
        for (int j = 0; j < NM_NJOINT; j++)
            start += set.p[i].flexion[j];
        cJSON_AddStringToObject(row, "posture", set.p[i].name);
        cJSON_AddStringToObject(row, "dir", pdir);
        cJSON_AddNumberToObject(row, "head_flexion_at_start_deg", start * 180 / 3.14159265358979323846);
        cJSON_AddNumberToObject(row, "torso_lean_deg", -set.p[i].torso_pitch * 180 / 3.14159265358979323846);
        cJSON_AddItemToArray(rows, row);
        st = read_back(pdir, row, err);
    }
    if (st == NM_OK) {
        char *text = cJSON_Print(root);
        snprintf(path, sizeof path, "%s/postures.json", dir);
        if (!text)
            st = nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
        else
            st = nm_atomic_write_text(path, text, err);
        cJSON_free(text);
        if (st == NM_OK && !o->quiet)
            print_postures(rows);
    }
    cJSON_Delete(root);
    return st;
}
