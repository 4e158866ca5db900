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

/* body b's points [lo, hi) of a table (one coordinate an array): arm = R p, x = r + arm,
 * x' = v + omega x arm, nm_dyn_point_state's numbers, four points at a time */
static inline void nm_dyn_body_points(const nm_dyn *d, int b, int lo, int hi,
                                      const double *restrict px, const double *restrict py,
                                      const double *restrict pz, double *restrict ax,
                                      double *restrict ay, double *restrict az,
                                      double *restrict xx, double *restrict xy,
                                      double *restrict xz, double *restrict vx,
                                      double *restrict vy, double *restrict vz)
{
    const double *R = d->R[b], *r = d->bs[b].r, *v = d->bs[b].v, *o = d->omega[b];
    const double R0 = R[0], R1 = R[1], R2 = R[2], R3 = R[3], R4 = R[4], R5 = R[5], R6 = R[6],
                 R7 = R[7], R8 = R[8], r0 = r[0], r1 = r[1], r2 = r[2], v0 = v[0], v1 = v[1],
                 v2 = v[2], o0 = o[0], o1 = o[1], o2 = o[2];
    for (int q = lo; q < hi; q++) {
        double a0 = R0 * px[q] + R1 * py[q] + R2 * pz[q];
        double a1 = R3 * px[q] + R4 * py[q] + R5 * pz[q];
        double a2 = R6 * px[q] + R7 * py[q] + R8 * pz[q];
        ax[q] = a0;
        ay[q] = a1;
        az[q] = a2;
        xx[q] = r0 + a0;
        xy[q] = r1 + a1;
        xz[q] = r2 + a2;
        vx[q] = v0 + (o1 * a2 - o2 * a1);
        vy[q] = v1 + (o2 * a0 - o0 * a2);
        vz[q] = v2 + (o0 * a1 - o1 * a0);
    }
}

/* the n segments of a point table (one coordinate an array), segment j from point a[j] to b[j]:
 * their vectors s, the vectors' rates of change sd and their squared lengths s2 */
static inline void nm_dyn_segments(int n, const int *a, const int *b, double *const *x,
                                   double *const *xd, double *const *s, double *const *sd,
                                   double *s2)
{
    for (int j = 0; j < n; j++) {
        double v[3];
        for (int c = 0; c < 3; c++) {
            v[c] = x[c][b[j]] - x[c][a[j]];
            s[c][j] = v[c];
            sd[c][j] = xd[c][b[j]] - xd[c][a[j]];
        }
        s2[j] = v3_dot(v, v);
    }
}

/* add force f (world) applied at world point x to body b (dyn.c) */
void nm_dyn_apply(nm_dyn *d, int b, const double f[3], const double x[3]);
/* every muscle's loads: its path's length and rate, the tension, the pull of every segment on
 * the bodies at its ends (muscle.c) */
void nm_dyn_muscles_load(nm_dyn *d);
/* the muscles' tables of points and segments (d->mus_work, d->mus_index) for d->m; 0, or -1
 * out of memory */
int nm_dyn_muscles_alloc(nm_dyn *d);

#endif
