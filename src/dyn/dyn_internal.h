/* neckmon dyn, private: helpers shared by the element files of the right-hand side */
#ifndef NM_DYN_INTERNAL_H
#define NM_DYN_INTERNAL_H

#include "dyn/rigid.h"
#include "neckmon/dyn.h"

/* world position and velocity of a point p (body frame) of body b; arm = R p */
static inline void nm_dyn_point_state(const nm_dyn *d, int b, const double p[3], double x[3],
                                      double xd[3], double arm[3])
{
    m3_mul_v(d->R[b], p, arm);
    v3_add(d->bs[b].r, arm, x);
    double c[3];
    v3_cross(d->omega[b], arm, c);
    v3_add(d->bs[b].v, c, xd);
}

/* add force f (world) applied at world point x to body b (dyn.c) */
void nm_dyn_apply(nm_dyn *d, int b, const double f[3], const double x[3]);
/* every muscle's loads: its path's length and rate, the tension, the pull of every segment on
 * the bodies at its ends (muscle.c); its scratch, doubles for nmus muscles (d->mus_work) */
void nm_dyn_muscles_load(nm_dyn *d);
size_t nm_dyn_muscle_work_size(int nmus);

#endif
