/* The whole criteria run on a channel set: choose the intercept set, gather and filter the
 * upper-neck loads (load cell, or inverse dynamics of the head), then Nij, the peak loads,
 * Nkm, NIC, the risk curves and the rating bands. Reads as a list of stages. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "criteria/crit_internal.h"

void nm_criteria_options_default(nm_criteria_options *o)
{
    memset(o, 0, sizeof *o);
    o->filter = NM_CRIT_FILTER_AUTO;
    o->cfc.constant = NM_CFC_K_J211;
    o->cfc.startup = NM_CFC_START_REFLECT;
    o->nic_t_start = NAN;
    o->nic_t_end = NAN;
    o->head_frame = NM_HEAD_FRAME_AUTO;
    o->gravity = NM_GRAVITY_AUTO;
}

void nm_criteria_result_free(nm_criteria_result *r)
{
    free(r->h_fx);
    free(r->h_fz);
    free(r->h_my_oc);
    free(r->h_nij);
    free(r->h_nkm);
    free(r->h_nij_mode);
    free(r->h_nic);
    memset(r, 0, sizeof *r);
}

// every value starts as "not computed" with a reason the stages overwrite
static void result_init(nm_criteria_result *r)
{
    memset(r, 0, sizeof *r);
    nm_crit_value *all[] = {&r->nij.max, &r->tension, &r->compression, &r->shear,
                            &r->extension_moment, &r->flexion_moment, &r->tension_cfc1000,
                            &r->shear_cfc1000, &r->nkm.max, &r->nic};
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++)
        crit_not_computed(all[i], "not reached");
    for (int m = 0; m < 4; m++) {
        crit_not_computed(&r->nij.modes[m], "not reached");
        crit_not_computed(&r->nkm.modes[m], "not reached");
    }
    r->nij.mode = r->nkm.mode = -1;
    nm_sourced *ds[] = {&r->dummy.tension_N, &r->dummy.compression_N, &r->dummy.flexion_Nm,
                        &r->dummy.extension_Nm, &r->dummy.condyle_offset_m,
                        &r->dummy.peak_tension_N, &r->dummy.peak_compression_N};
    for (size_t i = 0; i < sizeof ds / sizeof ds[0]; i++)
        ds[i]->value = NAN; /* no intercept set until one is chosen */
    for (int k = 0; k < NM_RISK_NLEVELS; k++)
        r->risk[k] = NAN;
    r->nic_window_s[0] = r->nic_window_s[1] = NAN;
}

// mark a four-mode result and all its modes not computed
static void mode_not_computed(nm_mode_result *m, const char *why)
{
    crit_not_computed(&m->max, "%s", why);
    for (int k = 0; k < 4; k++)
        crit_not_computed(&m->modes[k], "%s", why);
    m->mode = -1;
}

/* ---------------------------------------------------------------- the intercept set */

static int is_human(const char *code)
{
    return strcmp(code, "VH") == 0 || strcmp(code, "VM") == 0 || strcmp(code, "VF") == 0;
}

/* choose the intercepts: the option, else the set's dummy code, else (a human subject or no
 * code) the tables' first set with a note. *have = 0 if the dummy is known but has no set. */
static nm_status choose_dummy(const nm_chset *set, const nm_criteria_tables *tab,
                              const nm_criteria_options *o, nm_criteria_result *r, int *have,
                              nm_error *err)
{
    *have = 1;
    const nm_nij_dummy *d = NULL;
    if (o->dummy && *o->dummy) {
        d = nm_criteria_find_dummy(tab, o->dummy);
        if (!d) {
            char known[512];
            size_t k = 0;
            for (size_t i = 0; i < tab->n_dummies && k < sizeof known; i++)
                k += (size_t)snprintf(known + k, sizeof known - k, "%s%s (%s, %s)", i ? ", " : "",
                                      tab->dummies[i].id, tab->dummies[i].name,
                                      tab->dummies[i].position);
            return nm_error_set(err, NM_ERR_USAGE, tab->path, 0, o->dummy,
                                "no Nij intercept set of that name (expected one of %s, or a dummy code)",
                                known);
        }
        snprintf(r->dummy_basis, sizeof r->dummy_basis, "asked for ('%.60s')", o->dummy);
    } else if (set->dummy[0] && !is_human(set->dummy)) {
        d = nm_criteria_find_dummy(tab, set->dummy);
        const char *name = nm_dummy_name(set->dummy);
        if (!d) {
            *have = 0;
            snprintf(r->dummy_basis, sizeof r->dummy_basis,
                     "%.60s (code %s) has no intercept set in %.80s (give --dummy)",
                     name ? name : "the dummy", set->dummy, tab->path);
            return NM_OK;
        }
        snprintf(r->dummy_basis, sizeof r->dummy_basis, "from the channel codes (%s)", set->dummy);
    } else {
        if (tab->n_dummies == 0)
            return nm_error_set(err, NM_ERR_INPUT, tab->path, 0, NULL, "the tables hold no Nij intercept set");
        d = &tab->dummies[0];
        if (set->dummy[0])
            snprintf(r->dummy_basis, sizeof r->dummy_basis,
                     "human subject (code %s): no human intercept set exists; %.60s (%.30s) intercepts used",
                     set->dummy, d->name, d->position);
        else
            snprintf(r->dummy_basis, sizeof r->dummy_basis,
                     "dummy neither given nor detected: %.60s (%.30s) assumed (give --dummy)", d->name,
                     d->position);
        crit_note(r, "Nij intercepts: %s", r->dummy_basis);
    }
    r->dummy = *d;
    return NM_OK;
}

/* ---------------------------------------------------------------- the upper-neck loads */

static const char *const CELL_ROLES[3] = {"neckup.fx", "neckup.fz", "neckup.my"};

// the upper-neck load-cell channels on their common grid
static nm_status load_cell(const nm_chset *set, crit_loads *L, nm_error *err)
{
    memset(L, 0, sizeof *L);
    nm_status st = crit_grid_load(set, CELL_ROLES, 3, &L->g, err);
    if (st != NM_OK)
        return st;
    L->fx = L->g.v[0];
    L->fz = L->g.v[1];
    L->my = L->g.v[2];
    L->cfc_in_fx = L->g.cfc_in[0];
    L->cfc_in_fz = L->g.cfc_in[1];
    L->cfc_in_my = L->g.cfc_in[2];
    crit_missing(&L->g, CELL_ROLES, 3, L->missing, sizeof L->missing);
    return NM_OK;
}

/* the load cell when it is complete (and not overridden); else the head's inverse dynamics when
 * the kinematics are there; else whatever part of the load cell there is */
static nm_status gather_loads(const nm_chset *set, const nm_criteria_tables *tab,
                              const nm_criteria_options *o, nm_criteria_result *r, crit_loads *L,
                              nm_error *err)
{
    nm_status st = load_cell(set, L, err);
    if (st != NM_OK)
        return st;
    int complete = L->fx && L->fz && L->my;
    if (complete && !o->use_head_kinematics)
        return NM_OK;
    crit_loads H;
    int available = 0;
    st = crit_head_loads(set, tab, o, r, &H, &available, err);
    if (st != NM_OK) {
        crit_loads_free(L);
        return st;
    }
    if (!available) {
        if (o->use_head_kinematics)
            crit_note(r, "inverse dynamics asked for but not possible: missing %s", H.missing);
        else if (!complete)
            snprintf(L->missing + strlen(L->missing), sizeof L->missing - strlen(L->missing),
                     " (inverse dynamics instead needs %.120s)", H.missing);
        crit_loads_free(&H);
        return NM_OK;
    }
    if (complete)
        crit_note(r, "the load cell is ignored: upper-neck loads from head kinematics (asked for)");
    crit_loads_free(L);
    *L = H;
    return NM_OK;
}

/* ---------------------------------------------------------------- stages */

typedef struct {
    size_t n;
    double t0, dt;
    double *fx, *fz, *my_oc; /* CFC 600, NULL if absent */
} neck600;

// max of s*y (s = +1 or -1) as a positive peak: 0 with no time if never positive
static void peak(const double *y, size_t n, double t0, double dt, double s, nm_crit_value *v)
{
    v->computed = 1;
    v->value = 0.0;
    v->time_s = NAN;
    v->note[0] = '\0';
    for (size_t i = 0; i < n; i++)
        if (s * y[i] > v->value) {
            v->value = s * y[i];
            v->time_s = t0 + (double)i * dt;
        }
}

// largest |y| with its time and the sign in the note
static void peak_abs(const double *y, size_t n, double t0, double dt, nm_crit_value *v)
{
    nm_crit_value pos, neg;
    peak(y, n, t0, dt, +1.0, &pos);
    peak(y, n, t0, dt, -1.0, &neg);
    *v = neg.value > pos.value ? neg : pos;
    snprintf(v->note, sizeof v->note, "%s", neg.value > pos.value ? "negative (-Fx)" : "positive (+Fx)");
}

// filter the loads at the Nij class and form the condyle moment
static nm_status neck_filter(nm_criteria_result *r, const nm_criteria_tables *tab,
                             const nm_criteria_options *o, const crit_loads *L, int have_dummy,
                             neck600 *N, nm_error *err)
{
    memset(N, 0, sizeof *N);
    N->n = L->g.n;
    N->t0 = L->g.t0;
    N->dt = L->g.dt;
    int cfc = (int)tab->nij_cfc.value;
    const char *use = L->from_head ? "nij (inverse dynamics)" : "nij";
    const char *nm_fx = L->from_head ? "from head kinematics" : (L->g.src[0] ? L->g.src[0]->name : "");
    const char *nm_fz = L->from_head ? "from head kinematics" : (L->g.src[1] ? L->g.src[1]->name : "");
    const char *nm_my = L->from_head ? "from head kinematics" : (L->g.src[2] ? L->g.src[2]->name : "");
    nm_status st = NM_OK;
    double *my = NULL;
    if (L->fx)
        st = crit_filtered(r, o, L->fx, N->n, N->dt, L->cfc_in_fx, cfc, "neckup.fx", nm_fx, use, &N->fx, err);
    if (st == NM_OK && L->fz)
        st = crit_filtered(r, o, L->fz, N->n, N->dt, L->cfc_in_fz, cfc, "neckup.fz", nm_fz, use, &N->fz, err);
    if (st == NM_OK && L->my)
        st = crit_filtered(r, o, L->my, N->n, N->dt, L->cfc_in_my, cfc, "neckup.my", nm_my, use, &my, err);
    if (st != NM_OK) {
        free(N->fx);
        free(N->fz);
        memset(N, 0, sizeof *N);
        return st;
    }
    if (my && L->moment_at_oc) {
        N->my_oc = my;
    } else if (my && N->fx && have_dummy) {
        double d = r->dummy.condyle_offset_m.value;
        for (size_t i = 0; i < N->n; i++)
            my[i] = nm_nij_condyle_moment(my[i], N->fx[i], d);
        N->my_oc = my;
    } else {
        free(my);
    }
    return NM_OK;
}

// release the CFC 600 loads
static void neck_free(neck600 *N)
{
    free(N->fx);
    free(N->fz);
    free(N->my_oc);
    memset(N, 0, sizeof *N);
}

// why the condyle moment (or another neck quantity) is absent
static void why_no_moment(const crit_loads *L, const neck600 *N, int have_dummy, char *buf, size_t n)
{
    (void)N;
    if (L->unusable[0])
        snprintf(buf, n, "%.190s", L->unusable);
    else if (L->missing[0])
        snprintf(buf, n, "missing %.180s", L->missing); // the list cut as the unusable one is
    else if (!have_dummy)
        snprintf(buf, n, "no condyle offset D for this dummy");
    else
        snprintf(buf, n, "no upper-neck loads");
}

// Nij in four modes on Fz and My_oc at CFC 600
static nm_status stage_nij(nm_criteria_result *r, const nm_criteria_options *o, const neck600 *N,
                           const crit_loads *L, int have_dummy, nm_error *err)
{
    char why[200];
    if (!have_dummy || !N->fz || !N->my_oc) {
        if (!have_dummy)
            snprintf(why, sizeof why, "%s", r->dummy_basis);
        else
            why_no_moment(L, N, have_dummy, why, sizeof why);
        mode_not_computed(&r->nij, why);
        return NM_OK;
    }
    if (o->keep_histories) {
        r->h_nij = nm_calloc(N->n, sizeof *r->h_nij);
        r->h_nij_mode = nm_calloc(N->n, sizeof *r->h_nij_mode);
        if (!r->h_nij || !r->h_nij_mode)
            return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    }
    nm_nij_series(&r->dummy, NULL, N->fz, N->my_oc, 0.0, N->n, N->t0, N->dt, &r->nij, r->h_nij,
                  r->h_nij_mode);
    return NM_OK;
}

// peak tension and compression (Fz), shear (|Fx|), flexion and extension moments (My_oc)
static void stage_peaks(nm_criteria_result *r, const neck600 *N, const crit_loads *L,
                        int have_dummy)
{
    const char *why_fz = L->unusable[0] ? L->unusable : "missing neckup.fz";
    const char *why_fx = L->unusable[0] ? L->unusable : "missing neckup.fx";
    if (N->fz) {
        peak(N->fz, N->n, N->t0, N->dt, +1.0, &r->tension);
        peak(N->fz, N->n, N->t0, N->dt, -1.0, &r->compression);
    } else {
        crit_not_computed(&r->tension, "%s", why_fz);
        crit_not_computed(&r->compression, "%s", why_fz);
    }
    if (N->fx)
        peak_abs(N->fx, N->n, N->t0, N->dt, &r->shear);
    else
        crit_not_computed(&r->shear, "%s", why_fx);
    if (N->my_oc) {
        peak(N->my_oc, N->n, N->t0, N->dt, +1.0, &r->flexion_moment);
        peak(N->my_oc, N->n, N->t0, N->dt, -1.0, &r->extension_moment);
    } else {
        char why[200];
        why_no_moment(L, N, have_dummy, why, sizeof why);
        crit_not_computed(&r->flexion_moment, "%s", why);
        crit_not_computed(&r->extension_moment, "%s", why);
    }
}

// Nkm on Fx and My_oc with the Schmitt intercepts
static nm_status stage_nkm(nm_criteria_result *r, const nm_criteria_tables *tab,
                           const nm_criteria_options *o, const neck600 *N, const crit_loads *L,
                           int have_dummy, nm_error *err)
{
    if (!N->fx || !N->my_oc) {
        char why[200];
        why_no_moment(L, N, have_dummy, why, sizeof why);
        mode_not_computed(&r->nkm, why);
        return NM_OK;
    }
    if (o->keep_histories) {
        r->h_nkm = nm_calloc(N->n, sizeof *r->h_nkm);
        if (!r->h_nkm)
            return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    }
    nm_nkm_series(tab->nkm_shear_N.value, tab->nkm_flexion_Nm.value, tab->nkm_extension_Nm.value,
                  N->fx, N->my_oc, N->n, N->t0, N->dt, &r->nkm, r->h_nkm);
    return NM_OK;
}

// Euro NCAP frontal: upper-neck forces at CFC 1000 (standards.md 1.3)
static nm_status stage_euro_ncap(nm_criteria_result *r, const nm_criteria_options *o,
                                 const crit_loads *L, nm_error *err)
{
    const char *use = "euro-ncap";
    double *fz = NULL, *fx = NULL;
    nm_status st = NM_OK;
    if (L->fz)
        st = crit_filtered(r, o, L->fz, L->g.n, L->g.dt, L->cfc_in_fz, 1000, "neckup.fz",
                           L->from_head ? "from head kinematics" : L->g.src[1]->name, use, &fz, err);
    if (st == NM_OK && L->fx)
        st = crit_filtered(r, o, L->fx, L->g.n, L->g.dt, L->cfc_in_fx, 1000, "neckup.fx",
                           L->from_head ? "from head kinematics" : L->g.src[0]->name, use, &fx, err);
    if (st == NM_ERR_USAGE) { /* the class cannot be had at this sample rate */
        crit_not_computed(&r->tension_cfc1000, "%s", err->msg);
        crit_not_computed(&r->shear_cfc1000, "%s", err->msg);
        nm_error_clear(err);
        st = NM_OK;
    } else if (st == NM_OK) {
        if (fz)
            peak(fz, L->g.n, L->g.t0, L->g.dt, +1.0, &r->tension_cfc1000);
        else
            crit_not_computed(&r->tension_cfc1000, "missing neckup.fz");
        if (fx)
            peak_abs(fx, L->g.n, L->g.t0, L->g.dt, &r->shear_cfc1000);
        else
            crit_not_computed(&r->shear_cfc1000, "missing neckup.fx");
    }
    free(fz);
    free(fx);
    return st;
}

/* NIC from T1 and head x acceleration, each at the NIC class. Window: from t = 0 when the record
 * holds it (pre-trigger samples are left out, as Euro NCAP counts from time zero), else from the
 * first sample; to the end of the record unless the caller gives an end (head-restraint contact). */
static nm_status stage_nic(const nm_chset *set, const nm_criteria_tables *tab,
                           const nm_criteria_options *o, nm_criteria_result *r, nm_error *err)
{
    static const char *const ROLES[2] = {"t1.ax", "head.ax"};
    crit_grid g;
    nm_status st = crit_grid_load(set, ROLES, 2, &g, err);
    if (st != NM_OK)
        return st;
    char miss[64];
    crit_missing(&g, ROLES, 2, miss, sizeof miss);
    if (miss[0]) {
        crit_not_computed(&r->nic, "missing %s", miss);
        crit_grid_free(&g);
        return NM_OK;
    }
    int cfc = (int)tab->nic_cfc.value;
    double *t1 = NULL, *hd = NULL;
    st = crit_filtered(r, o, g.v[0], g.n, g.dt, g.cfc_in[0], cfc, "t1.ax", g.src[0]->name, "nic", &t1, err);
    if (st == NM_OK)
        st = crit_filtered(r, o, g.v[1], g.n, g.dt, g.cfc_in[1], cfc, "head.ax", g.src[1]->name, "nic", &hd, err);
    double tend = g.t0 + (double)(g.n - 1) * g.dt;
    double ts = o->nic_t_start, te = o->nic_t_end;
    if (isnan(ts))
        ts = (g.t0 <= 0.0 && tend >= 0.0) ? 0.0 : g.t0;
    if (isnan(te))
        te = tend;
    r->nic_window_s[0] = fmax(ts, g.t0);
    r->nic_window_s[1] = fmin(te, tend);
    if (st == NM_OK && o->keep_histories) {
        r->h_nic = nm_calloc(g.n, sizeof *r->h_nic);
        if (!r->h_nic)
            st = nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
        r->h_nic_n = g.n;
        r->h_nic_t0 = g.t0;
        r->h_nic_dt = g.dt;
    }
    if (st == NM_ERR_USAGE) { /* the NIC class cannot be had at this sample rate */
        crit_not_computed(&r->nic, "%s", err->msg);
        nm_error_clear(err);
        st = NM_OK;
    } else if (st == NM_OK) {
        nm_error e2;
        nm_error_clear(&e2);
        if (nm_nic_series(t1, hd, g.n, g.t0, g.dt, ts, te, &r->nic, r->h_nic, &e2) != NM_OK)
            crit_not_computed(&r->nic, "%s", e2.msg);
    }
    free(t1);
    free(hd);
    crit_grid_free(&g);
    return st;
}

// the Eppinger curves at the overall Nij maximum
static void stage_risk(nm_criteria_result *r, const nm_criteria_tables *tab)
{
    for (int k = 0; k < NM_RISK_NLEVELS; k++)
        r->risk[k] = r->nij.max.computed ? nm_risk_probability(&tab->risk[k], r->nij.max.value) : NAN;
}

// the value a rating quantity names, NULL if unknown
static const nm_crit_value *rating_value(const nm_criteria_result *r, const char *q)
{
    if (strcmp(q, "nij") == 0) return &r->nij.max;
    if (strcmp(q, "neck_tension_N") == 0) return &r->tension;
    if (strcmp(q, "neck_compression_N") == 0) return &r->compression;
    if (strcmp(q, "neck_tension_cfc1000_N") == 0) return &r->tension_cfc1000;
    if (strcmp(q, "neck_shear_cfc1000_N") == 0) return &r->shear_cfc1000;
    if (strcmp(q, "neck_extension_Nm") == 0) return &r->extension_moment;
    return NULL;
}

// the bands of the rating schemes that belong to this dummy
static void stage_ratings(nm_criteria_result *r, const nm_criteria_tables *tab, int have_dummy)
{
    if (!have_dummy)
        return;
    for (size_t i = 0; i < tab->n_ratings && r->n_ratings < NM_CRIT_MAX_RATINGS; i++) {
        const nm_rating_limit *lim = &tab->ratings[i];
        const nm_crit_value *v = rating_value(r, lim->quantity);
        if (strcmp(lim->dummy_code, r->dummy.code) != 0 || !v || !v->computed)
            continue;
        int band = lim->n_bounds;
        for (int b = 0; b < lim->n_bounds; b++)
            if (v->value <= lim->upper[b]) {
                band = b;
                break;
            }
        nm_rating_result *out = &r->ratings[r->n_ratings++];
        out->limit = lim;
        out->value = v->value;
        out->band = band;
    }
}

// keep the CFC 600 loads (the histories own them from here)
static void keep_neck(nm_criteria_result *r, neck600 *N)
{
    r->h_n = N->n;
    r->h_t0 = N->t0;
    r->h_dt = N->dt;
    r->h_fx = N->fx;
    r->h_fz = N->fz;
    r->h_my_oc = N->my_oc;
    memset(N, 0, sizeof *N);
}

/* ---------------------------------------------------------------- the run */

nm_status nm_criteria_compute(const nm_chset *set, const nm_criteria_tables *tab,
                              const nm_criteria_options *opt, nm_criteria_result *r, nm_error *err)
{
    nm_criteria_options def;
    if (!opt) {
        nm_criteria_options_default(&def);
        opt = &def;
    }
    result_init(r);
    int have_dummy = 0;
    nm_status st = choose_dummy(set, tab, opt, r, &have_dummy, err);
    if (st != NM_OK)
        return st;

    crit_loads L;
    st = gather_loads(set, tab, opt, r, &L, err);
    if (st != NM_OK)
        return st;
    neck600 N;
    st = neck_filter(r, tab, opt, &L, have_dummy, &N, err);
    if (st == NM_ERR_USAGE) { /* CFC 600 cannot be had at this sample rate: no neck criteria */
        snprintf(L.unusable, sizeof L.unusable, "%.200s", err->msg);
        crit_note(r, "upper-neck loads not usable: %.200s", err->msg);
        nm_error_clear(err);
        st = NM_OK;
    }
    if (st == NM_OK)
        st = stage_nij(r, opt, &N, &L, have_dummy, err);
    if (st == NM_OK) {
        stage_peaks(r, &N, &L, have_dummy);
        st = stage_nkm(r, tab, opt, &N, &L, have_dummy, err);
    }
    if (st == NM_OK)
        st = stage_euro_ncap(r, opt, &L, err);
    if (st == NM_OK)
        st = stage_nic(set, tab, opt, r, err);
    if (st == NM_OK) {
        stage_risk(r, tab);
        stage_ratings(r, tab, have_dummy);
        if (opt->keep_histories)
            keep_neck(r, &N);
    }
    neck_free(&N);
    crit_loads_free(&L);
    if (st != NM_OK)
        nm_criteria_result_free(r);
    return st;
}
