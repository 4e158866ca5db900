/* the analytic Jacobian (dyn/jacobian.c) against central differences of the full right-hand side,
 * the Schur-complement solver (sim/linsol.c) against a dense LU of the same Newton matrix, and
 * a pulse run with the default configuration against a tight-tolerance reference */
#include <math.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "../../src/dyn/rigid.h"
#include "neckmon/dyn.h"
#include "neckmon/model.h"
#include "neckmon/kin.h"
#include "neckmon/sim.h"
#include "nm_test.h"
#include "sim/linsol.h"

#define PI 3.14159265358979323846
#define DECK "neckmodel/male50.json"

// deterministic uniform numbers in [-1, 1]
static double rnd(unsigned *seed)
{
    *seed = *seed * 1664525u + 1013904223u;
    return (*seed >> 8) / 8388608.0 - 1.0;
}

// ---------------------------------------------------------------- a synthetic neck

// a stiffening curve through (0, 0), slopes k1 below and k2 above, 7 knots over [-span, span]
static void stiffening(nm_curve *c, double k1, double k2, double span)
{
    c->n = 7;
    for (int i = 0; i < 7; i++) {
        double x = span * (i - 3) / 3.0, k = x < 0 ? k1 : k2;
        c->x[i] = x;
        c->y[i] = k * x * (1 + 3 * fabs(x) / span);
    }
    nm_curve_prepare(c);
}

/* nine bodies stacked 18 mm apart (head 40 mm above C1), tilted joints, and per level three
 * ligaments (anterior, posterior, lateral) plus two spanning two levels, all with damping and
 * rate effects; pre-strains from -1 % (slack) to 4 % so that the zones of the law are visited */
static nm_model *synthetic_neck(void)
{
    nm_model *m = calloc(1, sizeof *m);
    snprintf(m->name, sizeof m->name, "synthetic neck");
    for (int b = 0; b < NM_NBODY; b++) {
        nm_body *bd = &m->body[b];
        snprintf(bd->name, sizeof bd->name, "B%d", b);
        bd->mass = b == NM_BODY_HEAD ? 4.5 : 0.25 + 0.02 * b;
        double I = b == NM_BODY_HEAD ? 0.022 : 4e-4;
        bd->inertia[0] = I; bd->inertia[1] = 1.3 * I; bd->inertia[2] = 0.7 * I;
        bd->com0[0] = -0.003 * b + 0.0005 * b * b;
        bd->com0[1] = 0.0002 * b;
        bd->com0[2] = -0.018 * b - (b == NM_BODY_HEAD ? 0.022 : 0.0);
    }
    for (int j = 0; j < NM_NJOINT; j++) {
        nm_joint *jt = &m->joint[j];
        snprintf(jt->name, sizeof jt->name, "J%d", j);
        jt->lower = j;
        jt->upper = j + 1;
        double c[3];
        for (int k = 0; k < 3; k++)
            c[k] = 0.5 * (m->body[j].com0[k] + m->body[j + 1].com0[k]) + 0.001 * (k == 0);
        for (int k = 0; k < 3; k++) {
            jt->centre_lower[k] = c[k] - m->body[j].com0[k];
            jt->centre_upper[k] = c[k] - m->body[j + 1].com0[k];
        }
        jt->tilt = -0.3 + 0.08 * j;
        for (int k = 0; k < 3; k++) {
            stiffening(&jt->curve[k], 1e5 * (1 + k), 3e5 * (1 + k), 0.003);
            stiffening(&jt->curve[3 + k], 3.0 + k, 9.0 + k, 0.6);
            jt->damping[k] = 40.0 + 10 * k;
            jt->damping[3 + k] = 0.04 + 0.01 * k;
        }
    }
    m->nlig = 3 * NM_NJOINT + 2;
    m->lig = calloc((size_t)m->nlig, sizeof *m->lig);
    for (int i = 0; i < m->nlig; i++) {
        nm_ligament *l = &m->lig[i];
        int j = i < 3 * NM_NJOINT ? i / 3 : (i == 3 * NM_NJOINT ? 6 : 0), s = i % 3;
        int span = i < 3 * NM_NJOINT ? 1 : 2;
        snprintf(l->name, sizeof l->name, "L%d", i);
        l->body_a = j;
        l->body_b = j + span;
        double px[3] = {0.009, -0.012, 0.002}, py[3] = {0.0, 0.001, 0.011};
        l->pa[0] = px[s]; l->pa[1] = py[s]; l->pa[2] = -0.005;
        l->pb[0] = px[s] + 0.001; l->pb[1] = -py[s]; l->pb[2] = 0.005;
        double xa[3], xb[3], dl[3];
        v3_add(m->body[l->body_a].com0, l->pa, xa);
        v3_add(m->body[l->body_b].com0, l->pb, xb);
        v3_sub(xb, xa, dl);
        l->l0 = v3_norm(dl) / (1.0 + 0.05 * (i % 4) / 3.0 - 0.01); // -1 % to 4 % pre-strain
        l->area = 15e-6;
        l->e_toe = 0.12;
        l->E_toe = 3e6;
        l->E_lin = 9e6;
        l->m_rate = 1.2 + 0.02 * i;
        l->v_ref = 0.01;
        l->damping = 3.0;
        l->e_trauma = 0.5;
        l->e_fail = 0.8;
    }
    return m;
}

// ---------------------------------------------------------------- the comparison

typedef struct {
    double worst_x, worst_u; /* largest column error of the kinematic and the dynamic rows */
    int col_x, col_u;
} jac_error;

// relative error of the analytic Jacobian per column against central differences, at (t, y)
static jac_error compare_jacobian(nm_sim *s, double t, const double *y)
{
    int n = nm_sim_state_size(s);
    double *Ja = malloc((size_t)n * n * sizeof *Ja), *Jd = malloc((size_t)n * n * sizeof *Jd);
    double *yp = malloc(3 * (size_t)n * sizeof *yp), *fp = yp + n, *fm = fp + n;
    nm_error err;
    nm_assert_ok(nm_sim_jacobian_eval(s, t, y, Ja), &err);
    static const double step[13] = {1e-8, 1e-8, 1e-8, 1e-7, 1e-7, 1e-7, 1e-7,
                                    1e-7, 1e-7, 1e-7, 1e-6, 1e-6, 1e-6};
    for (int c = 0; c < n; c++) {
        double h = step[c % 13];
        memcpy(yp, y, (size_t)n * sizeof *yp);
        yp[c] = y[c] + h;
        nm_assert_ok(nm_sim_rhs_eval(s, t, yp, fp), &err);
        yp[c] = y[c] - h;
        nm_assert_ok(nm_sim_rhs_eval(s, t, yp, fm), &err);
        for (int r = 0; r < n; r++)
            Jd[(size_t)c * n + r] = (fp[r] - fm[r]) / (2 * h);
    }
    // per row group (kinematic rows x: 0-6 of each body, dynamic rows u: 7-12), per column
    double big[2] = {0, 0};
    for (size_t k = 0; k < (size_t)n * n; k++)
        big[(k % n) % 13 >= 7] = fmax(big[(k % n) % 13 >= 7], fabs(Jd[k]));
    jac_error e = {0, 0, -1, -1};
    for (int c = 0; c < n; c++)
        for (int g = 0; g < 2; g++) {
            double dif = 0, ref = 0;
            for (int r = 0; r < n; r++) {
                if ((r % 13 >= 7) != g)
                    continue;
                dif = fmax(dif, fabs(Ja[(size_t)c * n + r] - Jd[(size_t)c * n + r]));
                ref = fmax(ref, fabs(Jd[(size_t)c * n + r]));
            }
            double rel = dif / fmax(ref, 1e-7 * big[g]);
            if (g == 0 && rel > e.worst_x) {
                e.worst_x = rel;
                e.col_x = c;
            }
            if (g == 1 && rel > e.worst_u) {
                e.worst_u = rel;
                e.col_u = c;
            }
        }
    free(Ja);
    free(Jd);
    free(yp);
    return e;
}

/* the simulation's state moved at random, by up to `size` times: 0.4 mm and 4 deg per body,
 * 0.8 m/s and 15 rad/s, and quaternions off unit length by up to 0.2 % */
static void random_state(nm_sim *s, unsigned *seed, double size, double *y)
{
    nm_sim_get_state(s, y);
    int n = nm_sim_state_size(s);
    for (int o = 0; o < n; o += 13) {
        for (int k = 0; k < 3; k++) {
            y[o + k] += size * 4e-4 * rnd(seed);
            y[o + 7 + k] += size * 0.8 * rnd(seed);
            y[o + 10 + k] += size * 15.0 * rnd(seed);
        }
        double phi[3] = {size * 0.07 * rnd(seed), size * 0.07 * rnd(seed), size * 0.07 * rnd(seed)};
        double dq[4], q[4];
        quat_from_rotvec(phi, dq);
        quat_mul(dq, y + o + 3, q);
        double scale = 1.0 + size * 0.002 * rnd(seed);
        for (int k = 0; k < 4; k++)
            y[o + 3 + k] = scale * q[k];
    }
}

static void test_analytic_jacobian_matches_differences_synthetic(void **state)
{
    (void)state;
    nm_model *m = synthetic_neck();
    nm_sim_options o = nm_sim_defaults();
    nm_sim *s;
    nm_error err;
    nm_assert_ok(nm_sim_create(m, &o, &s, &err), &err);
    nm_sim_fix(s, NM_BODY_T1);
    nm_assert_ok(nm_sim_reset(s, 0.0, &err), &err);
    unsigned seed = 12345u;
    double y[13 * NM_NBODY];
    for (int trial = 0; trial < 4; trial++) {
        random_state(s, &seed, 1.0, y);
        jac_error e = compare_jacobian(s, 0.0, y);
        print_message("state %d: worst column error %.2e (kinematic rows, column %d), %.2e "
                      "(dynamic rows, column %d)\n", trial, e.worst_x, e.col_x, e.worst_u, e.col_u);
        assert_true(e.worst_x < 1e-6);
        assert_true(e.worst_u < 1e-5);
    }
    nm_sim_free(s);
    free(m->lig);
    free(m);
}

// every body free (T1's rows and columns too), damping off
static void test_analytic_jacobian_matches_differences_all_free(void **state)
{
    (void)state;
    nm_model *m = synthetic_neck();
    nm_sim_options o = nm_sim_defaults();
    o.dyn.damping = 0;
    nm_sim *s;
    nm_error err;
    nm_assert_ok(nm_sim_create(m, &o, &s, &err), &err);
    nm_assert_ok(nm_sim_reset(s, 0.0, &err), &err);
    assert_int_equal(nm_sim_state_size(s), 13 * NM_NBODY);
    unsigned seed = 777u;
    double y[13 * NM_NBODY];
    random_state(s, &seed, 1.0, y);
    jac_error e = compare_jacobian(s, 0.0, y);
    print_message("worst column error %.2e (kinematic rows), %.2e (dynamic rows)\n", e.worst_x,
                  e.worst_u);
    assert_true(e.worst_x < 1e-6);
    assert_true(e.worst_u < 1e-5);
    nm_sim_free(s);
    free(m->lig);
    free(m);
}

// ---------------------------------------------------------------- the ligament law's slopes

/* nm_ligament_tension_d's partial derivatives against central differences over the zones of the
 * law (slack, toe, linear, traumatic, past failure) and of the rate factor (below, inside and
 * above the rounding band around v_ref); and the rounded rate factor equals 1 + m ln(v / v_ref)
 * outside its band, at 1.3 v_ref and 10 v_ref */
static void test_ligament_tension_slopes_match_differences(void **state)
{
    (void)state;
    nm_ligament l = {0};
    l.l0 = 0.01; l.area = 20e-6; l.e_toe = 0.15; l.E_toe = 2e6; l.E_lin = 8e6;
    l.m_rate = 1.3; l.v_ref = 0.01; l.damping = 5.0; l.e_trauma = 0.6; l.e_fail = 0.9;
    nm_dyn_options o = nm_dyn_defaults();
    double es[] = {-0.02, 0.003, 0.08, 0.147, 0.3, 0.7, 1.1};
    double vs[] = {-0.2, 0.005, 0.0085, 0.01, 0.0115, 0.05, 1.0};
    double worst = 0;
    for (size_t i = 0; i < sizeof es / sizeof es[0]; i++)
        for (size_t k = 0; k < sizeof vs / sizeof vs[0]; k++) {
            double e = es[i], v = vs[k], fe, fv, a, b, he = 1e-7, hv = 1e-8;
            double f = nm_ligament_tension_d(&l, e, v, &o, 0, &fe, &fv);
            nm_assert_near(f, nm_ligament_tension(&l, e, v, &o, 0), 0);
            double dfe = (nm_ligament_tension_d(&l, e + he, v, &o, 0, &a, &b) -
                          nm_ligament_tension_d(&l, e - he, v, &o, 0, &a, &b)) / (2 * he);
            double dfv = (nm_ligament_tension_d(&l, e, v + hv, &o, 0, &a, &b) -
                          nm_ligament_tension_d(&l, e, v - hv, &o, 0, &a, &b)) / (2 * hv);
            worst = fmax(worst, fabs(fe - dfe) / (1.0 + fabs(dfe)));
            worst = fmax(worst, fabs(fv - dfv) / (1.0 + fabs(dfv)));
        }
    print_message("worst slope error %.2e\n", worst);
    assert_true(worst < 1e-5);
    nm_dyn_options rate = {.rate_effects = 1};
    double sigma_A = nm_ligament_tension(&l, 0.4, 0.0, &rate, 0);
    for (double x = 1.3; x < 20; x *= 7.0)
        nm_assert_near(nm_ligament_tension(&l, 0.4, x * l.v_ref, &rate, 0),
                       (1 + l.m_rate * log(x)) * sigma_A, 1e-9);
}

// ---------------------------------------------------------------- the real deck in a pulse

// T1 translating backward with a -15 g, 100 ms half-sine (bench_pulse's frontal pulse)
static nm_halfsine frontal = {15 * 9.80665, 0.1};

// a simulation of the deck in the pulse, run to time t
static nm_sim *deck_at(const nm_model *m, const nm_sim_options *o, double t)
{
    nm_sim *s;
    nm_error err;
    nm_assert_ok(nm_sim_create(m, o, &s, &err), &err);
    nm_sim_prescribe(s, NM_BODY_T1, (nm_motion){nm_kin_halfsine_motion, &frontal});
    nm_assert_ok(nm_sim_reset(s, 0.0, &err), &err);
    if (t > 0)
        nm_assert_ok(nm_sim_run(s, &t, 1, NULL, NULL, &err), &err);
    return s;
}

// a constant world load on C1 (the t1-neckload drive's wrench, held at one value)
static nm_status constant_load(void *ctx, double t, const nm_dyn *d, double f[3], double tq[3])
{
    (void)ctx;
    (void)t;
    (void)d;
    f[0] = 150; f[1] = -20; f[2] = -400;
    tq[0] = 1.5; tq[1] = 6; tq[2] = -0.8;
    return NM_OK;
}

/* the deck in the pulse at each of times[0..n-1], whole or headless (the t1-neckload drive's
 * neck: nm_sim_remove_body fixes the head and switches off the C0-C1 joint and the ligaments
 * attached to the head, and a load acts on C1), nudged by 1e-4 of the random moves and moved
 * by the full ones: the analytic Jacobian against the differences */
/* the analytic Jacobian against the differences at the simulation's state nudged by 1e-4 of the
 * random moves and moved by the full ones (label starts the printed line); tol_x for the
 * kinematic rows, 1e-5 for the dynamic ones */
static void nudged_and_moved(nm_sim *s, double t, unsigned *seed, const char *label, double tol_x)
{
    int n = nm_sim_state_size(s);
    double *y = malloc((size_t)n * sizeof *y);
    random_state(s, seed, 1e-4, y);
    jac_error e = compare_jacobian(s, t, y);
    random_state(s, seed, 1.0, y);
    jac_error e2 = compare_jacobian(s, t, y);
    print_message("%st = %.2f s: worst column error %.2e / %.2e (kinematic / dynamic rows); "
                  "perturbed %.2e / %.2e\n", label, t, e.worst_x, e.worst_u, e2.worst_x,
                  e2.worst_u);
    assert_true(e.worst_x < tol_x && e2.worst_x < tol_x);
    assert_true(e.worst_u < 1e-5 && e2.worst_u < 1e-5);
    free(y);
}

static void check_deck_jacobian(const double *times, int n_times, unsigned seed, int headless)
{
    nm_model *m;
    nm_error err;
    nm_assert_ok(nm_model_load(DECK, &m, &err), &err);
    nm_sim_options o = nm_sim_defaults();
    for (int k = 0; k < n_times; k++) {
        nm_sim *s;
        nm_assert_ok(nm_sim_create(m, &o, &s, &err), &err);
        nm_sim_prescribe(s, NM_BODY_T1, (nm_motion){nm_kin_halfsine_motion, &frontal});
        if (headless) {
            nm_sim_remove_body(s, NM_BODY_HEAD);
            nm_sim_load(s, NM_BODY_HEAD - 1, constant_load, NULL);
        }
        nm_assert_ok(nm_sim_reset(s, 0.0, &err), &err);
        nm_assert_ok(nm_sim_run(s, &times[k], 1, NULL, NULL, &err), &err);
        assert_int_equal(nm_sim_state_size(s), 13 * (NM_NBODY - 1 - headless));
        nudged_and_moved(s, times[k], &seed, headless ? "headless, " : "", 1e-6);
        nm_sim_free(s);
    }
    nm_model_free(m);
}

/* the deck in the pulse (large rotations, ligaments past failure). The nudge takes the joints
 * off their curves' knots: the frontal pulse keeps the lateral deflections at exactly 0, a knot,
 * where the second derivative jumps and central differences converge only to O(h) */
static void test_analytic_jacobian_matches_differences_deck(void **state)
{
    (void)state;
    static const double times[4] = {0.02, 0.06, 0.12, 0.2};
    check_deck_jacobian(times, 4, 99u, 0);
}

// the headless neck of the t1-neckload drive: seven free bodies, the Jacobian still matches
static void test_analytic_jacobian_matches_differences_headless(void **state)
{
    (void)state;
    static const double times[2] = {0.03, 0.09};
    check_deck_jacobian(times, 2, 4242u, 1);
}

// ---------------------------------------------------------------- muscles

/* the deck's 72 muscles, active (every muscle excited at 0.7 from t = 0, so its activation rises
 * through the pulse) and passive, in the pulse at four times: the muscles' length and velocity
 * terms (the rank-one coupling along each path) against the differences. The active run's
 * states are nudged by 1e-4 of the random moves and moved by the full ones. */
static void test_analytic_jacobian_matches_differences_muscles(void **state)
{
    (void)state;
    nm_model *m;
    nm_error err;
    nm_assert_ok(nm_model_load(DECK, &m, &err), &err);
    assert_true(m->nmus > 0);
    double tt[2] = {0.0, 0.3}, uu[4] = {0.7, 0.7, 0.7, 0.7};
    char col[2][40] = {"flexor", "extensor"};
    nm_excitation ex = {.kind = NM_EXCITE_TABLE, .ncol = 2, .n = 2, .t = tt, .u = uu, .col = col};
    nm_activation act;
    nm_assert_ok(nm_activation_build(&act, m, &ex, 0.0, 0.3, &err), &err);
    unsigned seed = 2024u;
    double times[4] = {0.03, 0.07, 0.12, 0.2};
    for (int active = 1; active >= 0; active--)
        for (int k = 0; k < 4; k++) {
            nm_sim_options o = nm_sim_defaults();
            o.hold_pose = 1;
            nm_sim *s;
            nm_assert_ok(nm_sim_create(m, &o, &s, &err), &err);
            nm_sim_prescribe(s, NM_BODY_T1, (nm_motion){nm_kin_halfsine_motion, &frontal});
            if (active)
                nm_sim_activation(s, &act);
            nm_assert_ok(nm_sim_reset(s, 0.0, &err), &err);
            nm_assert_ok(nm_sim_run(s, &times[k], 1, NULL, NULL, &err), &err);
            const nm_dyn *d = nm_sim_dyn(s);
            double tmax = 0;
            for (int i = 0; i < m->nmus; i++)
                tmax = fmax(tmax, d->mus_force[i]);
            char label[64];
            snprintf(label, sizeof label, "%s muscles (largest tension %.0f N), ",
                     active ? "active" : "passive", tmax);
            /* the kinematic rows (r' = v, q' = q (x) w / 2) do not involve the muscles; their
             * differences are at the rounding floor of small columns here (1.1e-6 once) */
            nudged_and_moved(s, times[k], &seed, label, 1e-5);
            nm_sim_free(s);
        }
    nm_activation_free(&act);
    nm_model_free(m);
}

// ---------------------------------------------------------------- the Schur solver

// the dense Jacobian's nonzero blocks into a new block matrix (linsol.h), with its pattern
static SUNMatrix blocks_of(const double *J, int n, SUNContext sun)
{
    int nb = n / 13;
    unsigned char coupled[NM_NBODY * NM_NBODY] = {0};
    for (int i = 0; i < nb; i++)
        for (int j = 0; j < nb; j++)
            for (int r = 7; r < 13; r++)
                for (int c = 0; c < 13; c++)
                    if (J[(size_t)(13 * j + c) * n + 13 * i + r] != 0.0)
                        coupled[nb * i + j] = 1;
    SUNMatrix B = nm_blockmat(nb, coupled, sun);
    assert_non_null(B);
    for (int i = 0; i < nb; i++) {
        double *K = nm_blockmat_kin(B, i);
        for (int r = 0; r < 7; r++)
            for (int c = 0; c < 13; c++)
                K[13 * r + c] = J[(size_t)(13 * i + c) * n + 13 * i + r];
        for (int j = 0; j < nb; j++) {
            double *U = nm_blockmat_acc(B, i, j);
            assert_true((U != NULL) == (i == j || coupled[nb * i + j]));
            for (int r = 0; U && r < 6; r++)
                for (int c = 0; c < 13; c++)
                    U[13 * r + c] = J[(size_t)(13 * j + c) * n + 13 * i + 7 + r];
        }
        for (int j = 0; j < nb; j++) // nothing outside the blocks
            for (int r = 0; r < 7; r++)
                for (int c = 0; c < 13; c++)
                    if (j != i)
                        assert_true(J[(size_t)(13 * j + c) * n + 13 * i + r] == 0.0);
    }
    return B;
}

/* M = I - gamma J of the deck in the pulse, made the way CVODE makes it (clone, copy, scale and
 * add the identity): the Schur solution equals a dense LU's of the same M to 1e-10 */
static void test_schur_solution_equals_dense_lu(void **state)
{
    (void)state;
    nm_model *m;
    nm_error err;
    nm_assert_ok(nm_model_load(DECK, &m, &err), &err);
    nm_sim_options o = nm_sim_defaults();
    nm_sim *s = deck_at(m, &o, 0.1);
    int n = nm_sim_state_size(s), nb = n / 13;
    SUNContext sun;
    assert_int_equal(SUNContext_Create(NULL, &sun), 0);
    SUNMatrix Jd = SUNDenseMatrix(n, n, sun), Md = SUNDenseMatrix(n, n, sun);
    double *y = malloc((size_t)n * sizeof *y);
    nm_sim_get_state(s, y);
    nm_assert_ok(nm_sim_jacobian_eval(s, 0.1, y, SUNDenseMatrix_Data(Jd)), &err);
    SUNMatrix Jb = blocks_of(SUNDenseMatrix_Data(Jd), n, sun), Mb = SUNMatClone(Jb);
    assert_non_null(Mb);
    N_Vector b = N_VNew_Serial(n, sun), x = N_VNew_Serial(n, sun), xd = N_VNew_Serial(n, sun);
    SUNLinearSolver schur = nm_linsol_schur(nb, sun), dense = SUNLinSol_Dense(b, Md, sun);
    assert_non_null(schur);
    assert_non_null(dense);
    assert_int_equal(SUNLinSolInitialize(schur), 0);
    assert_int_equal(SUNLinSolInitialize(dense), 0);
    unsigned seed = 4242u;
    double gammas[3] = {1e-5, 1e-4, 1e-3};
    for (int g = 0; g < 3; g++) {
        assert_int_equal(SUNMatCopy(Jd, Md), 0);
        assert_int_equal(SUNMatCopy(Jb, Mb), 0);
        assert_int_equal(SUNMatScaleAddI(-gammas[g], Md), 0);
        assert_int_equal(SUNMatScaleAddI(-gammas[g], Mb), 0);
        const double *M = SUNDenseMatrix_Data(Md);
        double *bv = N_VGetArrayPointer(b);
        for (int k = 0; k < n; k++)
            bv[k] = rnd(&seed) * (k % 13 < 7 ? 1e-4 : 1.0);
        double res = 0; // residual of the Schur solution in the dense M
        assert_int_equal(SUNLinSolSetup(schur, Mb), 0);
        assert_int_equal(SUNLinSolSolve(schur, Mb, x, b, 0.0), 0);
        const double *xv = N_VGetArrayPointer(x), *xdv = N_VGetArrayPointer(xd);
        for (int r = 0; r < n; r++) {
            double sum = -bv[r];
            for (int c = 0; c < n; c++)
                sum += M[(size_t)c * n + r] * xv[c];
            res = fmax(res, fabs(sum));
        }
        assert_int_equal(SUNLinSolSetup(dense, Md), 0);
        assert_int_equal(SUNLinSolSolve(dense, Md, xd, b, 0.0), 0);
        double dif = 0, ref = 0;
        for (int k = 0; k < n; k++) {
            dif = fmax(dif, fabs(xv[k] - xdv[k]));
            ref = fmax(ref, fabs(xdv[k]));
        }
        print_message("gamma %.0e: |x - x_dense| / |x| = %.2e, residual %.2e\n", gammas[g],
                      dif / ref, res);
        assert_true(ref > 0);
        assert_true(dif / ref < 1e-10);
        assert_true(res < 1e-10);
        // the same solver solves in place (x and b one vector)
        N_VScale(1.0, b, x);
        assert_int_equal(SUNLinSolSolve(schur, Mb, x, x, 0.0), 0);
        for (int k = 0; k < n; k++)
            assert_true(fabs(xv[k] - xdv[k]) <= 1e-10 * ref);
    }
    free(y);
    SUNLinSolFree(schur);
    SUNLinSolFree(dense);
    N_VDestroy(b);
    N_VDestroy(x);
    N_VDestroy(xd);
    SUNMatDestroy(Jd);
    SUNMatDestroy(Md);
    SUNMatDestroy(Jb);
    SUNMatDestroy(Mb);
    SUNContext_Free(&sun);
    nm_sim_free(s);
    nm_model_free(m);
}

// ---------------------------------------------------------------- the default against a reference

typedef struct {
    double peak_pitch_deg, peak_strain;
} peaks;

static nm_status record(void *ctx, size_t k, double t, const nm_dyn *d)
{
    (void)k;
    (void)t;
    peaks *p = ctx;
    const double *q = d->bs[NM_BODY_HEAD].q;
    double pitch = 2.0 * atan2(q[2], q[0]) * 180 / PI;
    if (fabs(pitch) > fabs(p->peak_pitch_deg))
        p->peak_pitch_deg = pitch;
    for (int i = 0; i < d->m->nlig; i++)
        p->peak_strain = fmax(p->peak_strain, d->lig_strain[i]);
    return NM_OK;
}

static peaks run_pulse(const nm_model *m, const nm_sim_options *o, long *steps)
{
    double t[301];
    for (int i = 0; i <= 300; i++)
        t[i] = 1e-3 * i;
    nm_sim *s = deck_at(m, o, 0.0);
    peaks p = {0, 0};
    nm_error err;
    nm_assert_ok(nm_sim_run(s, t, 301, record, &p, &err), &err);
    nm_sim_stats st;
    nm_sim_get_stats(s, &st);
    *steps = st.steps;
    nm_sim_free(s);
    return p;
}

// the 15 g, 300 ms pulse with nm_sim_defaults against BDF dense at rtol 1e-9
static void test_default_pulse_matches_tight_reference(void **state)
{
    (void)state;
    nm_model *m;
    nm_error err;
    nm_assert_ok(nm_model_load(DECK, &m, &err), &err);
    nm_sim_options o = nm_sim_defaults(), ref = nm_sim_defaults();
    ref.solver = NM_SOLVER_BDF_DENSE;
    ref.rtol = 1e-9;
    ref.atol_scale = 1e-5;
    long n_def, n_ref;
    peaks p = run_pulse(m, &o, &n_def), r = run_pulse(m, &ref, &n_ref);
    print_message("default (%s, rtol %.0e): peak pitch %.4f deg, strain %.6f, %ld steps; "
                  "reference %.4f deg, %.6f, %ld steps\n", nm_solver_name(o.solver), o.rtol,
                  p.peak_pitch_deg, p.peak_strain, n_def, r.peak_pitch_deg, r.peak_strain, n_ref);
    assert_true(fabs(r.peak_pitch_deg) > 1.0); // the head moved
    nm_assert_near(p.peak_pitch_deg, r.peak_pitch_deg, 0.01);
    nm_assert_near(p.peak_strain, r.peak_strain, 1e-3);
    nm_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_analytic_jacobian_matches_differences_synthetic),
        cmocka_unit_test(test_analytic_jacobian_matches_differences_all_free),
        cmocka_unit_test(test_analytic_jacobian_matches_differences_deck),
        cmocka_unit_test(test_analytic_jacobian_matches_differences_headless),
        cmocka_unit_test(test_ligament_tension_slopes_match_differences),
        cmocka_unit_test(test_analytic_jacobian_matches_differences_muscles),
        cmocka_unit_test(test_schur_solution_equals_dense_lu),
        cmocka_unit_test(test_default_pulse_matches_tight_reference),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
