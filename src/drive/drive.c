/* neckmon drive: a measured test turned into a simulation (see include/neckmon/drive.h) */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "drive/drive_internal.h"

static const char *MODE_NAMES[NM_DRIVE_NMODES] = {"t1", "t1-head", "t1-neckload"};

const char *nm_drive_mode_name(nm_drive_mode m)
{
    return m >= 0 && m < NM_DRIVE_NMODES ? MODE_NAMES[m] : "?";
}

int nm_drive_mode_parse(const char *name)
{
    for (int i = 0; i < NM_DRIVE_NMODES; i++)
        if (name && strcmp(name, MODE_NAMES[i]) == 0)
            return i;
    return -1;
}

void nm_drive_defaults(nm_drive_options *o)
{
    memset(o, 0, sizeof *o);
    o->mode = NM_DRIVE_T1;
    o->t_end = NAN;
    o->film_cfc = 60.0;
    o->sled_frame = 1;
    o->condyle_offset_m = 0.0;
    o->head_reach = 0.15;
    o->sim = nm_sim_defaults();
    o->sim.hold_pose = 1; // the muscles' resting tension and a posture's pre-strain held at t0
    o->muscles.kind = NM_EXCITE_PASSIVE;
    o->posture = NULL;
}

void nm_drive_result_free(nm_drive_result *r)
{
    nm_trajectory_free(&r->t1);
    nm_trajectory_free(&r->head);
    nm_neckload_free(&r->neckload);
    nm_frame_accel_free(&r->frame);
    nm_run_record_free(&r->rec);
    nm_activation_free(&r->act);
    free(r->crossing_t);
    memset(r, 0, sizeof *r);
}

// one sentence more in the notes
static void note(nm_drive_result *r, const char *text)
{
    size_t k = strlen(r->notes);
    while (*text == ';' || *text == ' ')
        text++;
    if (*text && k + 1 < sizeof r->notes)
        snprintf(r->notes + k, sizeof r->notes - k, "%s%s", k ? "; " : "", text);
}

void drive_note(nm_drive_result *r, const char *fmt, ...)
{
    char buf[768];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    note(r, buf);
}

int drive_has_role(const nm_chset *set, const char *prefix, const char *suffix)
{
    char role[NM_ROLE_LEN];
    snprintf(role, sizeof role, "%s.%s", prefix, suffix);
    return nm_chset_by_role(set, role) != NULL;
}

// the output times: the trajectory's samples from the first to t_end
static nm_status output_times(const nm_trajectory *tr, double t_end, double **t_out, size_t *n,
                              nm_error *err)
{
    double t_last = tr->t0 + (double)(tr->n - 1) * tr->dt;
    if (isnan(t_end))
        t_end = t_last;
    if (t_end <= tr->t0 || t_end > t_last + 1e-9 * tr->dt)
        return nm_error_set(err, NM_ERR_USAGE, NULL, 0, "--t-end",
                            "%.6g s is outside the record (%.6g s to %.6g s)", t_end, tr->t0, t_last);
    size_t m = (size_t)floor((t_end - tr->t0) / tr->dt + 1e-6) + 1;
    if (m > tr->n)
        m = tr->n;
    *t_out = nm_calloc(m, sizeof **t_out);
    if (!*t_out)
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    for (size_t k = 0; k < m; k++)
        (*t_out)[k] = tr->t0 + (double)k * tr->dt;
    *n = m;
    return NM_OK;
}

typedef struct {
    nm_run_record *rec;
    size_t n;
    nm_drive_progress_fn progress;
    void *ctx;
    nm_error *err;
    const nm_model *m;
    int removed;           /* a body removed from the run (t1-neckload: the head), -1 if none */
} out_ctx;

// NAN for what a removed body has no value of: its pose and the elements attached to it
static void blank_removed(nm_run_record *r, const nm_model *m, int b)
{
    size_t k = r->n - 1;
    for (int i = 0; i < 3; i++) {
        r->pos[(k * NM_NBODY + (size_t)b) * 3 + i] = NAN;
        r->vel[(k * NM_NBODY + (size_t)b) * 3 + i] = NAN;
        r->angvel[(k * NM_NBODY + (size_t)b) * 3 + i] = NAN;
    }
    for (int i = 0; i < 4; i++)
        r->quat[(k * NM_NBODY + (size_t)b) * 4 + i] = NAN;
    for (int i = 0; i < m->nlig; i++)
        if (m->lig[i].body_a == b || m->lig[i].body_b == b) {
            r->strain[k * (size_t)r->nlig + (size_t)i] = NAN;
            r->force[k * (size_t)r->nlig + (size_t)i] = NAN;
        }
    for (int j = 0; j < NM_NJOINT; j++)
        if (m->joint[j].lower == b || m->joint[j].upper == b)
            for (int i = 0; i < 3; i++) {
                r->jforce[(k * NM_NJOINT + (size_t)j) * 3 + i] = NAN;
                r->jmoment[(k * NM_NJOINT + (size_t)j) * 3 + i] = NAN;
            }
}

// the output callback: record the sample, report progress
static nm_status on_output(void *ctx, size_t k, double t, const nm_dyn *d)
{
    out_ctx *c = ctx;
    nm_status st = nm_run_record_add(c->rec, t, d, c->err);
    if (st == NM_OK && c->removed >= 0)
        blank_removed(c->rec, c->m, c->removed);
    if (st == NM_OK && c->progress)
        c->progress(c->ctx, k, c->n, t);
    return st;
}

static double elapsed_s(const struct timespec *t0)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)(t.tv_sec - t0->tv_sec) + 1e-9 * (double)(t.tv_nsec - t0->tv_nsec);
}

// the mode's own channels present, before anything is built: errors that name what is missing
static nm_status check_mode_channels(const nm_chset *set, nm_drive_mode mode, nm_error *err)
{
    switch (mode) {
    case NM_DRIVE_T1: return NM_OK;
    case NM_DRIVE_T1_HEAD: return drive_head_check(set, err);
    case NM_DRIVE_T1_NECKLOAD: return drive_neckload_check(set, err);
    default:
        return nm_error_set(err, NM_ERR_USAGE, NULL, 0, "--mode", "unknown drive mode %d", (int)mode);
    }
}

// the T1 drive and, for a film-type T1 (relative to the sled), the sled's acceleration
static nm_status t1_drive(const nm_chset *set, const nm_drive_options *o, nm_drive_result *res,
                          nm_error *err)
{
    nm_status st = nm_kin_from_channels(&res->t1, set, "t1", NULL, o->film_cfc, err);
    if (st != NM_OK)
        return st;
    note(res, res->t1.notes);
    // a sensor-type T1 is inertial already: a sled acceleration would count the sled twice
    if (o->sled_frame && res->t1.film) {
        if ((st = nm_kin_frame_accel(&res->frame, &res->t1, set, "t1", o->film_cfc, err)) != NM_OK)
            return st;
        if (res->frame.n)
            note(res, res->frame.source);
    }
    if (res->t1.film && !res->frame.n)
        note(res, "T1 driven by film-type channels relative to the sled and no sled acceleration "
                  "found (sled.ax, or t1.ax to estimate it): the sled frame is treated as inertial");
    return NM_OK;
}

// the mode's prescribed motions and loads on a created simulation
static void set_up_mode(nm_sim *sim, const nm_model *m, const nm_drive_options *o,
                        nm_drive_result *res)
{
    nm_trajectory_prepare(&res->t1); // the paths are final: their per-interval rotations once
    nm_sim_prescribe(sim, NM_BODY_T1, (nm_motion){nm_kin_motion, &res->t1});
    if (o->mode == NM_DRIVE_T1_HEAD) {
        nm_trajectory_prepare(&res->head);
        nm_sim_prescribe(sim, NM_BODY_HEAD, (nm_motion){nm_kin_motion, &res->head});
    }
    if (o->mode == NM_DRIVE_T1_NECKLOAD) {
        int nlig = 0;
        for (int i = 0; i < m->nlig; i++)
            nlig += m->lig[i].body_a == NM_BODY_HEAD || m->lig[i].body_b == NM_BODY_HEAD;
        nm_sim_remove_body(sim, NM_BODY_HEAD);
        nm_sim_load(sim, res->neckload.body, nm_neckload_eval, &res->neckload);
        drive_note(res, "no head body: the head, the C0-C1 joint and the %d ligaments attached to "
                        "the head are removed (their outputs are NaN)", nlig);
    }
    if (res->frame.n)
        nm_sim_frame(sim, nm_kin_frame_accel_eval, &res->frame);
}

nm_status nm_drive_run(const nm_model *deck, const nm_chset *set, const nm_drive_options *o,
                       nm_drive_progress_fn progress, void *progress_ctx, nm_drive_result *res,
                       nm_error *err)
{
    memset(res, 0, sizeof *res);
    const nm_model *m = deck;
    nm_model *posed = NULL; // the deck in the options' posture (muscles.c)
    nm_status st = drive_posture_model(deck, o, &m, &posed, err);
    if (st != NM_OK)
        return st;
    st = check_mode_channels(set, o->mode, err);
    if (st == NM_OK)
        st = t1_drive(set, o, res, err);
    double *t_out = NULL;
    size_t n_out = 0;
    if (st == NM_OK)
        st = output_times(&res->t1, o->t_end, &t_out, &n_out, err);
    if (st != NM_OK) {
        nm_model_free(posed);
        return st;
    }
    double t0 = t_out[0], t_end = t_out[n_out - 1];
    if (o->mode == NM_DRIVE_T1_HEAD)
        st = drive_head_build(m, set, o, t0, t_end, res, err);
    else if (o->mode == NM_DRIVE_T1_NECKLOAD)
        st = drive_neckload_build(m, set, o, t0, t_end, res, err);
    if (st == NM_OK)
        st = nm_run_record_alloc(&res->rec, m, n_out, err);
    res->opt = o->sim;
    nm_sim *sim = NULL;
    if (st == NM_OK)
        st = nm_sim_create(m, &res->opt, &sim, err);
    if (st != NM_OK) {
        free(t_out);
        nm_model_free(posed);
        return st;
    }
    set_up_mode(sim, m, o, res);
    if ((st = drive_muscles(sim, m, o, t0, t_end, res, err)) != NM_OK) {
        nm_sim_free(sim);
        free(t_out);
        nm_model_free(posed);
        return st;
    }
    size_t nl = m->nlig > 0 ? (size_t)m->nlig : 0;
    res->crossing_t = nm_calloc(o->n_watch + nl + 1, sizeof *res->crossing_t);
    res->rupture_t = res->crossing_t ? res->crossing_t + o->n_watch : NULL;
    if (!res->crossing_t)
        st = nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    if (st == NM_OK)
        st = nm_sim_watch_strains(sim, o->n_watch, o->watch_lig, o->watch_strain, err);
    if (st != NM_OK) {
        nm_sim_free(sim);
        free(t_out);
        nm_model_free(posed);
        return st;
    }
    out_ctx c = {&res->rec, n_out, progress, progress_ctx, err, m,
                 o->mode == NM_DRIVE_T1_NECKLOAD ? NM_BODY_HEAD : -1};
    struct timespec start;
    clock_gettime(CLOCK_MONOTONIC, &start);
    st = nm_sim_reset(sim, t0, err);
    if (st == NM_OK)
        st = nm_sim_run(sim, t_out, n_out, on_output, &c, err);
    res->wall_s = elapsed_s(&start);
    nm_sim_get_stats(sim, &res->stats);
    memcpy(res->crossing_t, nm_sim_crossing_times(sim), (o->n_watch + nl) * sizeof *res->crossing_t);
    nm_sim_free(sim);
    free(t_out);
    nm_model_free(posed);
    return st;
}
