/* neckmon dyn: the Hill-type muscles (DESIGN.md "The model", item 3).
 *
 * A muscle is a line element through its path points (origin, via points, insertion), each fixed
 * on a body; no wrapping surfaces. Its length L is the sum of the segment lengths and its
 * lengthening rate v the sum of the segments' rates. The tension T(L, v, a) follows the
 * Millard2012EquilibriumMuscle with a rigid tendon (Millard et al. 2013, as OpenSim 4 computes it
 * with ignore_tendon_compliance):
 *
 *   fibre along the tendon  x = L - l_slack;  fibre l = sqrt(x^2 + h^2), h = l_opt sin(phi_opt)
 *   cos(phi) = x / l;  fibre velocity v_f = v cos(phi)
 *   lN = l / l_opt,  vN = v_f / (v_max l_opt)
 *   T = F_max (a fL(lN) fV(vN) + fPE(lN) + beta vN) cos(phi),  clamped at 0
 *
 * and T = 0 while the tendon is slack (x <= 0) or past the maximum pennation (OpenSim clamps the
 * fibre there). Two departures from OpenSim, both to keep T C1 for the implicit integrator: the
 * clamp of the fibre force at 0 is rounded over 0.1 % of F_max (it bites where a passive fibre
 * below its optimal length shortens: the damping term alone is negative), and a fibre below the
 * active curve's start keeps its damping (OpenSim clamps it; fL and fPE are 0 there anyway). The
 * tension acts along every segment on the two bodies at its ends (equal and opposite; a segment
 * between two points of one body loads nothing and keeps its length). */
#include <math.h>
#include <string.h>

#include "dyn/dyn_internal.h"
#include "dyn/rigid.h"

#define CLAMP_BLEND 0.001 /* width of the fibre force's rounded clamp at 0, in F_max */

/* max(x, 0) rounded over [0, w]: x^2 (2 w - x) / w^2 there (0 with slope 0 at 0, x with slope 1
 * at w), so the tension is C1 where the fibre force would be clamped; *slope = d/dx */
static double clamp_round(double x, double *slope)
{
    const double w = CLAMP_BLEND;
    if (x <= 0.0) {
        *slope = 0.0;
        return 0.0;
    }
    if (x >= w) {
        *slope = 1.0;
        return x;
    }
    *slope = x * (4.0 * w - 3.0 * x) / (w * w);
    return x * x * (2.0 * w - x) / (w * w);
}

// the tension and, unless dt_dl is NULL, its derivatives
static double tension(const nm_muscle_law *law, const nm_muscle *mu, double l, double v, double a,
                      double *dt_dl, double *dt_dv)
{
    if (dt_dl)
        *dt_dl = *dt_dv = 0.0;
    double x = l - mu->l_slack;
    if (x <= 0.0)
        return 0.0;
    double h = mu->height, lf = sqrt(x * x + h * h), ilf = 1.0 / lf, c = x * ilf;
    if (c < law->cos_pen_min)
        return 0.0;
    double ilo = 1.0 / mu->l_opt, ln = lf * ilo, vscale = ilo / law->v_max, vn = v * c * vscale;
    double fl, sfl, fp, sfp, fv = 1.0, sfv = 0.0;
    nm_mcurve2_eval(&law->length, ln, &fl, dt_dl ? &sfl : NULL, &fp, dt_dl ? &sfp : NULL);
    if (a > 0.0)
        fv = nm_mcurve_eval(&law->velocity, vn, dt_dl ? &sfv : NULL);
    double sclamp, fm = clamp_round(a * fl * fv + fp + law->damping * vn, &sclamp);
    if (fm == 0.0 || !dt_dl)
        return mu->f_max * fm * c;
    // derivatives by the path length and rate: dl_f/dL = cos, dcos/dL = h^2 / l_f^3
    double dc = h * h * ilf * ilf * ilf;
    double dln = c * ilo, dvn_dl = v * dc * vscale, dvn_dv = c * vscale;
    double fm_v = sclamp * (a * fl * sfv + law->damping);
    double dfm_dl = sclamp * (a * sfl * fv + sfp) * dln + fm_v * dvn_dl;
    *dt_dl = mu->f_max * (dfm_dl * c + fm * dc);
    *dt_dv = mu->f_max * fm_v * dvn_dv * c;
    return mu->f_max * fm * c;
}

double nm_muscle_tension_d(const nm_muscle_law *law, const nm_muscle *mu, double l, double v,
                           double a, double *dt_dl, double *dt_dv)
{
    return tension(law, mu, l, v, a, dt_dl, dt_dv);
}

/* Every muscle's loads, in passes over flat tables of all muscles' points and segments (the
 * points that end a segment between two bodies, grouped by body; the segments between two
 * bodies): every point's world position, velocity and arm, body by body; every segment's vector,
 * rate of change and squared length; every segment's length, direction and lengthening rate;
 * each path's length and rate; the tensions; the pulls on the bodies. The point and segment
 * passes run over contiguous arrays (one coordinate an array), so the compiler does four points
 * or segments at a time, and no pass carries a dependence from one element to the next, so the
 * processor overlaps many square roots and divisions; every number is made by the same
 * operations in the same order as one muscle at a time would, so F and T are the same to the
 * last bit. d->mus_work holds the tables' numbers (nm_dyn_muscles_alloc), d->mus_index their
 * indices. */

typedef struct {
    int npt, nseg;
    const int *boff;      /* NM_NBODY + 1: body b's points are [boff[b], boff[b + 1]) */
    const int *pt;        /* nmus x NM_MUSCLE_MAXPTS: a path point's index, -1 if it does not move */
    const int *seg;       /* nmus x NM_MUSCLE_MAXPTS: a segment's index, -1 on one body */
    const int *sa, *sb;   /* nseg: a segment's first and second point */
    const double *p[3];   /* npt: the points in their bodies' frames */
    double *x[3], *xd[3], *arm[3]; /* npt: world position and velocity, arm from the CoM */
    double *s[3], *sd[3], *s2;     /* nseg: vector, its rate of change, squared length */
    double *u[3], *len, *rate;     /* nseg: direction, length, lengthening rate */
} mus_tables;

// a segment k of muscle mu that joins two bodies
static int seg_moves(const nm_muscle *mu, int k)
{
    return mu->seg_len0[k] == 0.0;
}

// the ends of segments between two bodies (the points that move against their neighbours)
static int point_moves(const nm_muscle *mu, int k)
{
    return (k > 0 && seg_moves(mu, k - 1)) || (k + 1 < mu->npts && seg_moves(mu, k));
}

static void tables_count(const nm_model *m, int *npt, int *nseg)
{
    *npt = *nseg = 0;
    for (int i = 0; i < m->nmus; i++)
        for (int k = 0; k < m->mus[i].npts; k++) {
            *npt += point_moves(&m->mus[i], k);
            *nseg += k + 1 < m->mus[i].npts && seg_moves(&m->mus[i], k);
        }
}

// the tables' places in d->mus_work and d->mus_index (its head: npt, nseg)
static mus_tables tables(const nm_dyn *d)
{
    mus_tables t;
    const int *ix = d->mus_index;
    int n = d->m->nmus * NM_MUSCLE_MAXPTS;
    t.npt = ix[0];
    t.nseg = ix[1];
    t.boff = ix + 2;
    t.pt = t.boff + NM_NBODY + 1;
    t.seg = t.pt + n;
    t.sa = t.seg + n;
    t.sb = t.sa + t.nseg;
    double *w = d->mus_work;
    for (int c = 0; c < 3; c++) {
        t.p[c] = w + c * t.npt;
        t.x[c] = w + (3 + c) * t.npt;
        t.xd[c] = w + (6 + c) * t.npt;
        t.arm[c] = w + (9 + c) * t.npt;
    }
    w += 12 * (size_t)t.npt;
    for (int c = 0; c < 3; c++) {
        t.s[c] = w + c * t.nseg;
        t.sd[c] = w + (3 + c) * t.nseg;
        t.u[c] = w + (6 + c) * t.nseg;
    }
    t.s2 = w + 9 * t.nseg;
    t.len = w + 10 * t.nseg;
    t.rate = w + 11 * t.nseg;
    return t;
}

int nm_dyn_muscles_alloc(nm_dyn *d)
{
    const nm_model *m = d->m;
    int npt, nseg, n = m->nmus * NM_MUSCLE_MAXPTS;
    tables_count(m, &npt, &nseg);
    d->mus_work = nm_calloc(12 * (size_t)npt + 12 * (size_t)nseg + 1, sizeof(double));
    d->mus_index = nm_calloc(2 + NM_NBODY + 1 + 2 * (size_t)n + 2 * (size_t)nseg, sizeof(int));
    if (!d->mus_work || !d->mus_index)
        return -1;
    d->mus_index[0] = npt;
    d->mus_index[1] = nseg;
    int *boff = d->mus_index + 2, *pt = boff + NM_NBODY + 1, *seg = pt + n, *sa = seg + n,
        *sb = sa + nseg;
    double *p = d->mus_work;
    int np = 0, ns = 0;
    for (int q = 0; q < n; q++)
        pt[q] = -1;
    for (int b = 0; b < NM_NBODY; b++) { // the points body by body
        boff[b] = np;
        for (int i = 0; i < m->nmus; i++)
            for (int k = 0; k < m->mus[i].npts; k++)
                if (m->mus[i].body[k] == b && point_moves(&m->mus[i], k)) {
                    for (int c = 0; c < 3; c++)
                        p[c * npt + np] = m->mus[i].p[k][c];
                    pt[i * NM_MUSCLE_MAXPTS + k] = np++;
                }
    }
    boff[NM_NBODY] = np;
    for (int i = 0; i < m->nmus; i++)
        for (int k = 0; k < NM_MUSCLE_MAXPTS; k++) {
            int *sk = &seg[i * NM_MUSCLE_MAXPTS + k];
            *sk = -1;
            if (k + 1 < m->mus[i].npts && seg_moves(&m->mus[i], k)) {
                sa[ns] = pt[i * NM_MUSCLE_MAXPTS + k];
                sb[ns] = pt[i * NM_MUSCLE_MAXPTS + k + 1];
                *sk = ns++;
            }
        }
    return 0;
}

// every moving point's position, velocity and arm, body by body
static void points_pass(const nm_dyn *d, const mus_tables *t)
{
    for (int b = 0; b < NM_NBODY; b++)
        nm_dyn_body_points(d, b, t->boff[b], t->boff[b + 1], t->p[0], t->p[1], t->p[2],
                           t->arm[0], t->arm[1], t->arm[2], t->x[0], t->x[1], t->x[2], t->xd[0],
                           t->xd[1], t->xd[2]);
}

// the n segments' lengths, directions and lengthening rates, four at a time
static void segment_lengths(int n, const double *restrict s2, const double *restrict sx,
                            const double *restrict sy, const double *restrict sz,
                            const double *restrict dx, const double *restrict dy,
                            const double *restrict dz, double *restrict len,
                            double *restrict rate, double *restrict ux, double *restrict uy,
                            double *restrict uz)
{
    for (int j = 0; j < n; j++) {
        double ls = sqrt(s2[j]), il = 1.0 / ls;
        double u0 = sx[j] * il, u1 = sy[j] * il, u2 = sz[j] * il;
        ux[j] = u0;
        uy[j] = u1;
        uz[j] = u2;
        len[j] = ls;
        rate[j] = u0 * dx[j] + u1 * dy[j] + u2 * dz[j];
    }
}

static void lengths_pass(const mus_tables *t)
{
    segment_lengths(t->nseg, t->s2, t->s[0], t->s[1], t->s[2], t->sd[0], t->sd[1], t->sd[2],
                    t->len, t->rate, t->u[0], t->u[1], t->u[2]);
}

// muscle i's path length and lengthening rate: its segments' in path order
static void muscle_path(nm_dyn *d, int i, const mus_tables *t)
{
    const nm_muscle *mu = &d->m->mus[i];
    const int *seg = t->seg + i * NM_MUSCLE_MAXPTS;
    double len = 0.0, rate = 0.0;
    for (int k = 0; k + 1 < mu->npts; k++) {
        if (seg[k] < 0) { // both ends on one body: a constant length, no rate
            len += mu->seg_len0[k];
            continue;
        }
        len += t->len[seg[k]];
        rate += t->rate[seg[k]];
    }
    d->mus_length[i] = len;
    d->mus_rate[i] = rate;
}

// each point of muscle i pulled toward its neighbours on other bodies: t (u_k - u_k-1)
static void muscle_pull(nm_dyn *d, int i, double tn, const mus_tables *t)
{
    const nm_muscle *mu = &d->m->mus[i];
    const int *seg = t->seg + i * NM_MUSCLE_MAXPTS, *pt = t->pt + i * NM_MUSCLE_MAXPTS;
    for (int k = 0; k < mu->npts; k++) {
        int out = k + 1 < mu->npts ? seg[k] : -1, in = k > 0 ? seg[k - 1] : -1;
        if (out < 0 && in < 0)
            continue;
        double f[3], tq[3], arm[3];
        for (int c = 0; c < 3; c++) {
            f[c] = tn * ((out >= 0 ? t->u[c][out] : 0.0) - (in >= 0 ? t->u[c][in] : 0.0));
            arm[c] = t->arm[c][pt[k]];
        }
        v3_cross(arm, f, tq);
        int b = mu->body[k];
        for (int c = 0; c < 3; c++) {
            d->F[b][c] += f[c];
            d->T[b][c] += tq[c];
        }
    }
}

void nm_dyn_muscles_load(nm_dyn *d)
{
    int n = d->m->nmus, any = 0;
    for (int i = 0; i < n; i++)
        any |= d->mus_active[i];
    mus_tables t = tables(d);
    if (any) { // removed, or no muscles in this run: nothing to compute
        points_pass(d, &t);
        nm_dyn_segments(t.nseg, t.sa, t.sb, t.x, t.xd, t.s, t.sd, t.s2);
        lengths_pass(&t);
    }
    for (int i = 0; i < n; i++) {
        if (d->mus_active[i])
            muscle_path(d, i, &t);
        else
            d->mus_length[i] = d->mus_rate[i] = 0.0;
    }
    for (int i = 0; i < n; i++)
        d->mus_force[i] = d->mus_active[i] ? tension(&d->m->mlaw, &d->m->mus[i], d->mus_length[i],
                                                     d->mus_rate[i], d->mus_act[i], NULL, NULL)
                                           : 0.0;
    for (int i = 0; i < n; i++)
        if (d->mus_force[i] != 0.0)
            muscle_pull(d, i, d->mus_force[i], &t);
}

double nm_muscle_flexion_arm(const nm_dyn *d, int i, int j)
{
    const nm_muscle *mu = &d->m->mus[i];
    const nm_joint *jt = &d->m->joint[j];
    double x[NM_MUSCLE_MAXPTS][3], xd[NM_MUSCLE_MAXPTS][3], c[3], cd[3], arm[3];
    for (int k = 0; k < mu->npts; k++)
        nm_dyn_point_state(d, mu->body[k], mu->p[k], x[k], xd[k], arm);
    nm_dyn_point_state(d, jt->lower, jt->centre_lower, c, cd, arm);
    // dL/dtheta for a rotation about the world y axis through c of the bodies above the joint
    double dl = 0.0;
    for (int k = 0; k + 1 < mu->npts; k++) {
        double s[3], dx[2][3];
        v3_sub(x[k + 1], x[k], s);
        double ls = v3_norm(s);
        for (int e = 0; e < 2; e++) {
            double r[3], y[3] = {0, 1, 0};
            v3_sub(x[k + e], c, r);
            v3_cross(y, r, dx[e]);
            if (mu->body[k + e] < jt->upper)
                memset(dx[e], 0, sizeof dx[e]);
        }
        for (int m = 0; m < 3; m++)
            dl += s[m] / ls * (dx[1][m] - dx[0][m]);
    }
    return dl;
}
