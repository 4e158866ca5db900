/* neckmon dyn: the analytic Jacobian of the neck's equations of motion (nm_dyn_jacobian).
 *
 * Read top to bottom as it runs, mirroring the right-hand side:
 *   1. every element's loads differentiated with respect to a variation xi of the two bodies it
 *      connects, 12 numbers per body: dr (CoM, world), dphi (small rotation, world: dR =
 *      [dphi]x R), dv (world), dw (angular velocity, body axes). Ligaments from the 3x3 blocks
 *      d(f u)/ds and d(f u)/ds' of the line element, mapped through the attachment points'
 *      kinematics; joints by linearising joint_load (dyn.c) line by line, the rotation through
 *      the SO(3) log map (d theta = J_l^-1 psi for a left perturbation psi) and the derivative of
 *      J_l^-T; muscles as line elements at their tension plus the rank-one coupling of their
 *      tension's length and rate dependence across the path. Each body pair's force and torque
 *      blocks accumulate in J->work.
 *   2. the rigid-body rows v' = F / m and w' = I^-1 (R^T T - w x I w): R^T's own variation
 *      (R^T [T]x dphi) and the gyroscopic term.
 *   3. the columns from xi to the state: dphi = 2 E(q^) dq / |q| (R is built from q^ = q / |q|).
 *   4. the kinematic rows r' = v and q' = 1/2 q (x) (0, w) + gain (1 - |q|^2) q.
 * The result is in blocks per body (nm_dyn_jac); the caller places them in its matrix.
 * A "lin" is the derivative of a 3-vector with respect to the 24 numbers xi of an element's two
 * bodies (columns 0-11 the first body, 12-23 the second; r phi v w at 0 3 6 9 within each). */
#include <string.h>

#include "dyn/rigid.h"
#include "neckmon/dyn.h"

#define XR 0 /* offsets in one body's xi */
#define XP 3
#define XV 6
#define XW 9

typedef double lin[3][24];
typedef double pairblk[6][12]; /* rows: force 0-2, torque 3-5 (world); columns: xi of one body */

// ---------------------------------------------------------------- 3x3 and lin helpers

// S x = a x x
static void skew(const double a[3], double S[9])
{
    S[0] = 0;     S[1] = -a[2]; S[2] = a[1];
    S[3] = a[2];  S[4] = 0;     S[5] = -a[0];
    S[6] = -a[1]; S[7] = a[0];  S[8] = 0;
}

// out = M in (out must not be in, nor in the next two)
static void lin_mul(const double *restrict M, double (*restrict in)[24],
                    double (*restrict out)[24])
{
    for (int i = 0; i < 3; i++)
        for (int c = 0; c < 24; c++)
            out[i][c] = M[3 * i] * in[0][c] + M[3 * i + 1] * in[1][c] + M[3 * i + 2] * in[2][c];
}

// out = M^T in
static void lin_tmul(const double *restrict M, double (*restrict in)[24],
                     double (*restrict out)[24])
{
    for (int i = 0; i < 3; i++)
        for (int c = 0; c < 24; c++)
            out[i][c] = M[i] * in[0][c] + M[3 + i] * in[1][c] + M[6 + i] * in[2][c];
}

// out += s M in
static void lin_add_mul(double (*restrict out)[24], double s, const double *restrict M,
                        double (*restrict in)[24])
{
    for (int i = 0; i < 3; i++)
        for (int c = 0; c < 24; c++)
            out[i][c] += s * (M[3 * i] * in[0][c] + M[3 * i + 1] * in[1][c] +
                              M[3 * i + 2] * in[2][c]);
}

// out = a + s b
static void lin_axpy(lin a, double s, lin b, lin out)
{
    for (int i = 0; i < 3; i++)
        for (int c = 0; c < 24; c++)
            out[i][c] = a[i][c] + s * b[i][c];
}

// out[:, col .. col+2] += s M
static void lin_add_block(lin out, int col, double s, const double M[9])
{
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            out[i][col + k] += s * M[3 * i + k];
}

// out[:, col .. col+2] += s I
static void lin_add_eye(lin out, int col, double s)
{
    for (int i = 0; i < 3; i++)
        out[i][col + i] += s;
}

// ---------------------------------------------------------------- kinematics of points

typedef struct {
    double arm[3];   /* R p */
    double x[3], xd[3];
    double omega[3]; /* angular velocity, world */
} point;

// world position and velocity of the point p (body frame) of body b
static void point_eval(const nm_dyn *d, int b, const double p[3], point *pt)
{
    m3_mul_v(d->R[b], p, pt->arm);
    v3_add(d->bs[b].r, pt->arm, pt->x);
    memcpy(pt->omega, d->omega[b], sizeof pt->omega);
    double c[3];
    v3_cross(pt->omega, pt->arm, c);
    v3_add(d->bs[b].v, c, pt->xd);
}

/* variation of the point's position and velocity, added with sign s into the columns of side
 * (0 or 1): dx = dr - [a]x dphi; dx' = dv - [omega x a]x dphi - [a]x R dw */
static void point_lin(const nm_dyn *d, int b, const point *pt, int side, double s, lin dx, lin dxd)
{
    int o = 12 * side;
    double Sa[9], Soa[9], SaR[9], oa[3];
    skew(pt->arm, Sa);
    v3_cross(pt->omega, pt->arm, oa);
    skew(oa, Soa);
    m3_mul(Sa, d->R[b], SaR);
    lin_add_eye(dx, o + XR, s);
    lin_add_block(dx, o + XP, -s, Sa);
    lin_add_block(dxd, o + XP, -s, Soa);
    lin_add_eye(dxd, o + XV, s);
    lin_add_block(dxd, o + XW, -s, SaR);
}

// variation of body b's world angular velocity omega = R w, into side's columns
static void omega_lin(const nm_dyn *d, int b, const double omega[3], int side, lin dom)
{
    double So[9];
    skew(omega, So);
    lin_add_block(dom, 12 * side + XP, -1.0, So);
    lin_add_block(dom, 12 * side + XW, 1.0, d->R[b]);
}

// ---------------------------------------------------------------- accumulation per body pair

// body[i]'s force (row 0) or torque (row 3) gains s * dl (both sides' columns); a prescribed
// body's rows and columns (free_mask) are not needed and not made
static void scatter(nm_dyn_jac *J, unsigned free_mask, const int body[2], int i, int row,
                    double s, lin dl)
{
    if (!((free_mask >> body[i]) & 1u))
        return;
    for (int side = 0; side < 2; side++) {
        if (!((free_mask >> body[side]) & 1u))
            continue;
        pairblk *P = &J->work[body[i]][body[side]];
        for (int k = 0; k < 3; k++)
            for (int c = 0; c < 12; c++)
                (*P)[row + k][c] += s * dl[k][12 * side + c];
    }
}

// ---------------------------------------------------------------- ligaments

/* the line element: F_a = F = f u at xa, F_b = -F at xb, f(e, rate), u = s / L, s = xb - xa,
 * e = (L - l0) / l0, rate = u . s'. With P = I - u u^T:
 *   dF = K ds + C ds',  K = f_e / l0 u u^T + f_v / L u (P s')^T + f / L P = alpha I + u g^T,
 *   C = f_v u u^T,  alpha = f / L,  g = (f_e / l0 - alpha) u + f_v / L P s'.
 * An end's variation moves it by ds = +-(dr - [a]x dphi), ds' = +-(dv - [w x a]x dphi - [a]x R dw)
 * (w the world angular velocity), so dF = +-(alpha [I, -[a]x, 0, 0] + u rho^T) with
 *   rho = (g, -(g x a + f_v u x (w x a)), f_v u, -f_v R^T (u x a)).
 * The torques a x F: d(a x F) = a x dF + [F]x [a]x dphi of the arm's own body. */
static void line_jac(const nm_dyn *d, const int body[2], const point pt[2], double f, double f_len,
                     double f_rate, unsigned free_mask, nm_dyn_jac *J);

static void ligament_jac(const nm_dyn *d, int i, unsigned free_mask, nm_dyn_jac *J)
{
    const nm_ligament *l = &d->m->lig[i];
    if (!d->lig_active[i])
        return;
    int body[2] = {l->body_a, l->body_b};
    point pt[2];
    point_eval(d, l->body_a, l->pa, &pt[0]);
    point_eval(d, l->body_b, l->pb, &pt[1]);
    double s[3], sd[3];
    v3_sub(pt[1].x, pt[0].x, s);
    v3_sub(pt[1].xd, pt[0].xd, sd);
    double len = v3_norm(s);
    double u[3] = {s[0] / len, s[1] / len, s[2] / len};
    double rate = v3_dot(u, sd), e = (len - l->l0) / l->l0, fe, fv;
    double f = nm_ligament_tension_d(l, e, rate, &d->opt, d->lig_ruptured[i], &fe, &fv);
    if (f == 0.0)
        return;
    line_jac(d, body, pt, f, fe / l->l0, fv, free_mask, J);
}

/* one line element between the points pt of two bodies with tension f, df/dlength f_len and
 * df/drate f_rate (the block comment above ligament_jac) */
static void line_jac(const nm_dyn *d, const int body[2], const point pt[2], double f, double f_len,
                     double f_rate, unsigned free_mask, nm_dyn_jac *J)
{
    double s[3], sd[3];
    v3_sub(pt[1].x, pt[0].x, s);
    v3_sub(pt[1].xd, pt[0].xd, sd);
    double len = v3_norm(s);
    double u[3] = {s[0] / len, s[1] / len, s[2] / len};
    double rate = v3_dot(u, sd), fv = f_rate;
    double alpha = f / len, g[3], F[3];
    for (int k = 0; k < 3; k++) {
        g[k] = (f_len - alpha) * u[k] + fv / len * (sd[k] - rate * u[k]);
        F[k] = f * u[k];
    }
    for (int x = 0; x < 2; x++) { // the end whose body varies (a prescribed one's columns unused)
        if (!((free_mask >> body[x]) & 1u))
            continue;
        const point *p = &pt[x];
        double sgn = x ? 1.0 : -1.0, oa[3], c[3], h[3], ua[3], k[3], rho[12];
        v3_cross(p->omega, p->arm, oa);
        v3_cross(g, p->arm, h);
        v3_cross(u, oa, c);
        v3_cross(u, p->arm, ua);
        m3_tmul_v(d->R[body[x]], ua, k);
        for (int m = 0; m < 3; m++) {
            rho[XR + m] = g[m];
            rho[XP + m] = -(h[m] + fv * c[m]);
            rho[XV + m] = fv * u[m];
            rho[XW + m] = -fv * k[m];
        }
        double D[3][12] = {{0}}, Sa[9];
        skew(p->arm, Sa);
        for (int r = 0; r < 3; r++) {
            D[r][XR + r] = alpha;
            for (int m = 0; m < 3; m++)
                D[r][XP + m] = -alpha * Sa[3 * r + m];
            for (int cc = 0; cc < 12; cc++)
                D[r][cc] = sgn * (D[r][cc] + u[r] * rho[cc]);
        }
        for (int y = 0; y < 2; y++) { // the end whose body is loaded: +F on a, -F on b
            if (!((free_mask >> body[y]) & 1u))
                continue; // a prescribed body's rows
            double sy = y ? -1.0 : 1.0, tc[3];
            const double *a = pt[y].arm;
            pairblk *P = &J->work[body[y]][body[x]];
            for (int cc = 0; cc < 12; cc++) {
                double col[3] = {D[0][cc], D[1][cc], D[2][cc]};
                v3_cross(a, col, tc);
                for (int r = 0; r < 3; r++) {
                    (*P)[r][cc] += sy * col[r];
                    (*P)[3 + r][cc] += sy * tc[r];
                }
            }
            if (x == y) { // the arm turns with its body
                double SF[9], Sy[9], SFSa[9];
                skew(F, SF);
                skew(a, Sy);
                m3_mul(SF, Sy, SFSa);
                for (int r = 0; r < 3; r++)
                    for (int m = 0; m < 3; m++)
                        (*P)[3 + r][XP + m] += sy * SFSa[3 * r + m];
            }
        }
    }
}

// ---------------------------------------------------------------- muscles

/* a muscle segment at constant tension t and length l: the line element of line_jac with no
 * length or rate dependence, dF = +-(t / l) P (dr - [a]x dphi), P = I - u u^T, so the velocity
 * columns are zero; the torques a x F add [F]x [a]x dphi on the arm's own body, F = t u */
static void segment_jac(const int body[2], const point pt[2], const double u[3], double t,
                        double l, unsigned free_mask, nm_dyn_jac *J)
{
    double alpha = t / l, P[9], F[3] = {t * u[0], t * u[1], t * u[2]}, SF[9];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            P[3 * r + c] = alpha * ((r == c) - u[r] * u[c]);
    skew(F, SF);
    for (int x = 0; x < 2; x++) { // the end whose body varies (a prescribed body's columns unused)
        if (!((free_mask >> body[x]) & 1u))
            continue;
        double sgn = x ? 1.0 : -1.0, Sa[9], PSa[9], D[3][6];
        skew(pt[x].arm, Sa);
        m3_mul(P, Sa, PSa);
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++) {
                D[r][c] = sgn * P[3 * r + c];
                D[r][3 + c] = -sgn * PSa[3 * r + c];
            }
        for (int y = 0; y < 2; y++) { // the loaded end: +F on the first body, -F on the second
            if (!((free_mask >> body[y]) & 1u) ||
                (J->want && x != y && !J->want[NM_NBODY * body[y] + body[x]]))
                continue; // a prescribed body's rows, or a pair the caller does not store
            double sy = y ? -1.0 : 1.0, tc[3];
            pairblk *B = &J->work[body[y]][body[x]];
            for (int cc = 0; cc < 6; cc++) {
                double col[3] = {D[0][cc], D[1][cc], D[2][cc]};
                v3_cross(pt[y].arm, col, tc);
                int c = cc < 3 ? XR + cc : XP + cc - 3;
                for (int r = 0; r < 3; r++) {
                    (*B)[r][c] += sy * col[r];
                    (*B)[3 + r][c] += sy * tc[r];
                }
            }
            if (x == y) { // the arm turns with its body
                double SFSa[9];
                m3_mul(SF, Sa, SFSa);
                for (int r = 0; r < 3; r++)
                    for (int m = 0; m < 3; m++)
                        (*B)[3 + r][XP + m] += sy * SFSa[3 * r + m];
            }
        }
    }
}

// c . dx of a point as a row over its body's xi: dr c, dphi -(c x a)
static void row_dx(const point *p, const double c[3], double s, double row[12])
{
    double ca[3];
    v3_cross(c, p->arm, ca);
    for (int m = 0; m < 3; m++) {
        row[XR + m] += s * c[m];
        row[XP + m] -= s * ca[m];
    }
}

// c . dx' of a point of body b: dphi -(c x (w x a)), dv c, dw -R^T (c x a)
static void row_dxd(const nm_dyn *d, int b, const point *p, const double c[3], double s,
                    double row[12])
{
    double oa[3], coa[3], ca[3], k[3];
    v3_cross(p->omega, p->arm, oa);
    v3_cross(c, oa, coa);
    v3_cross(c, p->arm, ca);
    m3_tmul_v(d->R[b], ca, k);
    for (int m = 0; m < 3; m++) {
        row[XP + m] -= s * coa[m];
        row[XV + m] += s * c[m];
        row[XW + m] -= s * k[m];
    }
}

/* a muscle: tension T(L, v) along each segment k (points k, k + 1). At fixed T a segment varies as
 * the line element with f = T and no length or rate dependence (segment_jac). T itself varies by
 * dT = T_L dL + T_v dv, dL = sum u_k . d(x_k+1 - x_k),
 * dv = sum [u_k . d(x'_k+1 - x'_k) + q_k . d(x_k+1 - x_k)], q_k = P_k (x'_k+1 - x'_k) / l_k,
 * which loads every segment: the rank-one blocks w_b g_c^T over the path's bodies, w_b the wrench
 * on body b per unit tension and g_c the row of dT by body c's variation. Segments between two
 * points of one body carry no load and keep their length and rate (0) under any variation. */
static void muscle_jac(const nm_dyn *d, int i, unsigned free_mask, nm_dyn_jac *J)
{
    const nm_muscle *mu = &d->m->mus[i];
    if (!d->mus_active[i])
        return;
    point pt[NM_MUSCLE_MAXPTS];
    double u[NM_MUSCLE_MAXPTS][3], q[NM_MUSCLE_MAXPTS][3], seglen[NM_MUSCLE_MAXPTS];
    double len = 0.0, rate = 0.0;
    for (int k = 0; k < mu->npts; k++) // the ends of the segments between two bodies
        if ((k > 0 && mu->seg_len0[k - 1] == 0.0) || (k + 1 < mu->npts && mu->seg_len0[k] == 0.0))
            point_eval(d, mu->body[k], mu->p[k], &pt[k]);
    for (int k = 0; k + 1 < mu->npts; k++) {
        if (mu->seg_len0[k] > 0.0) {
            len += mu->seg_len0[k];
            continue;
        }
        double s[3], sd[3];
        v3_sub(pt[k + 1].x, pt[k].x, s);
        v3_sub(pt[k + 1].xd, pt[k].xd, sd);
        double ls = v3_norm(s), r;
        seglen[k] = ls;
        for (int m = 0; m < 3; m++)
            u[k][m] = s[m] / ls;
        r = v3_dot(u[k], sd);
        for (int m = 0; m < 3; m++)
            q[k][m] = (sd[m] - r * u[k][m]) / ls;
        len += ls;
        rate += r;
    }
    double tl, tv, t = nm_muscle_tension_d(&d->m->mlaw, mu, len, rate, d->mus_act[i], &tl, &tv);
    if (t == 0.0)
        return;
    double w[NM_NBODY][6], g[NM_NBODY][12];
    unsigned char on[NM_NBODY] = {0};
    memset(w, 0, sizeof w);
    memset(g, 0, sizeof g);
    for (int k = 0; k + 1 < mu->npts; k++) {
        if (mu->seg_len0[k] > 0.0)
            continue;
        int body[2] = {mu->body[k], mu->body[k + 1]};
        point ends[2] = {pt[k], pt[k + 1]};
        segment_jac(body, ends, u[k], t, seglen[k], free_mask, J);
        for (int e = 0; e < 2; e++) {
            int b = body[e];
            double sg = e ? 1.0 : -1.0, f[3] = {-sg * u[k][0], -sg * u[k][1], -sg * u[k][2]}, tq[3];
            row_dx(&ends[e], u[k], sg * tl, g[b]);
            row_dxd(d, b, &ends[e], u[k], sg * tv, g[b]);
            row_dx(&ends[e], q[k], sg * tv, g[b]);
            v3_cross(ends[e].arm, f, tq);
            for (int m = 0; m < 3; m++) {
                w[b][m] += f[m];
                w[b][3 + m] += tq[m];
            }
            on[b] = (free_mask >> b) & 1u; // rows and columns of free bodies only
        }
    }
    for (int b = 0; b < NM_NBODY; b++)
        for (int c = 0; on[b] && c < NM_NBODY; c++)
            if (on[c] && (!J->want || b == c || J->want[NM_NBODY * b + c])) {
                double *restrict dst = &J->work[b][c][0][0];
                const double *restrict gc = g[c];
                for (int r = 0; r < 6; r++) {
                    double wr = w[b][r];
                    for (int m = 0; m < 12; m++)
                        dst[12 * r + m] += wr * gc[m];
                }
            }
}

// ---------------------------------------------------------------- joints

// J_l^-1(theta) = I - 1/2 [th]x + beta [th]x^2, and beta'(a) / a (the branches of rigid.h)
static void so3_jlinv(const double th[3], double Jinv[9], double *beta_out, double *dbeta_a)
{
    double a2 = v3_dot(th, th), a = sqrt(a2), beta;
    if (a < 1e-4)
        beta = 1.0 / 12.0 + a2 / 720.0;
    else
        beta = 1.0 / a2 - (1.0 + cos(a)) / (2.0 * a * sin(a));
    if (a < 1e-2) // series of beta'(a) / a; the closed form cancels badly here
        *dbeta_a = 1.0 / 360.0 + a2 / 7560.0;
    else {
        double h = 0.5 * a, sh = sin(h);
        *dbeta_a = (-2.0 / (a2 * a) + cos(h) / (sh * 2.0 * a2) + 1.0 / (4.0 * a * sh * sh)) / a;
    }
    double S[9], S2[9];
    skew(th, S);
    m3_mul(S, S, S2);
    for (int k = 0; k < 9; k++)
        Jinv[k] = (k % 4 == 0) - 0.5 * S[k] + beta * S2[k];
    *beta_out = beta;
}

/* H = d/dtheta [J_l^-T(theta) g(theta)], g'_k the curve slopes:
 *   J_l^-T diag(g') - 1/2 [g]x + beta'/a (th x (th x g)) th^T
 *   + beta ((th.g) I + th g^T - 2 g th^T) */
static void elastic_torque_jac(const double th[3], const double g[3], const double gs[3],
                               const double Jinv[9], double beta, double dbeta_a, double H[9])
{
    double c1[3], c2[3], tg = v3_dot(th, g);
    v3_cross(th, g, c1);
    v3_cross(th, c1, c2);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            double h = Jinv[3 * c + r] * gs[c]; // (J_l^-T)_rc g'_c
            h += dbeta_a * c2[r] * th[c];
            h += beta * ((r == c) * tg + th[r] * g[c] - 2.0 * g[r] * th[c]);
            H[3 * r + c] = h;
        }
    H[1] += 0.5 * g[2]; H[2] -= 0.5 * g[1]; // - 1/2 [g]x
    H[3] -= 0.5 * g[2]; H[5] += 0.5 * g[0];
    H[6] += 0.5 * g[1]; H[7] -= 0.5 * g[0];
}

// out = diag(k) in, row by row, added with sign s
static void lin_add_diag(lin out, double s, const double k[3], lin in)
{
    for (int i = 0; i < 3; i++)
        for (int c = 0; c < 24; c++)
            out[i][c] += s * k[i] * in[i][c];
}

/* the 6-DOF bushing of joint_load (dyn.c), linearised: side 0 the lower body, 1 the upper. With
 * A = R_lo Ry, a variation gives d(A^T x) = A^T (dx + [x]x dphi_lo) and
 * d(A y) = A dy - [A y]x dphi_lo */
static void joint_jac(const nm_dyn *d, int j, unsigned free_mask, nm_dyn_jac *J)
{
    const nm_joint *jt = &d->m->joint[j];
    int lo = jt->lower, up = jt->upper, body[2] = {lo, up};
    // the forward quantities, as joint_load computes them
    double A[9], B[9];
    m3_mul(d->R[lo], d->joint_Ry[j], A);
    m3_mul(d->R[up], d->joint_Ry[j], B);
    point pL, pU;
    point_eval(d, lo, jt->centre_lower, &pL);
    point_eval(d, up, jt->centre_upper, &pU);
    double sep[3], rel[3], c[3], defl[3], defl_rate[3], wrel[3], wj[3], Rr[9], th[3];
    v3_sub(pU.x, pL.x, sep);
    m3_tmul_v(A, sep, defl);
    v3_cross(pL.omega, sep, c);
    v3_sub(pU.xd, pL.xd, rel);
    v3_sub(rel, c, rel);
    m3_tmul(A, B, Rr);
    mat_to_rotvec(Rr, th);
    v3_sub(pU.omega, pL.omega, wrel);
    m3_tmul_v(A, wrel, wj);
    m3_tmul_v(A, rel, defl_rate);
    double kd[3], g[3], gs[3], cd[3], cr[3], fj[3], mj[3];
    for (int k = 0; k < 3; k++) {
        fj[k] = -nm_curve_eval(&jt->curve[k], defl[k], &kd[k]);
        g[k] = nm_curve_eval(&jt->curve[3 + k], th[k], &gs[k]);
        cd[k] = d->opt.damping ? jt->damping[k] : 0.0;
        cr[k] = d->opt.damping ? jt->damping[3 + k] : 0.0;
        fj[k] -= cd[k] * defl_rate[k];
    }
    so3_jlinv_t(th, g, mj);
    for (int k = 0; k < 3; k++) {
        fj[k] += d->joint_preload[j][k];
        mj[k] = -mj[k] - cr[k] * wj[k] + d->joint_preload[j][3 + k];
    }
    double fw[3], mw[3];
    m3_mul_v(A, fj, fw);
    m3_mul_v(A, mj, mw);

    // variations of the joint centres, the angular velocities and the separation
    lin dOL, dOLd, dOU, dOUd, dwL, dwU, dsep, t;
    memset(dOL, 0, sizeof dOL); memset(dOLd, 0, sizeof dOLd);
    memset(dOU, 0, sizeof dOU); memset(dOUd, 0, sizeof dOUd);
    memset(dwL, 0, sizeof dwL); memset(dwU, 0, sizeof dwU);
    point_lin(d, lo, &pL, 0, 1.0, dOL, dOLd);
    point_lin(d, up, &pU, 1, 1.0, dOU, dOUd);
    omega_lin(d, lo, pL.omega, 0, dwL);
    omega_lin(d, up, pU.omega, 1, dwU);
    lin_axpy(dOU, -1.0, dOL, dsep);
    double Ssep[9], SwL[9], Srel[9], Swrel[9];
    skew(sep, Ssep);
    skew(pL.omega, SwL);
    skew(rel, Srel);
    skew(wrel, Swrel);
    // deflection d = A^T sep
    lin ddefl, ddefl_rate, dth, dwj;
    memcpy(t, dsep, sizeof t);
    lin_add_block(t, XP, 1.0, Ssep);
    lin_tmul(A, t, ddefl);
    // its rate A^T rel, rel = oU' - oL' - wL x sep
    lin_axpy(dOUd, -1.0, dOLd, t);
    lin_add_mul(t, 1.0, Ssep, dwL);
    lin_add_mul(t, -1.0, SwL, dsep);
    lin_add_block(t, XP, 1.0, Srel);
    lin_tmul(A, t, ddefl_rate);
    // rotation: psi = A^T (dphi_up - dphi_lo), d theta = J_l^-1 psi
    double Jinv[9], beta, dbeta_a, H[9];
    memset(t, 0, sizeof t);
    lin_add_eye(t, 12 + XP, 1.0);
    lin_add_eye(t, XP, -1.0);
    lin psi;
    lin_tmul(A, t, psi);
    so3_jlinv(th, Jinv, &beta, &dbeta_a);
    lin_mul(Jinv, psi, dth);
    // relative angular velocity in the joint frame
    lin_axpy(dwU, -1.0, dwL, t);
    lin_add_block(t, XP, 1.0, Swrel);
    lin_tmul(A, t, dwj);
    // loads in the joint frame, then in the world
    lin dfj, dmj, dfw, dmw;
    memset(dfj, 0, sizeof dfj);
    memset(dmj, 0, sizeof dmj);
    lin_add_diag(dfj, -1.0, kd, ddefl);
    lin_add_diag(dfj, -1.0, cd, ddefl_rate);
    elastic_torque_jac(th, g, gs, Jinv, beta, dbeta_a, H);
    lin_add_mul(dmj, -1.0, H, dth);
    lin_add_diag(dmj, -1.0, cr, dwj);
    double Sfw[9], Smw[9];
    skew(fw, Sfw);
    skew(mw, Smw);
    lin_mul(A, dfj, dfw);
    lin_add_block(dfw, XP, -1.0, Sfw);
    lin_mul(A, dmj, dmw);
    lin_add_block(dmw, XP, -1.0, Smw);
    // the pair: F_up = fw at oU, T_up += mw; F_lo = -fw at oU, T_lo -= mw
    double SaU[9], SfwSaU[9], armL[3], SarmL[9];
    skew(pU.arm, SaU);
    m3_mul(Sfw, SaU, SfwSaU);
    v3_sub(pU.x, d->bs[lo].r, armL);
    skew(armL, SarmL);
    lin dTu, dTl, darmL;
    lin_mul(SaU, dfw, dTu); // [aU]x dfw + [fw]x [aU]x dphi_up + dmw
    lin_add_block(dTu, 12 + XP, 1.0, SfwSaU);
    lin_axpy(dTu, 1.0, dmw, dTu);
    memcpy(darmL, dOU, sizeof darmL); // d(oU - r_lo)
    lin_add_eye(darmL, XR, -1.0);
    lin_mul(Sfw, darmL, dTl); // [fw]x darmL - [armL]x dfw - dmw
    lin_add_mul(dTl, -1.0, SarmL, dfw);
    lin_axpy(dTl, -1.0, dmw, dTl);
    scatter(J, free_mask, body, 1, 0, 1.0, dfw);
    scatter(J, free_mask, body, 0, 0, -1.0, dfw);
    scatter(J, free_mask, body, 1, 3, 1.0, dTu);
    scatter(J, free_mask, body, 0, 3, 1.0, dTl);
}

// ---------------------------------------------------------------- rigid bodies and the state

/* dphi = G dq for the world rotation of body b: G = 2 E(q^) / |q|, E = [-v | w I + [v]x] for
 * q^ = (w, v) */
static void rotation_of_quat(const double *q, double G[3][4])
{
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    double w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n, s = 2.0 / n;
    double E[3][4] = {{-x, w, -z, y}, {-y, z, w, -x}, {-z, -y, x, w}};
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 4; c++)
            G[r][c] = s * E[r][c];
}

// the 6 x 13 block of v', w' by a body's state from the derivatives by its xi
static void to_state_columns(double Y[6][12], double G[3][4], double out[6][13])
{
    for (int r = 0; r < 6; r++) {
        for (int k = 0; k < 3; k++) {
            out[r][k] = Y[r][XR + k];
            out[r][7 + k] = Y[r][XV + k];
            out[r][10 + k] = Y[r][XW + k];
        }
        for (int k = 0; k < 4; k++)
            out[r][3 + k] = Y[r][XP] * G[0][k] + Y[r][XP + 1] * G[1][k] + Y[r][XP + 2] * G[2][k];
    }
}

/* v' = F / m, w' = I^-1 (R^T T - w x I w): the element blocks of body pair (i, j) scaled, plus
 * for i = j the variation of R^T (R^T [T]x dphi) and the gyroscopic term -(w x I w)' */
static void body_rows(const nm_dyn *d, int i, int j, pairblk *P, double Y[6][12])
{
    const nm_body *bd = &d->m->body[i];
    const double *R = d->R[i];
    double Tx[9], tw[3][12]; // tw: the torque rows (and R^T's own variation), column by column
    skew(d->T[i], Tx);
    memcpy(tw, (*P)[3], sizeof tw);
    if (i == j)
        for (int k = 0; k < 3; k++)
            for (int m = 0; m < 3; m++)
                tw[k][XP + m] += Tx[3 * k + m];
    // row by row along the columns, so that the divisions go two at a time
    for (int k = 0; k < 3; k++)
        for (int c = 0; c < 12; c++)
            Y[k][c] = (*P)[k][c] / bd->mass;
    for (int k = 0; k < 3; k++) // R^T tw / I_k
        for (int c = 0; c < 12; c++)
            Y[3 + k][c] = (R[k] * tw[0][c] + R[3 + k] * tw[1][c] + R[6 + k] * tw[2][c]) /
                          bd->inertia[k];
    if (i != j)
        return;
    // d(w x I w)/dw = [w]x I - [I w]x
    const double *w = d->bs[i].w;
    double Iw[3] = {bd->inertia[0] * w[0], bd->inertia[1] * w[1], bd->inertia[2] * w[2]};
    double Sw[9], SIw[9];
    skew(w, Sw);
    skew(Iw, SIw);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            Y[3 + r][XW + c] -= (Sw[3 * r + c] * bd->inertia[c] - SIw[3 * r + c]) / bd->inertia[r];
}

/* r' = v; q' = 1/2 q (x) (0, w) + gain (1 - |q|^2) q:
 * dq'/dq = 1/2 [q (x) (0, w)]_q + gain ((1 - |q|^2) I - 2 q q^T), dq'/dw = 1/2 [q (x) (0, w)]_w */
static void kinematic_rows(const nm_dyn *d, int b, double gain, double K[7][13])
{
    const double *q = d->bs[b].q, *w = d->bs[b].w;
    memset(K, 0, 7 * sizeof *K);
    for (int k = 0; k < 3; k++)
        K[k][7 + k] = 1.0;
    double nq = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    double Wr[4][4] = {{0, -w[0], -w[1], -w[2]},
                       {w[0], 0, w[2], -w[1]},
                       {w[1], -w[2], 0, w[0]},
                       {w[2], w[1], -w[0], 0}};
    double Qw[4][3] = {{-q[1], -q[2], -q[3]},
                       {q[0], -q[3], q[2]},
                       {q[3], q[0], -q[1]},
                       {-q[2], q[1], q[0]}};
    for (int r = 0; r < 4; r++) {
        for (int c = 0; c < 4; c++)
            K[3 + r][3 + c] = 0.5 * Wr[r][c] + gain * ((r == c) * (1.0 - nq) - 2.0 * q[r] * q[c]);
        for (int c = 0; c < 3; c++)
            K[3 + r][10 + c] = 0.5 * Qw[r][c];
    }
}

// ---------------------------------------------------------------- the whole Jacobian

void nm_dyn_jacobian(const nm_dyn *d, unsigned free_mask, double quat_gain, nm_dyn_jac *J)
{
    // the body pairs the elements join, and their (and every body's own) blocks cleared
    memset(J->coupled, 0, sizeof J->coupled);
    for (int e = 0; e < NM_NJOINT + d->m->nlig; e++) {
        int j = e - NM_NJOINT;
        if (j < 0 && !d->joint_active[e])
            continue;
        int a = j < 0 ? d->m->joint[e].lower : d->m->lig[j].body_a;
        int b = j < 0 ? d->m->joint[e].upper : d->m->lig[j].body_b;
        J->coupled[a][b] = J->coupled[b][a] = 1;
    }
    for (int i = 0; i < d->m->nmus; i++) // a muscle couples every pair of bodies on its path
        for (int k = 0; d->mus_active[i] && k < d->m->mus[i].npts; k++)
            for (int l = 0; l < d->m->mus[i].npts; l++)
                J->coupled[d->m->mus[i].body[k]][d->m->mus[i].body[l]] = 1;
    /* the blocks made cleared: pairs of free bodies only, and of those not the ones the caller
     * does not store (only muscles join such pairs) */
    for (int i = 0; i < NM_NBODY; i++)
        for (int j = 0; j < NM_NBODY; j++)
            if (((free_mask >> i) & (free_mask >> j) & 1u) &&
                (i == j || (J->coupled[i][j] && (!J->want || J->want[NM_NBODY * i + j]))))
                memset(J->work[i][j], 0, sizeof J->work[i][j]);
    for (int j = 0; j < NM_NJOINT; j++)
        if (d->joint_active[j])
            joint_jac(d, j, free_mask, J);
    for (int i = 0; i < d->m->nlig; i++)
        ligament_jac(d, i, free_mask, J);
    for (int i = 0; i < d->m->nmus; i++)
        muscle_jac(d, i, free_mask, J);
    for (int i = 0; i < NM_NBODY; i++) {
        for (int j = 0; j < NM_NBODY; j++) // rows and columns of free bodies only
            if (!(free_mask & (1u << i)) || !(free_mask & (1u << j)) ||
                (J->want && i != j && !J->want[NM_NBODY * i + j]))
                J->coupled[i][j] = 0;
        if (!(free_mask & (1u << i)))
            continue;
        J->coupled[i][i] = 1;
        kinematic_rows(d, i, quat_gain, J->kin[i]);
        for (int j = 0; j < NM_NBODY; j++) {
            if (!J->coupled[i][j])
                continue;
            double Y[6][12], G[3][4];
            body_rows(d, i, j, &J->work[i][j], Y);
            rotation_of_quat(d->bs[j].q, G);
            to_state_columns(Y, G, J->acc[i][j]);
        }
    }
}
