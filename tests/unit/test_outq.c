/* The outputs evaluated on a second thread (nm_sim_options.output_thread, src/sim/outq.c): the
 * callback sees every output once, in order, with the same numbers bit for bit as when the
 * integrating thread evaluates them, ligaments rupturing mid-run included; an error of the
 * callback stops the run, and a motion that fails mid-run fails it with the motion's message,
 * either way. */
#include <math.h>

#include "neckmon/kin.h"
#include "neckmon/model.h"
#include "neckmon/sim.h"
#include "nm_test.h"

#define G 9.80665
#define NOUT 151

/* one output: every body's state and every element's outputs */
typedef struct {
    nm_body_state bs[NM_NBODY];
    double joint_force[NM_NJOINT][3], joint_moment[NM_NJOINT][3];
    double lig[4][128];  /* length, rate, strain, force */
    double mus[3][128];  /* length, force, activation */
} sample;

typedef struct {
    sample *s;
    size_t calls, next_k;
    int in_order;
    size_t fail_at;      /* the callback fails at this output (NOUT: never) */
} rec;

static nm_status record(void *ctx, size_t k, double t, const nm_dyn *d)
{
    (void)t;
    rec *r = ctx;
    r->calls++;
    if (k != r->next_k)
        r->in_order = 0;
    r->next_k = k + 1;
    if (k == r->fail_at)
        return nm_error_set(NULL, NM_ERR_INPUT, NULL, 0, NULL, "unused");
    sample *s = &r->s[k];
    memcpy(s->bs, d->bs, sizeof s->bs);
    memcpy(s->joint_force, d->joint_force, sizeof s->joint_force);
    memcpy(s->joint_moment, d->joint_moment, sizeof s->joint_moment);
    size_t nl = (size_t)d->m->nlig, nm = (size_t)d->m->nmus;
    memcpy(s->lig[0], d->lig_length, nl * sizeof(double));
    memcpy(s->lig[1], d->lig_rate, nl * sizeof(double));
    memcpy(s->lig[2], d->lig_strain, nl * sizeof(double));
    memcpy(s->lig[3], d->lig_force, nl * sizeof(double));
    memcpy(s->mus[0], d->mus_length, nm * sizeof(double));
    memcpy(s->mus[1], d->mus_force, nm * sizeof(double));
    memcpy(s->mus[2], d->mus_act, nm * sizeof(double));
    return NM_OK;
}

/* a 30 g, 100 ms half-sine T1 pulse for 150 ms under progressive rupture (most of the upper
 * ligaments fail mid-run), the muscles active by the seed 003 scheme; the last output's
 * element state into *last and the run's status */
static nm_status run(const nm_model *m, int threaded, rec *r, sample *last, nm_error *err)
{
    static const nm_halfsine hs = {30 * G, 0.1};
    nm_sim_options o = nm_sim_defaults();
    o.dyn.progressive_rupture = 1;
    o.output_thread = threaded;
    nm_sim *s;
    nm_assert_ok(nm_sim_create(m, &o, &s, err), err);
    nm_sim_prescribe(s, NM_BODY_T1, (nm_motion){nm_kin_halfsine_motion, (void *)&hs});
    nm_excitation ex = nm_excitation_seed003();
    nm_activation act;
    nm_assert_ok(nm_activation_build(&act, m, &ex, 0.0, 0.15, err), err);
    nm_sim_activation(s, &act);
    nm_assert_ok(nm_sim_watch_strains(s, 0, NULL, NULL, err), err);
    double t_out[NOUT];
    for (int k = 0; k < NOUT; k++)
        t_out[k] = 0.001 * k;
    nm_assert_ok(nm_sim_reset(s, 0, err), err);
    nm_status st = nm_sim_run(s, t_out, NOUT, record, r, err);
    if (st == NM_OK) {
        rec one = {last, 0, 0, 1, NOUT};
        record(&one, 0, 0.15, nm_sim_dyn(s));
    }
    nm_sim_free(s);
    nm_activation_free(&act);
    return st;
}

static void test_a_second_thread_gives_the_same_outputs(void **state)
{
    (void)state;
    nm_model *m;
    nm_error err;
    nm_assert_ok(nm_model_load("neckmodel/male50.json", &m, &err), &err);
    assert_true(m->nlig <= 128 && m->nmus <= 128 && m->nmus > 0);
    static sample a[NOUT], b[NOUT], la, lb;
    rec ra = {a, 0, 0, 1, NOUT}, rb = {b, 0, 0, 1, NOUT};
    nm_assert_ok(run(m, 0, &ra, &la, &err), &err);
    nm_assert_ok(run(m, 1, &rb, &lb, &err), &err);
    assert_int_equal(ra.calls, NOUT);
    assert_int_equal(rb.calls, NOUT);
    assert_true(ra.in_order && rb.in_order);
    for (int k = 0; k < NOUT; k++)
        assert_memory_equal(&a[k], &b[k], sizeof a[k]);
    assert_memory_equal(&la, &lb, sizeof la); // nm_sim_dyn after the run: the last output
    assert_memory_equal(&la, &a[NOUT - 1], sizeof la);
    // the comparison covers ruptures and active muscles: both change the outputs mid-run
    int ruptured = 0, active = 0;
    for (int i = 0; i < m->nlig; i++)
        ruptured += a[NOUT - 1].lig[2][i] > m->lig[i].e_fail && a[NOUT - 1].lig[3][i] == 0.0;
    for (int i = 0; i < m->nmus; i++)
        active += a[100].mus[2][i] > 0.5;
    assert_true(ruptured > 0);
    assert_true(active > 0);
    nm_model_free(m);
}

static void test_a_callback_error_stops_the_run(void **state)
{
    (void)state;
    nm_model *m;
    nm_error err;
    nm_assert_ok(nm_model_load("neckmodel/male50.json", &m, &err), &err);
    static sample a[NOUT], la;
    for (int threaded = 0; threaded < 2; threaded++) {
        rec r = {a, 0, 0, 1, 20};
        nm_error_clear(&err);
        nm_status st = run(m, threaded, &r, &la, &err);
        assert_int_equal(st, NM_ERR_INPUT);
        assert_int_equal(r.next_k, 21); // nothing after the failing output
        assert_int_equal(r.calls, 21);
    }
    nm_model_free(m);
}

// a T1 motion that ends at 50 ms: the run fails there, with the message of the motion's failure
static nm_status short_motion(void *ctx, double t, nm_body_state *st)
{
    if (t > 0.05)
        return NM_ERR_INPUT;
    return nm_kin_halfsine_motion(ctx, t, st);
}

static void test_a_motion_that_ends_fails_the_run_with_its_message(void **state)
{
    (void)state;
    static const nm_halfsine hs = {30 * G, 0.1};
    nm_model *m;
    nm_error err;
    nm_assert_ok(nm_model_load("neckmodel/male50.json", &m, &err), &err);
    static sample a[NOUT];
    for (int threaded = 0; threaded < 2; threaded++) {
        nm_sim_options o = nm_sim_defaults();
        o.output_thread = threaded;
        nm_sim *s;
        nm_assert_ok(nm_sim_create(m, &o, &s, &err), &err);
        nm_sim_prescribe(s, NM_BODY_T1, (nm_motion){short_motion, (void *)&hs});
        double t_out[NOUT];
        for (int k = 0; k < NOUT; k++)
            t_out[k] = 0.001 * k;
        nm_assert_ok(nm_sim_reset(s, 0, &err), &err);
        rec r = {a, 0, 0, 1, NOUT};
        nm_error_clear(&err);
        assert_int_equal(nm_sim_run(s, t_out, NOUT, record, &r, &err), NM_ERR_INPUT);
        assert_non_null(strstr(err.msg, "prescribed motion not available"));
        assert_true(r.in_order && r.calls >= 40 && r.calls <= 51); // the outputs before 50 ms
        nm_sim_free(s);
    }
    nm_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_a_second_thread_gives_the_same_outputs),
        cmocka_unit_test(test_a_callback_error_stops_the_run),
        cmocka_unit_test(test_a_motion_that_ends_fails_the_run_with_its_message),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
