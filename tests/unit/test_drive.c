/* The drive (src/drive) and the sled frame: a simulation in the decelerating sled frame equals
 * the inertial one seen from the sled; the sled's acceleration is recovered from T1 channels;
 * and on a real NBDL test the sled's deceleration is what flexes the head.
 *
 * The drive modes t1-head and t1-neckload against mode t1: the head motion of a t1-mode run,
 * prescribed, and the upper-neck load of that run, written as J211 channels and applied to C1,
 * must both reproduce the run's C1-C7 (the latter proves the sign convention: the flipped
 * moment does not); a sensor-type head's drift is fitted over the pre-event samples; the
 * missing channels of a mode are named. */
#include <math.h>

#include "dyn/rigid.h"
#include "neckmon/drive.h"
#include "neckmon/io.h"
#include "nm_test.h"

#define PI 3.14159265358979323846
#define G 9.80665

// a channel with a role (its name too) and samples y[0..n-1] from t0 added to set, unfiltered
static void add_samples(nm_chset *set, const char *role, const char *unit, size_t n, double t0,
                        double dt, const double *y)
{
    nm_test_add_samples(set, role, NULL, role, unit, t0, dt, n, 0, y);
}

// a channel with a role and samples f(t0 + i dt) added to set
static void add_role_from(nm_chset *set, const char *role, const char *unit, size_t n, double t0,
                          double dt, double (*f)(double t))
{
    double *y = malloc(n * sizeof *y);
    assert_non_null(y);
    for (size_t i = 0; i < n; i++)
        y[i] = f(t0 + (double)i * dt);
    add_samples(set, role, unit, n, t0, dt, y);
    free(y);
}

// the same from t = 0
static void add_role(nm_chset *set, const char *role, const char *unit, size_t n, double dt,
                     double (*f)(double t))
{
    add_role_from(set, role, unit, n, 0.0, dt, f);
}

/* a 10 g, 100 ms half-sine sled deceleration, and T1 moving relative to the sled by
 * 20 mm (1 - cos(2 pi t / 0.3)) forward */
static double sled_a(double t) { return t <= 0.1 ? -10 * G * sin(PI * t / 0.1) : 0.0; }
static double rel_x(double t) { return 0.02 * (1 - cos(2 * PI * t / 0.3)); }
static double rel_ax(double t) { return 0.02 * pow(2 * PI / 0.3, 2) * cos(2 * PI * t / 0.3); }
static double t1_ax(double t) { return sled_a(t) + rel_ax(t); }
static double zero(double t) { (void)t; return 0.0; }

// the channel body.axis ("t1", "ax": t1.ax) from t0, samples f(t0 + i dt)
static void add_axis(nm_chset *set, const char *body, const char *axis, const char *unit, size_t n,
                     double t0, double dt, double (*f)(double t))
{
    char role[NM_ROLE_LEN];
    snprintf(role, sizeof role, "%s.%s", body, axis);
    add_role_from(set, role, unit, n, t0, dt, f);
}

// sensor-type channels of a sagittal motion of body from t0: ax(t), no az, no wy
static void add_sensors(nm_chset *set, const char *body, size_t n, double t0, double dt,
                        double (*ax)(double t))
{
    add_axis(set, body, "ax", "m/s^2", n, t0, dt, ax);
    add_axis(set, body, "az", "m/s^2", n, t0, dt, zero);
    add_axis(set, body, "wy", "rad/s", n, t0, dt, zero);
}

// film-type channels of a sagittal motion of body from t = 0 (relative to the sled): x(t), no z,
// no ry
static void add_film(nm_chset *set, const char *body, size_t n, double dt, double (*x)(double t))
{
    add_axis(set, body, "x", "m", n, 0.0, dt, x);
    add_axis(set, body, "z", "m", n, 0.0, dt, zero);
    add_axis(set, body, "ry", "rad", n, 0.0, dt, zero);
}

/* ---- the deck and what a test of it leaves to free (cmocka setup/teardown) ---- */

typedef struct {
    nm_model *m;         /* neckmodel/male50.json */
    nm_chset set;        /* the test's channels; the mode comparisons: the pulse's T1 channels */
    nm_drive_result ref; /* the mode comparisons: the t1-mode run of set */
} deck;

// the deck, loaded, with no channels and no reference run
static int deck_setup(void **state)
{
    deck *f = calloc(1, sizeof *f);
    nm_error err;
    if (!f)
        return -1;
    *state = f;
    nm_chset_init(&f->set);
    return nm_model_load("neckmodel/male50.json", &f->m, &err) == NM_OK ? 0 : -1;
}

static int deck_teardown(void **state)
{
    deck *f = *state;
    nm_drive_result_free(&f->ref);
    nm_chset_free(&f->set);
    nm_model_free(f->m);
    free(f);
    return 0;
}

// the NBDL 12 g test 1607 (film-type T1 and head, a sled channel) into set
static void read_nbdl_1607(nm_chset *set)
{
    nm_error err;
    nm_assert_ok(nm_read_channels("dummy_inputs/csv/NBDL_12g_1607.csv", NULL, set, &err), &err);
}

// the drive of set with the default options but for the mode; its status (r filled whatever it is)
static nm_status drive_defaults_in(const nm_model *m, const nm_chset *set, nm_drive_mode mode,
                                   nm_drive_result *r, nm_error *err)
{
    nm_drive_options o;
    nm_drive_defaults(&o);
    o.mode = mode;
    return nm_drive_run(m, set, &o, NULL, NULL, r, err);
}

static void test_sled_acceleration_from_t1_accelerometer_and_film(void **state)
{
    (void)state;
    nm_chset set;
    nm_chset_init(&set);
    size_t n = 601;
    double dt = 0.0005;
    add_film(&set, "t1", n, dt, rel_x);
    nm_trajectory tr;
    nm_frame_accel fa;
    nm_error err;
    nm_assert_ok(nm_kin_from_channels(&tr, &set, "t1", NULL, 60, &err), &err);
    assert_int_equal(tr.film, 1);
    // film without an accelerometer: no sled acceleration to be had
    nm_assert_ok(nm_kin_frame_accel(&fa, &tr, &set, "t1", 60, &err), &err);
    assert_int_equal(fa.n, 0);
    add_role(&set, "t1.ax", "m/s^2", n, dt, t1_ax);
    nm_assert_ok(nm_kin_frame_accel(&fa, &tr, &set, "t1", 60, &err), &err);
    assert_int_equal(fa.n, n);
    assert_non_null(strstr(fa.source, "estimated"));
    // inside the record (away from the filter's start-up) the sled pulse comes back: CFC 60
    // rounds the half-sine's kinks at 0 and 100 ms by a few m/s^2
    double worst = 0, a[3];
    for (double t = 0.01; t < 0.29; t += 0.0005) {
        nm_kin_frame_accel_eval(&fa, t, a);
        if (fabs(t - 0.1) > 0.01)
            worst = fmax(worst, fabs(a[0] - sled_a(t)));
        nm_assert_near(a[1], 0, 0);
        nm_assert_near(a[2], 0, 0);
    }
    assert_true(worst < 0.02 * 10 * G);
    nm_frame_accel_free(&fa);
    // a sled channel wins over the estimate
    add_role(&set, "sled.ax", "m/s^2", n, dt, sled_a);
    nm_assert_ok(nm_kin_frame_accel(&fa, &tr, &set, "t1", 0, &err), &err);
    assert_non_null(strstr(fa.source, "sled acceleration channels"));
    for (size_t i = 0; i < n; i++)
        nm_assert_near(fa.a[3 * i], sled_a((double)i * dt), 1e-12);
    nm_frame_accel_free(&fa);
    nm_trajectory_free(&tr);
    nm_chset_free(&set);
}

/* the same pulse twice: T1 prescribed by the half-sine in the inertial frame, and T1 fixed in a
 * frame accelerating by the half-sine; the head seen from T1 must move the same */
typedef struct {
    double pitch[61], dx[61], dz[61];
} rel_path;

static nm_status record_rel(void *ctx, size_t k, double t, const nm_dyn *d)
{
    (void)t;
    rel_path *p = ctx;
    const nm_body_state *h = &d->bs[NM_BODY_HEAD], *b = &d->bs[NM_BODY_T1];
    double qi[4] = {b->q[0], -b->q[1], -b->q[2], -b->q[3]};
    // relative pitch of a sagittal motion: 2 atan2(q_y, q_w) of q_T1^-1 q_head
    double w = qi[0] * h->q[0] - qi[1] * h->q[1] - qi[2] * h->q[2] - qi[3] * h->q[3];
    double y = qi[0] * h->q[2] - qi[1] * h->q[3] + qi[2] * h->q[0] + qi[3] * h->q[1];
    p->pitch[k] = 2 * atan2(y, w);
    p->dx[k] = h->r[0] - b->r[0];
    p->dz[k] = h->r[2] - b->r[2];
    return NM_OK;
}

static nm_status sled_frame_accel(void *ctx, double t, double a[3])
{
    const nm_halfsine *hs = ctx;
    a[0] = t <= hs->duration ? -hs->peak * sin(PI * t / hs->duration) : 0.0;
    a[1] = a[2] = 0;
    return NM_OK;
}

static void run_pulse(const nm_model *m, int in_sled_frame, rel_path *p)
{
    static const nm_halfsine hs = {12 * G, 0.1};
    nm_sim_options o = nm_sim_defaults();
    o.rtol = 1e-8;
    nm_sim *sim;
    nm_error err;
    nm_assert_ok(nm_sim_create(m, &o, &sim, &err), &err);
    if (in_sled_frame) {
        nm_sim_fix(sim, NM_BODY_T1);
        nm_sim_frame(sim, sled_frame_accel, (void *)&hs);
    } else {
        nm_sim_prescribe(sim, NM_BODY_T1, (nm_motion){nm_kin_halfsine_motion, (void *)&hs});
    }
    double t_out[61];
    for (int k = 0; k < 61; k++)
        t_out[k] = 0.005 * k;
    nm_assert_ok(nm_sim_reset(sim, 0, &err), &err);
    nm_assert_ok(nm_sim_run(sim, t_out, 61, record_rel, p, &err), &err);
    nm_sim_free(sim);
}

static void test_sled_frame_equals_inertial_frame_seen_from_t1(void **state)
{
    const deck *f = *state;
    rel_path a, b;
    run_pulse(f->m, 0, &a);
    run_pulse(f->m, 1, &b);
    double peak = 0;
    for (int k = 0; k < 61; k++) {
        nm_assert_near(b.pitch[k], a.pitch[k], 1e-4);
        nm_assert_near(b.dx[k], a.dx[k], 1e-5);
        nm_assert_near(b.dz[k], a.dz[k], 1e-5);
        peak = fmin(peak, a.pitch[k]);
    }
    assert_true(peak < -20 * PI / 180); // the pulse flexes the head: the comparison is not empty
}

// NBDL 12 g test 1607: without the sled's deceleration the passive head flexes little; with it
// (estimated from the T1 accelerometer) it flexes far, as a passive neck in a 12 g pulse must
static double head_min_pitch(const nm_drive_result *r)
{
    double p = 0;
    for (size_t k = 0; k < r->rec.n; k++)
        p = fmin(p, nm_run_head_pitch(&r->rec, k));
    return p * 180 / PI;
}

static void test_nbdl_head_flexes_with_the_sled_deceleration(void **state)
{
    deck *f = *state;
    nm_error err;
    read_nbdl_1607(&f->set);
    nm_drive_options o;
    nm_drive_defaults(&o);
    nm_drive_result with, without;
    nm_assert_ok(nm_drive_run(f->m, &f->set, &o, NULL, NULL, &with, &err), &err);
    assert_true(with.frame.n > 0);
    assert_non_null(strstr(with.notes, "sled acceleration estimated"));
    o.sled_frame = 0;
    nm_assert_ok(nm_drive_run(f->m, &f->set, &o, NULL, NULL, &without, &err), &err);
    assert_int_equal(without.frame.n, 0);
    assert_non_null(strstr(without.notes, "treated as inertial"));
    double f_with = head_min_pitch(&with), f_without = head_min_pitch(&without);
    print_message("head pitch relative to T1, peak flexion: %.1f deg with the sled frame, %.1f "
                  "deg without\n", f_with, f_without);
    assert_true(f_with < -60);
    assert_true(f_without > -40);
    assert_int_equal(with.rec.n, 599);
    nm_drive_result_free(&with);
    nm_drive_result_free(&without);
}

static void test_missing_t1_channels_are_named(void **state)
{
    deck *f = *state;
    nm_error err;
    add_role(&f->set, "head.ax", "m/s^2", 100, 0.001, zero);
    nm_drive_result r;
    assert_int_equal(drive_defaults_in(f->m, &f->set, NM_DRIVE_T1, &r, &err), NM_ERR_INPUT);
    assert_non_null(strstr(err.msg, "t1.ax"));
    assert_non_null(strstr(err.msg, "t1.ry"));
    nm_drive_result_free(&r);
}

// ---------------------------------------------------------------- t1-head and t1-neckload

/* the pulse of the mode comparisons: T1 from sensors (inertial, no rotation), an 8 g, 100 ms
 * half-sine deceleration along x from t = 0, sampled at 10 kHz (a crash-data rate) */
#define CMP_DT 1e-4
#define CMP_N 2001 /* 0 to 200 ms */
#define BODY_C1 (NM_BODY_HEAD - 1)

static double cmp_ax(double t) { return t >= 0 && t <= 0.1 ? -8 * G * sin(PI * t / 0.1) : 0.0; }

// the T1 channels of the pulse, n samples of dt from t0
static void t1_pulse(nm_chset *set, size_t n, double t0, double dt)
{
    add_sensors(set, "t1", n, t0, dt, cmp_ax);
}

/* the drive of set in a mode, the other options default (D: the load cell's condyle offset)
 * but for the muscles: off, a ligamentous neck, whose head loads the neck only through the
 * joints and ligaments (in t1-neckload the muscles attached to the head go with it, so a t1 run
 * with them would load the lower spine directly where the headless neck cannot) */
static void drive_mode(const nm_model *m, const nm_chset *set, nm_drive_mode mode, double D,
                       nm_drive_result *r)
{
    nm_drive_options o;
    nm_drive_defaults(&o);
    o.mode = mode;
    o.condyle_offset_m = D;
    o.sim.dyn.muscles = 0;
    nm_error err;
    nm_assert_ok(nm_drive_run(m, set, &o, NULL, NULL, r, &err), &err);
}

/* the elements' loads at sample k of a t1-mode record (every body's state from it; T1 inertial,
 * gravity off, so the head carries the neck's load only): the wrench the neck exerts on the
 * head, and the head CG's acceleration in head axes. at_c1 0: the wrench as J211 gives it (head
 * axes, the moment about the head's condyle point); 1: in C1's axes about C1's condyle point
 * (the C0-C1 joint centre on C1), as t1-neckload takes its channels */
static void neck_on_head(nm_dyn *d, const nm_run_record *r, size_t k, int at_c1, double f[3],
                         double mo[3], double acc[3])
{
    for (int b = 0; b < NM_NBODY; b++) {
        nm_body_state *s = &d->bs[b];
        memcpy(s->r, &r->pos[(k * NM_NBODY + b) * 3], sizeof s->r);
        memcpy(s->q, &r->quat[(k * NM_NBODY + b) * 4], sizeof s->q);
        memcpy(s->v, &r->vel[(k * NM_NBODY + b) * 3], sizeof s->v);
        memcpy(s->w, &r->angvel[(k * NM_NBODY + b) * 3], sizeof s->w);
    }
    nm_dyn_forces(d);
    const double *Rh = d->R[NM_BODY_HEAD], *F = d->F[NM_BODY_HEAD], *T = d->T[NM_BODY_HEAD];
    const double *R = at_c1 ? d->R[BODY_C1] : Rh;
    double x[3], arm[3], rxF[3], M[3], a[3];
    if (at_c1) { // the joint under the head is the last one, C0-C1
        m3_mul_v(R, d->m->joint[NM_NJOINT - 1].centre_lower, arm);
        v3_add(d->bs[BODY_C1].r, arm, x);
    } else {
        m3_mul_v(Rh, d->m->condyle_head, arm);
        v3_add(d->bs[NM_BODY_HEAD].r, arm, x);
    }
    v3_sub(x, d->bs[NM_BODY_HEAD].r, arm); // head CoM to the point
    v3_cross(arm, F, rxF);
    for (int i = 0; i < 3; i++) {
        M[i] = T[i] - rxF[i]; // the torque about the CoM moved to the point
        a[i] = F[i] / d->m->body[NM_BODY_HEAD].mass;
    }
    m3_tmul_v(R, F, f);
    m3_tmul_v(R, M, mo);
    m3_tmul_v(Rh, a, acc);
}

/* neck_on_head (at_c1) at every sample k of a t1-mode run, with the run's own elements: nine
 * numbers a sample, the wrench f and mo at 9 k and 9 k + 3, the head's acceleration at 9 k + 6
 * (freed by the caller) */
static double *neck_on_head_per_sample(const nm_model *m, const nm_drive_result *ref, int at_c1)
{
    const nm_run_record *r = &ref->rec;
    nm_dyn d;
    nm_error err;
    nm_assert_ok(nm_dyn_init(&d, m, &ref->opt.dyn, &err), &err);
    double *w = malloc(9 * r->n * sizeof *w);
    assert_non_null(w);
    for (size_t k = 0; k < r->n; k++)
        neck_on_head(&d, r, k, at_c1, w + 9 * k, w + 9 * k + 3, w + 9 * k + 6);
    nm_dyn_free(&d);
    return w;
}

/* the head's channels of a t1-mode run: CG accelerations (head axes) and angular rates, as a
 * head accelerometer and rate sensor pack would give them */
static void add_head_sensors(const nm_model *m, const nm_drive_result *ref, nm_chset *set)
{
    static const char *ACC[3] = {"head.ax", "head.ay", "head.az"}, *W[3] = {"head.wx", "head.wy", "head.wz"};
    const nm_run_record *r = &ref->rec;
    double *w = neck_on_head_per_sample(m, ref, 0), *y = malloc(2 * r->n * sizeof *y);
    for (int i = 0; i < 3; i++) {
        for (size_t k = 0; k < r->n; k++) {
            y[k] = w[9 * k + 6 + i];
            y[r->n + k] = r->angvel[(k * NM_NBODY + NM_BODY_HEAD) * 3 + i];
        }
        add_samples(set, ACC[i], "m/s^2", r->n, r->t[0], CMP_DT, y);
        add_samples(set, W[i], "rad/s", r->n, r->t[0], CMP_DT, y + r->n);
    }
    free(y);
    free(w);
}

/* the upper-neck load of a t1-mode run as neckup channels (at_c1 as neck_on_head), read by a
 * load cell D above the condyles (M_P = M_C + D e_z x F), the moments times moment_sign;
 * unfiltered (cfc 0) */
static void add_neckup(const nm_model *m, const nm_drive_result *ref, int at_c1, double D,
                       double moment_sign, nm_chset *set)
{
    static const char *ROLE[6] = {"neckup.fx", "neckup.fy", "neckup.fz",
                                  "neckup.mx", "neckup.my", "neckup.mz"};
    const nm_run_record *r = &ref->rec;
    double *w = neck_on_head_per_sample(m, ref, at_c1), *y = malloc(6 * r->n * sizeof *y);
    for (size_t k = 0; k < r->n; k++) {
        const double *f = w + 9 * k, *mo = w + 9 * k + 3;
        double mp[3] = {mo[0] - D * f[1], mo[1] + D * f[0], mo[2]};
        for (int i = 0; i < 3; i++) {
            y[i * r->n + k] = f[i];
            y[(3 + i) * r->n + k] = moment_sign * mp[i];
        }
    }
    for (int i = 0; i < 6; i++)
        add_samples(set, ROLE[i], i < 3 ? "N" : "N m", r->n, r->t[0], CMP_DT, y + i * r->n);
    free(y);
    free(w);
}

// pitch of body b at sample k (a sagittal motion): 2 atan2(q_y, q_w), degrees
static double pitch_deg(const nm_run_record *r, size_t k, int b)
{
    const double *q = &r->quat[(k * NM_NBODY + b) * 4];
    return 2 * atan2(q[2], q[0]) * 180 / PI;
}

typedef struct {
    double pitch_deg, pos_mm; /* largest differences over C1-C7 */
    double c1_pitch_deg;      /* largest difference of C1's pitch */
    double c1_peak_deg;       /* C1's largest pitch in the reference */
} neck_diff;

// C1-C7 of record b against reference a (the same output times)
static neck_diff compare_necks(const nm_run_record *a, const nm_run_record *b)
{
    neck_diff e = {0, 0, 0, 0};
    assert_int_equal(b->n, a->n);
    for (size_t k = 0; k < a->n; k++)
        for (int body = 1; body <= BODY_C1; body++) {
            double dp = fabs(pitch_deg(b, k, body) - pitch_deg(a, k, body)), dx[3];
            v3_sub(&b->pos[(k * NM_NBODY + body) * 3], &a->pos[(k * NM_NBODY + body) * 3], dx);
            e.pitch_deg = fmax(e.pitch_deg, dp);
            e.pos_mm = fmax(e.pos_mm, 1e3 * v3_norm(dx));
            if (body == BODY_C1) {
                e.c1_pitch_deg = fmax(e.c1_pitch_deg, dp);
                e.c1_peak_deg = fmax(e.c1_peak_deg, fabs(pitch_deg(a, k, body)));
            }
        }
    return e;
}

// the t1-mode reference of the mode comparisons: the pulse's T1 channels into f->set, and the run
static void t1_reference(deck *f)
{
    t1_pulse(&f->set, CMP_N, 0.0, CMP_DT);
    drive_mode(f->m, &f->set, NM_DRIVE_T1, 0, &f->ref);
}

// the deck and the reference (a failed drive fails the test)
static int reference_setup(void **state)
{
    if (deck_setup(state) != 0)
        return -1;
    t1_reference(*state);
    return 0;
}

// the deck with its C0-C2 ligaments (alar, apical, TM) slack, and the reference in it
static int slack_c0_c2_reference_setup(void **state)
{
    if (deck_setup(state) != 0)
        return -1;
    deck *f = *state;
    for (int i = 0; i < f->m->nlig; i++)
        if (f->m->lig[i].body_b == NM_BODY_HEAD && f->m->lig[i].body_a != BODY_C1)
            f->m->lig[i].area = f->m->lig[i].damping = 0;
    t1_reference(f);
    return 0;
}

static void test_t1_head_with_the_head_motion_of_a_t1_run_reproduces_its_neck(void **state)
{
    deck *f = *state;
    const nm_drive_result *ref = &f->ref;
    nm_drive_result hd;
    add_head_sensors(f->m, ref, &f->set);
    drive_mode(f->m, &f->set, NM_DRIVE_T1_HEAD, 0, &hd);
    assert_true(hd.head.n > 0 && !hd.head.film);
    double head_mm = 0;
    for (size_t k = 0; k < ref->rec.n; k++) {
        double dx[3];
        v3_sub(&hd.rec.pos[(k * NM_NBODY + NM_BODY_HEAD) * 3],
               &ref->rec.pos[(k * NM_NBODY + NM_BODY_HEAD) * 3], dx);
        head_mm = fmax(head_mm, 1e3 * v3_norm(dx));
    }
    neck_diff e = compare_necks(&ref->rec, &hd.rec);
    print_message("t1-head against t1: head path within %.4f mm; C1-C7 within %.4f deg and %.4f mm "
                  "(C1 %.4f deg of a %.1f deg peak)\n", head_mm, e.pitch_deg, e.pos_mm,
                  e.c1_pitch_deg, e.c1_peak_deg);
    assert_true(e.c1_peak_deg > 10); // the neck moved: the comparison is not empty
    assert_true(head_mm < 0.05);
    assert_true(e.pitch_deg < 0.05);
    assert_true(e.pos_mm < 0.05);
    assert_non_null(strstr(hd.notes, "not drift-corrected")); // sensors, no pre-event samples
    nm_drive_result_free(&hd);
}

/* t1-neckload driven by the pulse's T1 channels and the neck load of the reference run (as
 * add_neckup: at_c1, D, moment_sign; the drive told D) against that run; the run kept in keep
 * unless NULL */
static neck_diff neckload_against(const deck *f, int at_c1, double D, double moment_sign,
                                  nm_drive_result *keep)
{
    nm_chset set;
    nm_error err;
    nm_assert_ok(nm_chset_copy(&set, &f->set, &err), &err);
    add_neckup(f->m, &f->ref, at_c1, D, moment_sign, &set);
    nm_drive_result r;
    drive_mode(f->m, &set, NM_DRIVE_T1_NECKLOAD, D, &r);
    neck_diff e = compare_necks(&f->ref.rec, &r.rec);
    if (keep)
        *keep = r;
    else
        nm_drive_result_free(&r);
    nm_chset_free(&set);
    return e;
}

/* the mechanics of t1-neckload, exactly: in a deck whose C0-C2 ligaments are slack (all of the
 * head's load on the neck then acts on C1; slack_c0_c2_reference_setup), the load of a t1-mode
 * run written in t1-neckload's own terms (C1's axes, about C1's condyle point; unfiltered, so the
 * drive filters it at CFC 600) drives C1-C7 of the headless neck along the run's path; with the
 * moments' sign flipped it does not; read by a load cell 17.78 mm above the condyles and reduced
 * with D it matches again */
static void test_t1_neckload_with_the_load_a_head_puts_on_c1_reproduces_the_t1_run(void **state)
{
    const double D = 0.01778; // the Hybrid III's condyle offset (FMVSS 208 S6.6)
    const deck *f = *state;
    const nm_model *m = f->m;
    nm_drive_result nl;
    neck_diff e = neckload_against(f, 1, 0, 1, &nl);
    neck_diff ef = neckload_against(f, 1, 0, -1, NULL);
    neck_diff eo = neckload_against(f, 1, D, 1, NULL);
    print_message("t1-neckload against t1, the head loading C1 only: C1 pitch within %.4f deg of "
                  "a %.1f deg peak, C1-C7 within %.4f deg and %.4f mm; moments flipped: C1 off by "
                  "%.1f deg; load cell %.2f mm above the condyles: C1 within %.4f deg\n",
                  e.c1_pitch_deg, e.c1_peak_deg, e.pitch_deg, e.pos_mm, ef.c1_pitch_deg, 1e3 * D,
                  eo.c1_pitch_deg);
    assert_true(e.c1_peak_deg > 10); // the neck moved: the comparison is not empty
    assert_true(e.pitch_deg < 0.02);
    assert_true(e.pos_mm < 0.02);
    assert_true(ef.c1_pitch_deg > 50);
    assert_true(eo.pitch_deg < 0.02);
    assert_non_null(strstr(nl.notes, "filtered at CFC 600"));
    // no head in the record: its pose and the elements attached to it are NaN, the rest not
    assert_true(isnan(nl.rec.pos[(5 * NM_NBODY + NM_BODY_HEAD) * 3]));
    assert_true(isnan(nm_run_head_pitch(&nl.rec, 5)));
    for (int i = 0; i < m->nlig; i++) {
        int on_head = m->lig[i].body_a == NM_BODY_HEAD || m->lig[i].body_b == NM_BODY_HEAD;
        assert_int_equal(isnan(nl.rec.strain[5 * (size_t)m->nlig + (size_t)i]) != 0, on_head);
    }
    nm_drive_result_free(&nl);
}

/* the sign convention on the whole deck: the upper-neck load of a t1-mode run as a J211 load
 * cell in the head would read it (head axes, about the head's condyles) drives the headless neck
 * close to the run, the flipped moment far from it. The gap left is what the headless mode
 * leaves out (the test above shows the mechanics exact): the C0-C2 ligaments (alar, apical, TM)
 * carry up to 530 N of the head's load straight to C2, which now passes through C1 (2.5 deg of
 * C1 pitch); the load cell's axes are taken as C1's while C0-C1 flexes 16 deg (0.9 deg); and the
 * moment is applied about C1's condyle point, off the head's by the C0-C1 joint's deflection */
static void test_t1_neckload_with_the_j211_load_of_a_t1_run_follows_it_flipped_does_not(void **state)
{
    const deck *f = *state;
    neck_diff e = neckload_against(f, 0, 0, 1, NULL);
    neck_diff ef = neckload_against(f, 0, 0, -1, NULL);
    print_message("t1-neckload against t1, J211 channels: C1 pitch within %.2f deg of a %.1f deg "
                  "peak, C1-C7 within %.2f mm; moments flipped: C1 off by %.1f deg, C1-C7 by "
                  "%.1f mm\n", e.c1_pitch_deg, e.c1_peak_deg, e.pos_mm, ef.c1_pitch_deg, ef.pos_mm);
    assert_true(e.c1_pitch_deg < 0.06 * e.c1_peak_deg);
    assert_true(e.pos_mm < 6);
    assert_true(ef.c1_pitch_deg > 20 * e.c1_pitch_deg);
    assert_true(ef.pos_mm > 10 * e.pos_mm);
}

/* the wrench's direction on its own: a J211 tension (+Fz, the neck pulling the head down) pulls
 * C1 up toward the head, a J211 flexion moment (+My) turns C1 nose-down (flexion), both in C1's
 * axes as C1 turns, the force acting at the condyles */
static void test_neckload_tension_and_flexion_act_on_c1_as_the_head_would(void **state)
{
    const nm_model *m = ((const deck *)*state)->m;
    nm_error err;
    nm_dyn d;
    nm_assert_ok(nm_dyn_init(&d, m, NULL, &err), &err);
    double f[6] = {0, 0, 100, 0, 0, 100}, mo[6] = {0, 10, 0, 0, 10, 0};
    nm_neckload nl = {2, 0.0, 1.0, f, mo, BODY_C1, {0.012, 0, -0.013}};
    for (int turn = 0; turn < 2; turn++) {
        double a = turn ? 30 * PI / 180 : 0, R[9], fw[3], arm[3], c[3], F[3], T[3];
        double q[4] = {cos(a / 2), 0, sin(a / 2), 0};
        memcpy(d.bs[BODY_C1].q, q, sizeof q);
        nm_assert_ok(nm_neckload_eval(&nl, 0.5, &d, F, T), &err);
        quat_to_mat(q, R);
        m3_mul_v(R, f, fw);
        m3_mul_v(R, nl.point, arm);
        for (int k = 0; k < 3; k++)
            nm_assert_near(F[k], -fw[k], 1e-12);
        v3_cross(arm, F, c);
        nm_assert_near(T[1], -10 + c[1], 1e-12); // the moment about y is turned by y alone
        if (!turn) {
            nm_assert_near(F[2], -100, 1e-12); // up (SAE z down)
            assert_true(T[1] - c[1] < 0);      // nose-down: flexion
        }
    }
    nm_dyn_free(&d);
}

/* a sensor-type head moving with T1 but for an accelerometer offset: fitted over 50 ms of
 * pre-event samples, the drift is removed; without pre-event samples it is said to stay, and a
 * head driven beyond the neck's reach is warned of */
static double head_bias;
static double biased_ax(double t) { return cmp_ax(t) + head_bias; }

static void drift_run(const nm_model *m, double t0, double bias, nm_drive_result *r)
{
    const double dt = 5e-4;
    size_t n = (size_t)llround((0.25 - t0) / dt) + 1;
    nm_chset set;
    nm_chset_init(&set);
    t1_pulse(&set, n, t0, dt);
    head_bias = bias;
    add_sensors(&set, "head", n, t0, dt, biased_ax);
    drive_mode(m, &set, NM_DRIVE_T1_HEAD, 0, r);
    nm_chset_free(&set);
}

// the head CoM's largest displacement from its T1-rigid neutral place over a run, m
static double head_off_neutral(const nm_model *m, const nm_run_record *r)
{
    double worst = 0, d0[3];
    v3_sub(m->body[NM_BODY_HEAD].com0, m->body[NM_BODY_T1].com0, d0);
    for (size_t k = 0; k < r->n; k++) {
        double d[3];
        v3_sub(&r->pos[(k * NM_NBODY + NM_BODY_HEAD) * 3], &r->pos[(k * NM_NBODY + NM_BODY_T1) * 3], d);
        v3_sub(d, d0, d);
        worst = fmax(worst, v3_norm(d));
    }
    return worst;
}

static void test_t1_head_sensor_drift_is_fitted_over_the_pre_event_samples(void **state)
{
    const deck *f = *state;
    const nm_model *m = f->m;
    nm_drive_result r;
    drift_run(m, -0.05, 0.5, &r); // 0.5 m/s^2 for 300 ms: 22.5 mm
    double left = head_off_neutral(m, &r.rec);
    print_message("drift: corrected by %.2f mm, %.4f mm left\n", 1e3 * r.head_drift_m, 1e3 * left);
    nm_assert_near(r.head_drift_m, 0.5 * 0.5 * 0.3 * 0.3, 1e-4);
    assert_true(left < 1e-4);
    assert_non_null(strstr(r.notes, "pre-event samples (t < 0, where nothing moves) and removed"));
    assert_null(strstr(r.notes, "warning"));
    nm_drive_result_free(&r);
    drift_run(m, 0.0, 0.5, &r); // no pre-event samples: 15.6 mm of drift stay
    nm_assert_near(r.head_drift_m, 0, 0);
    nm_assert_near(head_off_neutral(m, &r.rec), 0.5 * 0.5 * 0.25 * 0.25, 1e-4);
    assert_non_null(strstr(r.notes, "not drift-corrected"));
    nm_drive_result_free(&r);
    drift_run(m, 0.0, 20.0, &r); // 625 mm: far beyond the neck's reach
    assert_non_null(strstr(r.notes, "warning: the prescribed head CoM"));
    assert_non_null(strstr(r.notes, "more than the neck can reach"));
    nm_drive_result_free(&r);
}

/* a head moving with T1, given in the other frame than T1: sensor-type (inertial) with a
 * film-type T1 (relative to the sled, whose deceleration is estimated from t1.ax), and film-type
 * (relative to the sled) with a sensor-type T1 and a sled channel; moved by the sled's motion
 * (1.5 m by 300 ms), it stays at its neutral place relative to T1: within 5 mm with the
 * estimated sled deceleration (CFC 60 rounds the pulse's kinks, integrated twice), within
 * 0.5 mm with the sled channel */
static void test_t1_head_of_the_other_kind_is_moved_by_the_sled(void **state)
{
    const deck *f = *state;
    const nm_model *m = f->m;
    const size_t n = 601;
    const double dt = 0.0005;
    nm_drive_result r;
    nm_chset a, b;
    nm_chset_init(&a);
    add_film(&a, "t1", n, dt, rel_x);
    add_role(&a, "t1.ax", "m/s^2", n, dt, t1_ax);
    add_sensors(&a, "head", n, 0.0, dt, t1_ax);
    drive_mode(m, &a, NM_DRIVE_T1_HEAD, 0, &r);
    double off_a = head_off_neutral(m, &r.rec);
    assert_true(r.t1.film && !r.head.film && r.frame.n > 0);
    assert_non_null(strstr(r.notes, "moved into the sled frame"));
    nm_drive_result_free(&r);
    nm_chset_init(&b);
    add_sensors(&b, "t1", n, 0.0, dt, t1_ax);
    add_role(&b, "sled.ax", "m/s^2", n, dt, sled_a);
    add_film(&b, "head", n, dt, rel_x);
    drive_mode(m, &b, NM_DRIVE_T1_HEAD, 0, &r);
    double off_b = head_off_neutral(m, &r.rec);
    assert_true(!r.t1.film && r.head.film && r.frame.n == 0); // an inertial T1: no sled frame
    assert_non_null(strstr(r.notes, "moved into the inertial frame"));
    nm_drive_result_free(&r);
    print_message("head of the other kind than T1: %.3f mm (sensor head, film T1), %.3f mm (film "
                  "head, sensor T1) off its neutral place\n", 1e3 * off_a, 1e3 * off_b);
    assert_true(off_a < 5e-3);
    assert_true(off_b < 5e-4);
    nm_chset_free(&a);
    nm_chset_free(&b);
}

static void test_missing_head_and_neckload_channels_are_named(void **state)
{
    deck *f = *state;
    nm_error err;
    t1_pulse(&f->set, 201, 0.0, 1e-3);
    add_role(&f->set, "neckup.fx", "N", 201, 1e-3, zero);
    add_role(&f->set, "neckup.fz", "N", 201, 1e-3, zero);
    add_role(&f->set, "head.ry", "rad", 201, 1e-3, zero);
    nm_drive_result r;
    assert_int_equal(drive_defaults_in(f->m, &f->set, NM_DRIVE_T1_NECKLOAD, &r, &err), NM_ERR_INPUT);
    assert_non_null(strstr(err.msg, "mode t1-neckload needs neckup.fx, neckup.fz, neckup.my"));
    assert_non_null(strstr(err.msg, "missing neckup.my"));
    nm_drive_result_free(&r);
    assert_int_equal(drive_defaults_in(f->m, &f->set, NM_DRIVE_T1_HEAD, &r, &err), NM_ERR_INPUT);
    assert_non_null(strstr(err.msg, "mode t1-head needs"));
    assert_non_null(strstr(err.msg, "missing head.ax, head.az, head.wy or head.aly, head.x, head.z"));
    assert_null(strstr(strstr(err.msg, "missing"), "head.ry")); // present: not named missing
    nm_drive_result_free(&r);
}

/* NBDL 12 g test 1607 in t1-head: film-type T1 and head (relative to the sled), the head put at
 * its neutral place relative to T1 at t = 0, and its pitch relative to T1 the measured one */
static void test_nbdl_t1_head_starts_neutral_and_turns_as_measured(void **state)
{
    deck *f = *state;
    const nm_model *m = f->m;
    read_nbdl_1607(&f->set);
    nm_drive_result r;
    drive_mode(m, &f->set, NM_DRIVE_T1_HEAD, 0, &r);
    assert_true(r.head.film && r.t1.film && r.frame.n > 0);
    for (int i = 0; i < 3; i++)
        nm_assert_near(r.rec.pos[NM_BODY_HEAD * 3 + i] - r.rec.pos[NM_BODY_T1 * 3 + i],
                       m->body[NM_BODY_HEAD].com0[i] - m->body[NM_BODY_T1].com0[i], 1e-12);
    const nm_channel *hry = nm_chset_by_role(&f->set, "head.ry"), *try = nm_chset_by_role(&f->set, "t1.ry");
    double worst = 0, peak = 0;
    for (size_t k = 0; k < r.rec.n; k++) {
        double measured = hry->y[k] - try->y[k], model = nm_run_head_pitch(&r.rec, k);
        worst = fmax(worst, fabs(model - measured));
        peak = fmin(peak, model);
    }
    print_message("NBDL 1607 t1-head: head pitch relative to T1 %.1f deg at peak flexion, within "
                  "%.2f deg of the measured (CFC 60 smoothed)\n", peak * 180 / PI, worst * 180 / PI);
    assert_true(peak < -70 * PI / 180);
    assert_true(worst < 0.5 * PI / 180);
    for (size_t k = 0; k < r.rec.n; k++)
        assert_true(isfinite(pitch_deg(&r.rec, k, BODY_C1)));
    assert_non_null(strstr(r.notes, "head-T1 CoM distance ranges"));
    nm_drive_result_free(&r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sled_acceleration_from_t1_accelerometer_and_film),
        cmocka_unit_test_setup_teardown(test_sled_frame_equals_inertial_frame_seen_from_t1, deck_setup, deck_teardown),
        cmocka_unit_test_setup_teardown(test_nbdl_head_flexes_with_the_sled_deceleration, deck_setup, deck_teardown),
        cmocka_unit_test_setup_teardown(test_missing_t1_channels_are_named, deck_setup, deck_teardown),
        cmocka_unit_test_setup_teardown(test_t1_head_with_the_head_motion_of_a_t1_run_reproduces_its_neck, reference_setup, deck_teardown),
        cmocka_unit_test_setup_teardown(test_t1_neckload_with_the_load_a_head_puts_on_c1_reproduces_the_t1_run, slack_c0_c2_reference_setup, deck_teardown),
        cmocka_unit_test_setup_teardown(test_t1_neckload_with_the_j211_load_of_a_t1_run_follows_it_flipped_does_not, reference_setup, deck_teardown),
        cmocka_unit_test_setup_teardown(test_neckload_tension_and_flexion_act_on_c1_as_the_head_would, deck_setup, deck_teardown),
        cmocka_unit_test_setup_teardown(test_t1_head_sensor_drift_is_fitted_over_the_pre_event_samples, deck_setup, deck_teardown),
        cmocka_unit_test_setup_teardown(test_t1_head_of_the_other_kind_is_moved_by_the_sled, deck_setup, deck_teardown),
        cmocka_unit_test_setup_teardown(test_missing_head_and_neckload_channels_are_named, deck_setup, deck_teardown),
        cmocka_unit_test_setup_teardown(test_nbdl_t1_head_starts_neutral_and_turns_as_measured, deck_setup, deck_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
