/* virtual functional spinal units: static equilibrium of a level under a pure moment.
 * The upper cervical levels are tested as one C0-C2 unit (C2 fixed, the moment on the head; the
 * alar, apical and tectorial ligaments span both joints), as Panjabi 2001 loaded whole spines at
 * the occiput and measured each level: C0-C1 is the head relative to C1, C1-C2 C1 relative to C2.
 * Solved by Newton's method on the free bodies' displacements and rotation vectors, with moment
 * continuation and a finite-difference Jacobian (a unit has at most 12 unknowns). */
#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dyn/rigid.h"
#include "neckmon/dyn.h"
#include "neckmon/fsu.h"

#define MAXU 48 /* the whole spine: 8 free bodies */
/* forces enter the residual in kN, torques in N m and the constraint in rad: rows of one size,
 * so that the backtracking merit |r| is not ruled by the stiff disc forces */
#define FORCE_SCALE 1e-3

static const char *DIR_NAMES[NM_FSU_NDIRS] = {"flexion", "extension", "left", "right", "left",
                                              "right"};

const char *nm_fsu_direction_name(nm_fsu_direction d)
{
    return d < NM_FSU_NDIRS ? DIR_NAMES[d] : "unknown";
}

const char *nm_fsu_axis_name(nm_fsu_direction d)
{
    return d <= NM_FSU_EXTENSION ? "flexion-extension"
           : d <= NM_FSU_LATERAL_RIGHT ? "lateral-bending" : "axial-rotation";
}

// world axis and sign of a direction (SAE: +y extension, +x right bending, +z right rotation)
static void direction_axis(nm_fsu_direction d, double axis[3])
{
    static const double A[NM_FSU_NDIRS][3] = {{0, -1, 0}, {0, 1, 0}, {-1, 0, 0},
                                              {1, 0, 0},  {0, 0, -1}, {0, 0, 1}};
    memcpy(axis, A[d], sizeof A[d]);
}

nm_status nm_fsu_level(const nm_model *m, const char *level, int *fixed, int *loaded, nm_error *err)
{
    if (strcmp(level, "C0-C2") == 0 || strcmp(level, "C0-C1") == 0 || strcmp(level, "C1-C2") == 0) {
        *fixed = nm_model_body(m, "C2");
        *loaded = NM_BODY_HEAD;
        return *fixed >= 0 ? NM_OK : nm_error_set(err, NM_ERR_USAGE, NULL, 0, level, "no body C2");
    }
    for (int j = 0; j < NM_NJOINT; j++)
        if (strcmp(m->joint[j].name, level) == 0) {
            *fixed = m->joint[j].lower;
            *loaded = m->joint[j].upper;
            return NM_OK;
        }
    return nm_error_set(err, NM_ERR_USAGE, NULL, 0, level,
                        "unknown level: expected C0-C1 ... C7-T1 or C0-C2");
}

typedef struct {
    nm_dyn d;
    int nb, body[NM_NBODY]; /* free bodies of the unit */
    int loaded;
    double axis[3];   /* direction of the applied pure moment, world */
} unit;

// poses of the free bodies from the unknowns: displacement and rotation vector from neutral
static void set_pose(unit *u, const double *x)
{
    for (int i = 0; i < u->nb; i++) {
        nm_body_state *bs = &u->d.bs[u->body[i]];
        const double *com = u->d.m->body[u->body[i]].com0;
        for (int k = 0; k < 3; k++)
            bs->r[k] = com[k] + x[6 * i + k];
        quat_from_rotvec(x + 6 * i + 3, bs->q);
    }
}

/* residual of the rotation-controlled problem: net force and torque on each free body (N, N m)
 * with the pure moment x[n] (N m) about the axis on the loaded body, and the constraint that
 * the loaded body's rotation about the axis equals theta (rad) */
static void residual(unit *u, const double *x, double theta, double *res)
{
    int n = 6 * u->nb;
    set_pose(u, x);
    memset(u->d.ext_T, 0, sizeof u->d.ext_T);
    for (int k = 0; k < 3; k++)
        u->d.ext_T[u->loaded][k] = x[n] * u->axis[k];
    nm_dyn_forces(&u->d);
    for (int i = 0; i < u->nb; i++)
        for (int k = 0; k < 3; k++) {
            res[6 * i + k] = u->d.F[u->body[i]][k] * FORCE_SCALE;
            res[6 * i + 3 + k] = u->d.T[u->body[i]][k];
        }
    res[n] = v3_dot(x + 6 * (u->nb - 1) + 3, u->axis) - theta; // the loaded body is the last
}

// solve J dx = -r by Gaussian elimination with partial pivoting; 0 on success
static int solve(double *J, double *r, int n)
{
    for (int c = 0; c < n; c++) {
        int p = c;
        for (int i = c + 1; i < n; i++)
            if (fabs(J[i * n + c]) > fabs(J[p * n + c]))
                p = i;
        if (fabs(J[p * n + c]) < 1e-300)
            return -1;
        if (p != c) {
            for (int k = 0; k < n; k++) {
                double t = J[c * n + k];
                J[c * n + k] = J[p * n + k];
                J[p * n + k] = t;
            }
            double t = r[c];
            r[c] = r[p];
            r[p] = t;
        }
        for (int i = c + 1; i < n; i++) {
            double f = J[i * n + c] / J[c * n + c];
            for (int k = c; k < n; k++)
                J[i * n + k] -= f * J[c * n + k];
            r[i] -= f * r[c];
        }
    }
    for (int c = n - 1; c >= 0; c--) {
        double s = r[c];
        for (int k = c + 1; k < n; k++)
            s -= J[c * n + k] * r[k];
        r[c] = s / J[c * n + c];
    }
    return 0;
}

static double norm(const double *v, int n)
{
    double s = 0;
    for (int i = 0; i < n; i++)
        s += v[i] * v[i];
    return sqrt(s);
}

// the Jacobian of the residual by forward differences (n + 1 unknowns)
static void jacobian(unit *u, const double *x, double theta, const double *r, double *J, int n)
{
    double xt[MAXU + 1], rt[MAXU + 1];
    for (int c = 0; c < n; c++) {
        double h = c % 6 < 3 ? 1e-8 : 1e-7;
        if (c == n - 1)
            h = 1e-6; // the moment
        memcpy(xt, x, (size_t)n * sizeof *x);
        xt[c] += h;
        residual(u, xt, theta, rt);
        for (int i = 0; i < n; i++)
            J[i * n + c] = (rt[i] - r[i]) / h;
    }
}

/* Newton's method with backtracking for the equilibrium at a prescribed rotation theta (the
 * moment is an unknown: rotation control follows the flat neutral zones of the upper cervical
 * joints, where moment control would jump); 0 when |residual| < 1e-7 */
static int equilibrium(unit *u, double *x, double theta)
{
    int n = 6 * u->nb + 1;
    double r[MAXU + 1], J[(MAXU + 1) * (MAXU + 1)], dx[MAXU + 1], xt[MAXU + 1], rt[MAXU + 1];
    residual(u, x, theta, r);
    for (int it = 0; it < 100; it++) {
        double rn = norm(r, n);
        if (rn < 1e-7)
            return 0;
        jacobian(u, x, theta, r, J, n);
        for (int i = 0; i < n; i++)
            dx[i] = -r[i];
        if (solve(J, dx, n) != 0)
            return -1;
        double step = 1.0;
        int moved = 0;
        for (int ls = 0; ls < 30 && !moved; ls++, step *= 0.5) {
            for (int i = 0; i < n; i++)
                xt[i] = x[i] + step * dx[i];
            residual(u, xt, theta, rt);
            moved = norm(rt, n) < (1 - 1e-4 * step) * rn;
        }
        if (!moved)
            return norm(r, n) < 1e-6 ? 0 : -1;
        memcpy(x, xt, (size_t)n * sizeof *x);
        memcpy(r, rt, (size_t)n * sizeof *r);
    }
    return norm(r, n) < 1e-7 ? 0 : -1;
}

/* the equilibrium at theta from the one at theta_prev (in x): where Newton fails, the rotation step
 * is halved, down to 1/2^depth of it (steep steps in a joint curve need smaller steps) */
static int equilibrium_stepped(unit *u, double *x, double theta_prev, double theta, int depth)
{
    int n = 6 * u->nb + 1;
    double x0[MAXU + 1];
    memcpy(x0, x, (size_t)n * sizeof *x);
    if (equilibrium(u, x, theta) == 0)
        return 0;
    memcpy(x, x0, (size_t)n * sizeof *x);
    if (depth == 0)
        return -1;
    double mid = 0.5 * (theta_prev + theta);
    if (equilibrium_stepped(u, x, theta_prev, mid, depth - 1) != 0)
        return -1;
    return equilibrium_stepped(u, x, mid, theta, depth - 1);
}

// the unit's bodies, joints and ligaments switched on; everything else off
static nm_status unit_init(unit *u, const nm_model *m, int fixed, int loaded, nm_error *err)
{
    nm_dyn_options o = {0}; /* quasi-static, no muscles: a ligamentous specimen */
    nm_status st = nm_dyn_init(&u->d, m, &o, err);
    if (st != NM_OK)
        return st;
    u->loaded = loaded;
    u->nb = 0;
    for (int b = fixed + 1; b <= loaded; b++)
        u->body[u->nb++] = b;
    for (int j = 0; j < NM_NJOINT; j++)
        u->d.joint_active[j] = m->joint[j].lower >= fixed && m->joint[j].upper <= loaded;
    for (int i = 0; i < m->nlig; i++) {
        const nm_ligament *l = &m->lig[i];
        int inside = l->body_a >= fixed && l->body_b <= loaded && l->body_a <= loaded &&
                     l->body_b >= fixed;
        u->d.lig_active[i] = inside && l->type != NM_LIG_LN;
    }
    return NM_OK;
}

// the rotation of the level's upper body relative to its lower one about the axis, degrees
static double level_rotation(unit *u, const double *x, int bottom, int top)
{
    double Ra[9], Rb[9], Rr[9], th[3];
    set_pose(u, x);
    quat_to_mat(u->d.bs[top].q, Rb);
    quat_to_mat(u->d.bs[bottom].q, Ra);
    m3_tmul(Ra, Rb, Rr);
    mat_to_rotvec(Rr, th);
    return v3_dot(th, u->axis) * 180.0 / 3.14159265358979323846;
}

nm_status nm_fsu_run(const nm_model *m, const char *level, nm_fsu_direction dir,
                     const double *moments, int n, double *rot, nm_error *err)
{
    int fixed, loaded;
    nm_status st = nm_fsu_level(m, level, &fixed, &loaded, err);
    if (st != NM_OK)
        return st;
    if (loaded - fixed > 2)
        return nm_error_set(err, NM_ERR_USAGE, NULL, 0, level, "a unit spans at most two joints");
    // the bodies whose relative rotation is the level's: the unit's ends, or one joint of C0-C2
    int bottom = fixed, top = loaded;
    if (strcmp(level, "C0-C1") == 0)
        bottom = loaded - 1;
    else if (strcmp(level, "C1-C2") == 0)
        top = fixed + 1;
    unit u;
    if ((st = unit_init(&u, m, fixed, loaded, err)) != NM_OK)
        return st;
    direction_axis(dir, u.axis);
    double mmax = 0;
    for (int k = 0; k < n; k++)
        mmax = fmax(mmax, moments[k]);
    // trace the moment-rotation curve in rotation steps of 0.1 deg up to the largest moment
    double x[MAXU + 1] = {0}, prev_M = 0, prev_rot = 0, dth = 0.1 * 3.14159265358979323846 / 180;
    for (int k = 0; k < n; k++)
        rot[k] = NAN;
    int next = 0;
    for (int step = 0; step <= 1200 && next < n; step++) {
        double theta = step * dth;
        if (equilibrium_stepped(&u, x, step > 0 ? theta - dth : 0.0, theta, 4) != 0) {
            st = nm_error_set(err, NM_ERR_SOLVER, NULL, 0, level,
                              "no static equilibrium found at %.2f deg %s", theta * 180 / 3.14159265358979,
                              nm_fsu_direction_name(dir));
            break;
        }
        double M = x[6 * u.nb], r = level_rotation(&u, x, bottom, top);
        while (next < n && M >= moments[next]) { // interpolate at each requested moment passed
            double f = M > prev_M ? (moments[next] - prev_M) / (M - prev_M) : 1.0;
            rot[next++] = prev_rot + f * (r - prev_rot);
        }
        prev_M = M;
        prev_rot = r;
        if (M > mmax)
            break;
    }
    if (st == NM_OK && next < n)
        st = nm_error_set(err, NM_ERR_SOLVER, NULL, 0, level,
                          "%s: %.2f N m not reached within 120 deg", nm_fsu_direction_name(dir), mmax);
    nm_dyn_free(&u.d);
    return st;
}

// ---------------------------------------------------------------- axial stiffness of a column

/* residual of the axial test: the top body held at a displacement dz along the column axis with
 * no other motion, the bodies between free: net force and torque on each of them */
static void axial_residual(unit *u, const double *x, double dz, double *res)
{
    set_pose(u, x);
    nm_body_state *h = &u->d.bs[u->loaded];
    memcpy(h->r, u->d.m->body[u->loaded].com0, sizeof h->r);
    for (int k = 0; k < 3; k++)
        h->r[k] += dz * u->axis[k];
    memset(h->q, 0, sizeof h->q);
    h->q[0] = 1;
    memset(u->d.ext_T, 0, sizeof u->d.ext_T);
    nm_dyn_forces(&u->d);
    for (int i = 0; i < u->nb; i++)
        for (int k = 0; k < 3; k++) {
            res[6 * i + k] = u->d.F[u->body[i]][k] * FORCE_SCALE;
            res[6 * i + 3 + k] = u->d.T[u->body[i]][k];
        }
}

// Newton with backtracking on the axial test's free bodies
static int axial_equilibrium(unit *u, double *x, double dz)
{
    int n = 6 * u->nb;
    double J[MAXU * MAXU], r[MAXU], dx[MAXU], xt[MAXU], rt[MAXU];
    axial_residual(u, x, dz, r);
    for (int it = 0; it < 100; it++) {
        double rn = norm(r, n);
        if (rn < 1e-8)
            return 0;
        for (int c = 0; c < n; c++) {
            double hh = c % 6 < 3 ? 1e-8 : 1e-7;
            memcpy(xt, x, (size_t)n * sizeof *x);
            xt[c] += hh;
            axial_residual(u, xt, dz, rt);
            for (int i = 0; i < n; i++)
                J[i * n + c] = (rt[i] - r[i]) / hh;
        }
        for (int i = 0; i < n; i++)
            dx[i] = -r[i];
        if (solve(J, dx, n) != 0)
            return -1;
        double step = 1.0;
        int moved = 0;
        for (int ls = 0; ls < 30 && !moved; ls++, step *= 0.5) {
            for (int i = 0; i < n; i++)
                xt[i] = x[i] + step * dx[i];
            axial_residual(u, xt, dz, rt);
            moved = norm(rt, n) < (1 - 1e-4 * step) * rn;
        }
        if (!moved)
            return rn < 1e-6 ? 0 : -1;
        memcpy(x, xt, (size_t)n * sizeof *x);
        memcpy(r, rt, (size_t)n * sizeof *r);
    }
    return norm(r, n) < 1e-8 ? 0 : -1;
}

nm_status nm_fsu_column_axial(const nm_model *m, const nm_fsu_column *col, const double *disp_mm,
                              int n, double *force_N, nm_error *err)
{
    double len = sqrt(v3_dot(col->axis, col->axis));
    if (col->bottom < 0 || col->top >= NM_NBODY || col->top - col->bottom < 2 || !(len > 0))
        return nm_error_set(err, NM_ERR_USAGE, NULL, 0, "axial test",
                            "a column needs a free body between its ends and an axis");
    unit u;
    nm_status st = unit_init(&u, m, col->bottom, col->top, err);
    if (st != NM_OK)
        return st;
    u.nb = col->top - col->bottom - 1; // the bodies between free, the top held
    for (int k = 0; k < 3; k++)
        u.axis[k] = col->axis[k] / len;
    for (int i = 0; i < m->nlig; i++) { // the column with all its ligaments (LN too)
        const nm_ligament *l = &m->lig[i];
        u.d.lig_active[i] = l->body_a >= col->bottom && l->body_b <= col->top &&
                            l->body_a <= col->top && l->body_b >= col->bottom;
    }
    double x[MAXU] = {0};
    for (int k = 0; k < n && st == NM_OK; k++) {
        // approach each displacement in steps of at most 0.1 mm
        int steps = (int)ceil(fabs(disp_mm[k]) / 0.1);
        for (int s = 1; s <= steps && st == NM_OK; s++)
            if (axial_equilibrium(&u, x, 1e-3 * disp_mm[k] * s / steps) != 0)
                st = nm_error_set(err, NM_ERR_SOLVER, NULL, 0, "axial test",
                                  "no static equilibrium at %.2f mm", disp_mm[k] * s / steps);
        // the force holding the top body: minus the column's load on it along the axis
        force_N[k] = st == NM_OK ? -v3_dot(u.d.F[col->top], u.axis) : NAN;
        for (int i = 0; i < 6 * u.nb; i++)
            if (k + 1 < n && disp_mm[k + 1] * disp_mm[k] < 0)
                x[i] = 0; // a change of sign starts again from neutral
    }
    nm_dyn_free(&u.d);
    return st;
}

nm_status nm_fsu_axial(const nm_model *m, const double *disp_mm, int n, double *force_N,
                       nm_error *err)
{
    nm_fsu_column whole = {NM_BODY_T1, NM_BODY_HEAD, {0, 0, 1}};
    return nm_fsu_column_axial(m, &whole, disp_mm, n, force_N, err);
}

void nm_fsu_vertebra_axis(const nm_model *m, int body, double axis[3])
{
    assert(body >= 1 && body <= NM_NBODY - 2); // a vertebra with a joint below and above
    const nm_joint *lo = &m->joint[body - 1], *up = &m->joint[body];
    double len = 0;
    for (int k = 0; k < 3; k++) {
        axis[k] = m->body[lo->lower].com0[k] + lo->centre_lower[k] - m->body[up->lower].com0[k] -
                  up->centre_lower[k];
        len += axis[k] * axis[k];
    }
    for (int k = 0; k < 3; k++)
        axis[k] /= sqrt(len);
}
