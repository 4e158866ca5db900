/* neckmon sim: CVODE set-up, the right-hand side wrapper, output sampling, statistics */
#include <assert.h>
#include <float.h>
#include <math.h>
#include <cvode/cvode.h>
#include <cvode/cvode_proj.h>
#include <nvector/nvector_serial.h>
#include <stdlib.h>
#include <string.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "dyn/rigid.h"
#include "neckmon/sim.h"
#include "sim/linsol.h"
#include "sim/nvec.h"
#include "sim/outq.h"

#define NS 13 /* states of one free body: r q v w */

struct nm_sim {
    const nm_model *m;
    nm_sim_options opt;
    nm_dyn dyn;
    nm_motion motion[NM_NBODY];
    int fixed[NM_NBODY];
    nm_load_fn load[NM_NBODY];
    void *load_ctx[NM_NBODY];
    nm_frame_fn frame;
    void *frame_ctx;
    const nm_activation *act; /* muscle activation a(t); NULL: every activation 0 */
    /* watched strain levels: the caller's n_watch, then every ligament's e_fail. After every
     * step each ligament's strain is compared with its lowest level not crossed yet (upward
     * crossings: a ligament's levels are crossed in increasing order); a crossing's instant is
     * found on CVODE's interpolant of the step, for that ligament alone (see "limit
     * crossings") */
    int n_watch, n_roots;
    int *root_lig;          /* n_roots */
    double *root_level, *root_time; /* n_roots; root_time[n_watch + i] is ligament i's rupture */
    double *root_strain;    /* nlig: the strains at the end of the last step */
    double *root_prev;      /* nlig: the strains at root_t, the step's start */
    double root_t, root_tn; /* the last step's start and end (CVODE's time) */
    double *ev_t, *ev_e;    /* nlig: a crossing found in the last step not yet taken: its instant
                               and the strain there (ev_t NAN: none) */
    int n_ev;               /* crossings found and not taken */
    long root_evals;        /* strain evaluations: every ligament's, or one's in a search */
    int *root_pending;      /* nlig: each ligament's watched levels not crossed yet (a
                               ligament whose levels are all crossed is not measured again) */
    int *root_order;        /* n_roots: the levels ligament by ligament, each's ascending */
    int *root_first;        /* nlig + 1: ligament i's levels are root_order[first[i] .. first[i+1]) */
    int *root_next;         /* nlig: the position in root_order of i's next level to cross */
    long root_returns;      /* the instants at which crossings were taken */
    double t_taken;         /* the last of them */
    nm_sim_stats before; /* the counters of integrations before a restart (CVodeReInit zeroes them) */
    int nfree, free_body[NM_NBODY], slot[NM_NBODY]; /* slot: state offset of a free body, -1 if prescribed */
    int n;                                          /* state size */
    double t;
    SUNContext sun;
    void *cvode;
    N_Vector y, atol, yi; /* yi: the state interpolated inside a step */
    SUNMatrix A;
    SUNLinearSolver LS;
    SUNNonlinearSolver NLS;
    double quat_drift;
    nm_status cb_status; /* a motion or load callback's failure inside the RHS */
    nm_error cb_err;
    nm_dyn_jac jac;      /* the analytic Jacobian's blocks (BDF_DENSE_AJ, BDF_SCHUR) */
    unsigned char want[NM_NBODY * NM_NBODY]; /* the block solver's body pairs (body indices) */
    int evaluated;       /* dyn holds the element state of the bodies' states at t_evaluated */
    double t_evaluated;
};

nm_sim_options nm_sim_defaults(void)
{
    nm_sim_options o;
    memset(&o, 0, sizeof o);
    /* the fastest configuration found that meets issue 4's accuracy (0.01 deg in peak head
     * rotation, 1e-3 in peak ligament strain, against a tight reference) on real tests:
     * tools/solver_accuracy.py over the 20 NBDL volunteer tests, muscles passive and active,
     * against bdf-schur at rtol 1e-9 (README "Speed"). The error is set by the absolute
     * tolerances: rtol 1e-4 at atol_scale 0.2 gives at worst 0.0072 deg and 4.5e-4 strain (the
     * earlier default rtol 1e-5: 0.0093 deg, 2.5e-4, with 24 % more steps); atol_scale 0.5
     * (0.023 deg) and rtol 3e-4 (0.0089 deg, 9.0e-4) leave too little margin; atol_scale 1
     * (1e-3 rad/s) lets the head's rotation drift near its peak, where w crosses 0. On
     * bench_pulse's 15 g, 300 ms pulse the same holds (bench_pulse prints both). */
    o.solver = NM_SOLVER_BDF_SCHUR;
    o.rtol = 1e-4;
    o.atol_scale = 0.2;
    o.max_step = 0.0;
    o.max_steps = 100000;
    o.quat_gain = 10.0;
    o.dyn = nm_dyn_defaults();
    return o;
}

const char *nm_solver_name(nm_solver s)
{
    switch (s) {
    case NM_SOLVER_BDF_DENSE: return "bdf-dense";
    case NM_SOLVER_BDF_BAND: return "bdf-band";
    case NM_SOLVER_ADAMS: return "adams";
    case NM_SOLVER_BDF_DENSE_AJ: return "bdf-dense-aj";
    case NM_SOLVER_BDF_SCHUR: return "bdf-schur";
    default: return "unknown";
    }
}

int nm_solver_parse(const char *name)
{
    for (int k = 0; k < NM_SOLVER_NTYPES; k++)
        if (strcmp(name, nm_solver_name((nm_solver)k)) == 0)
            return k;
    return -1;
}

nm_status nm_sim_create(const nm_model *m, const nm_sim_options *opt, nm_sim **out, nm_error *err)
{
    nm_sim *s = calloc(1, sizeof *s);
    if (!s)
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    s->m = m;
    s->opt = opt ? *opt : nm_sim_defaults();
    nm_status st = nm_dyn_init(&s->dyn, m, &s->opt.dyn, err);
    if (st != NM_OK) {
        free(s);
        return st;
    }
    if (SUNContext_Create(NULL, &s->sun) != 0) {
        nm_sim_free(s);
        return nm_error_set(err, NM_ERR_SOLVER, NULL, 0, NULL, "SUNContext_Create failed");
    }
    *out = s;
    return NM_OK;
}

// release the integrator's objects (kept: the context, the element scratch)
static void solver_free(nm_sim *s)
{
    if (s->cvode)
        CVodeFree(&s->cvode);
    if (s->LS)
        SUNLinSolFree(s->LS);
    if (s->NLS)
        SUNNonlinSolFree(s->NLS);
    if (s->A)
        SUNMatDestroy(s->A);
    if (s->y)
        N_VDestroy(s->y);
    if (s->atol)
        N_VDestroy(s->atol);
    if (s->yi)
        N_VDestroy(s->yi);
    s->cvode = NULL;
    s->LS = NULL;
    s->NLS = NULL;
    s->A = NULL;
    s->y = s->atol = s->yi = NULL;
}

void nm_sim_free(nm_sim *s)
{
    if (!s)
        return;
    solver_free(s);
    free(s->root_lig);
    free(s->root_strain);
    free(s->root_pending);
    free(s->root_order);
    if (s->sun)
        SUNContext_Free(&s->sun);
    nm_dyn_free(&s->dyn);
    free(s);
}

void nm_sim_prescribe(nm_sim *s, int b, nm_motion motion)
{
    s->motion[b] = motion;
    s->fixed[b] = 0;
}

void nm_sim_fix(nm_sim *s, int b)
{
    s->motion[b].fn = NULL;
    s->fixed[b] = 1;
}

void nm_sim_remove_body(nm_sim *s, int b)
{
    nm_sim_fix(s, b);
    for (int j = 0; j < NM_NJOINT; j++)
        if (s->m->joint[j].lower == b || s->m->joint[j].upper == b)
            s->dyn.joint_active[j] = 0;
    for (int i = 0; i < s->m->nlig; i++)
        if (s->m->lig[i].body_a == b || s->m->lig[i].body_b == b)
            s->dyn.lig_active[i] = 0;
    for (int i = 0; i < s->m->nmus; i++)
        for (int k = 0; k < s->m->mus[i].npts; k++)
            if (s->m->mus[i].body[k] == b)
                s->dyn.mus_active[i] = 0;
}

void nm_sim_load(nm_sim *s, int b, nm_load_fn fn, void *ctx)
{
    s->load[b] = fn;
    s->load_ctx[b] = ctx;
}

void nm_sim_activation(nm_sim *s, const nm_activation *act)
{
    s->act = act;
}

void nm_sim_frame(nm_sim *s, nm_frame_fn fn, void *ctx)
{
    s->frame = fn;
    s->frame_ctx = ctx;
}

static int is_prescribed(const nm_sim *s, int b)
{
    return s->fixed[b] || s->motion[b].fn != NULL;
}

// ---------------------------------------------------------------- state <-> bodies

static void pack(const nm_sim *s, double *y)
{
    for (int i = 0; i < s->nfree; i++) {
        const nm_body_state *b = &s->dyn.bs[s->free_body[i]];
        double *p = y + NS * i;
        memcpy(p, b->r, 3 * sizeof *p);
        memcpy(p + 3, b->q, 4 * sizeof *p);
        memcpy(p + 7, b->v, 3 * sizeof *p);
        memcpy(p + 10, b->w, 3 * sizeof *p);
    }
}

static void unpack(nm_sim *s, const double *y)
{
    s->evaluated = 0;
    for (int i = 0; i < s->nfree; i++) {
        nm_body_state *b = &s->dyn.bs[s->free_body[i]];
        const double *p = y + NS * i;
        memcpy(b->r, p, 3 * sizeof *p);
        memcpy(b->q, p + 3, 4 * sizeof *p);
        memcpy(b->v, p + 7, 3 * sizeof *p);
        memcpy(b->w, p + 10, 3 * sizeof *p);
    }
}

/* the element loads at time t into d, for the free bodies' states in it: the prescribed
 * bodies' states, the external loads, the frame's acceleration and the activations first (d is
 * the sim's own, or an output queue's copy: src/sim/outq.h) */
static nm_status evaluate_in(const nm_sim *s, nm_dyn *d, double t, nm_error *err)
{
    for (int b = 0; b < NM_NBODY; b++) {
        if (s->motion[b].fn) {
            nm_status st = s->motion[b].fn(s->motion[b].ctx, t, &d->bs[b]);
            if (st != NM_OK)
                return nm_error_set(err, st, NULL, 0, s->m->body[b].name,
                                    "prescribed motion not available at t = %.6g s", t);
        }
    }
    for (int b = 0; b < NM_NBODY; b++) {
        memset(d->ext_F[b], 0, sizeof d->ext_F[b]);
        memset(d->ext_T[b], 0, sizeof d->ext_T[b]);
    }
    for (int b = 0; b < NM_NBODY; b++)
        if (s->load[b]) {
            double f[3], tq[3];
            nm_status st = s->load[b](s->load_ctx[b], t, d, f, tq);
            if (st != NM_OK)
                return nm_error_set(err, st, NULL, 0, s->m->body[b].name,
                                    "external load not available at t = %.6g s", t);
            for (int k = 0; k < 3; k++) {
                d->ext_F[b][k] += f[k];
                d->ext_T[b][k] += tq[k];
            }
        }
    if (s->frame) {
        double a[3];
        nm_status st = s->frame(s->frame_ctx, t, a);
        if (st != NM_OK)
            return nm_error_set(err, st, NULL, 0, "frame", "frame acceleration not available "
                                "at t = %.6g s", t);
        for (int i = 0; i < s->nfree; i++) {
            int b = s->free_body[i];
            for (int k = 0; k < 3; k++)
                d->ext_F[b][k] -= s->m->body[b].mass * a[k];
        }
    }
    if (s->act)
        nm_activation_eval(s->act, t, d->mus_act);
    nm_dyn_forces(d);
    return NM_OK;
}

static nm_status evaluate(nm_sim *s, double t, nm_error *err)
{
    s->evaluated = 0;
    nm_status st = evaluate_in(s, &s->dyn, t, err);
    if (st == NM_OK) {
        s->evaluated = 1;
        s->t_evaluated = t;
    }
    return st;
}

static nm_status outq_evaluate(const void *sim, nm_dyn *d, double t, nm_error *err)
{
    return evaluate_in(sim, d, t, err);
}

// the time derivative of every free body's state from the evaluated forces
static void derivatives(nm_sim *s, double *yd)
{
    for (int i = 0; i < s->nfree; i++) {
        int b = s->free_body[i];
        const nm_body_state *bs = &s->dyn.bs[b];
        double *p = yd + NS * i;
        memcpy(p, bs->v, 3 * sizeof *p);
        const double *q = bs->q;
        double wq[4] = {0, bs->w[0], bs->w[1], bs->w[2]}, dq[4];
        quat_mul(q, wq, dq);
        double nq = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
        double pull = s->opt.quat_gain * (1.0 - nq);
        for (int k = 0; k < 4; k++)
            p[3 + k] = 0.5 * dq[k] + pull * q[k];
        nm_dyn_body_accel(&s->dyn, b, p + 7, p + 10);
    }
}

static int rhs(sunrealtype t, N_Vector y, N_Vector yd, void *user)
{
    nm_sim *s = user;
    unpack(s, N_VGetArrayPointer(y));
    nm_status st = evaluate(s, t, &s->cb_err);
    if (st != NM_OK) {
        s->cb_status = st;
        return -1;
    }
    derivatives(s, N_VGetArrayPointer(yd));
    return 0;
}

// projection onto the constraint manifold: every quaternion back to unit length after each step
static int project(sunrealtype t, N_Vector ycur, N_Vector corr, sunrealtype eps, N_Vector errv,
                   void *user)
{
    (void)t;
    (void)eps;
    (void)errv;
    const nm_sim *s = user;
    const double *y = N_VGetArrayPointer(ycur);
    double *c = N_VGetArrayPointer(corr);
    for (int i = 0; i < s->n; i++)
        c[i] = 0.0;
    for (int i = 0; i < s->nfree; i++) {
        const double *q = y + NS * i + 3;
        double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        for (int k = 0; k < 4; k++)
            c[NS * i + 3 + k] = q[k] / n - q[k];
    }
    return 0;
}

void nm_sim_get_state(const nm_sim *s, double *y)
{
    pack(s, y);
}

nm_status nm_sim_rhs_eval(nm_sim *s, double t, const double *y, double *ydot)
{
    unpack(s, y);
    nm_status st = evaluate(s, t, &s->cb_err);
    if (st != NM_OK)
        return st;
    derivatives(s, ydot);
    return NM_OK;
}

/* the analytic Jacobian's blocks at (t, y): the element state at y, then its derivatives. CVODE
 * asks for J where it last evaluated the right-hand side, so dyn usually holds that state
 * already: with scratch (n numbers) the states are compared and the forces not evaluated twice;
 * with NULL they are evaluated anyway. */
static nm_status jacobian(nm_sim *s, double t, const double *y, double *scratch)
{
    int have = 0;
    if (scratch && s->evaluated && s->t_evaluated == t) {
        pack(s, scratch);
        have = memcmp(scratch, y, (size_t)s->n * sizeof *y) == 0;
    }
    if (!have) {
        unpack(s, y);
        nm_status st = evaluate(s, t, &s->cb_err);
        if (st != NM_OK)
            return st;
    }
    nm_dyn_jacobian(&s->dyn, nm_sim_free_mask(s), s->opt.quat_gain, &s->jac);
    return NM_OK;
}

// the blocks into a zeroed dense column-major n x n matrix
static void jac_to_dense(const nm_sim *s, double *A)
{
    size_t n = (size_t)s->n;
    for (int i = 0; i < s->nfree; i++) {
        int bi = s->free_body[i], oi = s->slot[bi];
        for (int r = 0; r < 7; r++)
            for (int c = 0; c < NS; c++)
                A[(size_t)(oi + c) * n + (size_t)(oi + r)] = s->jac.kin[bi][r][c];
        for (int j = 0; j < s->nfree; j++) {
            int bj = s->free_body[j], oj = s->slot[bj];
            if (!s->jac.coupled[bi][bj])
                continue;
            for (int r = 0; r < 6; r++)
                for (int c = 0; c < NS; c++)
                    A[(size_t)(oj + c) * n + (size_t)(oi + 7 + r)] = s->jac.acc[bi][bj][r][c];
        }
    }
}

// the blocks into a block matrix (linsol.h) made with body_coupling's pattern
static void jac_to_blocks(const nm_sim *s, SUNMatrix A)
{
    for (int i = 0; i < s->nfree; i++) {
        int bi = s->free_body[i];
        memcpy(nm_blockmat_kin(A, i), s->jac.kin[bi], sizeof s->jac.kin[bi]);
        for (int j = 0; j < s->nfree; j++) {
            int bj = s->free_body[j];
            if (!s->jac.coupled[bi][bj])
                continue;
            double *U = nm_blockmat_acc(A, i, j);
            if (U)
                memcpy(U, s->jac.acc[bi][bj], sizeof s->jac.acc[bi][bj]);
        }
    }
}

nm_status nm_sim_jacobian_eval(nm_sim *s, double t, const double *y, double *J)
{
    memset(J, 0, (size_t)s->n * (size_t)s->n * sizeof *J);
    const unsigned char *want = s->jac.want;
    s->jac.want = NULL; // every coupled pair: the exact Jacobian
    nm_status st = jacobian(s, t, y, NULL);
    s->jac.want = want;
    if (st == NM_OK)
        jac_to_dense(s, J);
    return st;
}

// CVODE's Jacobian callback; J comes zeroed
static int jac(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *user, N_Vector t1,
               N_Vector t2, N_Vector t3)
{
    (void)fy;
    (void)t2;
    (void)t3;
    nm_sim *s = user;
    nm_status st = jacobian(s, t, N_VGetArrayPointer(y), N_VGetArrayPointer(t1));
    if (st != NM_OK) {
        s->cb_status = st;
        return -1;
    }
    if (s->opt.solver == NM_SOLVER_BDF_SCHUR)
        jac_to_blocks(s, J);
    else
        jac_to_dense(s, SUNDenseMatrix_Data(J));
    return 0;
}

// ---------------------------------------------------------------- limit crossings

nm_status nm_sim_watch_strains(nm_sim *s, size_t n, const int *lig, const double *strain,
                               nm_error *err)
{
    int nl = s->m->nlig;
    if (n > 100000)
        return nm_error_set(err, NM_ERR_USAGE, NULL, 0, NULL, "too many strain levels (%zu)", n);
    for (size_t w = 0; w < n; w++)
        if (lig[w] < 0 || lig[w] >= nl || !isfinite(strain[w]))
            return nm_error_set(err, NM_ERR_USAGE, NULL, 0, NULL, "strain level %zu: ligament %d "
                                "of %d, strain %g", w, lig[w], nl, strain[w]);
    size_t nr = n + (size_t)nl;
    // one block: lig (ints), level, time (doubles)
    size_t ints = nr * sizeof(int), dbl = 2 * nr * sizeof(double);
    ints = (ints + sizeof(double) - 1) / sizeof(double) * sizeof(double);
    char *mem = nm_calloc(1, ints + dbl);
    double *rs = nm_calloc(4 * (size_t)nl + 1, sizeof *rs);
    int *rp = nm_calloc((size_t)nl + 1, sizeof *rp);
    int *ro = nm_calloc(nr + 2 * (size_t)nl + 2, sizeof *ro);
    if (!mem || !rs || !rp || !ro) {
        free(mem);
        free(rs);
        free(rp);
        free(ro);
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    }
    free(s->root_strain);
    s->root_strain = rs;
    s->root_prev = rs + nl;
    s->ev_t = rs + 2 * nl;
    s->ev_e = rs + 3 * nl;
    free(s->root_pending);
    s->root_pending = rp;
    free(s->root_order);
    s->root_order = ro;
    s->root_first = ro + nr;
    s->root_next = s->root_first + nl + 1;
    free(s->root_lig);
    s->root_lig = (int *)mem;
    s->root_level = (double *)(mem + ints);
    s->root_time = s->root_level + nr;
    s->n_watch = (int)n;
    s->n_roots = (int)nr;
    for (size_t w = 0; w < nr; w++) {
        int i = w < n ? lig[w] : (int)(w - n);
        s->root_lig[w] = i;
        s->root_level[w] = w < n ? strain[w] : s->m->lig[i].e_fail;
        s->root_time[w] = NAN;
        s->root_first[i + 1]++;
    }
    for (int i = 0; i < nl; i++)
        s->root_first[i + 1] += s->root_first[i];
    for (size_t w = 0; w < nr; w++) { // each ligament's levels in ascending order (ties by w)
        int i = s->root_lig[w], k = s->root_first[i] + s->root_next[i]++;
        for (; k > s->root_first[i] && s->root_level[s->root_order[k - 1]] > s->root_level[w]; k--)
            s->root_order[k] = s->root_order[k - 1];
        s->root_order[k] = (int)w;
    }
    for (int i = 0; i < nl; i++)
        s->root_next[i] = s->root_first[i];
    return NM_OK;
}

const double *nm_sim_crossing_times(const nm_sim *s)
{
    return s->root_time;
}

const double *nm_sim_rupture_times(const nm_sim *s)
{
    return s->root_time ? s->root_time + s->n_watch : NULL;
}

/* Limit crossings. After every step (t_a, t_b] of the integration each ligament's strain at t_b
 * is compared with its lowest level not crossed yet; a ligament that has crossed it has its
 * instant searched on CVODE's interpolant of the step, by the Illinois method CVODE's own root
 * finding uses and to its tolerance (100 units of roundoff of t), but on that ligament's strain
 * alone. (CVODE's root finding evaluates every root function at every step end, at every output
 * time inside a step and at every iterate of a search: twice the strain evaluations and a
 * search over all ligaments at once.) Crossings and outputs are taken in time order, so that a
 * rupture under progressive rupture, which restarts the integrator at its instant, comes after
 * the outputs before it. */

// the strain of each ligament with a level to cross (of ligament `only` alone if >= 0) at t for
// the state Y, from the attachment points' positions alone (free bodies from Y, prescribed ones
// from their motion; dyn's element state is left alone); 0, or -1 with s->cb_status set
static int watched_strains(nm_sim *s, double t, const double *Y, int only, double *strain)
{
    s->root_evals++;
    unsigned need = ~0u;
    if (only >= 0)
        need = 1u << s->m->lig[only].body_a | 1u << s->m->lig[only].body_b;
    double R[NM_NBODY][9], r[NM_NBODY][3];
    for (int b = 0; b < NM_NBODY; b++) {
        if (!(need >> b & 1u))
            continue;
        nm_body_state st = s->dyn.bs[b];
        const double *rb = st.r, *q = st.q;
        if (s->slot[b] >= 0) {
            rb = Y + s->slot[b];
            q = rb + 3;
        } else if (s->motion[b].fn) {
            nm_status ok = s->motion[b].fn(s->motion[b].ctx, t, &st);
            if (ok != NM_OK) {
                s->cb_status = nm_error_set(&s->cb_err, ok, NULL, 0, s->m->body[b].name,
                                            "prescribed motion not available at t = %.6g s", t);
                return -1;
            }
        }
        double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        double qn[4] = {q[0] / n, q[1] / n, q[2] / n, q[3] / n};
        quat_to_mat(qn, R[b]);
        memcpy(r[b], rb, sizeof r[b]);
    }
    for (int i = only >= 0 ? only : 0; i < (only >= 0 ? only + 1 : s->m->nlig); i++) {
        if (!s->root_pending[i])
            continue;
        const nm_ligament *l = &s->m->lig[i];
        double xa[3], xb[3], d[3];
        m3_mul_v(R[l->body_a], l->pa, xa);
        v3_add(xa, r[l->body_a], xa);
        m3_mul_v(R[l->body_b], l->pb, xb);
        v3_add(xb, r[l->body_b], xb);
        v3_sub(xb, xa, d);
        strain[i] = (v3_norm(d) - l->l0) / l->l0;
    }
    return 0;
}

// ligament i's next level to cross
static double next_level(const nm_sim *s, int i)
{
    return s->root_level[s->root_order[s->root_next[i]]];
}

/* the instant in (ta, tb] at which ligament i's strain, ea at ta and eb at tb, reaches `level`
 * (ea < level <= eb), into *tc, and its strain there into *ec; 0, or -1 (a motion failed) */
static int crossing_instant(nm_sim *s, int i, double level, double ta, double ea, double tb,
                            double eb, double *tc, double *ec)
{
    double hu = 0.0;
    CVodeGetLastStep(s->cvode, &hu);
    const double ttol = (fabs(s->root_tn) + fabs(hu)) * DBL_EPSILON * 100.0;
    double tlo = ta, glo = ea - level, thi = tb, ghi = eb - level, shi = eb, alph = 1.0;
    int side = 0, sideprev = -1;
    double *Y = N_VGetArrayPointer(s->yi);
    while (fabs(thi - tlo) > ttol) {
        if (sideprev == side)
            alph = side == 2 ? alph * 2.0 : alph * 0.5;
        else
            alph = 1.0;
        double tmid = thi - (thi - tlo) * ghi / (ghi - alph * glo);
        if (fabs(tmid - tlo) < 0.5 * ttol) { // too near an end: moved inward
            double frac = fabs(thi - tlo) / ttol;
            tmid = tlo + (frac > 5.0 ? 0.1 : 0.5 / frac) * (thi - tlo);
        }
        if (fabs(thi - tmid) < 0.5 * ttol) {
            double frac = fabs(thi - tlo) / ttol;
            tmid = thi - (frac > 5.0 ? 0.1 : 0.5 / frac) * (thi - tlo);
        }
        if (CVodeGetDky(s->cvode, tmid, 0, s->yi) != CV_SUCCESS || // into ev_e[i], which
            watched_strains(s, tmid, Y, i, s->ev_e) != 0)           // find_crossing sets after
            return -1;
        double e = s->ev_e[i], gmid = e - level;
        sideprev = side;
        if (gmid >= 0.0) { // reached in (tlo, tmid]
            thi = tmid;
            ghi = gmid;
            shi = e;
            side = 1;
            if (gmid == 0.0)
                break;
        } else {
            tlo = tmid;
            glo = gmid;
            side = 2;
        }
    }
    *tc = thi;
    *ec = shi;
    return 0;
}

/* ligament i's next crossing after ta (strain ea there) up to the step's end, if its strain there
 * has reached its next level: into ev_t[i] (NAN if none); 0 or -1 */
static int find_crossing(nm_sim *s, int i, double ta, double ea)
{
    s->ev_t[i] = NAN;
    if (!s->dyn.lig_active[i] || !s->root_pending[i])
        return 0;
    double level = next_level(s, i), eb = s->root_strain[i];
    if (!(ea < level && eb >= level))
        return 0;
    double tc, ec;
    if (crossing_instant(s, i, level, ta, ea, s->root_tn, eb, &tc, &ec) != 0)
        return -1;
    s->ev_t[i] = tc;
    s->ev_e[i] = ec;
    s->n_ev++;
    return 0;
}

// the strains at the step's end t (state Y) and every crossing inside the step; 0 or -1
static int step_crossings(nm_sim *s, double t, const double *Y)
{
    s->root_tn = t;
    s->n_ev = 0;
    if (watched_strains(s, t, Y, -1, s->root_strain) != 0)
        return -1;
    for (int i = 0; i < s->m->nlig; i++)
        if (find_crossing(s, i, s->root_t, s->root_prev[i]) != 0)
            return -1;
    memcpy(s->root_prev, s->root_strain, (size_t)s->m->nlig * sizeof *s->root_prev);
    s->root_t = t;
    return 0;
}

// the strains at the integrator's start t (state s->y), no crossing pending; 0 or -1
static int crossings_start(nm_sim *s, double t)
{
    s->root_t = s->root_tn = t;
    s->n_ev = 0;
    for (int i = 0; i < s->m->nlig; i++)
        s->ev_t[i] = NAN;
    return watched_strains(s, t, N_VGetArrayPointer(s->y), -1, s->root_prev);
}

// the earliest crossing not yet taken, or -1
static int earliest_crossing(const nm_sim *s)
{
    int first = -1;
    for (int i = 0; s->n_ev > 0 && i < s->m->nlig; i++)
        if (!isnan(s->ev_t[i]) && (first < 0 || s->ev_t[i] < s->ev_t[first]))
            first = i;
    return first;
}

/* take ligament i's crossing at tc: the level crossed recorded, with any other of the
 * ligament's at the same strain; a rupture latched. 1 if that asks for a restart (progressive
 * rupture), else 0 */
static int take_crossing(nm_sim *s, int i, double tc)
{
    if (s->root_returns == 0 || tc != s->t_taken)
        s->root_returns++;
    s->t_taken = tc;
    s->ev_t[i] = NAN;
    s->n_ev--;
    int restart = 0;
    double level = next_level(s, i);
    while (s->root_pending[i] && next_level(s, i) <= level) {
        int w = s->root_order[s->root_next[i]++];
        s->root_time[w] = tc;
        s->root_pending[i]--;
        if (w >= s->n_watch && !s->dyn.lig_ruptured[i]) {
            s->dyn.lig_ruptured[i] = 1;
            restart |= s->dyn.opt.progressive_rupture;
        }
    }
    return restart;
}

/* the crossings found in the last step up to time t, in time order: each taken; after one its
 * ligament's next level searched from its instant on. A rupture under progressive rupture
 * restarts the integrator at its instant (with every crossing at that instant taken): the rest of
 * the step is dropped and *restarted set */
static nm_status take_crossings(nm_sim *s, double t, int *restarted, nm_error *err)
{
    *restarted = 0;
    int i;
    while ((i = earliest_crossing(s)) >= 0 && s->ev_t[i] <= t) {
        double tc = s->ev_t[i], ec = s->ev_e[i];
        int restart = take_crossing(s, i, tc);
        while (restart && (i = earliest_crossing(s)) >= 0 && s->ev_t[i] == tc)
            take_crossing(s, i, tc);
        if (restart) {
            nm_sim_stats now; // the counters so far (nm_sim_get_stats adds the earlier ones)
            nm_sim_get_stats(s, &now);
            s->before = now;
            if (CVodeGetDky(s->cvode, tc, 0, s->y) != CV_SUCCESS ||
                CVodeReInit(s->cvode, tc, s->y) != CV_SUCCESS)
                return nm_error_set(err, NM_ERR_SOLVER, NULL, 0, NULL, "CVodeReInit after a "
                                    "rupture at t = %.6g s failed", tc);
            s->evaluated = 0;
            if (crossings_start(s, tc) != 0)
                break;
            *restarted = 1;
            return NM_OK;
        }
        if (find_crossing(s, i, tc, ec) != 0)
            break;
    }
    if (s->cb_status != NM_OK) {
        *err = s->cb_err;
        return s->cb_status;
    }
    return NM_OK;
}

// ---------------------------------------------------------------- set-up

// half bandwidth of the Jacobian in bodies: the largest index gap an element spans
static int body_bandwidth(const nm_sim *s)
{
    int bw = 1;
    for (int j = 0; j < NM_NJOINT; j++) {
        int g = abs(s->slot[s->m->joint[j].upper] - s->slot[s->m->joint[j].lower]) / NS;
        if (s->slot[s->m->joint[j].upper] >= 0 && s->slot[s->m->joint[j].lower] >= 0 && g > bw)
            bw = g;
    }
    for (int i = 0; i < s->m->nlig; i++) {
        int a = s->slot[s->m->lig[i].body_a], b = s->slot[s->m->lig[i].body_b];
        if (a >= 0 && b >= 0 && abs(a - b) / NS > bw)
            bw = abs(a - b) / NS;
    }
    for (int i = 0; i < s->m->nmus; i++) // a muscle couples every pair of its path's bodies
        for (int k = 0; k < s->m->mus[i].npts; k++)
            for (int l = 0; l < s->m->mus[i].npts; l++) {
                int a = s->slot[s->m->mus[i].body[k]], b = s->slot[s->m->mus[i].body[l]];
                if (a >= 0 && b >= 0 && abs(a - b) / NS > bw)
                    bw = abs(a - b) / NS;
            }
    return bw;
}

// which free bodies an element joins (free-body order, nfree x nfree), for the block matrix
static void body_coupling(const nm_sim *s, unsigned char *pattern)
{
    int nf = s->nfree;
    memset(pattern, 0, (size_t)nf * nf);
    for (int e = 0; e < NM_NJOINT + s->m->nlig; e++) {
        int a = e < NM_NJOINT ? s->m->joint[e].lower : s->m->lig[e - NM_NJOINT].body_a;
        int b = e < NM_NJOINT ? s->m->joint[e].upper : s->m->lig[e - NM_NJOINT].body_b;
        if (s->slot[a] < 0 || s->slot[b] < 0)
            continue;
        int i = s->slot[a] / NS, j = s->slot[b] / NS;
        pattern[nf * i + j] = pattern[nf * j + i] = 1;
    }

}

#define CHECK(call, what)                                                                     \
    do {                                                                                      \
        if ((call) < 0) {                                                                     \
            solver_free(s);                                                                   \
            return nm_error_set(err, NM_ERR_SOLVER, NULL, 0, NULL, "CVODE: %s failed", what); \
        }                                                                                     \
    } while (0)

// create CVODE for the current state at time s->t
static nm_status solver_init(nm_sim *s, nm_error *err)
{
    solver_free(s);
    s->y = N_VNew_Serial(s->n, s->sun);
    s->atol = N_VNew_Serial(s->n, s->sun);
    if (!s->y || !s->atol) {
        solver_free(s);
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    }
    if (s->opt.solver == NM_SOLVER_BDF_SCHUR) { // compiled vector kernels (nvec.h)
        nm_nvec_fast_ops(s->y);
        nm_nvec_fast_ops(s->atol);
    }
    pack(s, N_VGetArrayPointer(s->y));
    double *at = N_VGetArrayPointer(s->atol), sc = s->opt.atol_scale;
    for (int i = 0; i < s->nfree; i++)
        for (int k = 0; k < NS; k++)
            at[NS * i + k] = sc * (k < 3 ? 1e-6 : k < 7 ? 1e-6 : k < 10 ? 1e-4 : 1e-3);
    int adams = s->opt.solver == NM_SOLVER_ADAMS;
    s->cvode = CVodeCreate(adams ? CV_ADAMS : CV_BDF, s->sun);
    if (!s->cvode)
        return nm_error_set(err, NM_ERR_SOLVER, NULL, 0, NULL, "CVodeCreate failed");
    CHECK(CVodeInit(s->cvode, rhs, s->t, s->y), "CVodeInit");
    CHECK(CVodeSetUserData(s->cvode, s), "CVodeSetUserData");
    CHECK(CVodeSVtolerances(s->cvode, s->opt.rtol, s->atol), "CVodeSVtolerances");
    CHECK(CVodeSetMaxNumSteps(s->cvode, s->opt.max_steps), "CVodeSetMaxNumSteps");
    if (s->n_roots > 0) { // the limit crossings' interpolated states, and their start
        s->yi = N_VClone(s->y);
        if (!s->yi) {
            solver_free(s);
            return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
        }
        if (crossings_start(s, s->t) != 0) {
            solver_free(s);
            *err = s->cb_err;
            return s->cb_status;
        }
    }
    if (s->opt.max_step > 0)
        CHECK(CVodeSetMaxStep(s->cvode, s->opt.max_step), "CVodeSetMaxStep");
    if (adams) {
        s->NLS = SUNNonlinSol_FixedPoint(s->y, 0, s->sun);
        if (!s->NLS)
            return nm_error_set(err, NM_ERR_SOLVER, NULL, 0, NULL, "fixed-point solver");
        CHECK(CVodeSetNonlinearSolver(s->cvode, s->NLS), "CVodeSetNonlinearSolver");
        return NM_OK;
    }
    if (s->opt.solver == NM_SOLVER_BDF_BAND) {
        int bw = NS * (body_bandwidth(s) + 1) - 1;
        if (bw > s->n - 1)
            bw = s->n - 1;
        s->A = SUNBandMatrix(s->n, bw, bw, s->sun);
        s->LS = s->A ? SUNLinSol_Band(s->y, s->A, s->sun) : NULL;
    } else if (s->opt.solver == NM_SOLVER_BDF_SCHUR) {
        unsigned char pattern[NM_NBODY * NM_NBODY];
        body_coupling(s, pattern);
        /* the Newton matrix keeps the joints' and ligaments' body pairs: a muscle's coupling of
         * bodies nothing else joins (the head and C6, C1 and C7) is left out (a modified Newton
         * iteration; nm_dyn_jacobian itself is exact). Full muscle coupling fills the Schur
         * complement and costs a quarter of the run for no fewer steps (bench_pulse) */
        memset(s->want, 0, sizeof s->want);
        for (int i = 0; i < s->nfree; i++)
            for (int j = 0; j < s->nfree; j++)
                s->want[NM_NBODY * s->free_body[i] + s->free_body[j]] = pattern[s->nfree * i + j];
        s->jac.want = s->want;
        s->A = nm_blockmat(s->nfree, pattern, s->sun);
        s->LS = s->A ? nm_linsol_schur(s->nfree, s->sun) : NULL;
    } else {
        s->A = SUNDenseMatrix(s->n, s->n, s->sun);
        s->LS = s->A ? SUNLinSol_Dense(s->y, s->A, s->sun) : NULL;
    }
    if (!s->LS) {
        solver_free(s);
        return nm_error_set(err, NM_ERR_SOLVER, NULL, 0, NULL, "linear solver set-up failed");
    }
    CHECK(CVodeSetLinearSolver(s->cvode, s->LS, s->A), "CVodeSetLinearSolver");
    if (s->opt.solver == NM_SOLVER_BDF_DENSE_AJ || s->opt.solver == NM_SOLVER_BDF_SCHUR) {
        /* the analytic Jacobian costs about four right-hand sides: refresh it and the Newton
         * matrix every 5 steps (with CVODE's 51 and 20, Newton fails on stale matrices and cuts
         * the step: up to twice the steps in bench_pulse), and solve the corrector to 3 % of
         * the local error tolerance, not 10 %: the rate law near v_ref (the C0-C2 apical
         * ligament in the 15 g pulse) carries corrector errors into the head rotation
         * (bench_pulse at rtol 1e-5, atol_scale 0.3: peak pitch errors up to 0.012 deg at 10 %,
         * under 0.001 deg at 3 %) */
        CHECK(CVodeSetJacFn(s->cvode, jac), "CVodeSetJacFn");
        CHECK(CVodeSetJacEvalFrequency(s->cvode, 5), "CVodeSetJacEvalFrequency");
        CHECK(CVodeSetLSetupFrequency(s->cvode, 5), "CVodeSetLSetupFrequency");
        CHECK(CVodeSetNonlinConvCoef(s->cvode, 0.03), "CVodeSetNonlinConvCoef");
    }
    CHECK(CVodeSetProjFn(s->cvode, project), "CVodeSetProjFn");
    return NM_OK;
}

nm_status nm_sim_reset(nm_sim *s, double t0, nm_error *err)
{
    s->t = t0;
    s->quat_drift = 0.0;
    s->nfree = 0;
    for (int b = 0; b < NM_NBODY; b++) {
        s->slot[b] = -1;
        if (!is_prescribed(s, b)) {
            s->slot[b] = NS * s->nfree;
            s->free_body[s->nfree++] = b;
        }
    }
    s->n = NS * s->nfree;
    if (s->n == 0)
        return nm_error_set(err, NM_ERR_USAGE, NULL, 0, NULL, "every body is prescribed");
    // neutral posture
    for (int b = 0; b < NM_NBODY; b++) {
        nm_body_state *bs = &s->dyn.bs[b];
        memset(bs, 0, sizeof *bs);
        memcpy(bs->r, s->m->body[b].com0, sizeof bs->r);
        bs->q[0] = 1.0;
    }
    memset(s->dyn.lig_ruptured, 0, s->m->nlig > 0 ? (size_t)s->m->nlig : 1);
    s->root_returns = 0;
    s->root_evals = 0;
    memset(&s->before, 0, sizeof s->before);
    if (s->n_roots)
        memset(s->root_pending, 0, (size_t)s->m->nlig * sizeof *s->root_pending);
    for (int w = 0; w < s->n_roots; w++) {
        s->root_time[w] = NAN;
        s->root_pending[s->root_lig[w]]++;
    }
    for (int i = 0; s->n_roots && i < s->m->nlig; i++)
        s->root_next[i] = s->root_first[i];
    nm_status st = evaluate(s, t0, err); // prescribed bodies at t0
    if (st != NM_OK)
        return st;
    // free bodies move rigidly with a prescribed T1
    if (is_prescribed(s, NM_BODY_T1)) {
        const nm_body_state *t1 = &s->dyn.bs[NM_BODY_T1];
        double R[9], ww[3];
        quat_to_mat(t1->q, R);
        m3_mul_v(R, t1->w, ww);
        for (int i = 0; i < s->nfree; i++) {
            int b = s->free_body[i];
            nm_body_state *bs = &s->dyn.bs[b];
            double off[3], arm[3], c[3];
            v3_sub(s->m->body[b].com0, s->m->body[NM_BODY_T1].com0, off);
            m3_mul_v(R, off, arm);
            v3_add(t1->r, arm, bs->r);
            memcpy(bs->q, t1->q, sizeof bs->q);
            v3_cross(ww, arm, c);
            v3_add(t1->v, c, bs->v);
            memcpy(bs->w, t1->w, sizeof bs->w);
        }
    }
    st = evaluate(s, t0, err);
    if (st != NM_OK)
        return st;
    memset(s->dyn.joint_preload, 0, sizeof s->dyn.joint_preload);
    if (s->opt.hold_pose) // the elements in equilibrium at t0 (dyn.h, nm_dyn_hold_pose)
        nm_dyn_hold_pose(&s->dyn, nm_sim_free_mask(s)); // its residual is test_muscles' to check
    return solver_init(s, err);
}

nm_body_state *nm_sim_body_states(nm_sim *s)
{
    s->evaluated = 0; // the caller may change them
    return s->dyn.bs;
}

nm_status nm_sim_restart(nm_sim *s, nm_error *err)
{
    nm_status st = evaluate(s, s->t, err);
    if (st != NM_OK)
        return st;
    return solver_init(s, err);
}

// ---------------------------------------------------------------- running

// report unit quaternions, recording how far the integrator's were from unit length
static void normalise_quaternions(nm_sim *s)
{
    s->evaluated = 0;
    for (int i = 0; i < s->nfree; i++) {
        double *q = s->dyn.bs[s->free_body[i]].q;
        double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        if (fabs(n - 1.0) > s->quat_drift)
            s->quat_drift = fabs(n - 1.0);
        for (int k = 0; k < 4; k++)
            q[k] /= n;
    }
}

// CVODE's failure at t: the callback's error if one failed, else CVODE's flag
static nm_status solver_failed(nm_sim *s, double t, int flag, nm_error *err)
{
    if (s->cb_status != NM_OK) {
        *err = s->cb_err;
        return s->cb_status;
    }
    return nm_error_set(err, NM_ERR_SOLVER, NULL, 0, NULL, "CVODE failed at t = %.6g s (flag %d: "
                        "%s)", t, flag, CVodeGetReturnFlagName(flag));
}

/* the state at tk > s->t into s->y: CVODE steps on until its time passes tk (and returns the
 * interpolated state, as CVODE's normal mode does); with strain levels watched, one step at a
 * time, the crossings of each step taken up to tk (the later ones after the outputs before
 * them) */
static nm_status advance(nm_sim *s, double tk, nm_error *err)
{
    sunrealtype tret = s->t;
    s->cb_status = NM_OK;
    if (s->opt.step_to_outputs)
        CVodeSetStopTime(s->cvode, tk);
    if (s->n_roots == 0) {
        int flag = CVode(s->cvode, tk, s->y, &tret, CV_NORMAL);
        return flag < 0 ? solver_failed(s, (double)tret, flag, err) : NM_OK;
    }
    long steps = 0;
    for (;;) {
        int restarted;
        nm_status st = take_crossings(s, tk, &restarted, err);
        if (st != NM_OK)
            return st;
        if (restarted)
            continue; // at the rupture's instant, nothing pending: the next step
        if (s->root_tn >= tk)
            break;
        if (++steps > s->opt.max_steps)
            return solver_failed(s, s->root_tn, CV_TOO_MUCH_WORK, err);
        int flag = CVode(s->cvode, tk, s->y, &tret, CV_ONE_STEP);
        if (flag < 0)
            return solver_failed(s, (double)tret, flag, err);
        if (step_crossings(s, (double)tret, N_VGetArrayPointer(s->y)) != 0)
            return solver_failed(s, (double)tret, CV_RTFUNC_FAIL, err);
    }
    if (CVodeGetDky(s->cvode, tk, 0, s->y) != CV_SUCCESS)
        return nm_error_set(err, NM_ERR_SOLVER, NULL, 0, NULL, "CVODE cannot interpolate at t = "
                            "%.6g s", tk);
    return NM_OK;
}

// the integration from s->t through every output time, each output to q or, without one, to out
static nm_status run_outputs(nm_sim *s, const double *t_out, size_t n, nm_output_fn out,
                             void *ctx, nm_outq *q, nm_error *err)
{
    for (size_t k = 0; k < n; k++) {
        double tk = t_out[k];
        if (tk < s->t - 1e-12)
            return nm_error_set(err, NM_ERR_USAGE, NULL, 0, NULL,
                                "output time %.9g s is before the current time %.9g s", tk, s->t);
        if (tk > s->t) {
            nm_status st = advance(s, tk, err);
            if (st != NM_OK)
                return st;
            s->t = tk;
        }
        unpack(s, N_VGetArrayPointer(s->y));
        normalise_quaternions(s);
        nm_status st;
        if (q) { // the queue's thread evaluates it and calls out (its error comes at the finish)
            if (nm_outq_push(q, k, s->t, &s->dyn) != NM_OK)
                return NM_OK;
            continue;
        }
        if ((st = evaluate(s, s->t, err)) != NM_OK)
            return st;
        if (out && (st = out(ctx, k, s->t, &s->dyn)) != NM_OK)
            return st;
    }
    return NM_OK;
}

nm_status nm_sim_run(nm_sim *s, const double *t_out, size_t n, nm_output_fn out, void *ctx,
                     nm_error *err)
{
    if (!s->cvode)
        return nm_error_set(err, NM_ERR_USAGE, NULL, 0, NULL, "nm_sim_reset first");
    nm_outq *q = NULL;
    if (s->opt.output_thread && out && n > 1) {
        nm_status st = nm_outq_start(&q, &s->dyn, outq_evaluate, s, out, ctx, err);
        if (st != NM_OK)
            return st;
    }
    if (!q)
        return run_outputs(s, t_out, n, out, ctx, NULL, err);
    /* the queue's thread may write the callback's error while this one integrates: the run's
     * own error is kept apart until the thread is joined */
    nm_error rerr;
    nm_error_clear(&rerr);
    nm_status st = run_outputs(s, t_out, n, out, ctx, q, &rerr);
    nm_status qst = nm_outq_finish(q, err); // every output handed over, or the first failure
    if (qst != NM_OK)
        return qst;
    if (st != NM_OK) {
        if (err)
            *err = rerr;
        return st;
    }
    // the last output's element state in the sim's own nm_dyn too, as without a queue
    return evaluate(s, s->t, err);
}

const nm_dyn *nm_sim_dyn(const nm_sim *s)
{
    return &s->dyn;
}

double nm_sim_time(const nm_sim *s)
{
    return s->t;
}

unsigned nm_sim_free_mask(const nm_sim *s)
{
    unsigned m = 0;
    for (int i = 0; i < s->nfree; i++)
        m |= 1u << s->free_body[i];
    return m;
}

int nm_sim_state_size(const nm_sim *s)
{
    return s->n;
}

void nm_sim_get_stats(const nm_sim *s, nm_sim_stats *st)
{
    memset(st, 0, sizeof *st);
    if (!s->cvode)
        return;
    const nm_sim_stats *b = &s->before;
    long v;
#define ADD(field, call) v = 0, call(s->cvode, &v), st->field = b->field + v
    ADD(steps, CVodeGetNumSteps);
    ADD(rhs_evals, CVodeGetNumRhsEvals);
    ADD(lin_setups, CVodeGetNumLinSolvSetups);
    ADD(err_test_fails, CVodeGetNumErrTestFails);
    ADD(nonlin_iters, CVodeGetNumNonlinSolvIters);
    ADD(nonlin_fails, CVodeGetNumNonlinSolvConvFails);
    if (s->LS) {
        ADD(jac_evals, CVodeGetNumJacEvals);
        ADD(rhs_evals_jac, CVodeGetNumLinRhsEvals);
    }
#undef ADD
    st->root_evals = s->root_evals; // the sim's own count: restarts do not zero it
    st->root_returns = s->root_returns;
    CVodeGetLastOrder(s->cvode, &st->last_order);
    sunrealtype h;
    CVodeGetLastStep(s->cvode, &h);
    st->last_step = h;
    st->quat_drift = s->quat_drift;
}
