/* neckmon dyn: element forces and the Newton-Euler equations of the neck's bodies.
 *
 * Read top to bottom as the right-hand side runs: body kinematics, joint loads, ligament
 * loads, body accelerations. Joints and ligaments are conservative in their elastic part (the
 * joint torque is the exact gradient of its potential through the SO(3) log map), so with
 * damping and rate effects off the total energy is conserved; every load is applied as an
 * equal and opposite pair on one line, so momentum is conserved too. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dyn/dyn_internal.h"
#include "dyn/rigid.h"
#include "neckmon/dyn.h"

/* the ligaments' tables (d->lig_work): LIG_PT numbers a point (two a ligament, grouped by
 * body: position in the body frame, world position, velocity, arm) and LIG_SEG a ligament
 * (vector, its rate, squared length, direction, rest length); d->lig_index: each ligament's two
 * points, then each body's first point */
#define LIG_PT 12
#define LIG_SEG 11

static void ligament_tables(nm_dyn *d);

nm_dyn_options nm_dyn_defaults(void)
{
    nm_dyn_options o = {.damping = 1, .rate_effects = 1, .muscles = 1};
    return o;
}

nm_status nm_dyn_init(nm_dyn *d, const nm_model *m, const nm_dyn_options *opt, nm_error *err)
{
    memset(d, 0, sizeof *d);
    d->m = m;
    d->opt = opt ? *opt : nm_dyn_defaults();
    size_t n = m->nlig > 0 ? (size_t)m->nlig : 1;
    d->lig_length = nm_calloc(4 * n, sizeof(double));
    d->lig_active = nm_calloc(2 * n, 1);
    d->lig_work = nm_calloc(2 * LIG_PT * n + LIG_SEG * n, sizeof(double));
    d->lig_index = nm_calloc(2 * n + NM_NBODY + 1, sizeof(int));
    if (!d->lig_length || !d->lig_active || !d->lig_work || !d->lig_index) {
        nm_dyn_free(d);
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    }
    d->lig_rate = d->lig_length + n;
    d->lig_strain = d->lig_length + 2 * n;
    d->lig_force = d->lig_length + 3 * n;
    d->lig_ruptured = d->lig_active + n;
    memset(d->lig_active, 1, n);
    ligament_tables(d);
    size_t nm = m->nmus > 0 ? (size_t)m->nmus : 1;
    d->mus_act = nm_calloc(4 * nm, sizeof(double));
    d->mus_active = nm_calloc(nm, 1);
    if (!d->mus_act || !d->mus_active || nm_dyn_muscles_alloc(d) != 0) {
        nm_dyn_free(d);
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    }
    d->mus_length = d->mus_act + nm;
    d->mus_rate = d->mus_act + 2 * nm;
    d->mus_force = d->mus_act + 3 * nm;
    memset(d->mus_active, d->opt.muscles ? 1 : 0, nm);
    memset(d->joint_active, 1, sizeof d->joint_active);
    for (int j = 0; j < NM_NJOINT; j++)
        mat_rot_y(m->joint[j].tilt, d->joint_Ry[j]);
    for (int b = 0; b < NM_NBODY; b++) {
        memcpy(d->bs[b].r, m->body[b].com0, sizeof d->bs[b].r);
        d->bs[b].q[0] = 1.0;
    }
    return NM_OK;
}

nm_status nm_dyn_init_like(nm_dyn *d, const nm_dyn *proto, nm_error *err)
{
    const nm_model *m = proto->m;
    nm_status st = nm_dyn_init(d, m, &proto->opt, err);
    if (st != NM_OK)
        return st;
    size_t nl = m->nlig > 0 ? (size_t)m->nlig : 0, nm = m->nmus > 0 ? (size_t)m->nmus : 0;
    memcpy(d->lig_active, proto->lig_active, nl);
    memcpy(d->lig_ruptured, proto->lig_ruptured, nl);
    memcpy(d->joint_active, proto->joint_active, sizeof d->joint_active);
    memcpy(d->joint_preload, proto->joint_preload, sizeof d->joint_preload);
    memcpy(d->mus_active, proto->mus_active, nm);
    memcpy(d->mus_act, proto->mus_act, nm * sizeof *d->mus_act);
    memcpy(d->bs, proto->bs, sizeof d->bs);
    return NM_OK;
}

void nm_dyn_free(nm_dyn *d)
{
    free(d->lig_length);
    free(d->lig_active);
    free(d->lig_work);
    free(d->lig_index);
    free(d->mus_act);
    free(d->mus_active);
    free(d->mus_work);
    free(d->mus_index);
    d->lig_length = NULL;
    d->lig_active = NULL;
    d->lig_work = NULL;
    d->lig_index = NULL;
    d->mus_act = NULL;
    d->mus_active = NULL;
    d->mus_work = NULL;
    d->mus_index = NULL;
}

// ---------------------------------------------------------------- kinematics

// rotation matrices, world angular velocities and a cleared force accumulator
static void body_kinematics(nm_dyn *d)
{
    for (int b = 0; b < NM_NBODY; b++) {
        double q[4];
        const double *s = d->bs[b].q;
        double n = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2] + s[3] * s[3]);
        for (int k = 0; k < 4; k++)
            q[k] = s[k] / n;
        quat_to_mat(q, d->R[b]);
        m3_mul_v(d->R[b], d->bs[b].w, d->omega[b]);
        memcpy(d->F[b], d->ext_F[b], sizeof d->F[b]);
        memcpy(d->T[b], d->ext_T[b], sizeof d->T[b]);
    }
}

// add force f (world) applied at world point x to body b
void nm_dyn_apply(nm_dyn *d, int b, const double f[3], const double x[3])
{
    double arm[3], t[3];
    v3_sub(x, d->bs[b].r, arm);
    v3_cross(arm, f, t);
    for (int k = 0; k < 3; k++) {
        d->F[b][k] += f[k];
        d->T[b][k] += t[k];
    }
}

// ---------------------------------------------------------------- joints

/* joint j's frame A in the world and its rotation th (rotation vector of R_rel = A^T B, B the
 * upper body's matching frame) */
static void joint_rotation(const nm_dyn *d, int j, double A[9], double th[3])
{
    const nm_joint *jt = &d->m->joint[j];
    double B[9], Rr[9];
    m3_mul(d->R[jt->lower], d->joint_Ry[j], A); // joint frame in the world
    m3_mul(d->R[jt->upper], d->joint_Ry[j], B); // the upper body's matching frame
    m3_tmul(A, B, Rr);
    mat_to_rotvec(Rr, th);
}

void nm_dyn_joint_rotations(nm_dyn *d)
{
    body_kinematics(d);
    for (int j = 0; j < NM_NJOINT; j++) {
        double A[9];
        joint_rotation(d, j, A, d->joint_theta[j]);
    }
}

// one 6-DOF bushing: deflections in the joint frame, loads from the curves, applied as a pair
static void joint_load(nm_dyn *d, int j)
{
    const nm_joint *jt = &d->m->joint[j];
    int lo = jt->lower, up = jt->upper;
    double A[9], th[3];
    joint_rotation(d, j, A, th);
    double oL[3], oLd[3], aL[3], oU[3], oUd[3], aU[3];
    nm_dyn_point_state(d, lo, jt->centre_lower, oL, oLd, aL);
    nm_dyn_point_state(d, up, jt->centre_upper, oU, oUd, aU);
    double sep[3], dw[3], dd[3], c[3];
    const double *wl = d->omega[lo], *wu = d->omega[up];
    v3_sub(oU, oL, sep);
    m3_tmul_v(A, sep, dw); // d in the joint frame
    // d' = A^T [(oU' - oL') - wL x (oU - oL)]
    v3_cross(wl, sep, c);
    double rel[3];
    v3_sub(oUd, oLd, rel);
    v3_sub(rel, c, rel);
    m3_tmul_v(A, rel, dd);
    // relative angular velocity in the joint frame
    double wrel[3], wj[3];
    v3_sub(wu, wl, wrel);
    m3_tmul_v(A, wrel, wj);
    double fj[3], gj[3];
    for (int k = 0; k < 3; k++) {
        fj[k] = -nm_curve_eval_near(&jt->curve[k], dw[k], NULL, &d->joint_near[j][k]);
        gj[k] = nm_curve_eval_near(&jt->curve[3 + k], th[k], NULL, &d->joint_near[j][3 + k]);
        if (d->opt.damping) {
            fj[k] -= jt->damping[k] * dd[k];
        }
    }
    double mj[3];
    so3_jlinv_t(th, gj, mj); // elastic torque = -J_l^{-T} grad V
    for (int k = 0; k < 3; k++) {
        fj[k] += d->joint_preload[j][k];
        mj[k] = -mj[k] + d->joint_preload[j][3 + k];
        if (d->opt.damping)
            mj[k] -= jt->damping[3 + k] * wj[k];
        d->joint_d[j][k] = dw[k];
        d->joint_theta[j][k] = th[k];
        d->joint_force[j][k] = fj[k];
        d->joint_moment[j][k] = mj[k];
    }
    // to the world: force on the upper body at oU, reaction on the lower at the same point
    double fw[3], mw[3], nf[3];
    m3_mul_v(A, fj, fw);
    m3_mul_v(A, mj, mw);
    nm_dyn_apply(d, up, fw, oU);
    nf[0] = -fw[0]; nf[1] = -fw[1]; nf[2] = -fw[2];
    nm_dyn_apply(d, lo, nf, oU);
    for (int k = 0; k < 3; k++) {
        d->T[up][k] += mw[k];
        d->T[lo][k] -= mw[k];
    }
}

// ---------------------------------------------------------------- ligaments

/* Every ligament, a tension-only line element between two bodies, in passes as the muscles
 * (muscle.c): every attachment point's position and velocity, body by body, four points at a
 * time; every ligament's vector and its rate; every length, direction, rate and strain, four
 * ligaments at a time; the tensions; the pulls, added in ligament order as one ligament at a
 * time would (the same F and T to the last bit). The passes let the processor overlap many
 * ligaments' square roots, divisions and logarithms. */

typedef struct {
    const int *pa, *pb, *boff; /* nlig: each ligament's points; NM_NBODY + 1: body b's points */
    double *p[3], *x[3], *xd[3], *arm[3];          /* 2 nlig points */
    double *s[3], *sd[3], *s2, *u[3], *l0;         /* nlig ligaments */
} lig_tables;

static lig_tables lig_tables_of(const nm_dyn *d)
{
    int n = d->m->nlig, np = 2 * n;
    lig_tables t;
    t.pa = d->lig_index;
    t.pb = t.pa + n;
    t.boff = t.pb + n;
    double *w = d->lig_work;
    for (int c = 0; c < 3; c++) {
        t.p[c] = w + c * np;
        t.x[c] = w + (3 + c) * np;
        t.xd[c] = w + (6 + c) * np;
        t.arm[c] = w + (9 + c) * np;
    }
    w += (size_t)LIG_PT * np;
    for (int c = 0; c < 3; c++) {
        t.s[c] = w + c * n;
        t.sd[c] = w + (3 + c) * n;
        t.u[c] = w + (6 + c) * n;
    }
    t.s2 = w + 9 * n;
    t.l0 = w + 10 * n;
    return t;
}

// the attachment points body by body, and each ligament's rest length
static void ligament_tables(nm_dyn *d)
{
    const nm_model *m = d->m;
    int n = m->nlig, *pa = d->lig_index, *pb = pa + n, *boff = pb + n, np = 0;
    lig_tables t = lig_tables_of(d);
    for (int b = 0; b < NM_NBODY; b++) {
        boff[b] = np;
        for (int i = 0; i < n; i++)
            for (int e = 0; e < 2; e++) {
                const nm_ligament *l = &m->lig[i];
                if ((e ? l->body_b : l->body_a) != b)
                    continue;
                for (int c = 0; c < 3; c++)
                    t.p[c][np] = e ? l->pb[c] : l->pa[c];
                (e ? pb : pa)[i] = np++;
            }
    }
    boff[NM_NBODY] = np;
    for (int i = 0; i < n; i++)
        t.l0[i] = m->lig[i].l0;
}

// the n ligaments' lengths, directions, lengthening rates and strains, four at a time
static void ligament_lengths(int n, const double *restrict s2, const double *restrict sx,
                             const double *restrict sy, const double *restrict sz,
                             const double *restrict dx, const double *restrict dy,
                             const double *restrict dz, const double *restrict l0,
                             double *restrict len, double *restrict rate,
                             double *restrict strain, double *restrict ux,
                             double *restrict uy, double *restrict uz)
{
    for (int i = 0; i < n; i++) {
        double ls = sqrt(s2[i]);
        double u0 = sx[i] / ls, u1 = sy[i] / ls, u2 = sz[i] / ls;
        ux[i] = u0;
        uy[i] = u1;
        uz[i] = u2;
        len[i] = ls;
        rate[i] = u0 * dx[i] + u1 * dy[i] + u2 * dz[i];
        strain[i] = (ls - l0[i]) / l0[i];
    }
}

static void ligaments_load(nm_dyn *d)
{
    int n = d->m->nlig;
    if (n <= 0)
        return;
    lig_tables t = lig_tables_of(d);
    for (int b = 0; b < NM_NBODY; b++)
        nm_dyn_body_points(d, b, t.boff[b], t.boff[b + 1], t.p[0], t.p[1], t.p[2], t.arm[0],
                           t.arm[1], t.arm[2], t.x[0], t.x[1], t.x[2], t.xd[0], t.xd[1],
                           t.xd[2]);
    nm_dyn_segments(n, t.pa, t.pb, t.x, t.xd, t.s, t.sd, t.s2);
    ligament_lengths(n, t.s2, t.s[0], t.s[1], t.s[2], t.sd[0], t.sd[1], t.sd[2], t.l0,
                     d->lig_length, d->lig_rate, d->lig_strain, t.u[0], t.u[1], t.u[2]);
    for (int i = 0; i < n; i++)
        d->lig_force[i] = d->lig_active[i] ? nm_ligament_tension(&d->m->lig[i], d->lig_strain[i],
                                                                 d->lig_rate[i], &d->opt,
                                                                 d->lig_ruptured[i])
                                           : 0.0;
    for (int i = 0; i < n; i++) {
        double f = d->lig_force[i];
        if (f == 0.0)
            continue;
        const nm_ligament *l = &d->m->lig[i];
        double u[3], xa[3], xb[3];
        for (int c = 0; c < 3; c++) {
            u[c] = t.u[c][i];
            xa[c] = t.x[c][t.pa[i]];
            xb[c] = t.x[c][t.pb[i]];
        }
        double fb[3] = {-f * u[0], -f * u[1], -f * u[2]}, fa[3] = {f * u[0], f * u[1], f * u[2]};
        nm_dyn_apply(d, l->body_b, fb, xb);
        nm_dyn_apply(d, l->body_a, fa, xa);
    }
}

// ---------------------------------------------------------------- the whole evaluation

void nm_dyn_forces(nm_dyn *d)
{
    body_kinematics(d);
    for (int j = 0; j < NM_NJOINT; j++)
        if (d->joint_active[j])
            joint_load(d, j);
    ligaments_load(d);
    nm_dyn_muscles_load(d); /* muscle.c */
    if (d->opt.gravity)
        for (int b = 0; b < NM_NBODY; b++)
            for (int k = 0; k < 3; k++)
                d->F[b][k] += d->m->body[b].mass * d->m->gravity[k];
}

// Newton-Euler: m v' = F, I w' = T_body - w x (I w)
void nm_dyn_body_accel(const nm_dyn *d, int b, double dv[3], double dw[3])
{
    const nm_body *bd = &d->m->body[b];
    for (int k = 0; k < 3; k++)
        dv[k] = d->F[b][k] / bd->mass;
    double tb[3], w[3], Iw[3], c[3];
    m3_tmul_v(d->R[b], d->T[b], tb);
    memcpy(w, d->bs[b].w, sizeof w);
    for (int k = 0; k < 3; k++)
        Iw[k] = bd->inertia[k] * w[k];
    v3_cross(w, Iw, c);
    for (int k = 0; k < 3; k++)
        dw[k] = (tb[k] - c[k]) / bd->inertia[k];
}

// ---------------------------------------------------------------- energy and rupture

// integral of a curve from 0 to x: 3-point Gauss per knot interval (exact for the cubics)
double nm_curve_integral(const nm_curve *c, double x)
{
    static const double gx[3] = {-0.7745966692414834, 0.0, 0.7745966692414834};
    static const double gw[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
    double lo = x < 0 ? x : 0, hi = x < 0 ? 0 : x, sum = 0, a = lo;
    for (int k = 0; k <= c->n && a < hi; k++) {
        double b = k < c->n ? c->x[k] : hi;
        if (b > hi)
            b = hi;
        if (b <= a)
            continue;
        double m = 0.5 * (a + b), h = 0.5 * (b - a);
        for (int g = 0; g < 3; g++)
            sum += gw[g] * h * nm_curve_eval(c, m + h * gx[g], NULL);
        a = b;
    }
    return x < 0 ? -sum : sum;
}

double nm_dyn_energy(const nm_dyn *d, unsigned free_mask)
{
    double E = 0;
    for (int b = 0; b < NM_NBODY; b++) {
        if (!(free_mask & (1u << b)))
            continue;
        const nm_body *bd = &d->m->body[b];
        const nm_body_state *s = &d->bs[b];
        E += 0.5 * bd->mass * v3_dot(s->v, s->v);
        for (int k = 0; k < 3; k++)
            E += 0.5 * bd->inertia[k] * s->w[k] * s->w[k];
        if (d->opt.gravity)
            E -= bd->mass * v3_dot(d->m->gravity, s->r);
    }
    for (int j = 0; j < NM_NJOINT; j++)
        for (int k = 0; k < 3; k++) {
            E += nm_curve_integral(&d->m->joint[j].curve[k], d->joint_d[j][k]);
            E += nm_curve_integral(&d->m->joint[j].curve[3 + k], d->joint_theta[j][k]);
        }
    for (int i = 0; i < d->m->nlig; i++)
        if (d->lig_active[i])
            E += nm_ligament_energy(&d->m->lig[i], d->lig_strain[i]);
    return E;
}

