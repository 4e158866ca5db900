/* The injury assessment of the intervertebral joints: peak compression, tension, shear and
 * moments from the record's joint loads, peak rotations from the record's body poses, against
 * the joint limits of the limits file.
 *
 * The rotations are the joint deflections the dynamics use: the body states of each sample are
 * put into an nm_dyn and nm_dyn_forces evaluates them, so the joint frames, the tilt and the
 * SO(3) log are those of the right-hand side and not a second copy of them. */
#include <math.h>
#include <string.h>

#include "injury/injury_internal.h"
#include "neckmon/dyn.h"

// the row of a joint in a range-of-motion table, or -1
static int rom_row(const nm_injury_rom_table *t, const char *level)
{
    if (!t->available)
        return -1;
    for (int k = 0; k < t->nlevels; k++)
        if (strcmp(t->level[k], level) == 0)
            return t->has[k] ? k : -1;
    return -1;
}

// the limits of one joint's rotations (NAN where the table has none)
static void rom_limits(const nm_injury_rom_table *t, const char *level, double out[NM_ROM_N])
{
    int k = rom_row(t, level);
    for (int a = 0; a < NM_ROM_N; a++)
        out[a] = k < 0 ? NAN : t->rad[k][a];
}

// keep the larger of a running peak and a new value, with its time
static void keep(double *peak, double *t_peak, double v, double t)
{
    if (v > *peak) {
        *peak = v;
        *t_peak = t;
    }
}

// a load or rotation that never went that way peaks at 0, at no time
static void floor_at_zero(double *peak, double *t_peak)
{
    if (!(*peak > 0)) {
        *peak = 0.0;
        *t_peak = NAN;
    }
}

// the loads of joint j at sample k
static void add_loads(const nm_run_record *rec, size_t k, int j, nm_injury_joint_result *r)
{
    const double *f = &rec->jforce[(k * NM_NJOINT + (size_t)j) * 3];
    const double *mo = &rec->jmoment[(k * NM_NJOINT + (size_t)j) * 3];
    double t = rec->t[k];
    keep(&r->peak_compression_N, &r->t_compression_s, -f[2], t);
    keep(&r->peak_tension_N, &r->t_tension_s, f[2], t);
    keep(&r->peak_shear_N, &r->t_shear_s, hypot(f[0], f[1]), t);
    for (int a = 0; a < 3; a++)
        keep(&r->peak_moment_Nm[a], &r->t_moment_s[a], fabs(mo[a]), t);
}

// the rotations of joint j (rotation vector th, SAE: +y extension) at time t
static void add_rotation(const double th[3], double t, nm_injury_joint_result *r)
{
    keep(&r->peak_rot[NM_ROM_FLEXION], &r->t_rot_s[NM_ROM_FLEXION], -th[1], t);
    keep(&r->peak_rot[NM_ROM_EXTENSION], &r->t_rot_s[NM_ROM_EXTENSION], th[1], t);
    keep(&r->peak_rot[NM_ROM_LATERAL], &r->t_rot_s[NM_ROM_LATERAL], fabs(th[0]), t);
    keep(&r->peak_rot[NM_ROM_AXIAL], &r->t_rot_s[NM_ROM_AXIAL], fabs(th[2]), t);
}

// copy the body states of sample k into d; refuse a quaternion that is not a rotation. A body
// the run removed (t1-neckload's head: NAN throughout) is put at its neutral pose and marked.
static nm_status load_sample(const nm_run_record *rec, size_t k, nm_dyn *d, int removed[NM_NBODY],
                             nm_error *err)
{
    for (int b = 0; b < NM_NBODY; b++) {
        nm_body_state *s = &d->bs[b];
        memcpy(s->r, &rec->pos[(k * NM_NBODY + (size_t)b) * 3], sizeof s->r);
        memcpy(s->q, &rec->quat[(k * NM_NBODY + (size_t)b) * 4], sizeof s->q);
        memcpy(s->v, &rec->vel[(k * NM_NBODY + (size_t)b) * 3], sizeof s->v);
        memcpy(s->w, &rec->angvel[(k * NM_NBODY + (size_t)b) * 3], sizeof s->w);
        removed[b] = isnan(s->q[0]) && isnan(s->q[1]) && isnan(s->q[2]) && isnan(s->q[3]);
        if (removed[b]) {
            memset(s, 0, sizeof *s);
            memcpy(s->r, d->m->body[b].com0, sizeof s->r);
            s->q[0] = 1.0;
            continue;
        }
        double n = sqrt(s->q[0] * s->q[0] + s->q[1] * s->q[1] + s->q[2] * s->q[2] + s->q[3] * s->q[3]);
        if (!(fabs(n - 1.0) < 0.1))
            return nm_error_set(err, NM_ERR_USAGE, NULL, 0, "injury",
                                "the run record's quaternion of body %d at sample %zu has norm %g, "
                                "expected a unit quaternion", b, k, n);
    }
    return NM_OK;
}

// the verdict of one joint from its peaks and limits
static void judge(const nm_injury_joint_limits *jl, nm_injury_joint_result *r)
{
    r->p_compression = nm_injury_cdf(&jl->compression.d, r->peak_compression_N);
    r->p_tension = nm_injury_cdf(&jl->tension.d, r->peak_tension_N);
    r->p_shear = nm_injury_cdf(&jl->shear.d, r->peak_shear_N);
    const nm_injury_dist *L[3] = {&jl->compression.d, &jl->tension.d, &jl->shear.d};
    double peak[3] = {r->peak_compression_N, r->peak_tension_N, r->peak_shear_N};
    r->verdict = NM_JOINT_INTACT;
    for (int a = 0; a < NM_ROM_N; a++)
        if (r->peak_rot[a] >= r->rot_phys[a])
            r->verdict = NM_JOINT_BEYOND_PHYSIOLOGICAL;
    for (int a = 0; a < NM_ROM_N; a++)
        if (r->peak_rot[a] >= r->rot_injury[a])
            r->verdict = NM_JOINT_INJURED;
    for (int i = 0; i < 3; i++)
        if (peak[i] >= nm_injury_dist_threshold(L[i]))
            r->verdict = NM_JOINT_INJURED;
}

nm_status injury_assess_joints(const nm_model *m, const nm_injury_limits *lim,
                               const nm_run_record *rec, nm_injury_result *res, nm_error *err)
{
    nm_dyn d;
    nm_status st = nm_dyn_init(&d, m, NULL, err);
    if (st != NM_OK)
        return st;
    for (int j = 0; j < NM_NJOINT; j++) {
        nm_injury_joint_result *r = &res->joint[j];
        memset(r, 0, sizeof *r);
        r->peak_compression_N = r->peak_tension_N = r->peak_shear_N = -INFINITY;
        for (int a = 0; a < 3; a++)
            r->peak_moment_Nm[a] = -INFINITY;
        for (int a = 0; a < NM_ROM_N; a++)
            r->peak_rot[a] = -INFINITY;
        rom_limits(&lim->joints.rom_phys, m->joint[j].name, r->rot_phys);
        rom_limits(&lim->joints.rom_injury, m->joint[j].name, r->rot_injury);
    }
    for (size_t k = 0; k < rec->n && st == NM_OK; k++) {
        int removed[NM_NBODY];
        if ((st = load_sample(rec, k, &d, removed, err)) != NM_OK)
            break;
        nm_dyn_joint_rotations(&d); // the loads are the record's
        for (int j = 0; j < NM_NJOINT; j++) {
            if (removed[m->joint[j].upper] || removed[m->joint[j].lower])
                continue; // not simulated: its peaks stay unknown
            add_loads(rec, k, j, &res->joint[j]);
            add_rotation(d.joint_theta[j], rec->t[k], &res->joint[j]);
        }
    }
    nm_dyn_free(&d);
    if (st != NM_OK)
        return st;
    res->joint_worst = NM_JOINT_INTACT;
    for (int j = 0; j < NM_NJOINT; j++) {
        nm_injury_joint_result *r = &res->joint[j];
        floor_at_zero(&r->peak_compression_N, &r->t_compression_s);
        floor_at_zero(&r->peak_tension_N, &r->t_tension_s);
        for (int a = 0; a < NM_ROM_N; a++)
            floor_at_zero(&r->peak_rot[a], &r->t_rot_s[a]);
        judge(&lim->joints, r);
        if (r->verdict > res->joint_worst)
            res->joint_worst = r->verdict;
    }
    return NM_OK;
}

const char *nm_injury_joint_verdict_name(nm_injury_joint_verdict v)
{
    static const char *const N[3] = {"intact", "beyond physiological", "injured"};
    return (int)v >= 0 && v <= NM_JOINT_INJURED ? N[v] : "?";
}
