/* neckmon dyn: joint preloads that hold the initial posture (nm_dyn_hold_pose, see dyn.h).
 *
 * The joints' curves pass through zero at the deck's neutral posture, fitted to ligamentous
 * specimens. With muscles, their resting (passive, or minimum-activation) tension loads the
 * neutral posture; in a posture variant the ligaments start pre-strained. Either way the neck
 * would move before the test begins. A constant load of each joint on its upper body, on top of
 * its curve, makes the initial state an equilibrium of the neck's own elements without changing
 * any stiffness: the discs and facets carry the resting tension, as they do in vivo.
 *
 * Chain order 0 T1 ... 8 head, joint j between bodies j and j + 1: from the head down, the joint
 * below body b supplies the force and moment that cancel the net element load on b (its other
 * joints' preloads included), and its reaction goes to the body below. */
#include <string.h>

#include "dyn/rigid.h"
#include "neckmon/dyn.h"

// the elements' loads alone: external loads and gravity switched off for one evaluation
static void element_loads(nm_dyn *d)
{
    double eF[NM_NBODY][3], eT[NM_NBODY][3];
    int g = d->opt.gravity;
    memcpy(eF, d->ext_F, sizeof eF);
    memcpy(eT, d->ext_T, sizeof eT);
    memset(d->ext_F, 0, sizeof d->ext_F);
    memset(d->ext_T, 0, sizeof d->ext_T);
    d->opt.gravity = 0;
    nm_dyn_forces(d);
    d->opt.gravity = g;
    memcpy(d->ext_F, eF, sizeof eF);
    memcpy(d->ext_T, eT, sizeof eT);
}

double nm_dyn_hold_pose(nm_dyn *d, unsigned free_mask)
{
    memset(d->joint_preload, 0, sizeof d->joint_preload);
    element_loads(d);
    double F[NM_NBODY][3], T[NM_NBODY][3];
    memcpy(F, d->F, sizeof F);
    memcpy(T, d->T, sizeof T);
    for (int b = NM_NBODY - 1; b > 0; b--) {
        int j = b - 1; // the joint below body b
        const nm_joint *jt = &d->m->joint[j];
        if (!(free_mask & (1u << b)) || !d->joint_active[j])
            continue;
        double A[9], oU[3], arm[3], fw[3], mw[3], c[3];
        m3_mul(d->R[jt->lower], d->joint_Ry[j], A);
        m3_mul_v(d->R[b], jt->centre_upper, arm);
        v3_add(d->bs[b].r, arm, oU);
        for (int k = 0; k < 3; k++)
            fw[k] = -F[b][k];
        v3_cross(arm, fw, c);
        for (int k = 0; k < 3; k++)
            mw[k] = -T[b][k] - c[k];
        // the reaction on the body below, about its CoM
        double r[3], nf[3] = {-fw[0], -fw[1], -fw[2]}, cl[3];
        v3_sub(oU, d->bs[jt->lower].r, r);
        v3_cross(r, nf, cl);
        for (int k = 0; k < 3; k++) {
            F[jt->lower][k] += nf[k];
            T[jt->lower][k] += cl[k] - mw[k];
        }
        m3_tmul_v(A, fw, d->joint_preload[j]);
        m3_tmul_v(A, mw, d->joint_preload[j] + 3);
    }
    element_loads(d);
    double worst = 0.0;
    for (int b = 0; b < NM_NBODY; b++)
        if (free_mask & (1u << b))
            for (int k = 0; k < 3; k++) {
                worst = fmax(worst, fabs(d->F[b][k]));
                worst = fmax(worst, fabs(d->T[b][k]));
            }
    nm_dyn_forces(d); // leave the full evaluation in d
    return worst;
}
