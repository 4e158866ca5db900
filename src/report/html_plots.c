/* report.html's plot sections: input pulses, head kinematics, ligament strain histories, peak
 * strains by level, Nij, the stick figure of the spine. Each gathers the numbers of its plots
 * into the page's scratch space, in report units (ms, mm, deg, g, %, N, N m), and hands them to
 * the SVG plotter (svg.c), which thins them to the screen. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "report/html_page.h"

#define PI 3.14159265358979323846
#define RAD2DEG (180.0 / PI)
#define G0 9.80665          /* standard gravity, m/s^2 (the g of the pulse plots) */
#define N_WORST 6           /* ligaments with a strain history */
#define MAX_PULSES 8        /* channels in one pulse plot */
#define W_HALF 570          /* two plots side by side */
#define H_PLOT 290

static const char *const PALETTE[MAX_PULSES] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                                "#9467bd", "#8c564b", "#e377c2", "#17becf"};

/* the strain levels of a ligament, in the order of html_lig.lim_pct */
static const char *const LEVEL_NAME[SVG_NMARKS] = {"physiological", "sub-catastrophic",
                                                   "catastrophic"};
static const char *const LEVEL_COLOR[SVG_NMARKS] = {"#8a8a8a", "#6a3d9a", "#111111"};

/* the verdicts of the injury assessment, from the mildest, and their bar colours */
static const char *const VERDICT_COLOR[HTML_N_VERDICTS] = {"#7fb77e", "#e6b422", "#f08c00", "#c62828"};
#define NO_VERDICT_COLOR "#4c78a8"

/* ================================================================ channels and bodies */

// a channel's value at time t (linear, held at the ends)
static double chan_at(const nm_channel *c, double t)
{
    double u = (t - c->t0) / c->dt;
    if (!(u > 0))
        return c->y[0];
    size_t i = (size_t)u;
    if (i + 1 >= c->n)
        return c->y[c->n - 1];
    double a = u - (double)i;
    return (1 - a) * c->y[i] + a * c->y[i + 1];
}

// a channel as a plot's series: time in ms and scale times its samples; 0 if the arena is spent
static int chan_series(html_page *pg, const nm_channel *c, double scale, double **x, double **y)
{
    *x = html_take(pg, c->n);
    *y = html_take(pg, c->n);
    if (!*x || !*y)
        return 0;
    for (size_t k = 0; k < c->n; k++) {
        (*x)[k] = 1e3 * nm_channel_time(c, k);
        (*y)[k] = scale * c->y[k];
    }
    return 1;
}

static const nm_channel *role(const html_page *pg, const char *r)
{
    return pg->src->set ? nm_chset_by_role(pg->src->set, r) : NULL;
}

// the record sample nearest to time t
static size_t sample_at(const nm_run_record *r, double t)
{
    size_t best = 0;
    for (size_t k = 1; k < r->n; k++)
        if (fabs(r->t[k] - t) < fabs(r->t[best] - t))
            best = k;
    return best;
}

static void cross(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

// v rotated by the unit quaternion q (w x y z): v + 2 w (u x v) + 2 u x (u x v)
static void quat_apply(const double q[4], const double v[3], double out[3])
{
    const double u[3] = {q[1], q[2], q[3]};
    double c[3], cc[3];
    cross(u, v, c);
    cross(u, c, cc);
    for (int i = 0; i < 3; i++)
        out[i] = v[i] + 2 * q[0] * c[i] + 2 * cc[i];
}

// a point p of body b at sample k, world
static void body_point(const nm_run_record *r, size_t k, int b, const double p[3], double out[3])
{
    const double *pos = &r->pos[(k * NM_NBODY + (size_t)b) * 3];
    quat_apply(&r->quat[(k * NM_NBODY + (size_t)b) * 4], p, out);
    for (int i = 0; i < 3; i++)
        out[i] += pos[i];
}

/* ================================================================ input pulses */

typedef struct {
    const char *si, *what, *unit;
    double scale;
} unit_view;

static const unit_view UNITS[] = {
    {"m/s^2", "acceleration", "g", 1.0 / G0},
    {"rad/s^2", "angular acceleration", "rad/s²", 1.0},
    {"rad/s", "angular velocity", "deg/s", RAD2DEG},
    {"m/s", "velocity", "m/s", 1.0},
    {"m", "displacement", "mm", 1e3},
    {"rad", "angle", "deg", RAD2DEG},
};

static int is_pulse(const nm_channel *c)
{
    return strncmp(c->role, "t1.", 3) == 0 || strncmp(c->role, "head.", 5) == 0 ||
           strncmp(c->role, "sled.", 5) == 0;
}

// one plot of the channels of a quantity
static nm_status pulse_plot(html_page *pg, const unit_view *u)
{
    const nm_chset *set = pg->src->set;
    svg_series s[MAX_PULSES];
    char labels[MAX_PULSES][160], title[80], ylabel[80];
    size_t ns = 0, any = 0;
    for (size_t i = 0; i < set->n; i++)
        any += is_pulse(&set->ch[i]) && strcmp(set->ch[i].unit, u->si) == 0 && set->ch[i].n > 0;
    if (!any)
        return NM_OK;
    html_next_id(pg, "pulse");
    for (size_t i = 0; i < set->n && ns < MAX_PULSES; i++) {
        const nm_channel *c = &set->ch[i];
        if (!is_pulse(c) || strcmp(c->unit, u->si) != 0 || c->n == 0)
            continue;
        double *x, *y;
        if (!chan_series(pg, c, u->scale, &x, &y))
            return HTML_ERR_SCRATCH;
        if (strcmp(c->name, c->role) == 0)
            snprintf(labels[ns], sizeof labels[ns], "%s", c->role);
        else
            snprintf(labels[ns], sizeof labels[ns], "%s (%.120s)", c->role, c->name);
        s[ns] = (svg_series){x, y, c->n, labels[ns], PALETTE[ns], SVG_SOLID, 0, 0};
        ns++;
    }
    snprintf(title, sizeof title, "Input %s", u->what);
    snprintf(ylabel, sizeof ylabel, "%s [%s]", u->what, u->unit);
    svg_axes ax = {pg->id, title, "time [ms]", ylabel, W_HALF, H_PLOT, NAN, NAN, NAN, NAN, 0, 0};
    svg_plot(&pg->out, &ax, s, ns, NULL, 0);
    return NM_OK;
}

nm_status html_pulses(html_page *pg)
{
    html_section(pg, "pulses", "Input pulses");
    nm_status st = NM_OK;
    if (!pg->src->set) {
        html_note(pg, "no input channels given to the page");
    } else {
        html_note(pg, "The T1, head and sled channels of the input by role, as read (before any "
                 "filtering), in SAE J211 axes (x forward, z down; + pitch is extension).");
        svg_put(&pg->out, "<div class=\"row\">\n");
        for (size_t k = 0; k < sizeof UNITS / sizeof UNITS[0] && st == NM_OK; k++)
            st = pulse_plot(pg, &UNITS[k]);
        svg_put(&pg->out, "</div>\n");
    }
    html_section_end(pg);
    return st;
}

/* ================================================================ head kinematics */

// the model's head pitch relative to T1 beside the measured one
static nm_status head_pitch_plot(html_page *pg)
{
    const nm_run_record *r = pg->rec;
    const nm_channel *hry = role(pg, "head.ry"), *try_ = role(pg, "t1.ry");
    svg_series s[2];
    size_t ns = 0;
    html_next_id(pg, "head");
    double *y = html_take(pg, r->n);
    if (!y)
        return HTML_ERR_SCRATCH;
    for (size_t k = 0; k < r->n; k++)
        y[k] = RAD2DEG * nm_run_head_pitch(r, k);
    s[ns++] = (svg_series){pg->t_ms, y, r->n, "model (head relative to T1)", PALETTE[0], SVG_SOLID, 0, 0};
    if (hry) {
        double *x, *m;
        if (!chan_series(pg, hry, RAD2DEG, &x, &m))
            return HTML_ERR_SCRATCH;
        for (size_t k = 0; try_ && k < hry->n; k++)
            m[k] -= RAD2DEG * chan_at(try_, nm_channel_time(hry, k));
        s[ns++] = (svg_series){x, m, hry->n,
                               try_ ? "measured (head.ry - t1.ry)" : "measured head.ry (world: no t1.ry)",
                               PALETTE[1], SVG_DASHED, 0, 0};
    }
    svg_axes ax = {pg->id, "Head pitch relative to T1", "time [ms]",
                   "pitch [deg] (+ extension, - flexion)", W_HALF, H_PLOT, NAN, NAN, NAN, NAN, 0, 0};
    svg_rule zero = {0.0, 0, NULL, "#999", SVG_SOLID};
    svg_plot(&pg->out, &ax, s, ns, &zero, 1);
    return NM_OK;
}

// the model's head centre of mass displacement beside the measured head.x and head.z
static nm_status head_disp_plot(html_page *pg)
{
    static const char *const AXIS[2] = {"x", "z"};
    static const int COMP[2] = {0, 2};
    const nm_run_record *r = pg->rec;
    svg_series s[4];
    char labels[4][64];
    size_t ns = 0;
    html_next_id(pg, "head");
    for (int a = 0; a < 2; a++) {
        double *y = html_take(pg, r->n);
        if (!y)
            return HTML_ERR_SCRATCH;
        double p0 = r->pos[NM_BODY_HEAD * 3 + COMP[a]];
        for (size_t k = 0; k < r->n; k++)
            y[k] = 1e3 * (r->pos[(k * NM_NBODY + NM_BODY_HEAD) * 3 + COMP[a]] - p0);
        snprintf(labels[ns], sizeof labels[ns], "model %s (head centre of mass)", AXIS[a]);
        s[ns] = (svg_series){pg->t_ms, y, r->n, labels[ns], PALETTE[a], SVG_SOLID, 0, 0};
        ns++;
        char rl[16];
        snprintf(rl, sizeof rl, "head.%s", AXIS[a]);
        const nm_channel *c = role(pg, rl);
        if (!c)
            continue;
        double *x, *m;
        if (!chan_series(pg, c, 1e3, &x, &m))
            return HTML_ERR_SCRATCH;
        snprintf(labels[ns], sizeof labels[ns], "measured %s", rl);
        s[ns] = (svg_series){x, m, c->n, labels[ns], PALETTE[a], SVG_DASHED, 0, 0};
        ns++;
    }
    svg_axes ax = {pg->id, "Head displacement (world)", "time [ms]",
                   "displacement [mm] (x forward, z down)", W_HALF, H_PLOT, NAN, NAN, NAN, NAN, 0, 0};
    svg_plot(&pg->out, &ax, s, ns, NULL, 0);
    return NM_OK;
}

nm_status html_head(html_page *pg)
{
    html_section(pg, "head", "Head kinematics: model and measured");
    int measured = role(pg, "head.ry") || role(pg, "head.x") || role(pg, "head.z");
    html_note(pg, measured
                 ? "Solid: the model; dashed: the measured head where the input has it (head.ry, "
                   "head.x, head.z). The model's displacement is that of the head's centre of "
                   "mass from its start; the measured one is the point the input tracked, from "
                   "its own start."
                 : "The input has no measured head kinematics (head.ry, head.x, head.z): the "
                   "model alone.");
    svg_put(&pg->out, "<div class=\"row\">\n");
    nm_status st = head_pitch_plot(pg);
    if (st == NM_OK)
        st = head_disp_plot(pg);
    svg_put(&pg->out, "</div>\n");
    html_section_end(pg);
    return st;
}

/* ================================================================ ligament strains */

// 1 if ligament a is worse than b: verdict, then P(catastrophic), P(sub-catastrophic), peak
static int worse(const html_lig *a, const html_lig *b)
{
    int va = html_verdict_rank(a->verdict), vb = html_verdict_rank(b->verdict);
    if (va != vb)
        return va > vb;
    double pa = isfinite(a->p_cat) ? a->p_cat : -1, pb = isfinite(b->p_cat) ? b->p_cat : -1;
    if (pa != pb)
        return pa > pb;
    pa = isfinite(a->p_sub) ? a->p_sub : -1;
    pb = isfinite(b->p_sub) ? b->p_sub : -1;
    if (pa != pb)
        return pa > pb;
    return a->peak > b->peak;
}

// the n worst ligaments into idx; returns how many
static int worst_ligaments(const html_page *pg, int idx[], int n)
{
    int k = 0;
    for (; k < n && k < pg->m->nlig; k++) {
        int best = -1;
        for (int i = 0; i < pg->m->nlig; i++) {
            int taken = 0;
            for (int j = 0; j < k; j++)
                taken |= idx[j] == i;
            if (!taken && (best < 0 || worse(&pg->lig[i], &pg->lig[best])))
                best = i;
        }
        idx[k] = best;
    }
    return k;
}

// the strain history of ligament i with its limits and its peak
static nm_status strain_plot(html_page *pg, int i)
{
    const nm_run_record *r = pg->rec;
    const html_lig *v = &pg->lig[i];
    html_next_id(pg, "strain");
    double *y = html_take(pg, r->n), *px = html_take(pg, 1), *py = html_take(pg, 1);
    if (!y || !px || !py)
        return HTML_ERR_SCRATCH;
    for (size_t k = 0; k < r->n; k++)
        y[k] = 100 * r->strain[k * (size_t)r->nlig + (size_t)i];
    *px = 1e3 * v->t_peak;
    *py = 100 * v->peak;
    char title[96], peak[64], rl[SVG_NMARKS][48];
    snprintf(title, sizeof title, "%s%s%s%s", pg->m->lig[i].name, v->verdict ? " (" : "",
             v->verdict ? v->verdict : "", v->verdict ? ")" : "");
    snprintf(peak, sizeof peak, "peak %.1f %% at %.1f ms", *py, *px);
    svg_series s[2] = {{pg->t_ms, y, r->n, "strain", PALETTE[0], SVG_SOLID, 0, 0},
                       {px, py, 1, peak, PALETTE[1], SVG_SOLID, 1, 1}};
    svg_rule rules[SVG_NMARKS];
    size_t nr = 0;
    for (int k = 0; k < SVG_NMARKS; k++) {
        if (!isfinite(v->lim_pct[k]))
            continue;
        snprintf(rl[k], sizeof rl[k], "%s %.1f %%", LEVEL_NAME[k], v->lim_pct[k]);
        rules[nr++] = (svg_rule){v->lim_pct[k], 0, rl[k], LEVEL_COLOR[k], k ? SVG_DASHED : SVG_DOTTED};
    }
    svg_axes ax = {pg->id, title, "time [ms]", "strain [%]", 380, 250, NAN, NAN, NAN, NAN, 0, 0};
    svg_plot(&pg->out, &ax, s, 2, rules, nr);
    return NM_OK;
}

nm_status html_strains(html_page *pg)
{
    int idx[N_WORST];
    int n = worst_ligaments(pg, idx, N_WORST);
    html_section(pg, "strain-histories", "Strain histories of the worst ligaments");
    html_note(pg, pg->have_verdicts
                 ? "The ligaments with the worst verdicts (then the highest probability of "
                   "catastrophic failure, then the highest peak strain), with their limits: "
                   "physiological (dotted), sub-catastrophic and catastrophic (dashed), as the "
                   "injury assessment gives them. Strain = (l - l0) / l0."
                 : "The ligaments with the highest peak strain. Strain = (l - l0) / l0.");
    if (!pg->have_limits)
        html_note(pg, HTML_NO_LIMITS);
    svg_put(&pg->out, "<div class=\"row\">\n");
    nm_status st = NM_OK;
    for (int k = 0; k < n && st == NM_OK; k++)
        st = strain_plot(pg, idx[k]);
    svg_put(&pg->out, "</div>\n");
    html_section_end(pg);
    return st;
}

typedef struct {
    char label[40], tip[320];
} bar_text;

// the ligaments in the order of their levels (each level where it first occurs in the model)
static void by_level(const nm_model *m, int *order)
{
    int k = 0;
    for (int i = 0; i < m->nlig; i++) {
        int seen = 0;
        for (int j = 0; j < i && !seen; j++)
            seen = strcmp(m->lig[j].level, m->lig[i].level) == 0;
        if (seen)
            continue;
        for (int j = i; j < m->nlig; j++)
            if (strcmp(m->lig[j].level, m->lig[i].level) == 0)
                order[k++] = j;
    }
}

static const char *verdict_color(const char *v)
{
    int k = html_verdict_rank(v);
    return k < 0 ? NO_VERDICT_COLOR : VERDICT_COLOR[k];
}

// the ligament types the limits file has no failure limit for (report.neck), if any
static void no_limit_note(html_page *pg)
{
    const cJSON *arr = html_jget(pg->src->report, "neck.types_without_published_limit"), *t;
    char buf[400] = "";
    size_t n = 0;
    cJSON_ArrayForEach(t, arr) {
        if (cJSON_IsString(t) && n + strlen(t->valuestring) + 3 < sizeof buf)
            n += (size_t)snprintf(buf + n, sizeof buf - n, "%s%s", n ? ", " : "", t->valuestring);
    }
    if (n == 0)
        return;
    char text[512];
    snprintf(text, sizeof text, "No published failure limit for %s: their bars carry the "
                                "physiological mark only.", buf);
    html_note(pg, text);
}

// every ligament's peak strain, grouped by level, with its limit marks
nm_status html_peaks(html_page *pg)
{
    const nm_model *m = pg->m;
    size_t nl = m->nlig > 0 ? (size_t)m->nlig : 1;
    int *order = nm_calloc(nl, sizeof *order);
    svg_bar *bars = nm_calloc(nl, sizeof *bars);
    bar_text *txt = nm_calloc(nl, sizeof *txt);
    if (!order || !bars || !txt) {
        free(order);
        free(bars);
        free(txt);
        return NM_ERR_NOMEM;
    }
    by_level(m, order);
    int used[SVG_NMARKS] = {0}, seen_verdict[HTML_N_VERDICTS] = {0};
    for (int k = 0; k < m->nlig; k++) {
        int i = order[k];
        const nm_ligament *l = &m->lig[i];
        const html_lig *v = &pg->lig[i];
        size_t lv = strlen(l->level);
        const char *short_name = strncmp(l->name, l->level, lv) == 0 && l->name[lv] == ' '
                                     ? l->name + lv + 1 : l->name;
        snprintf(txt[k].label, sizeof txt[k].label, "%s", short_name);
        int n = snprintf(txt[k].tip, sizeof txt[k].tip, "%s: peak strain %.1f %% at %.1f ms",
                         l->name, 100 * v->peak, 1e3 * v->t_peak);
        if (v->verdict && n > 0 && (size_t)n < sizeof txt[k].tip)
            snprintf(txt[k].tip + n, sizeof txt[k].tip - (size_t)n, "; %s", v->verdict);
        bars[k] = (svg_bar){100 * v->peak, txt[k].label, l->level, txt[k].tip,
                            verdict_color(v->verdict), {NAN, NAN, NAN}};
        for (int j = 0; j < SVG_NMARKS; j++) {
            bars[k].mark[j] = v->lim_pct[j];
            used[j] |= isfinite(v->lim_pct[j]);
        }
        if (html_verdict_rank(v->verdict) >= 0)
            seen_verdict[html_verdict_rank(v->verdict)] = 1;
    }
    svg_key keys[HTML_N_VERDICTS + SVG_NMARKS + 1];
    char mark_label[SVG_NMARKS][48];
    size_t nk = 0;
    for (int j = 0; j < HTML_N_VERDICTS; j++)
        if (seen_verdict[j])
            keys[nk++] = (svg_key){html_verdicts[j], VERDICT_COLOR[j], SVG_KEY_BOX, SVG_SOLID, 0};
    if (!pg->have_verdicts)
        keys[nk++] = (svg_key){"peak strain", NO_VERDICT_COLOR, SVG_KEY_BOX, SVG_SOLID, 0};
    for (int j = 0; j < SVG_NMARKS; j++)
        if (used[j]) {
            snprintf(mark_label[j], sizeof mark_label[j], "%s limit", LEVEL_NAME[j]);
            keys[nk++] = (svg_key){mark_label[j], LEVEL_COLOR[j], SVG_KEY_MARK, SVG_SOLID, 0};
        }
    html_section(pg, "peak-strains", "Peak strain of every ligament");
    html_note(pg, pg->have_limits ? "Bars: the peak strain of each ligament over the run, coloured "
                               "by its verdict; marks: its limits. Grouped by level."
                             : "Bars: the peak strain of each ligament over the run, grouped "
                               "by level.");
    if (!pg->have_limits)
        html_note(pg, HTML_NO_LIMITS);
    else
        no_limit_note(pg);
    html_next_id(pg, "peaks");
    svg_axes ax = {pg->id, "Peak ligament strain by level", "ligament, grouped by level",
                   "peak strain [%]", 1160, 420, NAN, NAN, NAN, NAN, 0, 0};
    svg_bars(&pg->out, &ax, bars, (size_t)m->nlig, LEVEL_COLOR, keys, nk);
    html_section_end(pg);
    free(order);
    free(bars);
    free(txt);
    return NM_OK;
}

/* ================================================================ Nij */

// Nij (and Nkm) over time with the limit and the maximum
static nm_status nij_time_plot(html_page *pg, const nm_criteria_result *cr, double limit)
{
    size_t n = cr->h_n;
    html_next_id(pg, "nij");
    double *x = html_take(pg, n), *px = html_take(pg, 1), *py = html_take(pg, 1);
    if (!x || !px || !py)
        return HTML_ERR_SCRATCH;
    for (size_t k = 0; k < n; k++)
        x[k] = 1e3 * (cr->h_t0 + (double)k * cr->h_dt);
    *px = 1e3 * cr->nij.max.time_s;
    *py = cr->nij.max.value;
    char peak[96], lim[32];
    snprintf(peak, sizeof peak, "Nij max %.3f (%s) at %.1f ms", *py,
             nm_nij_mode_name((nm_nij_mode)cr->nij.mode), *px);
    snprintf(lim, sizeof lim, "limit %g", limit);
    svg_series s[3] = {{x, cr->h_nij, n, "Nij", PALETTE[0], SVG_SOLID, 0, 0},
                       {px, py, 1, peak, PALETTE[0], SVG_SOLID, 1, 1},
                       {x, cr->h_nkm, n, "Nkm", PALETTE[2], SVG_DASHED, 0, 0}};
    svg_rule rule = {limit, 0, lim, "#c62828", SVG_DASHED};
    svg_axes ax = {pg->id, "Nij over time", "time [ms]", "Nij, Nkm [1]", W_HALF, H_PLOT, NAN, NAN,
                   0.0, NAN, 0, 0};
    svg_plot(&pg->out, &ax, s, cr->h_nkm ? 3 : 2, &rule, 1);
    return NM_OK;
}

// the load path in the Fz-My_oc plane with the Nij = 1 envelope of the intercepts: the whole
// envelope, or (zoom) the load path's own extent with the envelope cut at the frame
static nm_status nij_plane_plot(html_page *pg, const nm_criteria_result *cr, int zoom)
{
    const nm_nij_dummy *d = &cr->dummy;
    size_t n = cr->h_n, kmax = 0;
    html_next_id(pg, "nij");
    for (size_t k = 1; k < n; k++)
        if (cr->h_nij[k] > cr->h_nij[kmax])
            kmax = k;
    double *ex = html_take(pg, 5), *ey = html_take(pg, 5);
    if (!ex || !ey)
        return HTML_ERR_SCRATCH;
    double env_x[5] = {d->flexion_Nm.value, 0, -d->extension_Nm.value, 0, d->flexion_Nm.value};
    double env_y[5] = {0, d->tension_N.value, 0, -d->compression_N.value, 0};
    memcpy(ex, env_x, sizeof env_x);
    memcpy(ey, env_y, sizeof env_y);
    char env[160], peak[64];
    snprintf(env, sizeof env, "Nij = 1 (%s: %.0f N, %.0f N, %.0f N m, %.0f N m)", d->id,
             d->tension_N.value, d->compression_N.value, d->flexion_Nm.value, d->extension_Nm.value);
    snprintf(peak, sizeof peak, "at the Nij maximum (%.1f ms)", 1e3 * (cr->h_t0 + (double)kmax * cr->h_dt));
    svg_series s[3] = {{cr->h_my_oc, cr->h_fz, n, "upper-neck load path", PALETTE[0], SVG_SOLID, 0, 0},
                       {&cr->h_my_oc[kmax], &cr->h_fz[kmax], 1, peak, PALETTE[0], SVG_SOLID, 1, 1},
                       {ex, ey, 5, env, "#c62828", SVG_DASHED, 0, 0}};
    svg_rule axes0[2] = {{0.0, 0, NULL, "#999", SVG_SOLID}, {0.0, 1, NULL, "#999", SVG_SOLID}};
    svg_axes ax = {pg->id, zoom ? "Fz-My_oc plane, the load path's extent" : "Fz-My_oc plane",
                   "My_oc [N m] (+ flexion, - extension)", "Fz [N] (+ tension, - compression)",
                   W_HALF, H_PLOT, NAN, NAN, NAN, NAN, 1, 0};
    if (zoom) {
        double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
        for (size_t k = 0; k < n; k++) {
            const double v[2] = {cr->h_my_oc[k], cr->h_fz[k]};
            for (int a = 0; a < 2; a++)
                if (isfinite(v[a])) {
                    lo[a] = fmin(lo[a], fmin(v[a], 0.0));
                    hi[a] = fmax(hi[a], fmax(v[a], 0.0));
                }
        }
        double px = 0.08 * (hi[0] - lo[0]), py = 0.08 * (hi[1] - lo[1]);
        ax.xmin = lo[0] - px;
        ax.xmax = hi[0] + px;
        ax.ymin = lo[1] - py;
        ax.ymax = hi[1] + py;
    }
    svg_plot(&pg->out, &ax, s, 3, axes0, 2);
    return NM_OK;
}

nm_status html_nij(html_page *pg)
{
    const nm_criteria_result *cr = pg->src->crit;
    html_section(pg, "nij", "Nij: over time and in the Fz-My_oc plane");
    nm_status st = NM_OK;
    if (!cr || !cr->nij.max.computed || !cr->h_nij || !cr->h_fz || !cr->h_my_oc || cr->h_n == 0) {
        char why[300];
        snprintf(why, sizeof why, "Nij time history not available: %s",
                 !cr ? "no criteria result given to the page"
                 : !cr->nij.max.computed ? cr->nij.max.note
                                         : "the criteria were computed without their histories");
        html_note(pg, why);
    } else {
        double limit = html_jnum(pg->src->report, "criteria.nij.limit");
        char basis[400];
        snprintf(basis, sizeof basis, "Upper-neck loads at the occipital condyles (%s), "
                                      "intercepts of %s. SAE J211: + Fz tension, + My flexion.",
                 cr->loads_from_head ? "from inverse dynamics of the head" : "from the load cell",
                 cr->dummy.name);
        html_note(pg, basis);
        svg_put(&pg->out, "<div class=\"row\">\n");
        st = nij_time_plot(pg, cr, isfinite(limit) ? limit : 1.0);
        if (isfinite(cr->dummy.tension_N.value + cr->dummy.compression_N.value +
                                    cr->dummy.flexion_Nm.value + cr->dummy.extension_Nm.value))
            for (int zoom = 0; zoom < 2 && st == NM_OK; zoom++)
                st = nij_plane_plot(pg, cr, zoom);
        svg_put(&pg->out, "</div>\n");
    }
    html_section_end(pg);
    return st;
}

/* ================================================================ stick figure */

typedef struct {
    size_t k;
    char label[160];
    const char *color;
} instant;

// the first rupture: the report's first catastrophic crossing, else the deck's failure strain
static int first_rupture(const html_page *pg, instant *in)
{
    const nm_run_record *r = pg->rec;
    double t_best = INFINITY;
    int which = -1;
    for (int i = 0; i < pg->m->nlig; i++) {
        double t = pg->lig[i].t_rupture;
        if (!pg->have_limits) {
            t = NAN;
            for (size_t k = 0; k < r->n && isnan(t); k++)
                if (r->strain[k * (size_t)r->nlig + (size_t)i] >= pg->m->lig[i].e_fail)
                    t = r->t[k];
        }
        if (isfinite(t) && t < t_best) {
            t_best = t;
            which = i;
        }
    }
    if (which < 0)
        return 0;
    in->k = sample_at(r, t_best);
    snprintf(in->label, sizeof in->label, "first rupture: %s %s (%.1f ms)",
             pg->m->lig[which].name, pg->have_limits ? "past its catastrophic limit"
                                                     : "past the deck's failure strain",
             1e3 * t_best);
    return 1;
}

// append the x (forward) and up (-z) of a world point p, mm
static void put_sagittal(const double p[3], double *x, double *y, size_t *n)
{
    x[*n] = 1e3 * p[0];
    y[*n] = -1e3 * p[2];
    (*n)++;
}

// the column at sample k: T1 centre of mass, the joint centres from C7-T1 up, the head's centre
// of mass (the first n - 3 points), then a NAN and a head-forward tick of two points
static size_t spine_points(const html_page *pg, size_t k, double *x, double *y)
{
    const nm_run_record *r = pg->rec;
    size_t n = 0;
    double p[3];
    const double zero[3] = {0, 0, 0}, fwd[3] = {0.06, 0, 0};
    body_point(r, k, NM_BODY_T1, zero, p);
    put_sagittal(p, x, y, &n);
    for (int b = 1; b < NM_NBODY; b++)
        for (int j = 0; j < NM_NJOINT; j++)
            if (pg->m->joint[j].upper == b) {
                body_point(r, k, pg->m->joint[j].lower, pg->m->joint[j].centre_lower, p);
                put_sagittal(p, x, y, &n);
            }
    body_point(r, k, NM_BODY_HEAD, zero, p);
    put_sagittal(p, x, y, &n);
    x[n] = y[n] = NAN;
    n++;
    put_sagittal(p, x, y, &n);
    body_point(r, k, NM_BODY_HEAD, fwd, p);
    put_sagittal(p, x, y, &n);
    return n;
}

nm_status html_spine(html_page *pg)
{
    const cJSON *R = pg->src->report;
    instant in[3];
    int ni = 0;
    in[ni].k = 0;
    snprintf(in[ni].label, sizeof in[ni].label, "start (%.1f ms)", pg->t_ms[0]);
    in[ni++].color = "#8a8a8a";
    double fl = html_jnum(R, "head.peak_flexion_deg"), ex = html_jnum(R, "head.peak_extension_deg");
    int flex = !(ex > fl);
    double t = html_jnum(R, flex ? "head.t_peak_flexion_s" : "head.t_peak_extension_s");
    if (isfinite(t)) {
        in[ni].k = sample_at(pg->rec, t);
        snprintf(in[ni].label, sizeof in[ni].label, "peak head %s %.1f deg (%.1f ms)",
                 flex ? "flexion" : "extension", flex ? fl : ex, 1e3 * t);
        in[ni++].color = PALETTE[0];
    }
    int rupture = first_rupture(pg, &in[ni]);
    if (rupture)
        in[ni++].color = PALETTE[1];
    html_section(pg, "spine", "Sagittal view of the spine");
    html_note(pg, "The column in the sagittal plane (x forward, up = -z, world frame, equal scales): "
             "T1's centre of mass, the joint centres C7-T1 ... C0-C1 (occipital condyles), the "
             "head's centre of mass and a 60 mm tick along the head's forward axis.");
    if (!rupture)
        html_note(pg, pg->have_limits ? "No ligament ruptured (none crossed its catastrophic limit)."
                                 : "No ligament reached the deck's failure strain e_fail (limits "
                                   "not available: the report has no injury assessment).");
    html_next_id(pg, "spine");
    svg_series s[6];
    size_t ns = 0;
    for (int i = 0; i < ni; i++) {
        double *x = html_take(pg, 16), *y = html_take(pg, 16);
        if (!x || !y)
            return HTML_ERR_SCRATCH;
        size_t n = spine_points(pg, in[i].k, x, y);
        s[ns++] = (svg_series){x, y, n - 3, in[i].label, in[i].color, SVG_SOLID, 1, 0};
        s[ns++] = (svg_series){x + n - 2, y + n - 2, 2, NULL, in[i].color, SVG_SOLID, 0, 0};
    }
    svg_axes ax = {pg->id, "Spine at chosen instants", "x, forward [mm]", "up, -z [mm]", 600, 560,
                   NAN, NAN, NAN, NAN, 1, 1};
    svg_plot(&pg->out, &ax, s, ns, NULL, 0);
    html_section_end(pg);
    return NM_OK;
}
