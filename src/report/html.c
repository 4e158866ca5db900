/* report.html: the page of one run (include/neckmon/html.h). This file holds the page's frame,
 * its text sections (summary, criteria table, ligament table, warnings) and what the sections
 * share (the report object, the scratch space, the verdicts); html_plots.c the plot sections.
 * The page is made in memory (svg_buf, svg.h) and written onto its file at once. Text from the
 * report is escaped. */
#include "neckmon/html.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "report/html_page.h"

const char *const html_verdicts[HTML_N_VERDICTS] = {"intact", "beyond physiological",
                                                    "sub-catastrophic", "ruptured"};

/* ================================================================ text */

const char *nm_html_entity(char c)
{
    switch (c) {
    case '&': return "&amp;";
    case '<': return "&lt;";
    case '>': return "&gt;";
    case '"': return "&quot;";
    default: return NULL;
    }
}

void nm_html_escape(FILE *fp, const char *s)
{
    for (; s && *s; s++) {
        const char *e = nm_html_entity(*s);
        if (e)
            fputs(e, fp);
        else
            fputc(*s, fp);
    }
}

/* ================================================================ the report object */

// the item at a dotted path ("nij.max") under o; NULL if absent
const cJSON *html_jget(const cJSON *o, const char *path)
{
    char key[64];
    while (o && *path) {
        const char *dot = strchr(path, '.');
        size_t n = dot ? (size_t)(dot - path) : strlen(path);
        if (n >= sizeof key)
            return NULL;
        memcpy(key, path, n);
        key[n] = '\0';
        o = cJSON_GetObjectItemCaseSensitive(o, key);
        path += n + (dot ? 1 : 0);
    }
    return o;
}

double html_jnum(const cJSON *o, const char *path)
{
    const cJSON *x = html_jget(o, path);
    return cJSON_IsNumber(x) ? x->valuedouble : NAN;
}

const char *html_jstr(const cJSON *o, const char *path)
{
    const cJSON *x = html_jget(o, path);
    return cJSON_IsString(x) ? x->valuestring : NULL;
}

// the entry of an array of objects whose "name" is name; NULL if none
static const cJSON *jfind(const cJSON *arr, const char *name)
{
    const cJSON *e;
    cJSON_ArrayForEach(e, arr) {
        const char *s = html_jstr(e, "name");
        if (s && strcmp(s, name) == 0)
            return e;
    }
    return NULL;
}

/* ================================================================ the page's state */

// n doubles of scratch; NULL when the arena is spent (sized up front, so a broken invariant)
double *html_take(html_page *pg, size_t n)
{
    if (pg->used + n > pg->cap)
        return NULL;
    double *p = pg->arena + pg->used;
    pg->used += n;
    return p;
}

// the next plot's id: prefix-N
const char *html_next_id(html_page *pg, const char *prefix)
{
    snprintf(pg->id, sizeof pg->id, "%s-%d", prefix, ++pg->nplots);
    pg->used = 0;
    return pg->id;
}

// a number as an engineer reads it: no exponent for the magnitudes of a report
static const char *fmt(double v, char *buf, size_t n)
{
    if (!isfinite(v))
        snprintf(buf, n, "\xe2\x80\x93"); /* an en dash */
    else if (fabs(v) >= 100)
        snprintf(buf, n, "%.0f", v);
    else if (fabs(v) >= 10)
        snprintf(buf, n, "%.1f", v);
    else
        snprintf(buf, n, "%.3g", v);
    return buf;
}

int html_verdict_rank(const char *v)
{
    for (int k = 0; v && k < HTML_N_VERDICTS; k++)
        if (strcmp(v, html_verdicts[k]) == 0)
            return k;
    return -1;
}

// the CSS class of a result word: pass, warn or fail
static const char *status_class(const char *s)
{
    if (!s)
        return "";
    if (strcmp(s, "pass") == 0 || strcmp(s, "below threshold") == 0 || strcmp(s, "intact") == 0)
        return "pass";
    if (strcmp(s, "fail") == 0 || strcmp(s, "above threshold") == 0 ||
        strcmp(s, "ruptured") == 0 || strcmp(s, "sub-catastrophic") == 0)
        return "fail";
    if (strcmp(s, "beyond physiological") == 0)
        return "warn";
    return "";
}

// the record's peaks, and the report's verdicts and limits matched by name
static void lig_views(html_page *pg)
{
    const cJSON *arr = html_jget(pg->src->report, "ligaments");
    for (int i = 0; i < pg->m->nlig; i++) {
        html_lig *v = &pg->lig[i];
        double f;
        nm_run_ligament_peak(pg->rec, i, &v->peak, &v->t_peak, &f);
        v->verdict = NULL;
        v->p_sub = v->p_cat = v->t_rupture = NAN;
        for (int k = 0; k < SVG_NMARKS; k++)
            v->lim_pct[k] = NAN;
        const cJSON *e = jfind(arr, pg->m->lig[i].name);
        if (!e)
            continue;
        v->verdict = html_jstr(e, "verdict");
        v->p_sub = html_jnum(e, "p_subcatastrophic");
        v->p_cat = html_jnum(e, "p_catastrophic");
        v->lim_pct[0] = html_jnum(e, "physiological_strain_pct");
        for (int k = 1; k < SVG_NMARKS; k++) {
            const cJSON *l = html_jget(e, k == 1 ? "limits.subcatastrophic" : "limits.catastrophic");
            const char *unit = html_jstr(l, "unit");
            if (unit && strcmp(unit, "%") == 0)
                v->lim_pct[k] = html_jnum(l, "threshold");
            if (isfinite(v->lim_pct[k]))
                pg->have_limits = 1;
        }
        v->t_rupture = html_jnum(e, "first_crossing.catastrophic.time_s");
        if (v->verdict)
            pg->have_verdicts = 1;
    }
}

/* ================================================================ page frame */

static const char *CSS =
    "body{font:14px/1.45 system-ui,Segoe UI,Helvetica,Arial,sans-serif;color:#222;margin:0 auto;"
    "max-width:1180px;padding:0 12px 40px}\n"
    "h1{font-size:22px;margin:18px 0 6px}h2{font-size:18px;border-bottom:1px solid #ccc;"
    "margin-top:30px;padding-bottom:3px}\n"
    "nav a{margin-right:12px}table{border-collapse:collapse;font-size:13px;margin:6px 0}\n"
    "td,th{border:1px solid #ddd;padding:2px 7px;text-align:left;vertical-align:top}td{white-space:nowrap}"
    "th{background:#f3f3f3}td.n{text-align:right;font-variant-numeric:tabular-nums}\n"
    ".pass{color:#1a7f37}.fail{color:#c62828;font-weight:bold}.warn{color:#a35f00}\n"
    ".row{display:flex;flex-wrap:wrap;gap:10px;align-items:flex-start}.note{color:#555;font-size:13px;max-width:1100px}\n"
    "svg.plot{background:#fff;max-width:100%;height:auto}\n"
    "svg text{font-family:Helvetica,Arial,sans-serif;font-size:11px;fill:#222}\n"
    "svg .ttl{font-size:13px;font-weight:bold}svg .lab{font-size:12px}"
    "svg .tick{font-size:10px;fill:#444}svg .blab{font-size:9px}\n"
    "svg .glab{font-size:11px;font-weight:bold}svg .rule{font-size:10px}"
    "svg .grid{stroke:#e8e8e8;stroke-width:1}svg .box{fill:none;stroke:#888}\n";

/* the browser check: every plot has a non-empty box, else (or on any script error) say why */
static const char *CHECK_JS =
    "(function(){var s=document.querySelectorAll('svg.plot'),bad=[];"
    "for(var i=0;i<s.length;i++){var b=s[i].getBBox();if(!(b.width>0&&b.height>0))bad.push(s[i].id);}"
    "document.documentElement.setAttribute('data-nm-check',"
    "bad.length?'empty plots: '+bad.join(' '):'ok '+s.length);})();";

// the test's name: the basename of the report's input file
static void test_name(const html_page *pg, char *buf, size_t n)
{
    const char *f = html_jstr(pg->src->report, "input.file");
    const char *base = f ? strrchr(f, '/') : NULL;
    snprintf(buf, n, "%s", base ? base + 1 : f ? f : "run");
}

static void page_open(html_page *pg)
{
    svg_buf *out = &pg->out;
    char name[256];
    test_name(pg, name, sizeof name);
    svg_put(out, "<!DOCTYPE html>\n<html lang=\"en\" data-nm-check=\"pending\">\n<head>\n"
                 "<meta charset=\"utf-8\">\n"
                 "<meta name=\"viewport\" content=\"width=device-width\">\n"
                 "<title>neckmon report: ");
    svg_escape(out, name);
    svg_put(out, "</title>\n<script>window.onerror=function(m){"
                 "document.documentElement.setAttribute('data-nm-check','error: '+m);};</script>\n"
                 "<style>\n");
    svg_put(out, CSS);
    svg_put(out, "</style>\n</head>\n<body>\n<h1>neckmon report: ");
    svg_escape(out, name);
    svg_put(out, "</h1>\n<nav><a href=\"#criteria\">criteria</a>"
                 "<a href=\"#pulses\">input pulses</a><a href=\"#head\">head</a><a href=\"#strain-histories\">strain histories</a>"
                 "<a href=\"#peak-strains\">peak strains</a><a href=\"#nij\">Nij</a>"
                 "<a href=\"#spine\">spine</a><a href=\"#ligament-table\">ligament table</a>"
                 "<a href=\"#warnings\">warnings</a></nav>\n");
}

static void page_close(html_page *pg)
{
    svg_printf(&pg->out, "<p class=\"note\">Written by neckmon %s. The page is self-contained: its "
                         "plots are inline SVG and it loads nothing.</p>\n<script>%s</script>\n"
                         "</body>\n</html>\n",
               NM_VERSION, CHECK_JS);
}

// <h2 id>title</h2>
void html_section(html_page *pg, const char *id, const char *title)
{
    svg_printf(&pg->out, "<section id=\"%s\">\n<h2>%s</h2>\n", id, title);
}

void html_section_end(html_page *pg)
{
    svg_put(&pg->out, "</section>\n");
}

// <p class="note">text</p>, text escaped
void html_note(html_page *pg, const char *text)
{
    svg_put(&pg->out, "<p class=\"note\">");
    svg_escape(&pg->out, text);
    svg_put(&pg->out, "</p>\n");
}

/* ================================================================ summary */

// a row of the summary table: key and escaped value
static void kv(svg_buf *out, const char *key, const char *value)
{
    svg_printf(out, "<tr><th>%s</th><td>", key);
    svg_escape(out, value ? value : "");
    svg_put(out, "</td></tr>\n");
}

static void section_summary(html_page *pg)
{
    svg_buf *out = &pg->out;
    const cJSON *R = pg->src->report;
    char buf[512], a[32], b[32];
    html_section(pg, "summary", "Summary");
    svg_put(out, "<table>\n");
    snprintf(buf, sizeof buf, "%s (%s)", html_jstr(R, "input.file") ? html_jstr(R, "input.file") : "",
             html_jstr(R, "input.format") ? html_jstr(R, "input.format") : "");
    kv(out, "input", buf);
    const char *dummy = html_jstr(R, "input.dummy");
    kv(out, "dummy / subject", dummy && nm_dummy_name(dummy) ? nm_dummy_name(dummy) : dummy);
    kv(out, "drive mode", html_jstr(R, "mode"));
    snprintf(buf, sizeof buf, "%s (%.300s, sha256 %.12s...)", pg->m->name,
             html_jstr(R, "model.file") ? html_jstr(R, "model.file") : pg->m->path, pg->m->sha256);
    kv(out, "model", buf);
    snprintf(buf, sizeof buf, "%s, rtol %g, %.0f steps", html_jstr(R, "solver.name") ? html_jstr(R, "solver.name") : "",
             html_jnum(R, "solver.rtol"), html_jnum(R, "solver.stats.steps"));
    kv(out, "solver", buf);
    snprintf(buf, sizeof buf, "%zu samples, %s to %s ms", pg->rec->n, fmt(pg->t_ms[0], a, sizeof a),
             fmt(pg->t_ms[pg->rec->n - 1], b, sizeof b));
    kv(out, "simulated", buf);
    double fl = html_jnum(R, "head.peak_flexion_deg"), ex = html_jnum(R, "head.peak_extension_deg");
    snprintf(buf, sizeof buf, "peak flexion %.1f deg at %.1f ms, peak extension %.1f deg at %.1f ms", fl,
             1e3 * html_jnum(R, "head.t_peak_flexion_s"), ex, 1e3 * html_jnum(R, "head.t_peak_extension_s"));
    kv(out, "head relative to T1", buf);
    const char *nij_status = html_jstr(R, "criteria.nij.status");
    snprintf(buf, sizeof buf, "%s (%s)", fmt(html_jnum(R, "criteria.nij.max"), a, sizeof a),
             nij_status ? nij_status : "not computed");
    kv(out, "Nij", buf);
    const char *worst = html_jstr(R, "neck.worst_verdict");
    if (worst) {
        snprintf(buf, sizeof buf, "worst verdict %s; largest probability of catastrophic failure "
                                  "%.1f %%; %.0f ligaments at or past sub-catastrophic",
                 worst, 100 * html_jnum(R, "neck.p_catastrophic_max"), html_jnum(R, "neck.n_past_subcatastrophic"));
        kv(out, "neck (ligaments)", buf);
    } else {
        kv(out, "neck (ligaments)", "limits not available: the report has no injury assessment");
    }
    svg_put(out, "</table>\n");
    html_section_end(pg);
}

/* ================================================================ criteria table */

typedef struct {
    const char *name;
    const char *value, *time, *limit, *status, *mode; /* paths under report.criteria; NULL: none */
    const char *unit;
} crit_row;

static const crit_row CRIT_ROWS[] = {
    {"Nij (FMVSS 208)", "nij.max", "nij.time_s", "nij.limit", "nij.status", "nij.mode_words", "1"},
    {"upper-neck tension Fz", "neck_tension_max_N", "neck_tension_time_s", "neck_tension_limit_N",
     "neck_tension_status", NULL, "N"},
    {"upper-neck compression Fz", "neck_compression_max_N", "neck_compression_time_s",
     "neck_compression_limit_N", "neck_compression_status", NULL, "N"},
    {"upper-neck shear |Fx|", "neck_shear_max_N", NULL, NULL, NULL, NULL, "N"},
    {"flexion moment My_oc", "neck_flexion_moment_max_Nm", NULL, NULL, NULL, NULL, "N m"},
    {"extension moment My_oc", "neck_extension_moment_max_Nm", NULL, NULL, NULL, NULL, "N m"},
    {"tension Fz at CFC 1000", "neck_tension_cfc1000_max_N", NULL, NULL, NULL, NULL, "N"},
    {"shear |Fx| at CFC 1000", "neck_shear_cfc1000_max_N", NULL, NULL, NULL, NULL, "N"},
    {"Nkm", "nkm.max", "nkm.time_s", "nkm.limit", "nkm.status", "nkm.mode", "1"},
    {"NIC", "nic.max", "nic.time_s", "nic.tolerance_m2_s2", "nic.status", NULL, "m²/s²"},
};

// one row: criterion, value, unit, time, limit, result (coloured), note
static void crit_tr(svg_buf *out, const char *name, double value, const char *unit, double t_s,
                    double limit, const char *status, const char *what)
{
    char a[32], b[32], c[32];
    svg_put(out, "<tr><td>");
    svg_escape(out, name);
    svg_printf(out, "</td><td class=\"n\">%s</td><td>%s</td><td class=\"n\">%s</td>"
                    "<td class=\"n\">%s</td><td class=\"%s\">",
               fmt(value, a, sizeof a), unit, fmt(1e3 * t_s, b, sizeof b), fmt(limit, c, sizeof c),
               status_class(status));
    svg_escape(out, status ? status : "");
    svg_put(out, "</td><td>");
    svg_escape(out, what ? what : "");
    svg_put(out, "</td></tr>\n");
}

static void section_criteria(html_page *pg)
{
    svg_buf *out = &pg->out;
    const cJSON *C = html_jget(pg->src->report, "criteria"), *N = html_jget(pg->src->report, "neck");
    html_section(pg, "criteria", "Criteria");
    svg_put(out, "<table>\n<tr><th>criterion</th><th>value</th><th>unit</th><th>at [ms]</th>"
                 "<th>limit</th><th>result</th><th>note</th></tr>\n");
    for (size_t i = 0; i < sizeof CRIT_ROWS / sizeof CRIT_ROWS[0]; i++) {
        const crit_row *r = &CRIT_ROWS[i];
        crit_tr(out, r->name, html_jnum(C, r->value), r->unit, r->time ? html_jnum(C, r->time) : NAN,
                r->limit ? html_jnum(C, r->limit) : NAN, r->status ? html_jstr(C, r->status) : "no limit",
                r->mode ? html_jstr(C, r->mode) : NULL);
    }
    static const char *const RISK[4] = {"AIS2+", "AIS3+", "AIS4+", "AIS5+"};
    for (int k = 0; k < 4; k++) {
        char key[48], name[48];
        snprintf(key, sizeof key, "risk.nij_ais%dplus", k + 2);
        snprintf(name, sizeof name, "%s risk from Nij (Eppinger)", RISK[k]);
        crit_tr(out, name, 100 * html_jnum(C, key), "%", NAN, NAN, NULL, "probability at the Nij maximum");
    }
    const cJSON *rt;
    cJSON_ArrayForEach(rt, html_jget(C, "ratings")) {
        char name[160];
        snprintf(name, sizeof name, "%s: %s", html_jstr(rt, "scheme") ? html_jstr(rt, "scheme") : "rating",
                 html_jstr(rt, "quantity") ? html_jstr(rt, "quantity") : "");
        crit_tr(out, name, html_jnum(rt, "value"), "", NAN, NAN, html_jstr(rt, "band"), "rating band");
    }
    if (N) {
        char what[160];
        snprintf(what, sizeof what, "largest P(catastrophic) over the ligaments, in %%; %.0f at or "
                                    "past sub-catastrophic",
                 html_jnum(N, "n_past_subcatastrophic"));
        crit_tr(out, "ligaments of the model (neck)", 100 * html_jnum(N, "p_catastrophic_max"), "%", NAN,
                NAN, html_jstr(N, "worst_verdict"), what);
    } else {
        crit_tr(out, "ligaments of the model (neck)", NAN, "", NAN, NAN, "limits not available",
                "the report has no injury assessment");
    }
    svg_put(out, "</table>\n");
    const char *basis = html_jstr(C, "dummy.basis");
    if (basis)
        html_note(pg, basis);
    html_section_end(pg);
}

/* ================================================================ tables */

static void section_ligament_table(html_page *pg)
{
    svg_buf *out = &pg->out;
    html_section(pg, "ligament-table", "Ligaments");
    if (!pg->have_limits)
        html_note(pg, HTML_NO_LIMITS);
    svg_put(out, "<table>\n<tr><th>ligament</th><th>type</th><th>level</th><th>side</th>"
                 "<th>peak strain [%]</th><th>at [ms]</th><th>physiological [%]</th>"
                 "<th>sub-catastrophic [%]</th><th>catastrophic [%]</th>"
                 "<th>P(sub-catastrophic) [%]</th><th>P(catastrophic) [%]</th><th>verdict</th></tr>\n");
    for (int i = 0; i < pg->m->nlig; i++) {
        const nm_ligament *l = &pg->m->lig[i];
        const html_lig *v = &pg->lig[i];
        char a[SVG_NMARKS][32], p[2][32], e[32], t[32];
        for (int k = 0; k < SVG_NMARKS; k++)
            fmt(v->lim_pct[k], a[k], sizeof a[k]);
        svg_put(out, "<tr><td>");
        svg_escape(out, l->name);
        svg_printf(out, "</td><td>%s</td><td>", nm_ligament_type_name(l->type));
        svg_escape(out, l->level);
        svg_printf(out, "</td><td>%c</td><td class=\"n\">%s</td><td class=\"n\">%s</td>"
                        "<td class=\"n\">%s</td><td class=\"n\">%s</td><td class=\"n\">%s</td>"
                        "<td class=\"n\">%s</td><td class=\"n\">%s</td><td class=\"%s\">",
                   l->side, fmt(100 * v->peak, e, sizeof e), fmt(1e3 * v->t_peak, t, sizeof t),
                   a[0], a[1], a[2], fmt(100 * v->p_sub, p[0], sizeof p[0]),
                   fmt(100 * v->p_cat, p[1], sizeof p[1]), status_class(v->verdict));
        svg_escape(out, v->verdict ? v->verdict : "\xe2\x80\x93");
        svg_put(out, "</td></tr>\n");
    }
    svg_put(out, "</table>\n");
    html_section_end(pg);
}

// the strings of an array as list items
static void list_strings(svg_buf *out, const cJSON *arr)
{
    const cJSON *w;
    cJSON_ArrayForEach(w, arr) {
        if (!cJSON_IsString(w))
            continue;
        svg_put(out, "<li>");
        svg_escape(out, w->valuestring);
        svg_put(out, "</li>\n");
    }
}

static void section_warnings(html_page *pg)
{
    svg_buf *out = &pg->out;
    html_section(pg, "warnings", "Warnings and notes");
    svg_put(out, "<ul>\n");
    list_strings(out, html_jget(pg->src->report, "warnings"));
    list_strings(out, html_jget(pg->src->report, "criteria.notes"));
    svg_put(out, "</ul>\n");
    html_section_end(pg);
}

/* ================================================================ the page */

// scratch for the largest plot: every pulse channel twice, a dozen record-long series
static size_t arena_size(const nm_html_sources *src)
{
    size_t n = 24 * src->rec->n + 256;
    if (src->crit)
        n += 4 * src->crit->h_n;
    for (size_t i = 0; src->set && i < src->set->n; i++)
        n += 2 * src->set->ch[i].n;
    return n;
}

// the sections of the page, in order, into pg->out; the first that fails (scratch space,
// memory) ends the page
static nm_status page_sections(html_page *pg)
{
    page_open(pg);
    section_summary(pg);
    section_criteria(pg);
    nm_status st = html_pulses(pg);
    if (st == NM_OK)
        st = html_head(pg);
    if (st == NM_OK)
        st = html_strains(pg);
    if (st == NM_OK)
        st = html_peaks(pg);
    if (st == NM_OK)
        st = html_nij(pg);
    if (st == NM_OK)
        st = html_spine(pg);
    if (st == NM_OK) {
        section_ligament_table(pg);
        section_warnings(pg);
        page_close(pg);
    }
    return st;
}

nm_status nm_html_print(const nm_html_sources *src, FILE *fp, nm_error *err)
{
    if (!src || !src->report || !src->rec || !src->model || src->rec->n == 0 ||
        src->rec->nlig != src->model->nlig)
        return nm_error_set(err, NM_ERR_USAGE, NULL, 0, "report.html",
                            "a page needs the report, a record of at least one sample and its model");
    html_page pg = {{0}, src, src->rec, src->model, NULL, 0, 0, NULL, NULL, 0, 0, 0, ""};
    pg.cap = arena_size(src);
    pg.lig = nm_calloc(src->model->nlig > 0 ? (size_t)src->model->nlig : 1, sizeof *pg.lig);
    pg.t_ms = nm_calloc(src->rec->n, sizeof *pg.t_ms);
    pg.arena = nm_calloc(pg.cap, sizeof *pg.arena);
    nm_status st = pg.lig && pg.t_ms && pg.arena ? NM_OK : NM_ERR_NOMEM;
    if (st == NM_OK) {
        for (size_t k = 0; k < src->rec->n; k++)
            pg.t_ms[k] = 1e3 * src->rec->t[k];
        lig_views(&pg);
        st = page_sections(&pg);
    }
    if (st == NM_OK && pg.out.nomem)
        st = NM_ERR_NOMEM;
    if (st == NM_OK)
        fwrite(pg.out.s, 1, pg.out.len, fp);
    svg_buf_free(&pg.out);
    free(pg.lig);
    free(pg.t_ms);
    free(pg.arena);
    if (st == NM_ERR_NOMEM)
        return nm_error_set(err, st, NULL, 0, "report.html", "out of memory");
    if (st != NM_OK)
        return nm_error_set(err, st, NULL, 0, "report.html", "plot scratch space too small");
    if (ferror(fp))
        return nm_error_set(err, NM_ERR_IO, NULL, 0, "report.html", "write failed: %s", strerror(errno));
    return NM_OK;
}

nm_status nm_html_write_unsynced(const nm_html_sources *src, const char *path,
                                 nm_atomic_file *af, nm_error *err)
{
    nm_status st = nm_atomic_open(af, path, err);
    if (st != NM_OK)
        return st;
    if ((st = nm_html_print(src, af->fp, err)) != NM_OK) {
        nm_atomic_abort(af);
        if (err && !err->file[0])
            snprintf(err->file, sizeof err->file, "%s", path);
        return st;
    }
    return nm_atomic_close(af, err);
}

nm_status nm_html_write(const nm_html_sources *src, const char *path, nm_error *err)
{
    nm_atomic_file af;
    nm_status st = nm_html_write_unsynced(src, path, &af, err);
    return st == NM_OK ? nm_atomic_rename(af.tmp, af.path, err) : st;
}
