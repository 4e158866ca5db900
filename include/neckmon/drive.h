/* neckmon drive: a measured test turned into a simulation of the neck (DESIGN.md "Drive modes").
 *
 * From a channel set: the T1 trajectory (kin), the sled frame's own acceleration where the
 * motion is given relative to the sled, the simulation set up for the drive mode, integrated
 * through the input's sample times, and every output sample recorded. The model stays
 * read-only; everything mutable lives in the result.
 *
 * The modes (README "Drive modes" gives the detail):
 *   t1           T1 prescribed; head and C1-C7 free.
 *   t1-head      T1 and the head prescribed; C1-C7 free. The measured head CG path and rotation
 *                are applied as increments from t0 to the model head's neutral pose relative to
 *                T1 at t0 (the measured initial head-T1 offset is replaced by the model's); a
 *                double-integrated (sensor) path has its relative drift fitted over the
 *                pre-event samples (t < 0) and removed; a head-T1 distance beyond the neck's
 *                reach is warned of.
 *   t1-neckload  T1 prescribed; no head body (its joint and ligaments removed); the measured
 *                upper-neck wrench (J211: the load the neck puts on the head, +Fz tension, +My
 *                flexion, load-cell axes) reversed onto C1 at the occipital condyles, its axes
 *                turning with C1. */
#ifndef NECKMON_DRIVE_H
#define NECKMON_DRIVE_H

#include "neckmon/kin.h"
#include "neckmon/report.h"
#include "neckmon/sim.h"

typedef enum {
    NM_DRIVE_T1 = 0,       /* T1 prescribed; head and C1-C7 free */
    NM_DRIVE_T1_HEAD,      /* T1 and head prescribed; C1-C7 free */
    NM_DRIVE_T1_NECKLOAD,  /* T1 prescribed; the upper-neck wrench on C1, no head body */
    NM_DRIVE_NMODES
} nm_drive_mode;

const char *nm_drive_mode_name(nm_drive_mode m);
/* the mode of a name (t1, t1-head, t1-neckload); -1 if unknown */
int nm_drive_mode_parse(const char *name);

typedef struct {
    nm_drive_mode mode;
    double t_end;      /* s; NAN: the end of the record */
    double film_cfc;   /* smoothing of film-type channels before differentiation (60) */
    int sled_frame;    /* 1 (default): apply the sled's acceleration when one is found */
    double condyle_offset_m; /* t1-neckload: D, the occipital condyles' distance below the load
                                cell's sensing centre along its z axis; the moment at the
                                condyles is (Mx + D Fy, My - D Fx, Mz), as Nij's My - D Fx
                                (0, the default: the channels are at the condyles) */
    double head_reach; /* t1-head: warn when the head-T1 CoM distance exceeds the neutral one
                          by more than this fraction (0.15) */
    nm_sim_options sim;
    /* muscles and posture (src/drive/muscles.c) */
    nm_excitation muscles;     /* the deck's muscles' excitation (dyn.h): NM_EXCITE_PASSIVE, the
                                  default, is cadaver-like (every activation 0); a table stays
                                  the caller's */
    const nm_posture *posture; /* a posture variant of the deck (model.h); NULL: the deck (NP) */
    /* limit crossings (nm_sim_watch_strains, found on the integrator's interpolant of each
     * step): the first upward crossing of strain watch_strain[w] by ligament watch_lig[w],
     * n_watch of them (the caller's arrays); every ligament's e_fail is watched always */
    size_t n_watch;
    const int *watch_lig;
    const double *watch_strain;
} nm_drive_options;

void nm_drive_defaults(nm_drive_options *o);

/* the t1-neckload drive's wrench on a uniform time base: the measured upper-neck load as J211
 * gives it (the load the neck exerts on the head, load-cell axes: +Fz tension, +My flexion), the
 * moment reduced to the occipital condyles. Its body (C1) gets the opposite load at the
 * condyles, the load-cell axes taken as that body's axes. */
typedef struct {
    size_t n;
    double t0, dt;
    double *f, *m;          /* n x 3: force (N) and moment about the condyles (N m) */
    int body;               /* the body loaded: the lower body of the joint under the head (C1) */
    double point[3];        /* the condyles in that body's frame (its joint's centre), m */
} nm_neckload;

void nm_neckload_free(nm_neckload *nl);

/* the nm_load_fn of an nm_neckload (ctx = const nm_neckload *): the wrench on its body at t
 * (cubic interpolation, clamped to the record), world force and torque about the body's CoM */
nm_status nm_neckload_eval(void *ctx, double t, const nm_dyn *d, double force[3],
                           double torque[3]);

typedef struct {
    nm_trajectory t1;       /* the T1 drive */
    nm_trajectory head;     /* t1-head: the head's drive as prescribed (n == 0 in other modes) */
    nm_neckload neckload;   /* t1-neckload: the wrench on C1 (n == 0 in other modes) */
    double head_drift_m;    /* t1-head: the largest drift correction of the head path, m */
    nm_frame_accel frame;   /* the sled's acceleration (frame.n == 0: the world is inertial) */
    nm_run_record rec;      /* every output sample */
    nm_sim_options opt;     /* the solver settings used */
    nm_sim_stats stats;
    double wall_s;          /* integration wall time */
    nm_activation act;      /* the muscles' activation a(t) of the run */
    double *crossing_t;     /* n_watch first-crossing times of the watched levels, NAN: none */
    double *rupture_t;      /* nlig instants each ligament reached its e_fail, NAN: never */
    char notes[2048];       /* what was assumed, one sentence each, for the report's warnings */
} nm_drive_result;

void nm_drive_result_free(nm_drive_result *r);

/* progress of the integration: called after each output sample k of n */
typedef void (*nm_drive_progress_fn)(void *ctx, size_t k, size_t n, double t);

/* simulate the test in set with model m; res is filled (free it with nm_drive_result_free
 * whatever the status). A mode whose channels are missing is NM_ERR_INPUT naming them. */
nm_status nm_drive_run(const nm_model *m, const nm_chset *set, const nm_drive_options *o,
                       nm_drive_progress_fn progress, void *progress_ctx, nm_drive_result *res,
                       nm_error *err);

#endif
