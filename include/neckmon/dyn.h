/* neckmon dyn: the forces of the neck's elements and the Newton-Euler right-hand side.
 *
 * A body's state: CoM position r (world), unit quaternion q (body to world), CoM velocity v
 * (world), angular velocity w (body axes). nm_dyn holds the scratch space and the element
 * outputs of one evaluation; it is made once per simulation and never allocates afterwards. */
#ifndef NECKMON_DYN_H
#define NECKMON_DYN_H

#include "neckmon/model.h"

typedef struct {
    double r[3], q[4], v[3], w[3];
} nm_body_state;

typedef struct {
    int damping;       /* joint and ligament damping (default on) */
    int rate_effects;  /* the ligament lengthening-rate factor s(v) (default on) */
    int gravity;       /* gravity on the free bodies (default off, DESIGN.md) */
    int progressive_rupture; /* a ligament past e_fail stops carrying load (default off) */
    int muscles;       /* the deck's muscles act (default on; off: a ligamentous specimen) */
} nm_dyn_options;

/* the defaults: damping and rate effects on, gravity off, rupture reported only */
nm_dyn_options nm_dyn_defaults(void);

typedef struct {
    const nm_model *m;
    nm_dyn_options opt;
    nm_body_state bs[NM_NBODY];
    double R[NM_NBODY][9];         /* body to world */
    double omega[NM_NBODY][3];     /* angular velocity, world (R w) */
    double F[NM_NBODY][3];         /* total force on each body, world, N */
    double T[NM_NBODY][3];         /* total torque about each CoM, world, N m */
    double ext_F[NM_NBODY][3];     /* external loads (applied by the drive), world */
    double ext_T[NM_NBODY][3];
    /* joint outputs, joint frame: deflections, and the load the joint puts on the upper body */
    double joint_d[NM_NJOINT][3], joint_theta[NM_NJOINT][3];
    double joint_force[NM_NJOINT][3], joint_moment[NM_NJOINT][3];
    /* ligament outputs */
    double *lig_length, *lig_rate, *lig_strain, *lig_force;
    unsigned char *lig_active;     /* 0: removed for this run (e.g. LN in an FSU test) */
    unsigned char joint_active[NM_NJOINT]; /* 0: removed (a virtual FSU keeps its own joint) */
    /* a constant load of each joint on its upper body (joint frame, force N then moment N m), on
     * top of its curves: set by nm_dyn_hold_pose so that the initial posture is an equilibrium;
     * 0 unless set */
    double joint_preload[NM_NJOINT][6];
    double joint_Ry[NM_NJOINT][9]; /* each joint frame's pitch by its tilt, from m at init */
    int joint_near[NM_NJOINT][6];  /* each joint curve's interval at the last evaluation */
    unsigned char *lig_ruptured;   /* latched by sim when a ligament reaches e_fail (sim.c,
                                      take_crossing) */
    /* muscles (m->nmus each): the activation is an input (set before nm_dyn_forces; 0 until set),
     * the path length, its lengthening rate and the tension are outputs */
    double *mus_act, *mus_length, *mus_rate, *mus_force;
    unsigned char *mus_active;     /* 0: removed for this run */
    double *mus_work;              /* the muscles' tables of points and segments (muscle.c) */
    int *mus_index;                /* their indices */
    double *lig_work;              /* the ligaments' tables of points and lengths (dyn.c) */
    int *lig_index;                /* their indices */
} nm_dyn;

nm_status nm_dyn_init(nm_dyn *d, const nm_model *m, const nm_dyn_options *opt, nm_error *err);
/* d made for proto's model and options, with what a run set on proto beyond them: the removed
 * joints, ligaments and muscles, the joint preloads, the activations and the body states (an
 * output thread's copy, src/sim/outq.c); the element outputs are left to its first evaluation */
nm_status nm_dyn_init_like(nm_dyn *d, const nm_dyn *proto, nm_error *err);
void nm_dyn_free(nm_dyn *d);

/* forces of every element for the body states in d->bs: fills F, T and the outputs */
void nm_dyn_forces(nm_dyn *d);

/* only the joints' rotations (joint_theta) and R, omega for the body states in d->bs: what
 * nm_dyn_forces gives of them, without the loads */
void nm_dyn_joint_rotations(nm_dyn *d);

/* accelerations of body b from F and T: dv/dt (world) and dw/dt (body) */
void nm_dyn_body_accel(const nm_dyn *d, int b, double dv[3], double dw[3]);

/* tension of one ligament (N, >= 0) at strain e and lengthening rate v (m/s) */
double nm_ligament_tension(const nm_ligament *l, double e, double v, const nm_dyn_options *opt,
                           int ruptured);
/* the same and its partial derivatives dF/de (N) and dF/dv (N s/m) */
double nm_ligament_tension_d(const nm_ligament *l, double e, double v, const nm_dyn_options *opt,
                             int ruptured, double *df_de, double *df_dv);
/* its quasi-static stress-strain law sigma(e) [Pa] (no rate, no damping, not ruptured) */
double nm_ligament_stress(const nm_ligament *l, double e);
/* the elastic energy stored in one ligament at strain e (J), quasi-static law */
double nm_ligament_energy(const nm_ligament *l, double e);
/* integral of a curve from 0 to x */
double nm_curve_integral(const nm_curve *c, double x);

/* the tension of one muscle (N, >= 0) at path length l (m), lengthening rate v (m/s) and
 * activation a, and its partial derivatives dT/dl (N/m) and dT/dv (N s/m) (src/dyn/muscle.c) */
double nm_muscle_tension_d(const nm_muscle_law *law, const nm_muscle *mu, double l, double v,
                           double a, double *dt_dl, double *dt_dv);
/* the moment arm of muscle i about the y axis of joint j in the current body states: -dL/dtheta
 * (m) for a rotation of the joint's upper body and everything above it about the joint centre,
 * so a positive arm flexes (the muscle shortens as the upper body pitches forward, -y) */
double nm_muscle_flexion_arm(const nm_dyn *d, int i, int j);

/* set joint_preload so that, in the current body states, the loads of the joints, ligaments and
 * muscles on every body in free_mask sum to zero (external loads and gravity left out): the
 * joints carry the muscles' resting tension and a posture's ligament pre-tension, and the neck
 * does not move before the test begins. Solved along the chain from the head down (each joint
 * balances everything above it); evaluates the forces (src/dyn/hold.c). Returns the largest
 * residual load (N or N m) after. */
double nm_dyn_hold_pose(nm_dyn *d, unsigned free_mask);

/* kinetic energy of the bodies flagged in `free_mask` plus the elastic energy of all elements */
double nm_dyn_energy(const nm_dyn *d, unsigned free_mask);

/* the analytic Jacobian of the equations of motion, in blocks per body (nm_dyn_jacobian). A
 * free body's state is 13 numbers r q v w (nm_body_state's order) with r' = v,
 * q' = 1/2 q (x) (0, w) + quat_gain (1 - |q|^2) q, v' = F / m and w' as nm_dyn_body_accel.
 * kin[b]: d(r', q') of body b by its own state (those rows depend on nothing else);
 * acc[b][c]: d(v', w') of body b by body c's state, valid where coupled[b][c] (b == c, or an
 * element joins them), and zero elsewhere. */
typedef struct {
    double kin[NM_NBODY][7][13];
    double acc[NM_NBODY][NM_NBODY][6][13];
    unsigned char coupled[NM_NBODY][NM_NBODY];
    double work[NM_NBODY][NM_NBODY][6][12]; /* scratch: element loads by body variations */
    const unsigned char *want; /* NM_NBODY x NM_NBODY: the body pairs the caller stores (a block
                                  solver's pattern); NULL: every coupled pair. Blocks outside it
                                  are not made (acc there is left undefined, coupled 0) */
} nm_dyn_jac;

/* J at the state of the last nm_dyn_forces, rows and columns of the bodies in free_mask only.
 * External loads (ext_F, ext_T) count as independent of the state. Allocates nothing. */
void nm_dyn_jacobian(const nm_dyn *d, unsigned free_mask, double quat_gain, nm_dyn_jac *J);

/* ---------------------------------------------------------------- muscle activation
 * (src/dyn/activation.c). The excitation u(t) is prescribed, so the first-order activation
 * dynamics da/dt = (u - a) / tau (tau = tau_act while u > a, else tau_deact; the law's constants)
 * are solved exactly once at set-up, piece by piece, and a(t) is a known function of time: no
 * integrator states. A living muscle's activation is a_min + (1 - a_min) a_hat with a_hat the
 * solution from 0 (OpenSim's lower bound); a passive (cadaver) run has every activation 0. */

typedef enum {
    NM_EXCITE_PASSIVE = 0, /* no activation: cadaver-like, the default */
    NM_EXCITE_SCHEME,      /* seed 003: flexors at `level` from `onset` for `duration`, extensors
                              at extensor_ratio x level */
    NM_EXCITE_TABLE        /* a schedule: u(t) per column, a column naming a group or a muscle */
} nm_excite_kind;

typedef struct {
    nm_excite_kind kind;
    double level, onset, duration, extensor_ratio; /* NM_EXCITE_SCHEME; times in s */
    int ncol;              /* NM_EXCITE_TABLE: columns, times and values */
    size_t n;
    double *t;             /* n times, s, non-decreasing (a repeated time makes a step) */
    double *u;             /* n x ncol excitations in [0, 1], piecewise linear in time */
    char (*col)[40];       /* column names: "flexor", "extensor", a muscle, or a muscle without
                              "_L" for both sides */
} nm_excitation;

/* the seed 003 scheme: level 1 (estimated: the seed gives the ratio only), onset 74 ms,
 * duration 100 ms, extensors at 0.7 */
nm_excitation nm_excitation_seed003(void);
/* a schedule from CSV text: a header "time_ms" (or "time_s") and column names, then rows of
 * numbers; '#' lines are comments. Errors name the file and the line. */
nm_status nm_excitation_parse(const char *text, size_t len, const char *file, nm_excitation *ex,
                              nm_error *err);
void nm_excitation_free(nm_excitation *ex);

/* one piece of an activation history: u linear, tau fixed */
typedef struct {
    double t, a, u, du, tau; /* start time, a_hat and u there, du/dt, time constant */
} nm_act_piece;

typedef struct {
    int nmus, ncol;
    int passive;           /* every activation 0 */
    double a_min;
    int *col;              /* nmus: the column of each muscle */
    int *npiece;           /* ncol */
    nm_act_piece **piece;  /* ncol arrays of pieces, from t0 */
    double t0;
} nm_activation;

/* a(t) of every muscle of m under excitation ex from t0 (a_hat(t0) = 0) to t1 */
nm_status nm_activation_build(nm_activation *act, const nm_model *m, const nm_excitation *ex,
                              double t0, double t1, nm_error *err);
void nm_activation_free(nm_activation *act);
/* every muscle's activation at time t into a (nmus numbers); allocates nothing */
void nm_activation_eval(const nm_activation *act, double t, double *a);
/* the activation of muscle i at t */
double nm_activation_at(const nm_activation *act, int i, double t);

#endif
