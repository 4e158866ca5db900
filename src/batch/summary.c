/* neckmon batch: summary.json and summary.csv, one row per test, written atomically.
 *
 * The columns are one table (NM_BATCH_COLUMNS) that the JSON, the CSV and index.html all read,
 * followed by the worst ligaments, the runtime and the error. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "batch/batch_internal.h"
#include "core/json.h"

#define COL(key, label, kind, field, digits) \
    {key, label, kind, offsetof(nm_batch_row, field), digits, 1}
#define COL_NOT_HTML(key, kind, field) {key, key, kind, offsetof(nm_batch_row, field), 0, 0}

const batch_column NM_BATCH_COLUMNS[] = {
    COL("name", "test", COL_TEXT, name, 0),
    COL_NOT_HTML("input", COL_TEXT, input),   /* index.html: the test name's tooltip */
    COL("format", "format", COL_TEXT, format, 0),
    COL("dummy", "dummy", COL_TEXT, dummy, 0),
    COL_NOT_HTML("dummy_name", COL_TEXT, dummy_name),
    COL("nij", "Nij", COL_NUMBER, nij, 4),
    COL("nij_mode", "Nij mode", COL_TEXT, nij_mode, 0),
    COL("neck_tension_N", "tension [N]", COL_NUMBER, tension_N, -1),
    COL("neck_compression_N", "compression [N]", COL_NUMBER, compression_N, -1),
    COL("nic_m2_s2", "NIC [m^2/s^2]", COL_NUMBER, nic_m2_s2, 4),
    COL("nkm", "Nkm", COL_NUMBER, nkm, 4),
    COL("nkm_mode", "Nkm mode", COL_TEXT, nkm_mode, 0),
    COL("head_peak_flexion_deg", "head flexion [deg]", COL_NUMBER, head_flexion_deg, -1),
    COL("head_peak_extension_deg", "head extension [deg]", COL_NUMBER, head_extension_deg, -1),
    COL("neck_measure", "neck measure", COL_NUMBER, neck_measure, 4),
    COL("neck_verdict", "neck verdict", COL_TEXT, neck_verdict, 0),
    COL("ligaments_past_subcatastrophic", "past sub-cat.", COL_COUNT, n_subcatastrophic, 0),
    COL("ligaments_past_catastrophic", "past cat.", COL_COUNT, n_catastrophic, 0),
    COL("max_ligament_strain", "max strain", COL_NUMBER, max_strain, 4),
};
const int NM_BATCH_NCOLUMNS = (int)(sizeof NM_BATCH_COLUMNS / sizeof NM_BATCH_COLUMNS[0]);

const char NM_BATCH_COMPARISON_TEXT[] =
    "Tests that ran, with an Nij and a model verdict: the dummy counts an injury when Nij >= 1 "
    "(FMVSS 208), the model when any ligament is past catastrophic failure (verdict 'ruptured'; "
    "table 'catastrophic') or past sub-catastrophic failure ('sub-catastrophic' or 'ruptured'; "
    "table 'subcatastrophic'). Disagreements are the tests off the diagonal. Spearman's rank "
    "correlation (average ranks for ties) between Nij and the neck measure, and between Nij and "
    "the largest ligament strain, over the tests where both are known. Once for all tests and "
    "once per dummy code.";

const char *batch_col_text(const batch_column *c, const nm_batch_row *r)
{
    return (const char *)r + c->offset;
}

double batch_col_number(const batch_column *c, const nm_batch_row *r)
{
    const char *p = (const char *)r + c->offset;
    if (c->kind == COL_COUNT) {
        int v;
        memcpy(&v, p, sizeof v);
        return v < 0 ? NAN : v;
    }
    double v;
    memcpy(&v, p, sizeof v);
    return v;
}

/* ---------------------------------------------------------------- summary.json */

static cJSON *row_json(const nm_batch_row *r)
{
    cJSON *o = cJSON_CreateObject();
    for (int k = 0; k < NM_BATCH_NCOLUMNS; k++) {
        const batch_column *c = &NM_BATCH_COLUMNS[k];
        if (c->kind == COL_TEXT)
            json_add_str(o, c->key, batch_col_text(c, r));
        else
            json_add_num(o, c->key, batch_col_number(c, r));
        if (k == 1)
            cJSON_AddStringToObject(o, "status", r->ok ? "ok" : "failed");
    }
    cJSON *w = cJSON_AddArrayToObject(o, "worst_ligaments");
    for (int i = 0; i < r->n_worst; i++) {
        cJSON *l = cJSON_CreateObject();
        cJSON_AddStringToObject(l, "name", r->worst[i].name);
        json_add_num(l, "peak_strain", r->worst[i].peak_strain);
        json_add_num(l, "p_catastrophic", r->worst[i].p_catastrophic);
        json_add_str(l, "verdict", r->worst[i].verdict);
        cJSON_AddItemToArray(w, l);
    }
    char rel[300];
    snprintf(rel, sizeof rel, "%s/report.json", r->name);
    json_add_str(o, "report", r->ok ? rel : NULL);
    json_add_num(o, "runtime_s", r->runtime_s);
    json_add_str(o, "error", r->ok ? NULL : r->error);
    return o;
}

static cJSON *table_json(const nm_batch_table *t)
{
    cJSON *o = cJSON_CreateObject();
    cJSON *pos = cJSON_AddObjectToObject(o, "nij_ge_1");
    cJSON_AddNumberToObject(pos, "model_yes", t->both);
    cJSON_AddNumberToObject(pos, "model_no", t->nij_only);
    cJSON *neg = cJSON_AddObjectToObject(o, "nij_lt_1");
    cJSON_AddNumberToObject(neg, "model_yes", t->model_only);
    cJSON_AddNumberToObject(neg, "model_no", t->neither);
    return o;
}

static cJSON *names_json(const nm_batch_row *rows, const int *idx, int n)
{
    cJSON *a = cJSON_CreateArray();
    for (int i = 0; i < n; i++)
        cJSON_AddItemToArray(a, cJSON_CreateString(rows[idx[i]].name));
    return a;
}

static cJSON *rho_json(double rho, int n)
{
    cJSON *o = cJSON_CreateObject();
    json_add_num(o, "rho", rho);
    cJSON_AddNumberToObject(o, "n", n);
    return o;
}

static cJSON *comparison_json(const nm_batch_row *rows, const nm_batch_comparison *c)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "definition", NM_BATCH_COMPARISON_TEXT);
    cJSON *groups = cJSON_AddArrayToObject(o, "groups");
    for (int g = 0; g < c->n; g++) {
        const nm_batch_group *gr = &c->group[g];
        cJSON *x = cJSON_CreateObject();
        cJSON_AddStringToObject(x, "dummy", gr->dummy);
        cJSON_AddNumberToObject(x, "tests", gr->n_tests);
        cJSON_AddNumberToObject(x, "compared", gr->n_compared);
        cJSON_AddItemToObject(x, "catastrophic", table_json(&gr->catastrophic));
        cJSON_AddItemToObject(x, "subcatastrophic", table_json(&gr->subcatastrophic));
        cJSON_AddItemToObject(x, "disagree_catastrophic",
                              names_json(rows, gr->disagree_cat, gr->n_disagree_cat));
        cJSON_AddItemToObject(x, "disagree_subcatastrophic",
                              names_json(rows, gr->disagree_sub, gr->n_disagree_sub));
        cJSON_AddItemToObject(x, "spearman_nij_neck_measure", rho_json(gr->spearman, gr->n_ranked));
        cJSON_AddItemToObject(x, "spearman_nij_max_strain",
                              rho_json(gr->spearman_strain, gr->n_ranked_strain));
        cJSON_AddItemToArray(groups, x);
    }
    return o;
}

static cJSON *settings_json(const nm_batch_info *info)
{
    cJSON *s = cJSON_CreateObject();
    json_add_str(s, "model", info->model_file);
    json_add_str(s, "model_sha256", info->model_sha256);
    json_add_str(s, "tables", info->tables_file);
    json_add_str(s, "map", info->map_file);
    json_add_str(s, "mode", info->mode);
    json_add_num(s, "t_end_s", info->t_end_s);
    return s;
}

nm_status nm_batch_write_json(const char *path, const nm_batch_info *info, const nm_batch_row *rows,
                              int n, const nm_batch_comparison *c, nm_error *err)
{
    int ok = 0;
    for (int i = 0; i < n; i++)
        ok += rows[i].ok;
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "schema", NM_BATCH_SUMMARY_SCHEMA);
    cJSON_AddStringToObject(root, "neckmon_version", NM_VERSION);
    cJSON_AddItemToObject(root, "settings", settings_json(info));
    cJSON *counts = cJSON_AddObjectToObject(root, "counts");
    cJSON_AddNumberToObject(counts, "tests", n);
    cJSON_AddNumberToObject(counts, "ok", ok);
    cJSON_AddNumberToObject(counts, "failed", n - ok);
    cJSON *tests = cJSON_AddArrayToObject(root, "tests");
    for (int i = 0; i < n; i++)
        cJSON_AddItemToArray(tests, row_json(&rows[i]));
    cJSON_AddItemToObject(root, "comparison", comparison_json(rows, c));
    char *text = json_print(root);
    cJSON_Delete(root);
    if (!text)
        return nm_error_set(err, NM_ERR_NOMEM, path, 0, NULL, "out of memory writing the summary");
    nm_status st = nm_atomic_write_text(path, text, err);
    cJSON_free(text);
    return st;
}

/* ---------------------------------------------------------------- summary.csv */

// a CSV field, quoted when it holds a separator, a quote or a line break
static void csv_text(FILE *fp, const char *s)
{
    if (!s[0]) {
        fputs("n/a", fp);
        return;
    }
    if (!strpbrk(s, ",\"\r\n")) {
        fputs(s, fp);
        return;
    }
    fputc('"', fp);
    for (const char *p = s; *p; p++) {
        if (*p == '"')
            fputc('"', fp);
        fputc(*p, fp);
    }
    fputc('"', fp);
}

void batch_format_number(char *buf, size_t n, double v, int digits)
{
    if (!isfinite(v))
        snprintf(buf, n, "n/a");
    else if (digits < 0)
        snprintf(buf, n, "%.*f", -digits, v);
    else
        snprintf(buf, n, "%.*g", digits > 0 ? digits : 10, v);
}

static void csv_number(FILE *fp, double v, int digits)
{
    char buf[64];
    batch_format_number(buf, sizeof buf, v, digits);
    fputs(buf, fp);
}

static void csv_row(FILE *fp, const nm_batch_row *r)
{
    for (int k = 0; k < NM_BATCH_NCOLUMNS; k++) {
        const batch_column *c = &NM_BATCH_COLUMNS[k];
        if (k)
            fputc(',', fp);
        if (c->kind == COL_TEXT)
            csv_text(fp, batch_col_text(c, r));
        else
            csv_number(fp, batch_col_number(c, r), c->digits);
        if (k == 1)
            fputs(r->ok ? ",ok" : ",failed", fp);
    }
    for (int i = 0; i < NM_BATCH_WORST; i++) {
        fputc(',', fp);
        csv_text(fp, i < r->n_worst ? r->worst[i].name : "");
        fputc(',', fp);
        csv_number(fp, i < r->n_worst ? r->worst[i].peak_strain : NAN, 4);
    }
    fputc(',', fp);
    csv_number(fp, r->runtime_s, 4);
    fputc(',', fp);
    csv_text(fp, r->ok ? "" : r->error);
    fputc('\n', fp);
}

nm_status nm_batch_write_csv(const char *path, const nm_batch_row *rows, int n, nm_error *err)
{
    nm_atomic_file af;
    nm_status st = nm_atomic_open(&af, path, err);
    if (st != NM_OK)
        return st;
    for (int k = 0; k < NM_BATCH_NCOLUMNS; k++)
        fprintf(af.fp, "%s%s%s", k ? "," : "", NM_BATCH_COLUMNS[k].key, k == 1 ? ",status" : "");
    for (int i = 1; i <= NM_BATCH_WORST; i++)
        fprintf(af.fp, ",worst_ligament_%d,worst_ligament_%d_strain", i, i);
    fputs(",runtime_s,error\n", af.fp);
    for (int i = 0; i < n; i++)
        csv_row(af.fp, &rows[i]);
    return nm_atomic_commit(&af, err);
}
