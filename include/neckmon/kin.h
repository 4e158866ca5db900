/* neckmon kin: rigid-body trajectories from measured channels.
 *
 * A trajectory is the motion of one body (T1 or the head) as samples on a uniform time base:
 * CoM-or-origin position r (world), unit quaternion q (body to world), velocity v (world),
 * angular velocity w (body axes), acceleration a (world), angular acceleration al (body axes).
 * Built from body-fixed sensor channels (accelerations at a sensor point, angular rate or
 * angular acceleration) or from film-type channels (world displacement and angle). Queried at
 * any t through a smooth interpolant: quintic Hermite in position (continuous velocity and
 * acceleration) and a cubic Hermite in the rotation vector relative to each sample
 * (continuous angular velocity). The world frame is the sled frame at t0; the motion starts at
 * rest relative to the sled unless initial velocities are given. */
#ifndef NECKMON_KIN_H
#define NECKMON_KIN_H

#include <stddef.h>

#include "neckmon/channel.h"
#include "neckmon/dyn.h"

typedef struct {
    size_t n;
    double t0, dt;
    double *r, *q, *v, *w, *a, *al; /* n x 3 (q: n x 4) */
    double *seg;                    /* (n - 1) x 6: each interval's rotation vector and end
                                       tangent (nm_trajectory_prepare), valid if seg_ready */
    int seg_ready;
    int planar;                     /* 1: the channels were sagittal only (x, z, pitch) */
    int film;                       /* 1: from film-type channels (relative to the sled) */
    char notes[512];                /* what was assumed (missing components, smoothing) */
} nm_trajectory;

void nm_trajectory_free(nm_trajectory *tr);
/* room for n samples, at rest at the identity */
nm_status nm_trajectory_alloc(nm_trajectory *tr, size_t n, double t0, double dt, nm_error *err);

/* what nm_trajectory_eval makes per sample interval (its rotation between the samples), made
 * once for all intervals: call when q and w are final (the drive does, before the simulation);
 * the evaluations give the same numbers either way, faster after it */
void nm_trajectory_prepare(nm_trajectory *tr);

/* pose and velocity at time t (clamped to the record) as a prescribed-body state, and the
 * world acceleration and body angular acceleration there (either may be NULL) */
void nm_trajectory_eval(const nm_trajectory *tr, double t, nm_body_state *st, double acc[3],
                        double alpha[3]);

/* from body-fixed sensors: acceleration at the sensor (body axes, m/s^2, 3 arrays), angular
 * velocity (body axes, rad/s) or, when w is NULL, angular acceleration (rad/s^2) integrated
 * from rest; sensor offset from the body origin (body axes, m); initial orientation q0 (or
 * NULL for the identity). The orientation is integrated by a fourth-order Magnus step per
 * sample interval (exact for a rate linear in time); the acceleration is transported to the
 * origin (a_O = a_S - al x r - w x (w x r)), rotated to the world and integrated twice
 * (Simpson-corrected trapezoids) from rest. Missing axes are NULL (taken as 0). */
nm_status nm_kin_from_sensors(nm_trajectory *tr, size_t n, double t0, double dt,
                              const double *const acc[3], const double *const w[3],
                              const double *const alpha[3], const double offset[3],
                              const double q0[4], nm_error *err);

/* from film-type channels: world displacement (m) and Euler angles (rad, applied z-y-x:
 * yaw, pitch, roll), NULL where absent (0); smoothed by the CFC filter of class cfc (0: none)
 * and differentiated by fourth-order central differences */
nm_status nm_kin_from_film(nm_trajectory *tr, size_t n, double t0, double dt,
                           const double *const pos[3], const double *const ang[3], double cfc,
                           nm_error *err);

/* a body's trajectory from a channel set by roles (prefix "t1" or "head"): sensors when
 * <prefix>.ax.. are there with .w* or .al*, else film (<prefix>.x .z .ry ...); a planar
 * test fills missing components with zero and says so in tr->notes */
nm_status nm_kin_from_channels(nm_trajectory *tr, const nm_chset *set, const char *prefix,
                               const double offset[3], double film_cfc, nm_error *err);

/* the world (sled) frame's own acceleration in inertial space, on a uniform time base: the
 * free bodies of a simulation in the sled frame feel -m a (nm_sim_frame) */
typedef struct {
    size_t n;
    double t0, dt;
    double *a;          /* n x 3, world axes, m/s^2 */
    char source[512];   /* where it came from, for the report */
} nm_frame_accel;

void nm_frame_accel_free(nm_frame_accel *fa);

/* the sled's acceleration for a test whose body trajectory tr (of body prefix) was built from
 * set: from sled.ax/.ay/.az channels when present (smoothed by CFC cfc); else, when tr is
 * film-type (relative to the sled) and the body's accelerometers prefix.ax are there, estimated
 * along x as the accelerometer reading (taken in the sled frame) smoothed by CFC cfc minus the
 * film's own second derivative, the sled moving along x only (horizontal rails). Sensor-based
 * trajectories are inertial already and get none. fa->n == 0 when there is none. */
nm_status nm_kin_frame_accel(nm_frame_accel *fa, const nm_trajectory *tr, const nm_chset *set,
                             const char *prefix, double cfc, nm_error *err);

/* the nm_frame_fn callback of sim (ctx = const nm_frame_accel *): linear interpolation,
 * clamped to the record */
nm_status nm_kin_frame_accel_eval(void *ctx, double t, double a[3]);

/* an analytic frontal sled pulse for benchmarks and tests: acceleration along x of
 * -peak sin(pi t / duration) for 0 <= t <= duration, then none (constant velocity), from rest at
 * the origin, no rotation */
typedef struct {
    double peak;     /* m/s^2 */
    double duration; /* s */
} nm_halfsine;

/* the nm_motion callback of an nm_halfsine (ctx = const nm_halfsine *) */
nm_status nm_kin_halfsine_motion(void *ctx, double t, nm_body_state *st);

/* the nm_motion callback of sim for a trajectory (ctx = const nm_trajectory *) */
nm_status nm_kin_motion(void *ctx, double t, nm_body_state *st);

#endif
