/* kin: an analytic 3D rigid-body motion, turned into the signals a dummy would record, is
 * reconstructed to 1e-6 in position and orientation; film-type channels likewise */
#include <math.h>

#include "../../src/dyn/rigid.h"
#include "neckmon/io.h"
#include "neckmon/kin.h"
#include "nm_test.h"

// the analytic motion: rotation vector phi(t) (non-commuting axes) and origin position r(t),
// starting at rest in translation
static void motion(double t, double q[4], double r[3])
{
    double phi[3] = {0.3 * sin(5 * t), 0.5 * (1 - cos(4 * t)), 0.2 * t * t};
    quat_from_rotvec(phi, q);
    r[0] = 0.4 * t * t + 0.2 * t * t * t;
    r[1] = 0.03 * (1 - cos(6 * t));
    r[2] = -0.05 * t * t * t;
}

// body angular velocity by a central difference of the quaternion (h = 1e-6)
static void omega(double t, double w[3])
{
    double qa[4], qb[4], r[3], qi[4], p[4], dq[4], q[4];
    double h = 1e-6;
    motion(t - h, qa, r);
    motion(t + h, qb, r);
    motion(t, q, r);
    for (int k = 0; k < 4; k++)
        dq[k] = (qb[k] - qa[k]) / (2 * h);
    qi[0] = q[0]; qi[1] = -q[1]; qi[2] = -q[2]; qi[3] = -q[3];
    quat_mul(qi, dq, p);
    for (int k = 0; k < 3; k++)
        w[k] = 2 * p[k + 1];
}

// the signals of a sensor at offset p: acceleration at the sensor in body axes, angular rate
static void sensor(double t, const double p[3], double aS[3], double w[3])
{
    double h = 1e-4, q[4], r[3], rp[3], rm[3], R[9], aw[3], ab[3], wp[3], wm[3], al[3], c1[3], c2[3], c3[3];
    motion(t, q, r);
    motion(t + h, q, rp);
    motion(t - h, q, rm);
    motion(t, q, r);
    for (int k = 0; k < 3; k++)
        aw[k] = (rp[k] - 2 * r[k] + rm[k]) / (h * h);
    // exact second derivative of the polynomial/trigonometric r: recompute analytically
    aw[0] = 0.8 + 1.2 * t;
    aw[1] = 0.03 * 36 * cos(6 * t);
    aw[2] = -0.3 * t;
    quat_to_mat(q, R);
    m3_tmul_v(R, aw, ab);
    omega(t, w);
    omega(t + 1e-5, wp);
    omega(t - 1e-5, wm);
    for (int k = 0; k < 3; k++)
        al[k] = (wp[k] - wm[k]) / 2e-5;
    v3_cross(al, p, c1);
    v3_cross(w, p, c2);
    v3_cross(w, c2, c3);
    for (int k = 0; k < 3; k++)
        aS[k] = ab[k] + c1[k] + c3[k];
}

// orientation error: the angle of q_a^-1 q_b
static double angle_between(const double a[4], const double b[4])
{
    double d = fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]);
    return 2 * acos(d > 1 ? 1 : d);
}

static void test_sensor_signals_reconstruct_analytic_3d_motion(void **state)
{
    (void)state;
    size_t n = 3001;
    double dt = 1e-4, p[3] = {0.02, -0.01, 0.03};
    double *a[3], *w[3];
    for (int k = 0; k < 3; k++) {
        a[k] = calloc(n, sizeof(double));
        w[k] = calloc(n, sizeof(double));
    }
    for (size_t i = 0; i < n; i++) {
        double aS[3], ww[3];
        sensor(i * dt, p, aS, ww);
        for (int k = 0; k < 3; k++) {
            a[k][i] = aS[k];
            w[k][i] = ww[k];
        }
    }
    nm_trajectory tr;
    nm_error err;
    double q0[4], r0[3];
    motion(0, q0, r0);
    nm_assert_ok(nm_kin_from_sensors(&tr, n, 0.0, dt, (const double *const *)a,
                                     (const double *const *)w, NULL, p, q0, &err), &err);
    double max_r = 0, max_q = 0, max_v = 0;
    for (size_t i = 0; i < 2 * (n - 1); i++) { // samples and midpoints (the interpolant)
        double t = 0.5 * i * dt, q[4], r[3];
        nm_body_state st;
        nm_trajectory_eval(&tr, t, &st, NULL, NULL);
        motion(t, q, r);
        for (int k = 0; k < 3; k++)
            max_r = fmax(max_r, fabs(st.r[k] - r[k]));
        max_q = fmax(max_q, angle_between(st.q, q));
        double wt[3];
        omega(t, wt);
        for (int k = 0; k < 3; k++)
            max_v = fmax(max_v, fabs(st.w[k] - wt[k]));
    }
    print_message("position error %.3g m, orientation error %.3g rad, rate error %.3g rad/s\n",
                  max_r, max_q, max_v);
    assert_true(max_r < 1e-6);
    assert_true(max_q < 1e-6);
    assert_true(max_v < 1e-4);
    // the motion is not trivial: the origin moved 30 mm and turned by 0.44 rad
    nm_body_state end;
    nm_trajectory_eval(&tr, 0.3, &end, NULL, NULL);
    assert_true(end.r[0] > 0.03);
    assert_true(angle_between(end.q, q0) > 0.4);
    // the intervals' rotations made once (nm_trajectory_prepare) give the same states to the bit
    nm_body_state before[97], after;
    for (int i = 0; i < 97; i++)
        nm_trajectory_eval(&tr, 0.3 * i / 96.0 + 1e-5, &before[i], NULL, NULL);
    nm_trajectory_prepare(&tr);
    assert_true(tr.seg_ready);
    for (int i = 0; i < 97; i++) {
        nm_trajectory_eval(&tr, 0.3 * i / 96.0 + 1e-5, &after, NULL, NULL);
        assert_memory_equal(&after, &before[i], sizeof after);
    }
    nm_trajectory_free(&tr);
    for (int k = 0; k < 3; k++) {
        free(a[k]);
        free(w[k]);
    }
}

// film-type: world x, z and pitch of a planar motion give velocity and pitch rate
static void test_film_channels_planar_motion(void **state)
{
    (void)state;
    size_t n = 601;
    double dt = 5e-4;
    double *x = calloc(n, sizeof *x), *z = calloc(n, sizeof *z), *ry = calloc(n, sizeof *ry);
    for (size_t i = 0; i < n; i++) {
        double t = i * dt;
        x[i] = 0.1 * t * t;
        z[i] = 0.02 * sin(10 * t);
        ry[i] = -0.8 * (1 - cos(8 * t));
    }
    const double *pos[3] = {x, NULL, z}, *ang[3] = {NULL, ry, NULL};
    nm_trajectory tr;
    nm_error err;
    nm_assert_ok(nm_kin_from_film(&tr, n, 0.0, dt, pos, ang, 0, &err), &err);
    double max_v = 0, max_w = 0;
    for (size_t i = 2; i + 2 < n; i++) {
        double t = i * dt;
        max_v = fmax(max_v, fabs(tr.v[3 * i] - 0.2 * t));
        max_v = fmax(max_v, fabs(tr.v[3 * i + 2] - 0.2 * cos(10 * t)));
        max_w = fmax(max_w, fabs(tr.w[3 * i + 1] - (-6.4 * sin(8 * t))));
    }
    print_message("film: velocity error %.3g m/s, pitch rate error %.3g rad/s\n", max_v, max_w);
    assert_true(max_v < 1e-6);
    assert_true(max_w < 1e-4);
    nm_trajectory_free(&tr);
    free(x);
    free(z);
    free(ry);
}

// the NBDL example: T1 motion from film channels, planar, said so
static void test_nbdl_t1_from_channels(void **state)
{
    (void)state;
    nm_chset set;
    nm_error err;
    nm_assert_ok(nm_read_channels("dummy_inputs/csv/NBDL_12g_1607.csv", NULL, &set, &err), &err);
    nm_trajectory tr;
    nm_assert_ok(nm_kin_from_channels(&tr, &set, "t1", NULL, 60, &err), &err);
    assert_true(tr.planar);
    assert_non_null(strstr(tr.notes, "planar"));
    assert_non_null(strstr(tr.notes, "film"));
    // the measured T1 x displacement peaks at 90.2 mm (source data), the smoothed one near it
    double peak = 0;
    for (size_t i = 0; i < tr.n; i++)
        peak = fmax(peak, tr.r[3 * i]);
    nm_assert_near(peak, 0.0902, 0.002);
    // a missing role is named
    nm_trajectory t2;
    assert_int_equal(nm_kin_from_channels(&t2, &set, "neckup", NULL, 60, &err), NM_ERR_INPUT);
    assert_non_null(strstr(err.msg, "neckup.ax"));
    nm_trajectory_free(&tr);
    nm_chset_free(&set);
}

// the analytic half-sine pulse: delta-v 2 peak duration / pi, continuous at the pulse's end,
// and its velocity is the derivative of its position
static void test_halfsine_pulse_delta_v_and_continuity(void **state)
{
    (void)state;
    nm_halfsine p = {15 * 9.80665, 0.1};
    nm_body_state a, b, c;
    nm_kin_halfsine_motion(&p, 0.1, &a);
    nm_assert_near(a.v[0], -2 * p.peak * p.duration / 3.14159265358979323846, 1e-12);
    nm_kin_halfsine_motion(&p, 0.1 - 1e-9, &b);
    nm_kin_halfsine_motion(&p, 0.1 + 1e-9, &c);
    nm_assert_near(c.r[0] - b.r[0], a.v[0] * 2e-9, 1e-12); // no jump in position at the end
    nm_assert_near(b.v[0], c.v[0], 1e-6);
    nm_kin_halfsine_motion(&p, 0.05 - 1e-6, &b);
    nm_kin_halfsine_motion(&p, 0.05 + 1e-6, &c);
    nm_kin_halfsine_motion(&p, 0.05, &a);
    nm_assert_near((c.r[0] - b.r[0]) / 2e-6, a.v[0], 1e-6);
    nm_assert_near((c.v[0] - b.v[0]) / 2e-6, -p.peak, 1e-3); // peak acceleration at mid-pulse
    assert_true(a.q[0] == 1.0 && a.w[1] == 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sensor_signals_reconstruct_analytic_3d_motion),
        cmocka_unit_test(test_film_channels_planar_motion),
        cmocka_unit_test(test_nbdl_t1_from_channels),
        cmocka_unit_test(test_halfsine_pulse_delta_v_and_continuity),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
