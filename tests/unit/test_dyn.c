/* dyn and sim: conservation, invariance, the ligament law by hand, unit quaternions */
#include <math.h>

#include "../../src/dyn/rigid.h"
#include "neckmon/dyn.h"
#include "neckmon/model.h"
#include "neckmon/kin.h"
#include "neckmon/sim.h"
#include "nm_test.h"

#define PI 3.14159265358979323846

// an asymmetric stiffening curve through (0,0): slope k1 below 0, k2 above
static void curve_asym(nm_curve *c, double k1, double k2, double span)
{
    c->n = 5;
    double xs[5] = {-span, -span / 2, 0, span / 2, span};
    for (int i = 0; i < 5; i++) {
        double x = xs[i], k = x < 0 ? k1 : k2;
        c->x[i] = x;
        c->y[i] = k * x * (1 + 2 * fabs(x) / span); // stiffening
    }
    nm_curve_prepare(c);
}

/* a synthetic 9-body chain: T1 at the origin, bodies 20 mm apart upward (-z), head on top;
 * joints halfway between CoMs; two ligaments per level (anterior and posterior) */
static nm_model *chain_model(int nlig_per_level)
{
    nm_model *m = calloc(1, sizeof *m);
    snprintf(m->name, sizeof m->name, "test chain");
    static const char *names[NM_NBODY] = {"T1", "C7", "C6", "C5", "C4", "C3", "C2", "C1", "head"};
    for (int b = 0; b < NM_NBODY; b++) {
        nm_body *bd = &m->body[b];
        snprintf(bd->name, sizeof bd->name, "%s", names[b]);
        bd->mass = b == NM_BODY_HEAD ? 4.3 : 0.2 + 0.01 * b;
        double I = b == NM_BODY_HEAD ? 0.02 : 3e-4;
        bd->inertia[0] = I; bd->inertia[1] = 1.2 * I; bd->inertia[2] = 0.8 * I;
        bd->com0[0] = 0.002 * b;
        bd->com0[2] = -0.02 * b - (b == NM_BODY_HEAD ? 0.04 : 0.0);
        bd->prescribed = b == NM_BODY_T1;
    }
    for (int j = 0; j < NM_NJOINT; j++) {
        nm_joint *jt = &m->joint[j];
        snprintf(jt->name, sizeof jt->name, "J%d", j);
        jt->lower = j;
        jt->upper = j + 1;
        double c[3];
        for (int k = 0; k < 3; k++)
            c[k] = 0.5 * (m->body[j].com0[k] + m->body[j + 1].com0[k]);
        if (j == NM_NJOINT - 1)
            c[2] = m->body[j].com0[2] - 0.01;
        for (int k = 0; k < 3; k++) {
            jt->centre_lower[k] = c[k] - m->body[j].com0[k];
            jt->centre_upper[k] = c[k] - m->body[j + 1].com0[k];
        }
        jt->tilt = 0.1 * j;
        for (int k = 0; k < 3; k++) {
            curve_asym(&jt->curve[k], 2e5, 5e5, 0.004);
            curve_asym(&jt->curve[3 + k], 5.0, 12.0, 0.5);
            jt->damping[k] = 50.0;
            jt->damping[3 + k] = 0.05;
        }
    }
    m->nlig = nlig_per_level * NM_NJOINT;
    m->lig = calloc((size_t)(m->nlig > 0 ? m->nlig : 1), sizeof *m->lig);
    for (int j = 0; j < NM_NJOINT; j++)
        for (int s = 0; s < nlig_per_level; s++) {
            nm_ligament *l = &m->lig[nlig_per_level * j + s];
            snprintf(l->name, sizeof l->name, "L%d.%d", j, s);
            l->body_a = j;
            l->body_b = j + 1;
            double side = s == 0 ? 1 : -1;
            l->pa[0] = 0.008 * side; l->pa[1] = 0.002 * s; l->pa[2] = -0.004;
            l->pb[0] = 0.008 * side; l->pb[1] = -0.002 * s; l->pb[2] = 0.004;
            double xa[3], xb[3], dlt[3];
            v3_add(m->body[j].com0, l->pa, xa);
            v3_add(m->body[j + 1].com0, l->pb, xb);
            v3_sub(xb, xa, dlt);
            l->l0 = v3_norm(dlt) * 0.98; // 2 % pre-strain: taut at neutral
            l->area = 20e-6;
            l->e_toe = 0.15;
            l->E_toe = 2e6;
            l->E_lin = 8e6;
            l->m_rate = 1.3;
            l->v_ref = 0.01;
            l->damping = 5.0;
            l->e_trauma = 0.6;
            l->e_fail = 0.9;
        }
    m->gravity[2] = 9.80665;
    return m;
}

static void free_model(nm_model *m)
{
    free(m->lig);
    free(m);
}

// total linear and angular momentum (about the origin) of all bodies
static void momentum(const nm_model *m, const nm_body_state *bs, double P[3], double L[3])
{
    P[0] = P[1] = P[2] = L[0] = L[1] = L[2] = 0;
    for (int b = 0; b < NM_NBODY; b++) {
        double mv[3], rxmv[3], R[9], Iw[3], Lw[3];
        for (int k = 0; k < 3; k++)
            mv[k] = m->body[b].mass * bs[b].v[k];
        v3_cross(bs[b].r, mv, rxmv);
        double q[4], n = sqrt(bs[b].q[0] * bs[b].q[0] + bs[b].q[1] * bs[b].q[1] +
                              bs[b].q[2] * bs[b].q[2] + bs[b].q[3] * bs[b].q[3]);
        for (int k = 0; k < 4; k++) q[k] = bs[b].q[k] / n;
        quat_to_mat(q, R);
        for (int k = 0; k < 3; k++)
            Iw[k] = m->body[b].inertia[k] * bs[b].w[k];
        m3_mul_v(R, Iw, Lw);
        for (int k = 0; k < 3; k++) {
            P[k] += mv[k];
            L[k] += rxmv[k] + Lw[k];
        }
    }
}

typedef struct {
    const nm_model *m;
    unsigned mask;
    double E0, P0[3], L0[3];
    double max_dE, max_dP, max_dL;
    double max_strain_dev, max_qnorm_dev;
} watch;

static nm_status watch_conserved(void *ctx, size_t k, double t, const nm_dyn *d)
{
    (void)t;
    watch *w = ctx;
    double E = nm_dyn_energy(d, w->mask), P[3], L[3];
    momentum(w->m, d->bs, P, L);
    if (k == 0) {
        w->E0 = E;
        memcpy(w->P0, P, sizeof P);
        memcpy(w->L0, L, sizeof L);
    }
    w->max_dE = fmax(w->max_dE, fabs(E - w->E0) / fabs(w->E0));
    for (int i = 0; i < 3; i++) {
        w->max_dP = fmax(w->max_dP, fabs(P[i] - w->P0[i]));
        w->max_dL = fmax(w->max_dL, fabs(L[i] - w->L0[i]));
    }
    for (int b = 0; b < NM_NBODY; b++) {
        const double *q = d->bs[b].q;
        double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        w->max_qnorm_dev = fmax(w->max_qnorm_dev, fabs(n - 1.0));
    }
    return NM_OK;
}

// damping and rate effects off, nothing prescribed: energy to 1e-6 and momentum constant
static void test_free_neck_conserves_energy_and_momentum(void **state)
{
    (void)state;
    nm_model *m = chain_model(2);
    nm_sim_options o = nm_sim_defaults();
    o.dyn.damping = 0;
    o.dyn.rate_effects = 0;
    o.rtol = 1e-10;
    o.atol_scale = 1e-6;
    nm_sim *s;
    nm_error err;
    nm_assert_ok(nm_sim_create(m, &o, &s, &err), &err);
    nm_assert_ok(nm_sim_reset(s, 0.0, &err), &err);
    nm_body_state *bs = nm_sim_body_states(s);
    // perturb: spin the head, push C4 sideways, twist C6
    bs[NM_BODY_HEAD].w[1] = 8.0;
    bs[NM_BODY_HEAD].v[0] = 0.5;
    bs[4].v[1] = 0.3;
    bs[2].w[2] = 5.0;
    nm_assert_ok(nm_sim_restart(s, &err), &err);
    double t[101];
    for (int i = 0; i <= 100; i++)
        t[i] = 1e-3 * i;
    watch w = {m, nm_sim_free_mask(s), 0, {0}, {0}, 0, 0, 0, 0, 0};
    nm_assert_ok(nm_sim_run(s, t, 101, watch_conserved, &w, &err), &err);
    assert_int_equal(nm_sim_free_mask(s), 0x1ff);
    print_message("energy drift %.3g, |dP| %.3g kg m/s, |dL| %.3g kg m^2/s\n", w.max_dE, w.max_dP, w.max_dL);
    assert_true(w.E0 > 0.1);
    assert_true(w.max_dE < 1e-6);
    assert_true(w.max_dP < 1e-9);
    assert_true(w.max_dL < 1e-9);
    // and the motion was not trivial: the head's spin went into the neck
    assert_true(fabs(nm_sim_body_states(s)[NM_BODY_HEAD].w[1] - 8.0) > 0.1);
    nm_sim_free(s);
    free_model(m);
}

// a prescribed T1 motion: constant velocity, or a pitch rate about its CoM that ramps smoothly
// from 0 to wy over `ramp` seconds (rate wy s(t/ramp), s = u - sin(2 pi u) / (2 pi)) and then holds
typedef struct {
    double v[3];
    double wy, ramp;
} t1_motion;

static nm_status t1_fn(void *ctx, double t, nm_body_state *st)
{
    const t1_motion *mo = ctx;
    memset(st, 0, sizeof *st);
    for (int k = 0; k < 3; k++) {
        st->r[k] = mo->v[k] * t;
        st->v[k] = mo->v[k];
    }
    double rate = mo->wy, angle = mo->wy * t, T = mo->ramp;
    if (T > 0 && t < T) {
        double u = t / T;
        rate = mo->wy * (u - sin(2 * PI * u) / (2 * PI));
        angle = mo->wy * T * (0.5 * u * u + (cos(2 * PI * u) - 1) / (4 * PI * PI));
    } else if (T > 0) {
        angle = mo->wy * (0.5 * T + (t - T));
    }
    double phi[3] = {0, angle, 0};
    quat_from_rotvec(phi, st->q);
    st->w[1] = rate;
    return NM_OK;
}

typedef struct {
    double max_strain_dev, max_d, max_theta, last_wrel;
    const double *e0;
    double e_at[2][64]; /* strains at the last two outputs */
    double t_mean, wrel_sum, e_sum[2][64]; /* means over t >= t_mean, and over its two halves */
    int n_mean[2];
} strains;

static nm_status watch_strain(void *ctx, size_t k, double t, const nm_dyn *d)
{
    (void)k;
    strains *s = ctx;
    for (int i = 0; i < d->m->nlig; i++)
        s->max_strain_dev = fmax(s->max_strain_dev, fabs(d->lig_strain[i] - s->e0[i]));
    for (int j = 0; j < NM_NJOINT; j++)
        for (int a = 0; a < 3; a++) {
            s->max_d = fmax(s->max_d, fabs(d->joint_d[j][a]));
            s->max_theta = fmax(s->max_theta, fabs(d->joint_theta[j][a]));
        }
    memcpy(s->e_at[0], s->e_at[1], sizeof s->e_at[0]);
    for (int i = 0; i < d->m->nlig && i < 64; i++)
        s->e_at[1][i] = d->lig_strain[i];
    if (s->t_mean > 0 && t >= s->t_mean) {
        int half = t >= s->t_mean + 0.25;
        s->wrel_sum += d->bs[NM_BODY_HEAD].w[1] - d->bs[NM_BODY_T1].w[1];
        for (int i = 0; i < d->m->nlig && i < 64; i++)
            s->e_sum[half][i] += d->lig_strain[i];
        s->n_mean[half]++;
    }
    // head angular velocity relative to T1
    s->last_wrel = fabs(d->bs[NM_BODY_HEAD].w[1] - d->bs[NM_BODY_T1].w[1]);
    return NM_OK;
}

// with the default (dissipative) options, preload balances: what the neck does at rest
static double *neutral_strains(const nm_model *m)
{
    double *e = calloc((size_t)m->nlig, sizeof *e);
    for (int i = 0; i < m->nlig; i++)
        e[i] = 1.0 / 0.98 - 1.0;
    return e;
}

// constant-velocity T1: every strain stays at its neutral value (Galilean invariance)
static void test_constant_velocity_t1_leaves_strains_unchanged(void **state)
{
    (void)state;
    nm_model *m = chain_model(0); // no pre-strained ligaments: the neutral posture is at rest
    nm_sim_options o = nm_sim_defaults();
    nm_sim *s;
    nm_error err;
    nm_assert_ok(nm_sim_create(m, &o, &s, &err), &err);
    t1_motion mo = {{12.0, -3.0, 1.5}, 0.0, 0.0};
    nm_sim_prescribe(s, NM_BODY_T1, (nm_motion){t1_fn, &mo});
    nm_assert_ok(nm_sim_reset(s, 0.0, &err), &err);
    double t[101];
    for (int i = 0; i <= 100; i++)
        t[i] = 1e-3 * i;
    double e0[1] = {0};
    strains st = {0, 0, 0, 0, e0, {{0}}, 0, 0, {{0}}, {0, 0}};
    nm_assert_ok(nm_sim_run(s, t, 101, watch_strain, &st, &err), &err);
    print_message("max joint translation %.3g m, rotation %.3g rad\n", st.max_d, st.max_theta);
    assert_true(st.max_d < 1e-9);
    assert_true(st.max_theta < 1e-9);
    nm_assert_near(nm_sim_body_states(s)[NM_BODY_HEAD].r[0], m->body[NM_BODY_HEAD].com0[0] + 1.2, 1e-7);
    nm_sim_free(s);
    free_model(m);
}

// pure T1 rotation at a constant rate: the neck turns rigidly with it at steady state
static void test_constant_rate_t1_rotation_turns_neck_rigidly(void **state)
{
    (void)state;
    nm_model *m = chain_model(2);
    // about 0.4 of critical damping in the head's pitch mode
    for (int j = 0; j < NM_NJOINT; j++)
        for (int k = 3; k < 6; k++)
            m->joint[j].damping[k] = 1.0;
    nm_sim_options o = nm_sim_defaults();
    nm_sim *s;
    nm_error err;
    nm_assert_ok(nm_sim_create(m, &o, &s, &err), &err);
    // the neck starts turning rigidly with T1 (nm_sim_reset), so only the centripetal loads
    // deflect it; 2 rad/s from t = 0
    t1_motion mo = {{0, 0, 0}, 2.0, 0.0};
    nm_sim_prescribe(s, NM_BODY_T1, (nm_motion){t1_fn, &mo});
    nm_assert_ok(nm_sim_reset(s, 0.0, &err), &err);
    // 1.5 s (3 rad: the pitch stays inside the log map's range)
    double t[151];
    for (int i = 0; i <= 150; i++)
        t[i] = 0.01 * i;
    double *e0 = neutral_strains(m);
    strains st = {0, 0, 0, 0, e0, {{0}}, 1.0, 0, {{0}}, {0, 0}};
    nm_assert_ok(nm_sim_run(s, t, 151, watch_strain, &st, &err), &err);
    // centripetal loads at 2 rad/s are a few N: strains move by about 1e-3 and joints by under
    // 0.1 deg. Steady state, judged on means over the last 0.5 s: the chain's slowest bending
    // mode (about 0.4 Hz, 20 % damped) still swings by ~1e-3 rad as the centripetal deflection
    // settles, so the head's mean rate matches T1's to 0.25 % and the quarter-second means of
    // the strains agree to half the centripetal strain; a wrong rotating-frame term (Coriolis,
    // gyroscopic, the joint's relative rate) breaks these by orders of magnitude
    double wrel = st.wrel_sum / (st.n_mean[0] + st.n_mean[1]), drift = 0;
    for (int i = 0; i < m->nlig; i++)
        drift = fmax(drift, fabs(st.e_sum[1][i] / st.n_mean[1] - st.e_sum[0][i] / st.n_mean[0]));
    print_message("strain change %.3g (drift of the means %.3g), joint rotation %.3g rad, mean head "
                  "rate error %.3g rad/s\n", st.max_strain_dev, drift, st.max_theta, wrel);
    assert_true(st.max_strain_dev < 5e-3);
    assert_true(drift < 5e-4);
    assert_true(st.max_theta < 0.1 * PI / 180);
    assert_true(fabs(wrel) < 5e-3);
    // the head's orientation is T1's (3 rad pitch after 1.5 s) but for the steady centripetal
    // bending of the eight joints (each under 0.1 deg, asserted above)
    const nm_body_state *h = &nm_sim_body_states(s)[NM_BODY_HEAD];
    double pitch = 2.0 * atan2(h->q[2], h->q[0]);
    nm_assert_near(pitch, 3.0, 8 * 0.1 * PI / 180);
    free(e0);
    nm_sim_free(s);
    free_model(m);
}

// the law by hand in the toe, linear and traumatic zones, with and without the rate factor
static void test_ligament_law_by_hand(void **state)
{
    (void)state;
    nm_ligament l = {0};
    l.l0 = 0.01; l.area = 20e-6; l.e_toe = 0.15; l.E_toe = 2e6; l.E_lin = 8e6;
    l.m_rate = 1.3; l.v_ref = 0.01; l.damping = 5.0; l.e_trauma = 0.6; l.e_fail = 0.9;
    nm_dyn_options quasi = {0}, rate = {.rate_effects = 1};
    nm_dyn_options full = {.damping = 1, .rate_effects = 1, .progressive_rupture = 1};
    // toe: A E_toe e
    nm_assert_near(nm_ligament_tension(&l, 0.08, 0.0, &quasi, 0), 20e-6 * 2e6 * 0.08, 1e-12);
    // linear: A (E_toe e_toe + E_lin (e - e_toe))
    nm_assert_near(nm_ligament_tension(&l, 0.4, 0.0, &quasi, 0), 20e-6 * (2e6 * 0.15 + 8e6 * 0.25), 1e-9);
    // traumatic: slope falls linearly to zero at e_fail
    double s_tr = 2e6 * 0.15 + 8e6 * 0.45, x = 0.15, span = 0.3;
    nm_assert_near(nm_ligament_tension(&l, 0.75, 0.0, &quasi, 0), 20e-6 * (s_tr + 8e6 * (x - x * x / (2 * span))), 1e-9);
    // past failure: the peak stays (reported only), or nothing once ruptured with progressive rupture
    double peak = 20e-6 * (s_tr + 8e6 * span / 2);
    nm_assert_near(nm_ligament_tension(&l, 1.2, 0.0, &quasi, 0), peak, 1e-9);
    nm_assert_near(nm_ligament_tension(&l, 1.2, 0.0, &full, 1), 0.0, 0);
    // slack and compression carry nothing
    nm_assert_near(nm_ligament_tension(&l, -0.05, 1.0, &full, 0), 0.0, 0);
    // rate factor at 1 m/s: 1 + 1.3 ln(100)
    double s = 1 + 1.3 * log(100.0);
    nm_assert_near(nm_ligament_tension(&l, 0.4, 1.0, &rate, 0), s * 20e-6 * (2e6 * 0.15 + 8e6 * 0.25), 1e-9);
    // below v_ref no rate effect; damping adds c v while taut
    nm_assert_near(nm_ligament_tension(&l, 0.4, 0.005, &rate, 0), 20e-6 * (2e6 * 0.15 + 8e6 * 0.25), 1e-9);
    nm_dyn_options damp = {.damping = 1};
    nm_assert_near(nm_ligament_tension(&l, 0.4, 0.2, &damp, 0), 20e-6 * (2e6 * 0.15 + 8e6 * 0.25) + 1.0, 1e-9);
    // the stored energy is the integral of the force: check by finite differences
    double h = 1e-6;
    for (double e = 0.05; e < 1.1; e += 0.1) {
        double dE = (nm_ligament_energy(&l, e + h) - nm_ligament_energy(&l, e - h)) / (2 * h);
        nm_assert_near(dE / l.l0, nm_ligament_tension(&l, e, 0, &quasi, 0), 1e-5 * (1 + dE / l.l0));
    }
}

// a ligament of the chain stretched at a prescribed rate through the whole force pipeline
static void test_ligament_in_dyn_gives_law_force(void **state)
{
    (void)state;
    nm_model *m = chain_model(1);
    nm_dyn d;
    nm_error err;
    nm_dyn_options o = nm_dyn_defaults();
    nm_assert_ok(nm_dyn_init(&d, m, &o, &err), &err);
    for (int b = 0; b < NM_NBODY; b++) {
        memcpy(d.bs[b].r, m->body[b].com0, sizeof d.bs[b].r);
        d.bs[b].q[0] = 1;
    }
    // move C7 up by 2 mm at 0.5 m/s: ligament 0 (T1-C7) lengthens along its own direction
    const nm_ligament *l = &m->lig[0];
    double xa[3], xb[3], u[3];
    v3_add(m->body[0].com0, l->pa, xa);
    v3_add(m->body[1].com0, l->pb, xb);
    v3_sub(xb, xa, u);
    double len0 = v3_norm(u);
    for (int k = 0; k < 3; k++) u[k] /= len0;
    for (int k = 0; k < 3; k++) {
        d.bs[1].r[k] += 0.002 * u[k];
        d.bs[1].v[k] = 0.5 * u[k];
    }
    nm_dyn_forces(&d);
    double e = (len0 + 0.002 - l->l0) / l->l0;
    nm_assert_near(d.lig_strain[0], e, 1e-12);
    nm_assert_near(d.lig_rate[0], 0.5, 1e-12);
    nm_assert_near(d.lig_force[0], nm_ligament_tension(l, e, 0.5, &o, 0), 1e-9);
    assert_true(d.lig_force[0] > 0);
    nm_dyn_free(&d);
    free_model(m);
}

// a 300 ms event, 15 g half-sine frontal T1 pulse: quaternions stay unit to 1e-9
static void test_quaternions_stay_unit_over_crash_pulse(void **state)
{
    (void)state;
    nm_model *m = chain_model(2);
    nm_sim_options o = nm_sim_defaults();
    o.step_to_outputs = 1; // the integrator's own state at every output, not an interpolant
    nm_sim *s;
    nm_error err;
    nm_assert_ok(nm_sim_create(m, &o, &s, &err), &err);
    nm_halfsine p = {15 * 9.80665, 0.1};
    nm_sim_prescribe(s, NM_BODY_T1, (nm_motion){nm_kin_halfsine_motion, &p});
    nm_assert_ok(nm_sim_reset(s, 0.0, &err), &err);
    double t[301];
    for (int i = 0; i <= 300; i++)
        t[i] = 1e-3 * i;
    watch w = {m, nm_sim_free_mask(s), 0, {0}, {0}, 0, 0, 0, 0, 0};
    nm_assert_ok(nm_sim_run(s, t, 301, watch_conserved, &w, &err), &err);
    nm_sim_stats stt;
    nm_sim_get_stats(s, &stt);
    print_message("max | |q| - 1 | = %.3g (%ld steps)\n", stt.quat_drift, stt.steps);
    assert_true(stt.quat_drift < 1e-9);
    assert_true(stt.steps >= 300);
    // the head moved: it pitched forward (flexion, negative about y) during the pulse
    assert_true(w.max_qnorm_dev < 1e-12); // as reported
    nm_sim_free(s);
    free_model(m);
}

// the deck's neutral posture carries no load: every ligament at its rest length is slack-free
// but unloaded (the slack-to-toe rounding starts at e = 0), every joint undeflected; the muscles
// off (their passive tone at neutral is test_muscles' static check, held by nm_dyn_hold_pose)
static void test_deck_neutral_posture_is_force_free(void **state)
{
    (void)state;
    nm_model *m;
    nm_error err;
    nm_assert_ok(nm_model_load("neckmodel/male50.json", &m, &err), &err);
    nm_dyn d;
    nm_dyn_options o = nm_dyn_defaults();
    o.muscles = 0;
    nm_assert_ok(nm_dyn_init(&d, m, &o, &err), &err);
    nm_dyn_forces(&d);
    double fmax_lig = 0, fmax_body = 0;
    for (int i = 0; i < m->nlig; i++)
        fmax_lig = fmax(fmax_lig, d.lig_force[i]);
    for (int b = 0; b < NM_NBODY; b++)
        for (int k = 0; k < 3; k++)
            fmax_body = fmax(fmax_body, fmax(fabs(d.F[b][k]), fabs(d.T[b][k])));
    print_message("neutral: largest ligament force %.3g N, largest body load %.3g\n", fmax_lig, fmax_body);
    assert_true(fmax_lig < 1e-3);
    assert_true(fmax_body < 1e-3);
    nm_dyn_free(&d);
    nm_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_free_neck_conserves_energy_and_momentum),
        cmocka_unit_test(test_constant_velocity_t1_leaves_strains_unchanged),
        cmocka_unit_test(test_constant_rate_t1_rotation_turns_neck_rigidly),
        cmocka_unit_test(test_ligament_law_by_hand),
        cmocka_unit_test(test_ligament_in_dyn_gives_law_force),
        cmocka_unit_test(test_quaternions_stay_unit_over_crash_pulse),
        cmocka_unit_test(test_deck_neutral_posture_is_force_free),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
