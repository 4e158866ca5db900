/* The content of timeseries.h5 and results.mat, described once (layout.h): every path, array,
 * shape, unit and attribute, in file order. Units are SI; a time history has one row per
 * sample. A sink error stops the walk: every later call is skipped and the walk returns it. */
#include "report/layout.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "neckmon/injury.h"

#define FORMAT_TAG "timeseries-1"
#define GROUP_LEN 96   /* a group's path */
#define PATH_LEN 192   /* an array's path: a group's and a name */
#define LEVEL_COLUMNS "physiological, sub-catastrophic, catastrophic"

/* one walk: the sink, the first error, and scratch for the arrays the walk derives */
typedef struct {
    const nm_layout_sink *s;
    nm_status st;
    double *buf;
} walk;

/* ================================================================ the sink's calls */

static void group(walk *w, const char *path)
{
    if (w->st == NM_OK)
        w->st = w->s->group(w->s->ctx, path);
}

static void matrix(walk *w, const char *path, const double *data, size_t rows, size_t cols,
                   const char *unit)
{
    if (w->st == NM_OK)
        w->st = w->s->matrix(w->s->ctx, path, data, rows, cols, unit);
}

static void names(walk *w, const char *path, const char *base, size_t stride, size_t len, int n)
{
    if (w->st == NM_OK)
        w->st = w->s->strings(w->s->ctx, path, base, stride, len, n > 0 ? (size_t)n : 0, "-");
}

static void text(walk *w, const char *path, const char *key, const char *value)
{
    if (w->st == NM_OK)
        w->st = w->s->attr_text(w->s->ctx, path, key, value);
}

static void number(walk *w, const char *path, const char *key, double value)
{
    if (w->st == NM_OK)
        w->st = w->s->attr_double(w->s->ctx, path, key, value);
}

static void integer(walk *w, const char *path, const char *key, int value)
{
    if (w->st == NM_OK)
        w->st = w->s->attr_int(w->s->ctx, path, key, value);
}

// "group/name" in p (PATH_LEN bytes)
static const char *join(char *p, const char *group, const char *name)
{
    snprintf(p, PATH_LEN, "%s/%s", group, name);
    return p;
}

/* ================================================================ derived arrays (in w->buf) */

// column block [off, off + width) of every sample (stride per sample), n x width
static const double *gather(walk *w, const double *src, size_t n, size_t stride, size_t off,
                            size_t width)
{
    for (size_t k = 0; k < n; k++)
        memcpy(&w->buf[k * width], &src[k * stride + off], width * sizeof(double));
    return w->buf;
}

// the times t0 + k dt of n samples
static const double *time_grid(walk *w, size_t n, double t0, double dt)
{
    for (size_t k = 0; k < n; k++)
        w->buf[k] = t0 + (double)k * dt;
    return w->buf;
}

// n mode codes as numbers; NULL for none
static const double *codes(walk *w, const int *mode, size_t n)
{
    if (!mode)
        return NULL;
    for (size_t k = 0; k < n; k++)
        w->buf[k] = mode[k];
    return w->buf;
}

/* the injury result's nlig x NM_INJ_NLEVELS table: first crossing times (what 0), the levels
 * that are strains (what 1) or those that are forces (what 2); NAN where none */
static const double *crossing_table(walk *w, const nm_injury_result *ir, int what)
{
    for (int i = 0; i < ir->nlig; i++)
        for (int k = 0; k < NM_INJ_NLEVELS; k++) {
            int is_force;
            double level = nm_injury_level_threshold(&ir->lig[i].limit, (nm_injury_level)k,
                                                     &is_force);
            double *out = &w->buf[(size_t)i * NM_INJ_NLEVELS + (size_t)k];
            if (what == 0)
                *out = ir->lig[i].t_cross[k];
            else
                *out = is_force == (what == 2) ? level : NAN;
        }
    return w->buf;
}

// doubles of scratch the walk needs: four columns of the record, the longest criteria
// history, the crossing tables
static size_t scratch_size(const nm_run_record *r, const nm_run_extras *x)
{
    size_t n = 4 * r->n;
    if (x->criteria) {
        n = x->criteria->h_n > n ? x->criteria->h_n : n;
        n = x->criteria->h_nic_n > n ? x->criteria->h_nic_n : n;
    }
    size_t nc = (size_t)(r->nlig > 0 ? r->nlig : 0) * NM_INJ_NLEVELS;
    return (nc > n ? nc : n) + 1;
}

/* ================================================================ the groups */

// /bodies/<name>/{position, quaternion, velocity, angular_velocity}
static void walk_bodies(walk *w, const nm_run_record *r, const nm_model *m)
{
    group(w, "/bodies");
    for (int b = 0; b < NM_NBODY && w->st == NM_OK; b++) {
        char g[GROUP_LEN], p[PATH_LEN];
        snprintf(g, sizeof g, "/bodies/%s", m->body[b].name);
        group(w, g);
        size_t n = r->n, o3 = (size_t)b * 3, o4 = (size_t)b * 4;
        matrix(w, join(p, g, "position"), gather(w, r->pos, n, NM_NBODY * 3, o3, 3), n, 3, "m");
        matrix(w, join(p, g, "quaternion"), gather(w, r->quat, n, NM_NBODY * 4, o4, 4), n, 4, "1");
        text(w, p, "layout", "w x y z, body to world");
        matrix(w, join(p, g, "velocity"), gather(w, r->vel, n, NM_NBODY * 3, o3, 3), n, 3, "m/s");
        matrix(w, join(p, g, "angular_velocity"), gather(w, r->angvel, n, NM_NBODY * 3, o3, 3), n,
               3, "rad/s");
    }
}

// /ligaments/{names, strain, force}
static void walk_ligaments(walk *w, const nm_run_record *r, const nm_model *m)
{
    size_t nl = (size_t)(r->nlig > 0 ? r->nlig : 0);
    group(w, "/ligaments");
    names(w, "/ligaments/names", m->nlig > 0 ? m->lig[0].name : "", sizeof m->lig[0],
          sizeof m->lig[0].name, m->nlig);
    matrix(w, "/ligaments/strain", r->strain, r->n, nl, "1");
    matrix(w, "/ligaments/force", r->force, r->n, nl, "N");
}

// with the injury result, each ligament's first crossings of its three levels and the levels
// themselves (in /ligaments)
static void walk_crossings(walk *w, const nm_run_record *r, const nm_injury_result *ir)
{
    size_t nl = (size_t)(r->nlig > 0 ? r->nlig : 0);
    if (!ir)
        return;
    matrix(w, "/ligaments/crossings", crossing_table(w, ir, 0), nl, NM_INJ_NLEVELS, "s");
    text(w, "/ligaments/crossings", "columns", LEVEL_COLUMNS);
    text(w, "/ligaments/crossings", "description",
         "first time each level was reached (root time or interpolated); NaN: never");
    matrix(w, "/ligaments/crossing_levels", crossing_table(w, ir, 1), nl, NM_INJ_NLEVELS, "1");
    text(w, "/ligaments/crossing_levels", "columns", LEVEL_COLUMNS);
    text(w, "/ligaments/crossing_levels", "description",
         "the levels as strains; NaN: no published limit, or a force limit");
    matrix(w, "/ligaments/crossing_force_levels", crossing_table(w, ir, 2), nl, NM_INJ_NLEVELS,
           "N");
    text(w, "/ligaments/crossing_force_levels", "columns", LEVEL_COLUMNS);
    text(w, "/ligaments/crossing_force_levels", "description",
         "the levels that are force limits; NaN elsewhere");
}

// /joints/<name>/{force, moment}: joint frame, the load on the upper body
static void walk_joints(walk *w, const nm_run_record *r, const nm_model *m)
{
    group(w, "/joints");
    for (int j = 0; j < NM_NJOINT && w->st == NM_OK; j++) {
        char g[GROUP_LEN], p[PATH_LEN];
        snprintf(g, sizeof g, "/joints/%s", m->joint[j].name);
        group(w, g);
        size_t o3 = (size_t)j * 3;
        matrix(w, join(p, g, "force"), gather(w, r->jforce, r->n, NM_NJOINT * 3, o3, 3), r->n, 3,
               "N");
        matrix(w, join(p, g, "moment"), gather(w, r->jmoment, r->n, NM_NJOINT * 3, o3, 3), r->n,
               3, "N m");
    }
}

// /muscles/{names, length, force, activation} (nothing without muscles)
static void walk_muscles(walk *w, const nm_run_record *r, const nm_model *m)
{
    if (r->nmus <= 0)
        return;
    size_t nm = (size_t)r->nmus;
    group(w, "/muscles");
    names(w, "/muscles/names", m->mus[0].name, sizeof m->mus[0], sizeof m->mus[0].name, m->nmus);
    matrix(w, "/muscles/length", r->mus_length, r->n, nm, "m");
    matrix(w, "/muscles/force", r->mus_force, r->n, nm, "N");
    matrix(w, "/muscles/activation", r->mus_act, r->n, nm, "1");
}

// /input/<role>: every channel with a role, a vector with unit, t0, dt, name and cfc
static void walk_inputs(walk *w, const nm_chset *set)
{
    group(w, "/input");
    for (size_t i = 0; set && i < set->n && w->st == NM_OK; i++) {
        const nm_channel *c = &set->ch[i];
        if (!c->role[0])
            continue;
        char p[PATH_LEN];
        matrix(w, join(p, "/input", c->role), c->y, c->n, 0, c->unit);
        number(w, p, "t0", c->t0);
        number(w, p, "dt", c->dt);
        text(w, p, "name", c->name);
        integer(w, p, "cfc", c->cfc);
    }
}

// /criteria/<name>: one history (absent when not kept) with its unit and what it is
static void history(walk *w, const char *name, const double *y, size_t n, const char *unit,
                    const char *description)
{
    if (!y)
        return;
    char p[PATH_LEN];
    matrix(w, join(p, "/criteria", name), y, n, 0, unit);
    text(w, p, "description", description);
}

/* /criteria: the time histories the criteria kept, on their own time bases (/criteria/time
 * for the upper-neck loads, Nij and Nkm; /criteria/nic_time for NIC). A criterion that was
 * not computed is absent, and so is the group when nothing was kept */
static void walk_criteria(walk *w, const nm_criteria_result *c)
{
    if (!c)
        return;
    int neck = c->h_n > 0 && (c->h_fx || c->h_fz || c->h_my_oc);
    int nic = c->h_nic && c->h_nic_n > 0 && c->nic.computed;
    if (!neck && !nic)
        return;
    group(w, "/criteria");
    text(w, "/criteria", "dummy", c->dummy.id);
    text(w, "/criteria", "loads",
         c->loads_from_head ? "inverse dynamics of the head" : "upper-neck load cell");
    if (neck) {
        size_t n = c->h_n;
        matrix(w, "/criteria/time", time_grid(w, n, c->h_t0, c->h_dt), n, 0, "s");
        history(w, "fx", c->h_fx, n, "N", "upper-neck shear Fx at CFC 600 (J211: + the neck "
                "pushes the head forward)");
        history(w, "fz", c->h_fz, n, "N", "upper-neck axial force Fz at CFC 600 (J211: + "
                "tension)");
        history(w, "my_oc", c->h_my_oc, n, "N m", "moment about the occipital condyles, My - D "
                "Fx at CFC 600 (J211: + flexion)");
        if (c->nij.max.computed) {
            char modes[96] = "the Nij mode of each sample:";
            for (int k = 0; k < NM_NIJ_NMODES; k++)
                snprintf(modes + strlen(modes), sizeof modes - strlen(modes), "%s %d %s",
                         k ? "," : "", k, nm_nij_mode_name((nm_nij_mode)k));
            history(w, "nij", c->h_nij, n, "1", "Nij in the mode of each sample (FMVSS 208 "
                    "S6.6)");
            history(w, "nij_mode", codes(w, c->h_nij_mode, n), n, "-", modes);
        }
        if (c->nkm.max.computed)
            history(w, "nkm", c->h_nkm, n, "1", "Nkm in the mode of each sample (Schmitt 2002)");
    }
    if (nic) {
        size_t n = c->h_nic_n;
        matrix(w, "/criteria/nic_time", time_grid(w, n, c->h_nic_t0, c->h_nic_dt), n, 0, "s");
        history(w, "nic", c->h_nic, n, "m^2/s^2", "NIC (Bostrom 1996); NaN outside the window");
        number(w, "/criteria/nic", "window_start_s", c->nic_window_s[0]);
        number(w, "/criteria/nic", "window_end_s", c->nic_window_s[1]);
    }
}

/* ================================================================ the file */

nm_status nm_layout_walk_part(const nm_run_record *r, const nm_model *m, const nm_run_extras *x,
                              const nm_layout_sink *sink, nm_layout_part part, nm_error *err)
{
    const nm_run_extras none = {NULL, NULL, NULL};
    if (!x)
        x = &none;
    int head = part != NM_LAYOUT_FROM_INJURY, rest = part != NM_LAYOUT_BEFORE_INJURY;
    if (rest && x->injury && x->injury->nlig != r->nlig)
        return nm_error_set(err, NM_ERR_USAGE, NULL, 0, NULL, "an injury result of %d ligaments "
                            "for a record of %d", x->injury->nlig, r->nlig);
    walk w = {sink, NM_OK, nm_calloc(scratch_size(r, x), sizeof(double))};
    if (!w.buf)
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    if (head) {
        text(&w, "/", "neckmon_format", FORMAT_TAG);
        matrix(&w, "/time", r->t, r->n, 0, "s");
        walk_bodies(&w, r, m);
        walk_ligaments(&w, r, m);
    }
    if (rest) {
        walk_crossings(&w, r, x->injury);
        walk_joints(&w, r, m);
        walk_muscles(&w, r, m);
        walk_inputs(&w, x->set);
        walk_criteria(&w, x->criteria);
    }
    free(w.buf);
    return w.st;
}

nm_status nm_layout_walk(const nm_run_record *r, const nm_model *m, const nm_run_extras *x,
                         const nm_layout_sink *sink, nm_error *err)
{
    return nm_layout_walk_part(r, m, x, sink, NM_LAYOUT_ALL, err);
}
