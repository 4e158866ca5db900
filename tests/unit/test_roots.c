/* Limit crossings, found on the integrator's interpolant of each step (src/sim): the first
 * upward crossing of a strain level lands on the analytic instant; only the first crossing
 * counts; every ligament's failure strain is watched, and under progressive rupture a failed
 * ligament stops carrying load and the motion changes. */
#include <math.h>

#include "neckmon/kin.h"
#include "neckmon/model.h"
#include "neckmon/sim.h"
#include "nm_test.h"

#define G 9.80665

/* C2 lifted straight up (-z) at V m/s from rest, C3 and below held, the rest free: the C2-C3
 * ligaments' strains are functions of t alone (10 mm in 20 ms: most of them fail) */
#define V 0.5

typedef struct {
    const nm_model *m;
    int body;
} lift;

static nm_status lift_motion(void *ctx, double t, nm_body_state *st)
{
    const lift *l = ctx;
    memset(st, 0, sizeof *st);
    memcpy(st->r, l->m->body[l->body].com0, sizeof st->r);
    st->r[2] -= V * t;
    st->v[2] = -V;
    st->q[0] = 1.0;
    return NM_OK;
}

// the strain of ligament i at time t of the lift, from the deck's geometry (unrotated bodies)
static double lift_strain(const nm_model *m, int i, int lifted, double t)
{
    const nm_ligament *l = &m->lig[i];
    double d[3];
    for (int k = 0; k < 3; k++) {
        double xa = m->body[l->body_a].com0[k] + l->pa[k], xb = m->body[l->body_b].com0[k] + l->pb[k];
        if (k == 2 && l->body_a == lifted)
            xa -= V * t;
        if (k == 2 && l->body_b == lifted)
            xb -= V * t;
        d[k] = xb - xa;
    }
    return (sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) - l->l0) / l->l0;
}

// the instant the lift takes ligament i to strain e (bisection), NAN if not within 20 ms
static double crossing(const nm_model *m, int i, int lifted, double e)
{
    if (lift_strain(m, i, lifted, 0) >= e || lift_strain(m, i, lifted, 0.02) < e)
        return NAN;
    double lo = 0, hi = 0.02;
    for (int it = 0; it < 80; it++) {
        double mid = 0.5 * (lo + hi);
        if (lift_strain(m, i, lifted, mid) < e)
            lo = mid;
        else
            hi = mid;
    }
    return 0.5 * (lo + hi);
}

static int body_index(const nm_model *m, const char *name)
{
    for (int b = 0; b < NM_NBODY; b++)
        if (strcmp(m->body[b].name, name) == 0)
            return b;
    fail_msg("no body %s", name);
    return -1;
}

/* the levels each[0 .. k) (NAN: the ligament's own e_fail) for every C2-C3 ligament, into lig
 * and level (room for 128); their count */
static size_t c2c3_levels(const nm_model *m, const double *each, int k, int *lig, double *level)
{
    int c2 = body_index(m, "C2"), c3 = body_index(m, "C3");
    size_t n = 0;
    for (int i = 0; i < m->nlig && n + (size_t)k <= 128; i++)
        if (m->lig[i].body_a == c3 && m->lig[i].body_b == c2)
            for (int j = 0; j < k; j++) {
                lig[n] = i;
                level[n++] = isnan(each[j]) ? m->lig[i].e_fail : each[j];
            }
    return n;
}

// the lift of lf->body for 20 ms, the bodies below it held, with the n strain levels watched
static nm_sim *lift_run(const nm_model *m, lift *lf, size_t n, const int *lig, const double *level)
{
    nm_error err;
    nm_sim *s;
    nm_sim_options o = nm_sim_defaults();
    nm_assert_ok(nm_sim_create(m, &o, &s, &err), &err);
    int up = lf->body;
    for (int b = 0; b < NM_NBODY; b++)
        if (b != up && (b == NM_BODY_T1 || m->body[b].com0[2] > m->body[up].com0[2]))
            nm_sim_fix(s, b); // T1 .. the body below held
    nm_sim_prescribe(s, up, (nm_motion){lift_motion, lf});
    nm_assert_ok(nm_sim_watch_strains(s, n, lig, level, &err), &err);
    double t_out[21];
    for (int k = 0; k < 21; k++)
        t_out[k] = 0.001 * k;
    nm_assert_ok(nm_sim_reset(s, 0, &err), &err);
    nm_assert_ok(nm_sim_run(s, t_out, 21, NULL, NULL, &err), &err);
    return s;
}

/* C2 lifted with the levels each[0 .. k) (NAN: e_fail) watched on every C2-C3 ligament: every
 * crossing and every failure lands on its analytic instant, and a level at e_fail on the
 * rupture's own. Counts the crossings, failures and levels at e_fail checked */
static void check_levels(const double *each, int k, int *crossed, int *failed, int *at_fail)
{
    nm_model *m;
    nm_error err;
    nm_assert_ok(nm_model_load("neckmodel/male50.json", &m, &err), &err);
    int c2 = body_index(m, "C2");
    lift lf = {m, c2};
    int lig[128];
    double level[128];
    size_t n = c2c3_levels(m, each, k, lig, level);
    assert_true(n >= 4 * (size_t)k);
    nm_sim *s = lift_run(m, &lf, n, lig, level);
    const double *tc = nm_sim_crossing_times(s), *tr = nm_sim_rupture_times(s);
    *crossed = *failed = *at_fail = 0;
    for (size_t w = 0; w < n; w++) {
        double ta = crossing(m, lig[w], c2, level[w]);
        if (isnan(ta)) {
            assert_true(isnan(tc[w]));
        } else {
            nm_assert_near(tc[w], ta, 1e-9);
            ++*crossed;
            if (isnan(each[w % (size_t)k])) { // the level at e_fail: the rupture's instant
                assert_true(tr[lig[w]] == tc[w]);
                ++*at_fail;
            }
        }
        if (w % (size_t)k == 0) { // each ligament once: its failure strain, watched always
            double tf = crossing(m, lig[w], c2, m->lig[lig[w]].e_fail);
            if (isnan(tf)) {
                assert_true(isnan(tr[lig[w]]));
            } else {
                nm_assert_near(tr[lig[w]], tf, 1e-9);
                ++*failed;
            }
        }
    }
    nm_sim_stats st;
    nm_sim_get_stats(s, &st);
    assert_true(st.root_returns >= 1);
    // one evaluation of every strain per step and at the start, and a search for each crossing
    assert_true(st.root_evals >= st.steps + 1 + st.root_returns);
    nm_sim_free(s);
    nm_model_free(m);
}

static void test_first_crossing_lands_on_the_analytic_instant(void **state)
{
    (void)state;
    static const double each[2] = {0.02, 0.05}; // every C2-C3 ligament at two levels
    int crossed, failed, at_fail;
    check_levels(each, 2, &crossed, &failed, &at_fail);
    assert_true(crossed >= 4); // the test has crossings to check
    print_message("C2 lifted 10 mm: %d crossings and %d failure instants checked\n", crossed, failed);
}

/* the solver watches a ligament's levels one at a time, lowest first: levels given in any order,
 * two at one strain, and a level at the failure strain itself each land on their own instant */
static void test_levels_in_any_order_and_ties_land_on_their_instants(void **state)
{
    (void)state;
    static const double each[4] = {0.05, 0.02, 0.02, NAN}; // descending, a tie, e_fail
    int crossed, failed, at_fail;
    check_levels(each, 4, &crossed, &failed, &at_fail);
    assert_true(crossed >= 12 && at_fail >= 2);
    print_message("levels out of order and tied: %d crossings, %d at the failure instant\n",
                  crossed, at_fail);
}

// a 30 g frontal half-sine: strong enough to fail ligaments of the passive neck
typedef struct {
    double t_rup[128];
    double force_after[128]; /* largest force of each ligament after its rupture instant */
    double head_x_end;
} pulse_result;

typedef struct {
    pulse_result *r;
    const nm_sim *s;
} pulse_ctx;

static nm_status pulse_out(void *ctx, size_t k, double t, const nm_dyn *d)
{
    (void)k;
    pulse_ctx *c = ctx;
    const double *tr = nm_sim_rupture_times(c->s);
    for (int i = 0; i < d->m->nlig; i++)
        if (!isnan(tr[i]) && t > tr[i] + 1e-9)
            c->r->force_after[i] = fmax(c->r->force_after[i], d->lig_force[i]);
    c->r->head_x_end = d->bs[NM_BODY_HEAD].r[0];
    return NM_OK;
}

static void run_pulse(const nm_model *m, int progressive, pulse_result *r)
{
    static const nm_halfsine hs = {30 * G, 0.1};
    memset(r, 0, sizeof *r);
    nm_sim_options o = nm_sim_defaults();
    o.dyn.progressive_rupture = progressive;
    nm_sim *s;
    nm_error err;
    nm_assert_ok(nm_sim_create(m, &o, &s, &err), &err);
    nm_sim_prescribe(s, NM_BODY_T1, (nm_motion){nm_kin_halfsine_motion, (void *)&hs});
    nm_assert_ok(nm_sim_watch_strains(s, 0, NULL, NULL, &err), &err);
    double t_out[151];
    for (int k = 0; k < 151; k++)
        t_out[k] = 0.001 * k;
    pulse_ctx c = {r, s};
    nm_assert_ok(nm_sim_reset(s, 0, &err), &err);
    nm_assert_ok(nm_sim_run(s, t_out, 151, pulse_out, &c, &err), &err);
    memcpy(r->t_rup, nm_sim_rupture_times(s), (size_t)m->nlig * sizeof(double));
    nm_sim_free(s);
}

static void test_progressive_rupture_drops_the_force_and_changes_the_motion(void **state)
{
    (void)state;
    nm_model *m;
    nm_error err;
    nm_assert_ok(nm_model_load("neckmodel/male50.json", &m, &err), &err);
    assert_true(m->nlig <= 128);
    static pulse_result off, on;
    run_pulse(m, 0, &off);
    run_pulse(m, 1, &on);
    int failed = 0, first = -1;
    for (int i = 0; i < m->nlig; i++) {
        if (isnan(on.t_rup[i]))
            continue;
        failed++;
        if (first < 0 || on.t_rup[i] < on.t_rup[first])
            first = i;
        nm_assert_near(on.force_after[i], 0.0, 0.0); // a failed element carries nothing
    }
    assert_true(failed >= 1);
    print_message("30 g pulse: %d ligaments fail under progressive rupture, the first %s at %.2f "
                  "ms; reported only: %s at %.2f ms, carrying %.0f N after\n", failed,
                  m->lig[first].name, on.t_rup[first] * 1e3, m->lig[first].name,
                  off.t_rup[first] * 1e3, off.force_after[first]);
    // up to the first failure the two runs are the same run
    nm_assert_near(off.t_rup[first], on.t_rup[first], 1e-6);
    assert_true(off.force_after[first] > 1.0); // reported only: it keeps carrying load
    assert_true(fabs(on.head_x_end - off.head_x_end) > 1e-4); // the motion changed
    nm_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_first_crossing_lands_on_the_analytic_instant),
        cmocka_unit_test(test_levels_in_any_order_and_ties_land_on_their_instants),
        cmocka_unit_test(test_progressive_rupture_drops_the_force_and_changes_the_motion),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
