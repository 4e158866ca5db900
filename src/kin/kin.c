/* neckmon kin: rigid-body trajectories from measured channels (see include/neckmon/kin.h) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dyn/rigid.h"
#include "neckmon/kin.h"

void nm_trajectory_free(nm_trajectory *tr)
{
    free(tr->r);
    memset(tr, 0, sizeof *tr);
}

nm_status nm_trajectory_alloc(nm_trajectory *tr, size_t n, double t0, double dt, nm_error *err)
{
    memset(tr, 0, sizeof *tr);
    if (n < 2 || n > NM_MAX_SAMPLES || !(dt > 0))
        return nm_error_set(err, NM_ERR_INPUT, NULL, 0, NULL,
                            "a trajectory needs at least 2 samples and dt > 0 (got %zu, %g s)", n, dt);
    double *m = nm_calloc(25 * n, sizeof *m);
    if (!m)
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    tr->n = n;
    tr->t0 = t0;
    tr->dt = dt;
    tr->r = m;
    tr->q = m + 3 * n;
    tr->v = m + 7 * n;
    tr->w = m + 10 * n;
    tr->a = m + 13 * n;
    tr->al = m + 16 * n;
    tr->seg = m + 19 * n;
    for (size_t i = 0; i < n; i++)
        tr->q[4 * i] = 1.0;
    return NM_OK;
}

// ---------------------------------------------------------------- helpers

// derivative of a sampled signal (stride s): fourth-order central differences inside,
// second-order one-sided at the ends
static void differentiate(const double *x, size_t s, size_t n, double h, double *dx, size_t ds)
{
    for (size_t i = 0; i < n; i++) {
        double d;
        if (i >= 2 && i + 2 < n)
            d = (x[(i - 2) * s] - 8 * x[(i - 1) * s] + 8 * x[(i + 1) * s] - x[(i + 2) * s]) / (12 * h);
        else if (i >= 1 && i + 1 < n)
            d = (x[(i + 1) * s] - x[(i - 1) * s]) / (2 * h);
        else if (i == 0)
            d = n > 2 ? (-3 * x[0] + 4 * x[s] - x[2 * s]) / (2 * h) : (x[s] - x[0]) / h;
        else
            d = n > 2 ? (3 * x[i * s] - 4 * x[(i - 1) * s] + x[(i - 2) * s]) / (2 * h)
                      : (x[i * s] - x[(i - 1) * s]) / h;
        dx[i * ds] = d;
    }
}

// right Jacobian of SO(3) at phi applied to u: J_r u = u - (1-cos a)/a^2 phi x u + (a-sin a)/a^3 phi x (phi x u)
static void so3_jr(const double phi[3], const double u[3], double out[3])
{
    double a2 = v3_dot(phi, phi), a = sqrt(a2), c1, c2;
    if (a < 1e-4) {
        c1 = 0.5 - a2 / 24.0;
        c2 = 1.0 / 6.0 - a2 / 120.0;
    } else {
        c1 = (1 - cos(a)) / a2;
        c2 = (a - sin(a)) / (a2 * a);
    }
    double x1[3], x2[3];
    v3_cross(phi, u, x1);
    v3_cross(phi, x1, x2);
    for (int k = 0; k < 3; k++)
        out[k] = u[k] - c1 * x1[k] + c2 * x2[k];
}

// inverse right Jacobian: J_r^-1 u = u + 1/2 phi x u + beta phi x (phi x u)
static void so3_jrinv(const double phi[3], const double u[3], double out[3])
{
    double a2 = v3_dot(phi, phi), a = sqrt(a2), beta;
    beta = a < 1e-4 ? 1.0 / 12.0 + a2 / 720.0 : 1.0 / a2 - (1.0 + cos(a)) / (2.0 * a * sin(a));
    double x1[3], x2[3];
    v3_cross(phi, u, x1);
    v3_cross(phi, x1, x2);
    for (int k = 0; k < 3; k++)
        out[k] = u[k] + 0.5 * x1[k] + beta * x2[k];
}

// rotation vector of the quaternion a^-1 (x) b
static void quat_delta(const double a[4], const double b[4], double phi[3])
{
    double ai[4] = {a[0], -a[1], -a[2], -a[3]}, d[4], R[9];
    quat_mul(ai, b, d);
    quat_to_mat(d, R);
    mat_to_rotvec(R, phi);
}

// ---------------------------------------------------------------- evaluation

// interval i's rotation vector log(q_i^-1 q_i+1) and its end tangent J_r^-1(dl) h w_i+1
static void interval_rotation(const nm_trajectory *tr, size_t i, double dl[3], double m1[3])
{
    double wj[3];
    quat_delta(tr->q + 4 * i, tr->q + 4 * (i + 1), dl);
    for (int k = 0; k < 3; k++)
        wj[k] = tr->dt * tr->w[3 * (i + 1) + k];
    so3_jrinv(dl, wj, m1);
}

void nm_trajectory_prepare(nm_trajectory *tr)
{
    tr->seg_ready = 0;
    for (size_t i = 0; tr->seg && i + 1 < tr->n; i++)
        interval_rotation(tr, i, tr->seg + 6 * i, tr->seg + 6 * i + 3);
    tr->seg_ready = tr->seg != NULL;
}

void nm_trajectory_eval(const nm_trajectory *tr, double t, nm_body_state *st, double acc[3],
                        double alpha[3])
{
    double h = tr->dt, s = (t - tr->t0) / h;
    if (s < 0)
        s = 0;
    if (s > (double)(tr->n - 1))
        s = (double)(tr->n - 1);
    size_t i = (size_t)s;
    if (i >= tr->n - 1)
        i = tr->n - 2;
    double u = s - (double)i, u2 = u * u, u3 = u2 * u, u4 = u3 * u, u5 = u4 * u;
    // quintic Hermite basis (value, slope, curvature at both ends) and its derivatives
    double H[6] = {1 - 10 * u3 + 15 * u4 - 6 * u5, u - 6 * u3 + 8 * u4 - 3 * u5,
                   0.5 * u2 - 1.5 * u3 + 1.5 * u4 - 0.5 * u5, 10 * u3 - 15 * u4 + 6 * u5,
                   -4 * u3 + 7 * u4 - 3 * u5, 0.5 * u3 - u4 + 0.5 * u5};
    double D[6] = {-30 * u2 + 60 * u3 - 30 * u4, 1 - 18 * u2 + 32 * u3 - 15 * u4,
                   u - 4.5 * u2 + 6 * u3 - 2.5 * u4, 30 * u2 - 60 * u3 + 30 * u4,
                   -12 * u2 + 28 * u3 - 15 * u4, 1.5 * u2 - 4 * u3 + 2.5 * u4};
    double A[6] = {-60 * u + 180 * u2 - 120 * u3, -36 * u + 96 * u2 - 60 * u3,
                   1 - 9 * u + 18 * u2 - 10 * u3, 60 * u - 180 * u2 + 120 * u3,
                   -24 * u + 84 * u2 - 60 * u3, 3 * u - 12 * u2 + 10 * u3};
    size_t j = i + 1;
    for (int k = 0; k < 3; k++) {
        double p0 = tr->r[3 * i + k], v0 = tr->v[3 * i + k] * h, a0 = tr->a[3 * i + k] * h * h;
        double p1 = tr->r[3 * j + k], v1 = tr->v[3 * j + k] * h, a1 = tr->a[3 * j + k] * h * h;
        st->r[k] = H[0] * p0 + H[1] * v0 + H[2] * a0 + H[3] * p1 + H[4] * v1 + H[5] * a1;
        st->v[k] = (D[0] * p0 + D[1] * v0 + D[2] * a0 + D[3] * p1 + D[4] * v1 + D[5] * a1) / h;
        if (acc)
            acc[k] = (A[0] * p0 + A[1] * v0 + A[2] * a0 + A[3] * p1 + A[4] * v1 + A[5] * a1) / (h * h);
    }
    // orientation: q_i (x) exp(phi(u)), phi a cubic Hermite with phi(0) = 0, phi'(0) = h w_i,
    // phi(1) = log(q_i^-1 q_j), phi'(1) = J_r^-1(phi(1)) h w_j
    double dl[3], m0[3], m1[3];
    for (int k = 0; k < 3; k++)
        m0[k] = h * tr->w[3 * i + k];
    if (tr->seg_ready) {
        memcpy(dl, tr->seg + 6 * i, sizeof dl);
        memcpy(m1, tr->seg + 6 * i + 3, sizeof m1);
    } else {
        interval_rotation(tr, i, dl, m1);
    }
    double c1 = u - 2 * u2 + u3, c2 = -2 * u3 + 3 * u2, c3 = u3 - u2;
    double d1 = 1 - 4 * u + 3 * u2, d2 = -6 * u2 + 6 * u, d3 = 3 * u2 - 2 * u;
    double phi[3], dphi[3], dq[4], w[3];
    for (int k = 0; k < 3; k++) {
        phi[k] = c1 * m0[k] + c2 * dl[k] + c3 * m1[k];
        dphi[k] = (d1 * m0[k] + d2 * dl[k] + d3 * m1[k]) / h;
    }
    quat_from_rotvec(phi, dq);
    quat_mul(tr->q + 4 * i, dq, st->q);
    so3_jr(phi, dphi, w);
    memcpy(st->w, w, sizeof w);
    if (alpha)
        for (int k = 0; k < 3; k++)
            alpha[k] = (1 - u) * tr->al[3 * i + k] + u * tr->al[3 * j + k];
}

nm_status nm_kin_motion(void *ctx, double t, nm_body_state *st)
{
    nm_trajectory_eval(ctx, t, st, NULL, NULL);
    return NM_OK;
}

nm_status nm_kin_halfsine_motion(void *ctx, double t, nm_body_state *st)
{
    const nm_halfsine *p = ctx;
    memset(st, 0, sizeof *st);
    st->q[0] = 1;
    double w = 3.14159265358979323846 / p->duration, a = -p->peak;
    if (t <= p->duration) {
        st->v[0] = a / w * (1 - cos(w * t));
        st->r[0] = a / w * (t - sin(w * t) / w);
    } else {
        st->v[0] = 2 * a / w;
        st->r[0] = a / w * p->duration + 2 * a / w * (t - p->duration);
    }
    return NM_OK;
}

// ---------------------------------------------------------------- integration

// v and r from a (world) from rest: trapezoids corrected by the end slopes (fourth order)
static void integrate_translation(nm_trajectory *tr)
{
    size_t n = tr->n;
    double h = tr->dt, *da = malloc(3 * n * sizeof *da);
    if (!da)
        return;
    for (int k = 0; k < 3; k++)
        differentiate(tr->a + k, 3, n, h, da + k, 3);
    for (int k = 0; k < 3; k++) {
        tr->v[k] = 0;
        tr->r[k] = 0;
    }
    for (size_t i = 0; i + 1 < n; i++)
        for (int k = 0; k < 3; k++) {
            double a0 = tr->a[3 * i + k], a1 = tr->a[3 * (i + 1) + k];
            tr->v[3 * (i + 1) + k] = tr->v[3 * i + k] + 0.5 * h * (a0 + a1) +
                                     h * h / 12.0 * (da[3 * i + k] - da[3 * (i + 1) + k]);
            tr->r[3 * (i + 1) + k] = tr->r[3 * i + k] + 0.5 * h * (tr->v[3 * i + k] + tr->v[3 * (i + 1) + k]) +
                                     h * h / 12.0 * (a0 - a1);
        }
    free(da);
}

nm_status nm_kin_from_sensors(nm_trajectory *tr, size_t n, double t0, double dt,
                              const double *const acc[3], const double *const w[3],
                              const double *const alpha[3], const double offset[3],
                              const double q0[4], nm_error *err)
{
    nm_status st = nm_trajectory_alloc(tr, n, t0, dt, err);
    if (st != NM_OK)
        return st;
    int have_w = w && (w[0] || w[1] || w[2]);
    for (int k = 0; k < 3; k++) {
        if (have_w) {
            for (size_t i = 0; i < n; i++)
                tr->w[3 * i + k] = w[k] ? w[k][i] : 0.0;
            differentiate(tr->w + k, 3, n, dt, tr->al + k, 3);
        } else {
            for (size_t i = 0; i < n; i++)
                tr->al[3 * i + k] = alpha && alpha[k] ? alpha[k][i] : 0.0;
            tr->w[k] = 0.0;
            for (size_t i = 0; i + 1 < n; i++)
                tr->w[3 * (i + 1) + k] = tr->w[3 * i + k] + 0.5 * dt * (tr->al[3 * i + k] + tr->al[3 * (i + 1) + k]);
        }
    }
    // orientation by a fourth-order Magnus step per interval (w linear in time over it)
    if (q0)
        memcpy(tr->q, q0, 4 * sizeof *q0);
    for (size_t i = 0; i + 1 < n; i++) {
        const double *wa = tr->w + 3 * i, *wb = tr->w + 3 * (i + 1);
        double c[3], om[3], dq[4];
        v3_cross(wa, wb, c);
        for (int k = 0; k < 3; k++)
            om[k] = 0.5 * dt * (wa[k] + wb[k]) + dt * dt / 12.0 * c[k];
        quat_from_rotvec(om, dq);
        quat_mul(tr->q + 4 * i, dq, tr->q + 4 * (i + 1));
        double nq = sqrt(v3_dot(tr->q + 4 * (i + 1) + 1, tr->q + 4 * (i + 1) + 1) +
                         tr->q[4 * (i + 1)] * tr->q[4 * (i + 1)]);
        for (int k = 0; k < 4; k++)
            tr->q[4 * (i + 1) + k] /= nq;
    }
    // acceleration at the origin, in the world
    static const double zero[3] = {0, 0, 0};
    const double *r = offset ? offset : zero;
    for (size_t i = 0; i < n; i++) {
        double aS[3], t1[3], t2[3], t3[3], aO[3], R[9];
        for (int k = 0; k < 3; k++)
            aS[k] = acc && acc[k] ? acc[k][i] : 0.0;
        v3_cross(tr->al + 3 * i, r, t1);
        v3_cross(tr->w + 3 * i, r, t2);
        v3_cross(tr->w + 3 * i, t2, t3);
        for (int k = 0; k < 3; k++)
            aO[k] = aS[k] - t1[k] - t3[k];
        quat_to_mat(tr->q + 4 * i, R);
        m3_mul_v(R, aO, tr->a + 3 * i);
    }
    integrate_translation(tr);
    snprintf(tr->notes, sizeof tr->notes, "from body-fixed sensors (%s); orientation by a "
             "fourth-order Magnus step; translation integrated from rest",
             have_w ? "angular rate" : "angular acceleration integrated from rest");
    return NM_OK;
}

// smoothed copy of a signal (CFC class cfc, 0: none)
static nm_status smoothed(const double *x, size_t n, double dt, double cfc, double *y, nm_error *err)
{
    if (cfc <= 0) {
        memcpy(y, x, n * sizeof *y);
        return NM_OK;
    }
    return nm_cfc_filter(x, y, n, dt, cfc, NULL, err);
}

nm_status nm_kin_from_film(nm_trajectory *tr, size_t n, double t0, double dt,
                           const double *const pos[3], const double *const ang[3], double cfc,
                           nm_error *err)
{
    nm_status st = nm_trajectory_alloc(tr, n, t0, dt, err);
    if (st != NM_OK)
        return st;
    double *buf = nm_calloc(4 * n, sizeof *buf);
    if (!buf) {
        nm_trajectory_free(tr);
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    }
    double *e[3] = {buf, buf + n, buf + 2 * n}, *tmp = buf + 3 * n;
    for (int k = 0; k < 3 && st == NM_OK; k++) {
        if (pos[k])
            st = smoothed(pos[k], n, dt, cfc, tmp, err);
        else
            memset(tmp, 0, n * sizeof *tmp);
        for (size_t i = 0; i < n; i++)
            tr->r[3 * i + k] = tmp[i];
        if (ang[k] && st == NM_OK)
            st = smoothed(ang[k], n, dt, cfc, e[k], err);
    }
    if (st != NM_OK) {
        free(buf);
        nm_trajectory_free(tr);
        return st;
    }
    for (int k = 0; k < 3; k++) {
        differentiate(tr->r + k, 3, n, dt, tr->v + k, 3);
        differentiate(tr->v + k, 3, n, dt, tr->a + k, 3);
    }
    // orientation from z-y-x angles: q = qz(yaw) qy(pitch) qx(roll)
    for (size_t i = 0; i < n; i++) {
        double hx = 0.5 * e[0][i], hy = 0.5 * e[1][i], hz = 0.5 * e[2][i];
        double qx[4] = {cos(hx), sin(hx), 0, 0}, qy[4] = {cos(hy), 0, sin(hy), 0};
        double qz[4] = {cos(hz), 0, 0, sin(hz)}, t[4];
        quat_mul(qz, qy, t);
        quat_mul(t, qx, tr->q + 4 * i);
    }
    // body angular velocity w = 2 (q^-1 (x) q')_vec, angular acceleration by differences
    double *dq = nm_calloc(4 * n, sizeof *dq);
    if (!dq) {
        free(buf);
        nm_trajectory_free(tr);
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    }
    for (int k = 0; k < 4; k++)
        differentiate(tr->q + k, 4, n, dt, dq + k, 4);
    for (size_t i = 0; i < n; i++) {
        const double *q = tr->q + 4 * i;
        double qi[4] = {q[0], -q[1], -q[2], -q[3]}, p[4];
        quat_mul(qi, dq + 4 * i, p);
        for (int k = 0; k < 3; k++)
            tr->w[3 * i + k] = 2.0 * p[k + 1];
    }
    for (int k = 0; k < 3; k++)
        differentiate(tr->w + k, 3, n, dt, tr->al + k, 3);
    free(dq);
    free(buf);
    snprintf(tr->notes, sizeof tr->notes, "from film-type displacement and angle, smoothed by a "
             "CFC %g filter, differentiated by fourth-order central differences", cfc);
    tr->film = 1;
    return NM_OK;
}

// ---------------------------------------------------------------- from a channel set

// the samples of role prefix.suffix, checked against the time base; NULL if absent
static const double *role_samples(const nm_chset *set, const char *prefix, const char *suffix,
                                  const nm_channel **base, int *count, nm_status *st, nm_error *err)
{
    char role[NM_ROLE_LEN];
    snprintf(role, sizeof role, "%s.%s", prefix, suffix);
    const nm_channel *c = nm_chset_by_role(set, role);
    if (!c || *st != NM_OK)
        return NULL;
    if (!*base) {
        *base = c;
    } else if (c->n != (*base)->n || fabs(c->dt - (*base)->dt) > 1e-9 * c->dt ||
               fabs(c->t0 - (*base)->t0) > 1e-9) {
        *st = nm_error_set(err, NM_ERR_INPUT, c->src_file, 0, c->code[0] ? c->code : c->name,
                           "%s is on another time base than %s (%zu samples at %g s from %g s, "
                           "expected %zu at %g s from %g s)", role, (*base)->role, c->n, c->dt,
                           c->t0, (*base)->n, (*base)->dt, (*base)->t0);
        return NULL;
    }
    (*count)++;
    return c->y;
}

nm_status nm_kin_from_channels(nm_trajectory *tr, const nm_chset *set, const char *prefix,
                               const double offset[3], double film_cfc, nm_error *err)
{
    static const char *ACC[3] = {"ax", "ay", "az"}, *W[3] = {"wx", "wy", "wz"};
    static const char *AL[3] = {"alx", "aly", "alz"}, *POS[3] = {"x", "y", "z"};
    static const char *ANG[3] = {"rx", "ry", "rz"};
    const nm_channel *base = NULL;
    nm_status st = NM_OK;
    const double *acc[3], *w[3], *al[3], *pos[3], *ang[3];
    int na = 0, nw = 0, nal = 0, np = 0, nang = 0;
    for (int k = 0; k < 3; k++) {
        acc[k] = role_samples(set, prefix, ACC[k], &base, &na, &st, err);
        w[k] = role_samples(set, prefix, W[k], &base, &nw, &st, err);
        al[k] = role_samples(set, prefix, AL[k], &base, &nal, &st, err);
        pos[k] = role_samples(set, prefix, POS[k], &base, &np, &st, err);
        ang[k] = role_samples(set, prefix, ANG[k], &base, &nang, &st, err);
    }
    if (st != NM_OK)
        return st;
    int sensors = na > 0 && (nw > 0 || nal > 0), film = np > 0 || nang > 0;
    if (!sensors && !film)
        return nm_error_set(err, NM_ERR_INPUT, set->source, 0, prefix,
                            "no %s motion: expected %s.ax/.ay/.az with %s.wx.. or %s.alx.. "
                            "(sensors), or %s.x/.z and %s.ry (film)", prefix, prefix, prefix,
                            prefix, prefix, prefix);
    if (sensors)
        st = nm_kin_from_sensors(tr, base->n, base->t0, base->dt, acc, nw ? w : NULL, al, offset,
                                 NULL, err);
    else
        st = nm_kin_from_film(tr, base->n, base->t0, base->dt, pos, ang, film_cfc, err);
    if (st != NM_OK)
        return st;
    // a sagittal test: say what was taken as zero
    const double *const *lat = sensors ? acc : pos;
    int planar = !lat[1] && (sensors ? (!w[0] && !w[2] && !al[0] && !al[2]) : (!ang[0] && !ang[2]));
    tr->planar = planar;
    if (planar) {
        size_t k = strlen(tr->notes);
        snprintf(tr->notes + k, sizeof tr->notes - k, "; planar test: %s y, roll and yaw "
                 "components absent, taken as 0", prefix);
    }
    return NM_OK;
}

// ---------------------------------------------------------------- the sled frame's acceleration

void nm_frame_accel_free(nm_frame_accel *fa)
{
    free(fa->a);
    memset(fa, 0, sizeof *fa);
}

nm_status nm_kin_frame_accel_eval(void *ctx, double t, double a[3])
{
    const nm_frame_accel *fa = ctx;
    double u = (t - fa->t0) / fa->dt;
    if (!(u > 0))
        u = 0;
    size_t i = (size_t)u;
    if (i >= fa->n - 1) {
        i = fa->n - 2;
        u = (double)(fa->n - 1);
    }
    double f = u - (double)i;
    for (int k = 0; k < 3; k++)
        a[k] = (1 - f) * fa->a[3 * i + k] + f * fa->a[3 * (i + 1) + k];
    return NM_OK;
}

// room for the samples of tr's time base
static nm_status frame_alloc(nm_frame_accel *fa, const nm_trajectory *tr, nm_error *err)
{
    fa->a = nm_calloc(3 * tr->n, sizeof *fa->a);
    if (!fa->a)
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    fa->n = tr->n;
    fa->t0 = tr->t0;
    fa->dt = tr->dt;
    return NM_OK;
}

nm_status nm_kin_frame_accel(nm_frame_accel *fa, const nm_trajectory *tr, const nm_chset *set,
                             const char *prefix, double cfc, nm_error *err)
{
    static const char *ACC[3] = {"ax", "ay", "az"};
    memset(fa, 0, sizeof *fa);
    const nm_channel *base = NULL;
    nm_status st = NM_OK;
    const double *sled[3], *body_ax = NULL;
    int ns = 0, nb = 0;
    for (int k = 0; k < 3; k++)
        sled[k] = role_samples(set, "sled", ACC[k], &base, &ns, &st, err);
    if (st != NM_OK)
        return st;
    if (ns == 0 && tr->film) {
        body_ax = role_samples(set, prefix, "ax", &base, &nb, &st, err);
        if (st != NM_OK)
            return st;
    }
    if (ns == 0 && !body_ax)
        return NM_OK;
    if (base->n != tr->n || fabs(base->dt - tr->dt) > 1e-9 * tr->dt || fabs(base->t0 - tr->t0) > 1e-9)
        return nm_error_set(err, NM_ERR_INPUT, base->src_file, 0, base->code[0] ? base->code : base->name,
                            "%s is on another time base than the %s trajectory (%zu samples at "
                            "%g s, expected %zu at %g s)", base->role, prefix, base->n, base->dt,
                            tr->n, tr->dt);
    if ((st = frame_alloc(fa, tr, err)) != NM_OK)
        return st;
    double *y = nm_calloc(tr->n, sizeof *y);
    if (!y) {
        nm_frame_accel_free(fa);
        return nm_error_set(err, NM_ERR_NOMEM, NULL, 0, NULL, "out of memory");
    }
    for (int k = 0; k < 3 && st == NM_OK; k++) {
        const double *x = ns ? sled[k] : (k == 0 ? body_ax : NULL);
        if (!x)
            continue;
        if ((st = smoothed(x, tr->n, tr->dt, cfc, y, err)) != NM_OK)
            break;
        for (size_t i = 0; i < tr->n; i++)
            fa->a[3 * i + k] = ns ? y[i] : y[i] - tr->a[3 * i];
    }
    free(y);
    if (st != NM_OK) {
        nm_frame_accel_free(fa);
        return st;
    }
    if (ns)
        snprintf(fa->source, sizeof fa->source, "sled acceleration channels (%s), CFC %g",
                 base->code[0] ? base->code : base->name, cfc);
    else
        snprintf(fa->source, sizeof fa->source, "sled acceleration estimated along x as the %s "
                 "accelerometer %s (read in the sled frame, CFC %g) minus the second derivative "
                 "of the film displacement relative to the sled; the sled taken as moving along "
                 "x only", prefix, base->code[0] ? base->code : base->name, cfc);
    return NM_OK;
}
