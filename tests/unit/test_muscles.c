/* the muscles: the muscle file of the deck (all 72 HYOID muscles), the Millard curves against the
 * points OpenSim builds them through, the tabulation against the exact Bezier curves, the
 * tension's derivatives, the activation dynamics against the analytic first-order solution, the
 * schedule file, the static checks at the neutral posture (passive forces small, moment arms about
 * C4-C5 with the anatomical sign), the errors, and the postures */
#include <dirent.h>
#include <hdf5.h>
#include <hdf5_hl.h>
#include <unistd.h>

#include "neckmon/dyn.h"
#include "neckmon/report.h"
#include "neckmon/model.h"
#include "neckmon/sim.h"
#include "nm_test.h"

#define DECK "neckmodel/male50.json"
#define POSTURES "neckmodel/postures_male50.json"
#define DEG (180.0 / 3.14159265358979323846)

static nm_model *deck(void)
{
    nm_model *m;
    nm_error err;
    nm_assert_ok(nm_model_load(DECK, &m, &err), &err);
    return m;
}

// ---------------------------------------------------------------- the muscle file

static void test_deck_carries_the_72_hyoid_muscles_with_their_constants(void **state)
{
    (void)state;
    nm_model *m = deck();
    assert_int_equal(m->nmus, 72);
    int groups[NM_MUSCLE_NGROUPS] = {0}, left = 0;
    for (int i = 0; i < m->nmus; i++) {
        groups[m->mus[i].group]++;
        left += m->mus[i].side == 'L';
        assert_true(m->mus[i].npts >= 2 && m->mus[i].npts <= 8);
    }
    print_message("%d flexors, %d extensors, %d left\n", groups[0], groups[1], left);
    assert_int_equal(groups[NM_MUSCLE_FLEXOR], 40);
    assert_int_equal(groups[NM_MUSCLE_EXTENSOR], 32);
    assert_int_equal(left, 36);
    // the .osim's numbers, converted: sternocleidomastoid and the 8-point longus colli
    const nm_muscle *scm = &m->mus[nm_model_muscle(m, "stern_mast")];
    nm_assert_near(scm->f_max, 186.165, 1e-9);
    nm_assert_near(scm->l_opt, 0.108, 1e-12);
    nm_assert_near(scm->l_slack, 0.056123, 1e-12);
    nm_assert_near(scm->pennation, 0.261799388, 1e-7); // 7 digits in the file
    assert_int_equal(scm->body[0], NM_BODY_T1); // the sternum (ribcage, welded to the thorax)
    assert_int_equal(scm->body[1], NM_BODY_HEAD);
    const nm_muscle *lc = &m->mus[nm_model_muscle(m, "long_col_c1thx")];
    assert_int_equal(lc->npts, 8);
    assert_int_equal(lc->body[7], nm_model_body(m, "C1"));
    // the law: Millard2012EquilibriumMuscle defaults (OPENSIM_MILLARD)
    nm_assert_near(m->mlaw.tau_act, 0.010, 1e-15);
    nm_assert_near(m->mlaw.tau_deact, 0.040, 1e-15);
    nm_assert_near(m->mlaw.a_min, 0.01, 1e-15);
    nm_assert_near(m->mlaw.damping, 0.1, 1e-15);
    nm_assert_near(m->mlaw.v_max, 10.0, 1e-15);
    nm_assert_near(m->mlaw.cos_pen_min, 0.1, 1e-6);
    assert_string_equal(m->muscles_path, "neckmodel/muscles_male50.json");
    assert_int_equal(strlen(m->muscles_sha256), 64);
    nm_model_free(m);
}

// the left and right muscles mirror each other (y -> -y) in the neutral posture
static void test_left_and_right_muscles_mirror(void **state)
{
    (void)state;
    nm_model *m = deck();
    int pairs = 0;
    double worst = 0;
    for (int i = 0; i < m->nmus; i++) {
        char name[48];
        snprintf(name, sizeof name, "%s_L", m->mus[i].name);
        int k = nm_model_muscle(m, name);
        if (k < 0)
            continue;
        pairs++;
        assert_int_equal(m->mus[k].npts, m->mus[i].npts);
        worst = fmax(worst, fabs(m->mus[k].l_neutral - m->mus[i].l_neutral));
    }
    print_message("%d pairs, largest left-right difference of the neutral length %.3f mm\n", pairs,
                  1e3 * worst);
    assert_int_equal(pairs, 36);
    assert_true(worst < 2e-3); // HYOID's hyoid attachments are not exactly mirrored
    nm_model_free(m);
}

// ---------------------------------------------------------------- the curves

/* the points OpenSim's curves are built through (SmoothSegmentedFunctionFactory): active
 * force-length 0 at 0.4441 and 1.8123 with slope 0, 1 at the optimal length with slope 0;
 * passive 0 at strain 0 and 1 at strain 0.7 with slope 2 / 0.7; force-velocity 0 at -1 with slope
 * 0, 1 at 0 with slope 5, 1.4 at +1 with slope 0; and linear with the end slopes beyond */
static void test_millard_curves_pass_through_their_defining_points(void **state)
{
    (void)state;
    nm_model *m = deck();
    const nm_muscle_law *L = &m->mlaw;
    struct { int c; double x, y, slope; } pt[] = {
        {0, 0.4441, 0, 0}, {0, 1.0, 1, 0}, {0, 1.8123, 0, 0}, {0, 0.3, 0, 0}, {0, 2.0, 0, 0},
        {1, 1.0, 0, 0}, {1, 1.7, 1, 2.0 / 0.7}, {1, 0.9, 0, 0}, {1, 1.8, 1 + 0.1 * 2.0 / 0.7, 2.0 / 0.7},
        {2, -1.0, 0, 0}, {2, 0.0, 1, 5}, {2, 1.0, 1.4, 0}, {2, -1.5, 0, 0}, {2, 1.5, 1.4, 0},
    };
    const nm_mcurve *tab[3] = {&L->active, &L->passive, &L->velocity};
    for (size_t k = 0; k < sizeof pt / sizeof pt[0]; k++) {
        double s, y = nm_muscle_curve_exact(L, pt[k].c, pt[k].x, &s), st, yt;
        nm_assert_near(y, pt[k].y, 2e-6); // 2.857143 in the file for 2 / 0.7
        nm_assert_near(s, pt[k].slope, 1e-5);
        yt = nm_mcurve_eval(tab[pt[k].c], pt[k].x, &st);
        nm_assert_near(yt, pt[k].y, 2e-6);
        nm_assert_near(st, pt[k].slope, 1e-5);
    }
    // shapes: the active curve rises to 1 and falls, the others never fall
    for (double x = 0.45; x < 1.8; x += 0.01) {
        double s, sp;
        nm_muscle_curve_exact(L, 0, x, &s);
        assert_true(x < 1.0 ? s >= 0 : s <= 1e-12);
        assert_true(nm_muscle_curve_exact(L, 1, x, &sp) >= 0 && sp >= 0);
    }
    print_message("fL(0.73) = %.4f, fL(1.5) = %.4f, fPE(1.365) = %.4f, fV(-0.5) = %.4f, "
                  "fV(0.5) = %.4f\n", nm_muscle_curve_exact(L, 0, 0.73, &(double){0}),
                  nm_muscle_curve_exact(L, 0, 1.5, &(double){0}),
                  nm_muscle_curve_exact(L, 1, 1.365, &(double){0}),
                  nm_muscle_curve_exact(L, 2, -0.5, &(double){0}),
                  nm_muscle_curve_exact(L, 2, 0.5, &(double){0}));
    nm_model_free(m);
}

// the tables the right-hand side uses against the exact Bezier curves, values and slopes
static void test_tabulated_curves_match_the_exact_bezier_curves(void **state)
{
    (void)state;
    nm_model *m = deck();
    const nm_muscle_law *L = &m->mlaw;
    const nm_mcurve *tab[3] = {&L->active, &L->passive, &L->velocity};
    double lo[3] = {0.3, 0.9, -1.2}, hi[3] = {1.9, 1.9, 1.2}, worst = 0, worst_s = 0;
    unsigned seed = 7u;
    for (int c = 0; c < 3; c++)
        for (int k = 0; k < 5000; k++) {
            seed = seed * 1664525u + 1013904223u;
            double x = lo[c] + (hi[c] - lo[c]) * (seed >> 8) / 16777216.0, s, st, fl, dfl, fp, dfp;
            double y = nm_muscle_curve_exact(L, c, x, &s), yt = nm_mcurve_eval(tab[c], x, &st);
            worst = fmax(worst, fabs(y - yt));
            worst_s = fmax(worst_s, fabs(s - st) / (1 + fabs(s)));
            if (c < 2) { // the common length table agrees with its own curve's
                nm_mcurve2_eval(&L->length, x, &fl, &dfl, &fp, &dfp);
                worst = fmax(worst, fabs((c ? fp : fl) - y));
                worst_s = fmax(worst_s, fabs((c ? dfp : dfl) - s) / (1 + fabs(s)));
            }
        }
    print_message("tabulated against exact: value %.2e, slope %.2e (relative)\n", worst, worst_s);
    assert_true(worst < 1e-7);
    assert_true(worst_s < 1e-4);
    nm_model_free(m);
}

// ---------------------------------------------------------------- the tension

// the rigid-tendon law by hand at a point of the plateau, and its derivatives by differences
static void test_tension_law_and_its_derivatives(void **state)
{
    (void)state;
    nm_model *m = deck();
    const nm_muscle_law *L = &m->mlaw;
    const nm_muscle *u = &m->mus[nm_model_muscle(m, "stern_mast")];
    // at the optimal fibre length, isometric: F = F_max a cos(phi_opt) (fPE(1) = 0)
    double xopt = u->l_opt * cos(u->pennation), dl, dv;
    double t = nm_muscle_tension_d(L, u, u->l_slack + xopt, 0.0, 0.6, &dl, &dv);
    nm_assert_near(t, u->f_max * 0.6 * cos(u->pennation), 1e-6);
    assert_true(nm_muscle_tension_d(L, u, 0.9 * u->l_slack, 0.0, 1.0, &dl, &dv) == 0.0);
    double worst = 0;
    double ls[4] = {0.7, 1.0, 1.2, 1.45}, vs[5] = {-0.6, -0.05, 0.0, 0.08, 0.5}, as[3] = {0, 0.3, 1};
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 5; j++)
            for (int k = 0; k < 3; k++) {
                double l = u->l_slack + ls[i] * xopt, v = vs[j] * L->v_max * u->l_opt;
                double h = 1e-7, f = nm_muscle_tension_d(L, u, l, v, as[k], &dl, &dv), a, b;
                if (f < 0.01 * u->f_max) // the rounded clamp: differences are poor near its ends
                    continue;
                double fl = (nm_muscle_tension_d(L, u, l + h, v, as[k], &a, &b) -
                             nm_muscle_tension_d(L, u, l - h, v, as[k], &a, &b)) / (2 * h);
                double hv = 1e-6;
                double fv = (nm_muscle_tension_d(L, u, l, v + hv, as[k], &a, &b) -
                             nm_muscle_tension_d(L, u, l, v - hv, as[k], &a, &b)) / (2 * hv);
                worst = fmax(worst, fabs(fl - dl) / (fabs(dl) + 1e3));
                worst = fmax(worst, fabs(fv - dv) / (fabs(dv) + 10));
            }
    print_message("worst tension slope error %.2e\n", worst);
    assert_true(worst < 1e-5);
    nm_model_free(m);
}

// ---------------------------------------------------------------- activation

/* the seed 003 scheme against the closed form: from onset, a_hat = u (1 - exp(-(t - on)/tau_act));
 * after the excitation ends, a_hat(off) exp(-(t - off)/tau_deact); a = a_min + (1 - a_min) a_hat */
static void test_scheme_activation_is_the_analytic_first_order_solution(void **state)
{
    (void)state;
    nm_model *m = deck();
    nm_excitation ex = nm_excitation_seed003();
    ex.level = 0.8;
    nm_activation act;
    nm_error err;
    nm_assert_ok(nm_activation_build(&act, m, &ex, -0.02, 0.3, &err), &err);
    int fl = nm_model_muscle(m, "stern_mast"), ext = nm_model_muscle(m, "splen_cap_sklc6");
    double ta = m->mlaw.tau_act, td = m->mlaw.tau_deact, am = m->mlaw.a_min, worst = 0;
    double on = 0.074, off = 0.174;
    double *a = calloc((size_t)m->nmus, sizeof *a);
    for (double t = -0.02; t <= 0.3; t += 0.00037) {
        for (int g = 0; g < 2; g++) {
            double u = g ? 0.8 * 0.7 : 0.8, ah;
            if (t < on)
                ah = 0;
            else if (t < off)
                ah = u * (1 - exp(-(t - on) / ta));
            else
                ah = u * (1 - exp(-(off - on) / ta)) * exp(-(t - off) / td);
            double want = am + (1 - am) * ah;
            worst = fmax(worst, fabs(nm_activation_at(&act, g ? ext : fl, t) - want));
        }
        nm_activation_eval(&act, t, a);
        nm_assert_near(a[fl], nm_activation_at(&act, fl, t), 1e-15);
    }
    print_message("scheme against the closed form: %.2e\n", worst);
    assert_true(worst < 1e-12);
    // the flexors at 10 ms after onset: 1 - 1/e of the way, extensors at 70 % of that
    nm_assert_near(nm_activation_at(&act, fl, on + ta), am + (1 - am) * 0.8 * (1 - exp(-1)), 1e-12);
    nm_activation_free(&act);
    // passive: every activation 0, no minimum
    nm_excitation pas = {.kind = NM_EXCITE_PASSIVE};
    nm_assert_ok(nm_activation_build(&act, m, &pas, 0.0, 0.3, &err), &err);
    nm_activation_eval(&act, 0.1, a);
    for (int i = 0; i < m->nmus; i++)
        assert_true(a[i] == 0.0);
    nm_activation_free(&act);
    free(a);
    nm_model_free(m);
}

/* a schedule file: a ramp up (tau_act while u > a: a = s (t - tau) + s tau exp(-t / tau)), then a
 * ramp down that crosses a (tau switches there, found in closed form) and a step; one muscle
 * column overrides its group's */
static void test_schedule_activation_ramps_steps_and_columns(void **state)
{
    (void)state;
    nm_model *m = deck();
    const char *csv = "# a test schedule\n"
                      "time_ms,flexor,extensor,stern_mast\n"
                      "0,0,0,0\n"
                      "50,0.5,0.2,1\n"
                      "100,0.0,0.2,1\n"
                      "100,0.0,0.6,0\n"
                      "200,0,0.6,0\n";
    nm_excitation ex;
    nm_error err;
    nm_assert_ok(nm_excitation_parse(csv, strlen(csv), "test.csv", &ex, &err), &err);
    assert_int_equal(ex.ncol, 3);
    assert_int_equal((int)ex.n, 5);
    nm_activation act;
    nm_assert_ok(nm_activation_build(&act, m, &ex, 0.0, 0.2, &err), &err);
    double ta = m->mlaw.tau_act, td = m->mlaw.tau_deact, am = m->mlaw.a_min;
    int fl = nm_model_muscle(m, "cleid_mast"), scm = nm_model_muscle(m, "stern_mast");
    int scm_l = nm_model_muscle(m, "stern_mast_L"), ext = nm_model_muscle(m, "trap_cl");
    double s = 0.5 / 0.05, worst = 0;
    for (double t = 0; t <= 0.05; t += 0.001) { // the flexors' ramp from 0
        double ah = s * (t - ta) + s * ta * exp(-t / ta);
        worst = fmax(worst, fabs(nm_activation_at(&act, fl, t) - (am + (1 - am) * ah)));
    }
    print_message("ramp against the closed form: %.2e\n", worst);
    assert_true(worst < 1e-12);
    // the ramp down from (50 ms, u 0.5) crosses a_hat; integrate the ODE finely and compare
    double ah = s * (0.05 - ta) + s * ta * exp(-0.05 / ta), t = 0.05, h = 1e-6, err_max = 0;
    while (t < 0.2 - 1e-12) {
        double u = t < 0.1 ? 0.5 - s * (t - 0.05) : 0.0, uh = t + h < 0.1 ? 0.5 - s * (t + h - 0.05) : 0.0;
        double k1 = (u - ah) / (u > ah ? ta : td);
        double a2 = ah + h * k1, k2 = (uh - a2) / (uh > a2 ? ta : td);
        ah += 0.5 * h * (k1 + k2);
        t += h;
        err_max = fmax(err_max, fabs(nm_activation_at(&act, fl, t) - (am + (1 - am) * ah)));
    }
    print_message("ramp down and hold against Heun with 1 us steps: %.2e\n", err_max);
    assert_true(err_max < 1e-6);
    // columns: stern_mast (and stern_mast_L, its name without _L) at 1 from 50 to 100 ms
    assert_true(nm_activation_at(&act, scm, 0.099) > nm_activation_at(&act, fl, 0.099) + 0.3);
    nm_assert_near(nm_activation_at(&act, scm, 0.08), nm_activation_at(&act, scm_l, 0.08), 0);
    // the extensors' step at 100 ms from 0.2 to 0.6: the jump in u is seen after it only
    double e0 = nm_activation_at(&act, ext, 0.1 - 1e-9), e1 = nm_activation_at(&act, ext, 0.1 + 0.004);
    assert_true(e1 > e0);
    nm_activation_free(&act);
    nm_excitation_free(&ex);
    nm_model_free(m);
}

// errors of the schedule file name the line and what was expected
static void test_schedule_errors_name_the_line(void **state)
{
    (void)state;
    struct { const char *text, *want; long line; } bad[] = {
        {"t,flexor\n0,0\n", "expected time_ms or time_s", 1},
        {"time_ms,flexor\n0,0\n10,1.5\n", "outside [0, 1]", 3},
        {"time_ms,flexor\n10,0\n5,0\n", "goes back", 3},
        {"time_ms,flexor,extensor\n0,0\n", "expected 3 columns", 2},
        {"time_ms,flexor\n", "no excitation rows", 1},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        nm_excitation ex;
        nm_error err;
        assert_int_equal(nm_excitation_parse(bad[k].text, strlen(bad[k].text), "s.csv", &ex, &err),
                         NM_ERR_INPUT);
        char buf[1024];
        nm_error_format(&err, buf, sizeof buf);
        print_message("%s\n", buf);
        assert_non_null(strstr(buf, bad[k].want));
        assert_int_equal(err.line, bad[k].line);
    }
    // a schedule without a column for some muscle
    nm_model *m = deck();
    const char *csv = "time_ms,flexor\n0,1\n";
    nm_excitation ex;
    nm_activation act;
    nm_error err;
    nm_assert_ok(nm_excitation_parse(csv, strlen(csv), "s.csv", &ex, &err), &err);
    assert_int_equal(nm_activation_build(&act, m, &ex, 0, 0.1, &err), NM_ERR_INPUT);
    assert_non_null(strstr(err.msg, "no column"));
    nm_excitation_free(&ex);
    nm_model_free(m);
}

// ---------------------------------------------------------------- static checks

// the deck in its neutral posture, muscles passive, forces evaluated into d
static nm_model *neutral(nm_dyn *d)
{
    nm_model *m = deck();
    nm_error err;
    nm_assert_ok(nm_dyn_init(d, m, NULL, &err), &err);
    nm_dyn_forces(d);
    return m;
}

/* with activation 0 at the neutral posture every muscle's passive force is below 5 % of its
 * maximum isometric force and below 10 N (the bound; the fibres sit at 0.65 to 1.16 optimal
 * lengths); the net load they put on the head is reported */
static void test_passive_forces_at_neutral_are_small(void **state)
{
    (void)state;
    nm_dyn d;
    nm_model *m = neutral(&d);
    double worst = 0, worst_ratio = 0, total = 0;
    int at = 0;
    for (int i = 0; i < m->nmus; i++) {
        total += d.mus_force[i];
        if (d.mus_force[i] > worst) {
            worst = d.mus_force[i];
            at = i;
        }
        worst_ratio = fmax(worst_ratio, d.mus_force[i] / m->mus[i].f_max);
    }
    print_message("passive at neutral: largest %.2f N (%s, %.1f %% of F_max), largest share "
                  "%.1f %%, sum %.1f N; net on the head %.1f N, %.2f N m pitch\n", worst,
                  m->mus[at].name, 100 * worst / m->mus[at].f_max, 100 * worst_ratio, total,
                  sqrt(d.F[NM_BODY_HEAD][0] * d.F[NM_BODY_HEAD][0] + d.F[NM_BODY_HEAD][2] * d.F[NM_BODY_HEAD][2]),
                  d.T[NM_BODY_HEAD][1]);
    assert_true(worst_ratio < 0.05);
    assert_true(worst < 10.0);
    // the joints' preload holds them: every free body in equilibrium at the neutral posture
    double res = nm_dyn_hold_pose(&d, 0x1FEu);
    print_message("after the hold: largest residual load %.2e\n", res);
    assert_true(res < 1e-9);
    nm_dyn_free(&d);
    nm_model_free(m);
}

/* each muscle's moment arm about C4-C5 flexion: flexors in front (+), extensors behind (-), for
 * every muscle crossing C4-C5 whose line is more than 6 mm from the joint centre. Closer lines
 * attach near the transverse processes (scalenes, the C1-C5 longus colli from the C5 tubercle):
 * lateral flexors whose sagittal arm is within the spread of the attachment; reported, not
 * asserted. Muscles that do not cross C4-C5 are checked at the highest joint they cross. */
static void test_moment_arms_about_c4_c5_have_the_anatomical_sign(void **state)
{
    (void)state;
    nm_dyn d;
    nm_model *m = neutral(&d);
    const int c45 = 3;
    int checked = 0, near = 0, elsewhere = 0;
    for (int i = 0; i < m->nmus; i++) {
        const nm_muscle *u = &m->mus[i];
        int lo = NM_NBODY, hi = -1;
        for (int k = 0; k < u->npts; k++) {
            lo = u->body[k] < lo ? u->body[k] : lo;
            hi = u->body[k] > hi ? u->body[k] : hi;
        }
        int j = lo <= m->joint[c45].lower && hi >= m->joint[c45].upper ? c45 : hi - 1;
        double arm = 1e3 * nm_muscle_flexion_arm(&d, i, j);
        double want = u->group == NM_MUSCLE_FLEXOR ? 1.0 : -1.0;
        if (fabs(arm) < 6.0) {
            near++;
            if (u->side == 'R')
                print_message("  near the axis: %-18s %-8s %-6s %+6.1f mm\n", u->name,
                              nm_muscle_group_name(u->group), m->joint[j].name, arm);
            continue;
        }
        if (j == c45)
            checked++;
        else
            elsewhere++;
        if (arm * want <= 0)
            fail_msg("%s (%s) has arm %+.1f mm about %s", u->name, nm_muscle_group_name(u->group),
                     arm, m->joint[j].name);
    }
    print_message("signs asserted: %d muscles about C4-C5, %d at their highest joint; %d within "
                  "6 mm (reported)\n", checked, elsewhere, near);
    assert_int_equal(checked + elsewhere + near, m->nmus);
    assert_true(checked >= 30);
    nm_dyn_free(&d);
    nm_model_free(m);
}

// ---------------------------------------------------------------- errors

// write the deck and a muscle file edited by one replacement into a folder; load; the error;
// the line the replacement starts on, and the error's line
static long load_with_edit(void **state, const char *from, const char *to, const char *want,
                           long *line)
{
    char *deck_text, *mus_text;
    size_t n1, n2;
    nm_error err;
    nm_assert_ok(nm_read_file(DECK, 1 << 26, &deck_text, &n1, &err), &err);
    nm_assert_ok(nm_read_file("neckmodel/muscles_male50.json", 1 << 26, &mus_text, &n2, &err), &err);
    char *hit = strstr(mus_text, from);
    assert_non_null(hit);
    FILE *fp = fopen(nm_test_tmpdir_path(state, "muscles_male50.json"), "w");
    fprintf(fp, "%.*s%s%s", (int)(hit - mus_text), mus_text, to, hit + strlen(from));
    fclose(fp);
    fp = fopen(nm_test_tmpdir_path(state, "deck.json"), "w");
    fputs(deck_text, fp);
    fclose(fp);
    nm_model *m;
    assert_int_equal(nm_model_load(nm_test_tmpdir_path(state, "deck.json"), &m, &err), NM_ERR_INPUT);
    char buf[2048];
    nm_error_format(&err, buf, sizeof buf);
    print_message("%s\n", buf);
    assert_non_null(strstr(buf, want));
    assert_non_null(strstr(buf, "muscles_male50.json"));
    if (line)
        *line = nm_text_line(mus_text, n2, hit);
    free(deck_text);
    free(mus_text);
    return err.line;
}

static void test_muscle_file_errors_name_the_muscle_and_the_field(void **state)
{
    static const char *const EDIT[][3] = {
        {"\"f_max\": 186.165", "\"f_max\": -186.165", "muscle 'stern_mast'"},
        {"\"f_max\": 186.165", "\"f_max\": -186.165", "field 'f_max'"},
        {"\"group\": \"flexor\"", "\"group\": \"bender\"", "field 'group'"},
        {"\"body\": \"T1\"", "\"body\": \"T2\"", "unknown body 'T2'"},
        {"\"source\": \"HYOID_OSIM, DESIGN\"", "\"source\": \"NOWHERE\"",
         "key 'NOWHERE' is not in 'sources'"},
        {"\"tau_act\": 10", "\"tau_act\": -10", "law activation"},
        {"\"isometric_slope\": 5", "\"isometric_slope\": 0.5", "law force_velocity"},
    };
    for (size_t i = 0; i < sizeof EDIT / sizeof *EDIT; i++)
        load_with_edit(state, EDIT[i][0], EDIT[i][1], EDIT[i][2], NULL);
    long line = 0; // a syntax error: the file and the line it is on
    long err_line = load_with_edit(state, "\"f_max\": 109.62,", "\"f_max\": 109.62,,",
                                   "not valid JSON", &line);
    assert_true(line > 1);
    assert_int_equal(err_line, line);
}

// a deck whose "muscles" key names a missing file says so; a deck without the key has none
static void test_deck_muscles_key(void **state)
{
    char *text;
    size_t n;
    nm_error err;
    nm_assert_ok(nm_read_file(DECK, 1 << 26, &text, &n, &err), &err);
    nm_model *m;
    assert_int_equal(nm_model_parse(text, n, nm_test_tmpdir_path(state, "x.json"), &m, &err),
                     NM_ERR_INPUT);
    assert_non_null(strstr(err.msg, "cannot read the muscle file"));
    char *key = strstr(text, "\"muscles\": \"muscles_male50.json\"");
    assert_non_null(key);
    memcpy(key, "\"xmuscle\"", 9); // rename the key: the deck has no muscles
    nm_assert_ok(nm_model_parse(text, n, DECK, &m, &err), &err);
    assert_int_equal(m->nmus, 0);
    nm_model_free(m);
    free(text);
}

// ---------------------------------------------------------------- postures

/* HF: the head flexed 20 deg relative to T1 in the posture's deck, every rest length kept, the
 * posterior elements of the upper neck pre-strained and the anterior slack; the posture held at
 * t0. TL: the whole neck turned 10 deg forward, no element pre-strained. */
static void test_postures_turn_the_deck_and_keep_rest_lengths(void **state)
{
    (void)state;
    nm_model *m = deck();
    nm_posture_set ps;
    nm_error err;
    nm_assert_ok(nm_posture_load(POSTURES, &ps, &err), &err);
    assert_int_equal(ps.n, 4);
    const nm_posture *hf = nm_posture_find(&ps, "HF"), *tl = nm_posture_find(&ps, "TL");
    assert_non_null(hf);
    assert_non_null(nm_posture_find(&ps, "HF/TL"));
    double sum = 0;
    for (int j = 0; j < NM_NJOINT; j++)
        sum += hf->flexion[j];
    nm_assert_near(sum * DEG, 20.0, 1e-3);
    nm_assert_near(tl->torso_pitch * DEG, -10.0, 1e-12);
    nm_model *p;
    nm_assert_ok(nm_model_posture(m, hf, &p, &err), &err);
    // the head's CoM-to-condyle line turned forward by 20 deg: -20 deg about y
    const double *v0 = m->condyle_head, *v1 = p->condyle_head;
    double turn = atan2(v0[2] * v1[0] - v0[0] * v1[2], v0[0] * v1[0] + v0[2] * v1[2]) * DEG;
    print_message("HF: the head turned %.2f deg about y relative to T1\n", turn);
    nm_assert_near(turn, -20.0, 1e-9);
    double cl_up = 0, all_min = 1;
    for (int i = 0; i < m->nlig; i++) {
        assert_true(p->lig[i].l0 == m->lig[i].l0);
        if (p->lig[i].type == NM_LIG_CL && strcmp(p->lig[i].level, "C1-C2") == 0)
            cl_up = fmax(cl_up, p->lig[i].prestrain);
        if (p->lig[i].type == NM_LIG_ALL)
            all_min = fmin(all_min, p->lig[i].prestrain);
    }
    double paam = p->lig[0].prestrain;
    for (int i = 0; i < m->nlig; i++)
        if (p->lig[i].type == NM_LIG_PAAM)
            paam = p->lig[i].prestrain;
    print_message("HF pre-strain: C1-C2 PAAM %.1f %%, C1-C2 CL %.1f %%, ALL smallest %.1f %%\n",
                  100 * paam, 100 * cl_up, 100 * all_min);
    assert_true(paam > 0.02);
    assert_true(all_min < 0);
    // held: the elements in equilibrium at t0
    nm_dyn d;
    nm_assert_ok(nm_dyn_init(&d, p, NULL, &err), &err);
    nm_dyn_forces(&d);
    double before = fabs(d.T[NM_BODY_HEAD][1]);
    double res = nm_dyn_hold_pose(&d, 0x1FEu);
    print_message("HF at t0: head pitch moment %.2f N m before the hold, residual %.1e after\n",
                  before, res);
    assert_true(before > 0.1);
    assert_true(res < 1e-9);
    nm_dyn_free(&d);
    nm_model_free(p);
    // TL: a rigid turn, nothing pre-strained, muscle lengths unchanged
    nm_assert_ok(nm_model_posture(m, tl, &p, &err), &err);
    for (int i = 0; i < m->nlig; i++)
        nm_assert_near(p->lig[i].prestrain, m->lig[i].prestrain, 1e-12);
    for (int i = 0; i < m->nmus; i++)
        nm_assert_near(p->mus[i].l_neutral, m->mus[i].l_neutral, 1e-12);
    nm_assert_near((p->joint[0].tilt - m->joint[0].tilt) * DEG, -10.0, 1e-9);
    nm_model_free(p);
    nm_model_free(m);
}

// ---------------------------------------------------------------- outputs

/* every muscle's length, tension and activation recorded and written to timeseries.h5 as
 * /muscles/{names,length,force,activation} (samples x muscles, units attached); the peaks */
static void test_record_and_timeseries_carry_the_muscles(void **state)
{
    nm_model *m = deck();
    nm_dyn d;
    nm_error err;
    nm_assert_ok(nm_dyn_init(&d, m, NULL, &err), &err);
    nm_run_record r;
    nm_assert_ok(nm_run_record_alloc(&r, m, 3, &err), &err);
    assert_int_equal(r.nmus, 72);
    for (int k = 0; k < 3; k++) {
        for (int i = 0; i < m->nmus; i++)
            d.mus_act[i] = 0.25 * k;
        d.bs[NM_BODY_HEAD].r[0] = m->body[NM_BODY_HEAD].com0[0] - 0.004 * k; // the head back
        nm_dyn_forces(&d);
        nm_assert_ok(nm_run_record_add(&r, 0.01 * k, &d, &err), &err);
    }
    int scm = nm_model_muscle(m, "stern_mast");
    double f, t, a;
    nm_run_muscle_peak(&r, scm, &f, &t, &a);
    print_message("stern_mast: peak %.1f N at %.2f s, activation %.2f\n", f, t, a);
    nm_assert_near(a, 0.5, 0);
    assert_true(f > 0.2 * m->mus[scm].f_max);
    const char *path = nm_test_tmpdir_path(state, "timeseries.h5");
    nm_assert_ok(nm_run_write_timeseries(&r, m, NULL, path, &err), &err);
    hid_t h = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(h >= 0);
    hsize_t dims[2];
    H5T_class_t cls;
    size_t sz;
    const char *sets[3] = {"/muscles/length", "/muscles/force", "/muscles/activation"};
    const char *units[3] = {"m", "N", "1"};
    for (int k = 0; k < 3; k++) {
        char unit[16];
        assert_true(H5LTget_dataset_info(h, sets[k], dims, &cls, &sz) >= 0);
        assert_int_equal((int)dims[0], 3);
        assert_int_equal((int)dims[1], 72);
        assert_true(H5LTget_attribute_string(h, sets[k], "unit", unit) >= 0);
        assert_string_equal(unit, units[k]);
    }
    double *force = calloc(3 * 72, sizeof *force);
    assert_true(H5LTread_dataset_double(h, "/muscles/force", force) >= 0);
    nm_assert_near(force[2 * 72 + scm], r.mus_force[2 * 72 + scm], 0);
    assert_true(H5LTget_dataset_info(h, "/muscles/names", dims, &cls, &sz) >= 0);
    assert_int_equal((int)dims[0], 72);
    char *names = calloc(72, sz);
    hid_t ds = H5Dopen2(h, "/muscles/names", H5P_DEFAULT), ty = H5Dget_type(ds);
    assert_true(H5Dread(ds, ty, H5S_ALL, H5S_ALL, H5P_DEFAULT, names) >= 0);
    assert_string_equal(names + (size_t)scm * sz, "stern_mast");
    H5Tclose(ty);
    H5Dclose(ds);
    H5Fclose(h);
    free(names);
    free(force);
    nm_run_record_free(&r);
    nm_dyn_free(&d);
    nm_model_free(m);
}

static int tmp_setup(void **state) { return nm_test_tmpdir_setup(state, "muscles"); }

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_deck_carries_the_72_hyoid_muscles_with_their_constants),
        cmocka_unit_test(test_left_and_right_muscles_mirror),
        cmocka_unit_test(test_millard_curves_pass_through_their_defining_points),
        cmocka_unit_test(test_tabulated_curves_match_the_exact_bezier_curves),
        cmocka_unit_test(test_tension_law_and_its_derivatives),
        cmocka_unit_test(test_scheme_activation_is_the_analytic_first_order_solution),
        cmocka_unit_test(test_schedule_activation_ramps_steps_and_columns),
        cmocka_unit_test(test_schedule_errors_name_the_line),
        cmocka_unit_test(test_passive_forces_at_neutral_are_small),
        cmocka_unit_test(test_moment_arms_about_c4_c5_have_the_anatomical_sign),
        cmocka_unit_test_setup_teardown(test_muscle_file_errors_name_the_muscle_and_the_field,
                                        tmp_setup, nm_test_tmpdir_teardown),
        cmocka_unit_test_setup_teardown(test_deck_muscles_key, tmp_setup, nm_test_tmpdir_teardown),
        cmocka_unit_test(test_postures_turn_the_deck_and_keep_rest_lengths),
        cmocka_unit_test_setup_teardown(test_record_and_timeseries_carry_the_muscles, tmp_setup,
                                        nm_test_tmpdir_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
