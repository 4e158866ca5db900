/* neckmon sim: one simulation of the neck, integrated with SUNDIALS CVODE.
 *
 * nm_sim holds all mutable state of one run (the model stays read-only and shareable). A
 * prescribed body gets its pose and velocity at any t from an nm_motion; every other body is
 * free. Outputs are sampled at the caller's times (CVODE's interpolation), never at solver
 * steps; the solver's statistics are returned. */
#ifndef NECKMON_SIM_H
#define NECKMON_SIM_H

#include "neckmon/dyn.h"
#include "neckmon/model.h"

/* pose and velocity of a prescribed body at time t (world position, quaternion body to world,
 * world velocity, body-axes angular velocity) */
typedef nm_status (*nm_motion_fn)(void *ctx, double t, nm_body_state *state);

typedef struct {
    nm_motion_fn fn;
    void *ctx;
} nm_motion;

/* an external load on a body at time t (world force at the CoM and world torque), e.g. the
 * measured upper-neck wrench of the t1-neckload drive */
typedef nm_status (*nm_load_fn)(void *ctx, double t, const nm_dyn *d, double force[3],
                                double torque[3]);

/* the acceleration of the world frame itself in inertial space at time t (world axes): a
 * simulation in the sled frame with the sled decelerating applies -m a to every free body */
typedef nm_status (*nm_frame_fn)(void *ctx, double t, double a[3]);

typedef enum {
    NM_SOLVER_BDF_DENSE = 0, /* BDF, Newton, dense direct solver, difference-quotient Jacobian */
    NM_SOLVER_BDF_BAND,      /* BDF, Newton, band solver (chain-ordered state) */
    NM_SOLVER_ADAMS,         /* Adams-Moulton, fixed-point iteration (non-stiff) */
    NM_SOLVER_BDF_DENSE_AJ,  /* BDF, Newton, dense direct solver, analytic Jacobian (jacobian.c) */
    NM_SOLVER_BDF_SCHUR,     /* BDF, Newton, analytic Jacobian, the position states eliminated
                                and the velocity Schur complement factored (linsol.c) */
    NM_SOLVER_NTYPES
} nm_solver;

typedef struct {
    nm_solver solver;
    double rtol;           /* relative tolerance */
    double atol_scale;     /* absolute tolerances: 1e-6 m, 1e-6 (quaternion), 1e-4 m/s, 1e-3 rad/s, times this */
    double max_step;       /* s, 0 = unlimited */
    long max_steps;        /* per output interval */
    double quat_gain;      /* 1/s, the term pulling |q| to 1 (Adams; BDF projects after each step) */
    int step_to_outputs;   /* 1: the solver stops at every output time (no interpolation) */
    int hold_pose;         /* 1: preload the joints so that the initial posture is an equilibrium
                              of the elements (nm_dyn_hold_pose; default 0, the drive sets it) */
    int output_thread;     /* 1: nm_sim_run evaluates its outputs and calls the output callback
                              on a second thread (src/sim/outq.h), beside the integration: the
                              same numbers; NBDL 1607's simulation 52.8 -> 49 ms (bench_run,
                              --threads 1 and 2) where a core is free. The callback must then
                              not touch the sim. Default 0 */
    nm_dyn_options dyn;
} nm_sim_options;

nm_sim_options nm_sim_defaults(void);
const char *nm_solver_name(nm_solver s);
/* the solver of a name nm_solver_name gives ("bdf-schur" ...), or -1 */
int nm_solver_parse(const char *name);

typedef struct {
    long steps, rhs_evals, jac_evals, lin_setups, rhs_evals_jac, nonlin_iters, nonlin_fails,
        err_test_fails, root_evals, root_returns;
    int last_order;
    double last_step;
    double quat_drift;     /* largest | |q| - 1 | of the integrator's state at the outputs */
} nm_sim_stats;

typedef struct nm_sim nm_sim;

nm_status nm_sim_create(const nm_model *m, const nm_sim_options *opt, nm_sim **sim, nm_error *err);
void nm_sim_free(nm_sim *sim);

/* prescribe body b with a motion (before nm_sim_reset); a body without one is free */
void nm_sim_prescribe(nm_sim *sim, int body, nm_motion motion);
/* fix body b at its neutral pose */
void nm_sim_fix(nm_sim *sim, int body);
/* remove body b from the run: fixed at its neutral pose, and every joint and ligament attached
 * to it switched off (the t1-neckload drive has no head) */
void nm_sim_remove_body(nm_sim *sim, int body);
/* add an external load on body b */
void nm_sim_load(nm_sim *sim, int body, nm_load_fn fn, void *ctx);

/* the muscles' activation a(t) (kept, not copied; before nm_sim_reset); without one every
 * activation is 0 (passive muscles) */
void nm_sim_activation(nm_sim *sim, const nm_activation *act);

/* the world frame accelerates (a non-inertial sled frame): -m a(t) on every free body */
void nm_sim_frame(nm_sim *sim, nm_frame_fn fn, void *ctx);

/* limit crossings found on the integrator's interpolant of each step (sim.c, "limit
 * crossings"), not by a search of the samples: before
 * nm_sim_reset, n strain levels strain[w] of ligaments lig[w] whose first upward crossing
 * times are wanted (copied; n = 0 clears them). Every ligament's failure strain e_fail is
 * watched too: with dyn.progressive_rupture the ligament stops carrying load at that instant
 * (the integrator restarts there), otherwise the instant is only reported. */
nm_status nm_sim_watch_strains(nm_sim *sim, size_t n, const int *lig, const double *strain,
                               nm_error *err);
/* the first crossing time of each watched level (n numbers), NAN while not crossed */
const double *nm_sim_crossing_times(const nm_sim *sim);
/* the time each ligament reached e_fail (nlig numbers), NAN while not */
const double *nm_sim_rupture_times(const nm_sim *sim);

/* start at t0: prescribed bodies from their motions, free bodies in the neutral posture moved
 * rigidly with T1 (or kept neutral when T1 is free), and the integrator initialised */
nm_status nm_sim_reset(nm_sim *sim, double t0, nm_error *err);

/* the body states of the current time; a test may change free bodies' states, then call
 * nm_sim_restart to re-initialise the integrator from them */
nm_body_state *nm_sim_body_states(nm_sim *sim);
nm_status nm_sim_restart(nm_sim *sim, nm_error *err);

/* called at every output time with the forces evaluated at that state (quaternions reported
 * normalised) */
typedef nm_status (*nm_output_fn)(void *ctx, size_t k, double t, const nm_dyn *d);

/* integrate through the output times t_out[0..n-1] (increasing, >= t0) */
nm_status nm_sim_run(nm_sim *sim, const double *t_out, size_t n, nm_output_fn out, void *ctx,
                     nm_error *err);

/* the element state at the current time */
const nm_dyn *nm_sim_dyn(const nm_sim *sim);
double nm_sim_time(const nm_sim *sim);
unsigned nm_sim_free_mask(const nm_sim *sim);
int nm_sim_state_size(const nm_sim *sim);
void nm_sim_get_stats(const nm_sim *sim, nm_sim_stats *st);

/* the integrator's state vector at the current time (nm_sim_state_size numbers) */
void nm_sim_get_state(const nm_sim *sim, double *y);

/* one right-hand-side evaluation at (t, y) into ydot (benchmarks and tests) */
nm_status nm_sim_rhs_eval(nm_sim *sim, double t, const double *y, double *ydot);

/* the analytic Jacobian d ydot / dy at (t, y) into J (n x n, column-major, overwritten) */
nm_status nm_sim_jacobian_eval(nm_sim *sim, double t, const double *y, double *J);

#endif
