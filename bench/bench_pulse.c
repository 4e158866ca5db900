/* Benchmark: a 300 ms event with a 15 g, 100 ms frontal half-sine T1 pulse on the full model.
 *
 * For each integrator configuration: median wall time over repeated runs, CVODE statistics,
 * and the error against a tight-tolerance reference (stock BDF dense, rtol 1e-9) in peak head
 * rotation (relative to T1) and peak ligament strain; "ok" marks the accuracy of issue 4
 * (0.01 deg, 1e-3). The stock configurations (difference-quotient Jacobians), the analytic
 * Jacobian with the dense solver, the Schur-complement solver and nm_sim_defaults ("default")
 * run side by side, and an explicit fixed-step RK4 baseline beside them at several steps.
 * Also the cost of one right-hand side. Then the muscles at the default configuration: the
 * ligament-only model (muscles off), the muscles passive, and all 72 muscles active (the seed 003
 * scheme; and every muscle at full excitation from t = 0), each with its ratio to the ligament
 * model's time. Usage: bench_pulse [MODEL] [REPEATS] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "neckmon/neckmon.h"

#define PI 3.14159265358979323846
#define NOUT 301

typedef struct {
    double peak_pitch_deg; /* largest |head pitch - T1 pitch| */
    double peak_strain;
} result;

static nm_status record(void *ctx, size_t k, double t, const nm_dyn *d)
{
    (void)k;
    (void)t;
    result *r = ctx;
    const double *q = d->bs[NM_BODY_HEAD].q;
    double pitch = 2.0 * atan2(q[2], q[0]) * 180 / PI;
    if (fabs(pitch) > fabs(r->peak_pitch_deg))
        r->peak_pitch_deg = pitch;
    for (int i = 0; i < d->m->nlig; i++)
        if (d->lig_strain[i] > r->peak_strain)
            r->peak_strain = d->lig_strain[i];
    return NM_OK;
}

// the accuracy of issue 4: 0.01 deg in peak head rotation, 1e-3 in peak strain
static const char *accurate(double d_pitch_deg, double d_strain)
{
    return fabs(d_pitch_deg) <= 0.01 && fabs(d_strain) <= 1e-3 ? "yes" : "no";
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

// one CVODE run (act: the muscles' activation, or NULL); wall seconds or a negative number
static double run_cvode_act(const nm_model *m, const nm_sim_options *o, const nm_activation *act,
                            result *r, nm_sim_stats *st)
{
    static double tout[NOUT];
    for (int i = 0; i < NOUT; i++)
        tout[i] = 1e-3 * i;
    nm_halfsine p = {15 * 9.80665, 0.1};
    nm_sim *s;
    nm_error err;
    memset(r, 0, sizeof *r);
    double t0 = now();
    if (nm_sim_create(m, o, &s, &err) != NM_OK)
        return -1;
    nm_sim_prescribe(s, NM_BODY_T1, (nm_motion){nm_kin_halfsine_motion, &p});
    if (act)
        nm_sim_activation(s, act);
    nm_status ok = nm_sim_reset(s, 0.0, &err);
    if (ok == NM_OK)
        ok = nm_sim_run(s, tout, NOUT, record, r, &err);
    double t1 = now();
    nm_sim_get_stats(s, st);
    nm_sim_free(s);
    if (ok != NM_OK) {
        char b[1024];
        fprintf(stderr, "  run failed: %s\n", nm_error_format(&err, b, sizeof b));
        return -1;
    }
    return t1 - t0;
}

static double run_cvode(const nm_model *m, const nm_sim_options *o, result *r, nm_sim_stats *st)
{
    return run_cvode_act(m, o, NULL, r, st);
}

// median wall time of reps runs, ms (negative on failure)
static double median_ms(const nm_model *m, const nm_sim_options *o, const nm_activation *act,
                        int reps, result *r, nm_sim_stats *st)
{
    double *tw = malloc((size_t)reps * sizeof *tw), med;
    int ok = 1;
    for (int k = 0; k < reps && ok; k++)
        ok = (tw[k] = run_cvode_act(m, o, act, r, st)) >= 0;
    qsort(tw, (size_t)reps, sizeof *tw, cmp);
    med = ok ? tw[reps / 2] * 1e3 : -1;
    free(tw);
    return med;
}

/* the muscles' cost: ligaments only, muscles passive, all muscles active (seed 003 scheme, and
 * every muscle at full excitation from t = 0), at the default configuration */
static void muscle_section(const nm_model *m, int reps)
{
    if (m->nmus == 0)
        return;
    nm_excitation scheme = nm_excitation_seed003(), full;
    memset(&full, 0, sizeof full);
    double t[2] = {0.0, 0.3}, u[4] = {1.0, 1.0, 1.0, 1.0};
    char col[2][40] = {"flexor", "extensor"};
    full.kind = NM_EXCITE_TABLE;
    full.ncol = 2;
    full.n = 2;
    full.t = t;
    full.u = u;
    full.col = col;
    nm_activation act[2];
    nm_error err;
    if (nm_activation_build(&act[0], m, &scheme, 0.0, 0.3, &err) != NM_OK ||
        nm_activation_build(&act[1], m, &full, 0.0, 0.3, &err) != NM_OK)
        return;
    struct { const char *name; int muscles; const nm_activation *act; } row[] = {
        {"ligaments only", 0, NULL},
        {"muscles passive", 1, NULL},
        {"all active, seed 003", 1, &act[0]},
        {"all active, full", 1, &act[1]},
    };
    printf("\nmuscles (%d), default configuration, the initial posture held (hold_pose):\n",
           m->nmus);
    printf("%-24s %10s %7s %7s %6s %12s %8s\n", "model", "median ms", "steps", "rhs", "jac",
           "peak pitch", "ratio");
    double base = 0;
    for (size_t k = 0; k < sizeof row / sizeof row[0]; k++) {
        nm_sim_options o = nm_sim_defaults();
        o.dyn.muscles = row[k].muscles;
        o.hold_pose = 1;
        result r;
        nm_sim_stats st;
        double ms = median_ms(m, &o, row[k].act, reps, &r, &st);
        if (k == 0)
            base = ms;
        printf("%-24s %10.2f %7ld %7ld %6ld %12.2f %8.2f\n", row[k].name, ms, st.steps,
               st.rhs_evals, st.jac_evals, r.peak_pitch_deg, ms / base);
    }
    nm_activation_free(&act[0]);
    nm_activation_free(&act[1]);
}

// explicit fixed-step RK4 on the same right-hand side
static double run_rk4(const nm_model *m, double h, result *r, long *nrhs)
{
    nm_sim_options o = nm_sim_defaults();
    nm_halfsine p = {15 * 9.80665, 0.1};
    nm_sim *s;
    nm_error err;
    memset(r, 0, sizeof *r);
    double t0 = now();
    if (nm_sim_create(m, &o, &s, &err) != NM_OK)
        return -1;
    nm_sim_prescribe(s, NM_BODY_T1, (nm_motion){nm_kin_halfsine_motion, &p});
    if (nm_sim_reset(s, 0.0, &err) != NM_OK)
        return -1;
    int n = nm_sim_state_size(s);
    double *y = malloc(7 * (size_t)n * sizeof *y), *k1 = y + n, *k2 = k1 + n, *k3 = k2 + n,
           *k4 = k3 + n, *yt = k4 + n, *ys = yt + n;
    nm_sim_get_state(s, y);
    long steps = (long)llround(0.3 / h), per_out = (long)llround(1e-3 / h);
    *nrhs = 0;
    for (long i = 0; i <= steps; i++) {
        double t = i * h;
        if (i % per_out == 0) {
            nm_sim_rhs_eval(s, t, y, k1); // evaluates the forces at (t, y) for the record
            record(r, 0, t, nm_sim_dyn(s));
        }
        if (i == steps)
            break;
        nm_sim_rhs_eval(s, t, y, k1);
        for (int j = 0; j < n; j++) yt[j] = y[j] + 0.5 * h * k1[j];
        nm_sim_rhs_eval(s, t + 0.5 * h, yt, k2);
        for (int j = 0; j < n; j++) yt[j] = y[j] + 0.5 * h * k2[j];
        nm_sim_rhs_eval(s, t + 0.5 * h, yt, k3);
        for (int j = 0; j < n; j++) yt[j] = y[j] + h * k3[j];
        nm_sim_rhs_eval(s, t + h, yt, k4);
        for (int j = 0; j < n; j++)
            ys[j] = y[j] + h / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
        memcpy(y, ys, (size_t)n * sizeof *y);
        *nrhs += 4;
    }
    double t1 = now();
    free(y);
    nm_sim_free(s);
    return t1 - t0;
}

// the cost of one right-hand side in microseconds (median of 5 batches of 2000)
static double rhs_cost_us(const nm_model *m)
{
    nm_sim_options o = nm_sim_defaults();
    nm_halfsine p = {15 * 9.80665, 0.1};
    nm_sim *s;
    nm_error err;
    nm_sim_create(m, &o, &s, &err);
    nm_sim_prescribe(s, NM_BODY_T1, (nm_motion){nm_kin_halfsine_motion, &p});
    nm_sim_reset(s, 0.0, &err);
    int n = nm_sim_state_size(s);
    double *y = malloc(2 * (size_t)n * sizeof *y), *yd = y + n, batch[5];
    nm_sim_get_state(s, y);
    for (int b = 0; b < 5; b++) {
        double t0 = now();
        for (int i = 0; i < 2000; i++)
            nm_sim_rhs_eval(s, 0.05, y, yd);
        batch[b] = (now() - t0) / 2000 * 1e6;
    }
    qsort(batch, 5, sizeof *batch, cmp);
    free(y);
    nm_sim_free(s);
    return batch[2];
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : "neckmodel/male50.json";
    int reps = argc > 2 ? atoi(argv[2]) : 7;
    nm_model *m;
    nm_error err;
    if (nm_model_load(path, &m, &err) != NM_OK) {
        char b[1024];
        fprintf(stderr, "bench_pulse: %s\n", nm_error_format(&err, b, sizeof b));
        return 1;
    }
    printf("bench_pulse: %s, %d ligaments, 15 g 100 ms half-sine at T1, 300 ms event, "
           "outputs every 1 ms, %d repeats\n", path, m->nlig, reps);
    printf("right-hand side: %.2f us per evaluation\n", rhs_cost_us(m));

    nm_sim_options ref = nm_sim_defaults();
    ref.solver = NM_SOLVER_BDF_DENSE;
    ref.rtol = 1e-9;
    ref.atol_scale = 1e-5;
    result rr;
    nm_sim_stats st;
    double tr = run_cvode(m, &ref, &rr, &st);
    printf("reference (bdf-dense rtol 1e-9): %.1f ms, %ld steps; peak head pitch %.4f deg, "
           "peak ligament strain %.6f\n\n", tr * 1e3, st.steps, rr.peak_pitch_deg, rr.peak_strain);

    printf("%-22s %8s %5s %10s %7s %7s %6s %6s %7s %12s %12s %3s\n", "configuration", "rtol",
           "atol", "median ms", "steps", "rhs", "jac", "lsetup", "rhsJac", "d_pitch deg",
           "d_strain", "ok");
    nm_sim_options def = nm_sim_defaults();
    struct { nm_solver s; double rtol, atol; } cfg[] = {
        {NM_SOLVER_BDF_DENSE, 1e-4, 1}, {NM_SOLVER_BDF_DENSE, 1e-5, 1},
        {NM_SOLVER_BDF_BAND, 1e-4, 1}, {NM_SOLVER_BDF_BAND, 1e-5, 1},
        {NM_SOLVER_ADAMS, 1e-4, 1}, {NM_SOLVER_ADAMS, 1e-5, 1},
        {NM_SOLVER_BDF_DENSE, 1e-5, 0.3}, {NM_SOLVER_BDF_BAND, 1e-5, 0.3},
        {NM_SOLVER_BDF_DENSE_AJ, 1e-5, 0.3},
        {NM_SOLVER_BDF_SCHUR, 1e-4, 1}, {NM_SOLVER_BDF_SCHUR, 1e-5, 1},
        {NM_SOLVER_BDF_SCHUR, 1e-4, 0.2}, {NM_SOLVER_BDF_SCHUR, 1e-5, 0.2},
        {def.solver, def.rtol, def.atol_scale},
    };
    for (size_t c = 0; c < sizeof cfg / sizeof cfg[0]; c++) {
        nm_sim_options o = nm_sim_defaults();
        o.solver = cfg[c].s;
        o.rtol = cfg[c].rtol;
        o.atol_scale = cfg[c].atol;
        char name[32];
        snprintf(name, sizeof name, "%s%s", nm_solver_name(cfg[c].s),
                 c + 1 == sizeof cfg / sizeof cfg[0] ? " (default)" : "");
        double *tw = malloc((size_t)reps * sizeof *tw);
        result r;
        int ok = 1;
        for (int k = 0; k < reps && ok; k++)
            ok = (tw[k] = run_cvode(m, &o, &r, &st)) >= 0;
        if (!ok) {
            printf("%-22s %8.0e %5.2g %10s\n", name, cfg[c].rtol, cfg[c].atol, "failed");
            free(tw);
            continue;
        }
        qsort(tw, (size_t)reps, sizeof *tw, cmp);
        double dp = r.peak_pitch_deg - rr.peak_pitch_deg, ds = r.peak_strain - rr.peak_strain;
        printf("%-22s %8.0e %5.2g %10.2f %7ld %7ld %6ld %6ld %7ld %12.4f %12.2e %3s\n", name,
               cfg[c].rtol, cfg[c].atol, tw[reps / 2] * 1e3, st.steps, st.rhs_evals,
               st.jac_evals, st.lin_setups, st.rhs_evals_jac, dp, ds, accurate(dp, ds));
        free(tw);
    }
    double hs[] = {1e-5, 4e-6, 2e-6};
    for (size_t i = 0; i < sizeof hs / sizeof hs[0]; i++) {
        result r;
        long nrhs;
        double tw = run_rk4(m, hs[i], &r, &nrhs);
        char name[32];
        snprintf(name, sizeof name, "rk4 fixed h=%.0es", hs[i]);
        double dp = r.peak_pitch_deg - rr.peak_pitch_deg, ds = r.peak_strain - rr.peak_strain;
        if (tw < 0 || !isfinite(r.peak_pitch_deg))
            printf("%-22s %8s %5s %10s (unstable)\n", name, "-", "-", "-");
        else
            printf("%-22s %8s %5s %10.2f %7.0f %7ld %6s %6s %7s %12.4f %12.2e %3s\n", name, "-",
                   "-", tw * 1e3, 0.3 / hs[i], nrhs, "-", "-", "-", dp, ds, accurate(dp, ds));
    }
    muscle_section(m, reps);
    nm_model_free(m);
    return 0;
}
