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

/* Every muscle's loads, in passes over the muscles: each path's points and segments; each
 * path's length, rate and segment directions; the tensions; the pulls on the bodies. The passes
 * carry no dependence from one muscle to the next, so the processor overlaps the square roots
 * and divisions of many muscles (one muscle at a time, each waited on its own chain of them);
 * every number is made by the same operations in the same order as one muscle at a time would,
 * so F and T are the same to the last bit. Scratch: d->mus_work, per muscle NM_MUSCLE_MAXPTS
 * segment directions and point arms, then SEG_WORK numbers per segment (its vector, its rate
 * of change and its squared length). */
#define SEG_WORK 7
#define WORK_PER_MUSCLE (2 * NM_MUSCLE_MAXPTS * 3 + NM_MUSCLE_MAXPTS * SEG_WORK)

// the ends of segments between two bodies (the points that move against their neighbours)
static int point_moves(const nm_muscle *mu, int k)
{
    return (k > 0 && mu->seg_len0[k - 1] == 0.0) || (k + 1 < mu->npts && mu->seg_len0[k] == 0.0);
}

// muscle i's points' arms and, for each segment between two bodies, its vector, rate and
// squared length (into sw, SEG_WORK a segment)
static void muscle_segments(nm_dyn *d, int i, double (*arm)[3], double *sw)
{
    const nm_muscle *mu = &d->m->mus[i];
    double x[NM_MUSCLE_MAXPTS][3], xd[NM_MUSCLE_MAXPTS][3];
    for (int k = 0; k < mu->npts; k++)
        if (point_moves(mu, k))
            nm_dyn_point_state(d, mu->body[k], mu->p[k], x[k], xd[k], arm[k]);
    for (int k = 0; k + 1 < mu->npts; k++) {
        if (mu->seg_len0[k] > 0.0)
            continue;
        double *s = sw + SEG_WORK * k, *sd = s + 3;
        v3_sub(x[k + 1], x[k], s);
        v3_sub(xd[k + 1], xd[k], sd);
        s[6] = v3_dot(s, s);
    }
}

// muscle i's path length and lengthening rate, and its segments' directions u
static void muscle_path(nm_dyn *d, int i, double (*u)[3], const double *sw)
{
    const nm_muscle *mu = &d->m->mus[i];
    double len = 0.0, rate = 0.0;
    for (int k = 0; k + 1 < mu->npts; k++) {
        if (mu->seg_len0[k] > 0.0) { // both ends on one body: a constant length, no rate
            len += mu->seg_len0[k];
            continue;
        }
        const double *s = sw + SEG_WORK * k, *sd = s + 3;
        double ls = sqrt(s[6]), il = 1.0 / ls;
        for (int c = 0; c < 3; c++)
            u[k][c] = s[c] * il;
        len += ls;
        rate += v3_dot(u[k], sd);
    }
    d->mus_length[i] = len;
    d->mus_rate[i] = rate;
}

// each point of muscle i pulled toward its neighbours on other bodies: t (u_k - u_k-1)
static void muscle_pull(nm_dyn *d, int i, double t, double (*u)[3], double (*arm)[3])
{
    const nm_muscle *mu = &d->m->mus[i];
    for (int k = 0; k < mu->npts; k++) {
        int out = k + 1 < mu->npts && mu->seg_len0[k] == 0.0, in = k > 0 && mu->seg_len0[k - 1] == 0.0;
        if (!out && !in)
            continue;
        double f[3], tq[3];
        for (int c = 0; c < 3; c++)
            f[c] = t * ((out ? u[k][c] : 0.0) - (in ? u[k - 1][c] : 0.0));
        v3_cross(arm[k], f, tq);
        int b = mu->body[k];
        for (int c = 0; c < 3; c++) {
            d->F[b][c] += f[c];
            d->T[b][c] += tq[c];
        }
    }
}

void nm_dyn_muscles_load(nm_dyn *d)
{
    int n = d->m->nmus;
    for (int i = 0; i < n; i++) {
        double *w = d->mus_work + (size_t)i * WORK_PER_MUSCLE;
        if (d->mus_active[i]) // removed, or no muscles in this run: nothing to compute
            muscle_segments(d, i, (double(*)[3])(w + 3 * NM_MUSCLE_MAXPTS),
                            w + 6 * NM_MUSCLE_MAXPTS);
    }
    for (int i = 0; i < n; i++) {
        double *w = d->mus_work + (size_t)i * WORK_PER_MUSCLE;
        if (d->mus_active[i])
            muscle_path(d, i, (double(*)[3])w, w + 6 * NM_MUSCLE_MAXPTS);
        else
            d->mus_length[i] = d->mus_rate[i] = 0.0;
    }
    for (int i = 0; i < n; i++)
        d->mus_force[i] = d->mus_active[i] ? tension(&d->m->mlaw, &d->m->mus[i], d->mus_length[i],
                                                     d->mus_rate[i], d->mus_act[i], NULL, NULL)
                                           : 0.0;
    for (int i = 0; i < n; i++) {
        double *w = d->mus_work + (size_t)i * WORK_PER_MUSCLE;
        if (d->mus_force[i] != 0.0)
            muscle_pull(d, i, d->mus_force[i], (double(*)[3])w,
                        (double(*)[3])(w + 3 * NM_MUSCLE_MAXPTS));
    }
}

size_t nm_dyn_muscle_work_size(int nmus)
{
    return (size_t)(nmus > 0 ? nmus : 1) * WORK_PER_MUSCLE;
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
