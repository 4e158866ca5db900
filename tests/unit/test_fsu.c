/* virtual FSU tests of the deck against the experiments (neckmodel/fsu_targets.json)
 *
 * Every flexion and extension target with a corridor (Panjabi 2001 at 1 N m for every level,
 * Nightingale 2007 at 1 and 3.5 N m for C0-C2, C4-C5, C6-C7) must hold, except the one row in
 * KNOWN_OUTSIDE, which neckmodel/README.md ("Where the sourced data do not allow the corridor")
 * explains: the posterior atlanto-axial membrane of seed 002, at rest length in the neutral posture,
 * holds C1-C2 stiffer in flexion than Panjabi's level, whose rotation at 1 N m includes a 4.5 deg
 * neutral zone; the joint curve is at its floor. That row is printed, not asserted, and the test
 * fails if it comes inside (so the list cannot go stale). */
#include <cjson/cJSON.h>
#include <math.h>

#include "neckmon/fsu.h"
#include "neckmon/model.h"
#include "nm_test.h"

static const struct {
    const char *level, *direction;
    double moment;
} KNOWN_OUTSIDE[] = {
    {"C1-C2", "flexion", 1.0}, /* posterior atlanto-axial membrane: 3.9 deg with no joint */
};

static int known_outside(const char *level, const char *dir, double m)
{
    for (size_t i = 0; i < sizeof KNOWN_OUTSIDE / sizeof KNOWN_OUTSIDE[0]; i++)
        if (!strcmp(level, KNOWN_OUTSIDE[i].level) && !strcmp(dir, KNOWN_OUTSIDE[i].direction) &&
            fabs(m - KNOWN_OUTSIDE[i].moment) < 1e-9)
            return 1;
    return 0;
}

static cJSON *load_targets(void)
{
    char *txt;
    size_t len;
    nm_error err;
    nm_assert_ok(nm_read_file("neckmodel/fsu_targets.json", 1 << 24, &txt, &len, &err), &err);
    cJSON *root = cJSON_ParseWithLength(txt, len);
    free(txt);
    assert_non_null(root);
    return root;
}

static double num(const cJSON *o, const char *k)
{
    const cJSON *v = cJSON_GetObjectItem(o, k);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

static void test_fsu_flexion_extension_within_corridors(void **state)
{
    (void)state;
    nm_model *m;
    nm_error err;
    nm_assert_ok(nm_model_load("neckmodel/male50.json", &m, &err), &err);
    cJSON *root = load_targets();
    const cJSON *t;
    int checked = 0, outside = 0;
    cJSON_ArrayForEach(t, cJSON_GetObjectItem(root, "targets"))
    {
        const char *level = cJSON_GetObjectItem(t, "level")->valuestring;
        const char *dir = cJSON_GetObjectItem(t, "direction")->valuestring;
        double lo = num(t, "lower_deg"), hi = num(t, "upper_deg"), mom = num(t, "moment_Nm");
        if (isnan(lo) || (strcmp(dir, "flexion") && strcmp(dir, "extension")))
            continue;
        nm_fsu_direction d = strcmp(dir, "flexion") ? NM_FSU_EXTENSION : NM_FSU_FLEXION;
        double rot;
        nm_assert_ok(nm_fsu_run(m, level, d, &mom, 1, &rot, &err), &err);
        int inside = rot >= lo && rot <= hi;
        print_message("%-6s %-9s %.1f N m: %6.2f deg, corridor [%.2f, %.2f] %s\n", level, dir, mom,
                      rot, lo, hi, inside ? "inside" : "OUTSIDE");
        if (known_outside(level, dir, mom)) {
            outside++;
            if (inside)
                fail_msg("%s %s at %.1f N m is now inside: remove it from KNOWN_OUTSIDE", level, dir, mom);
        } else if (!inside) {
            fail_msg("%s %s at %.1f N m: %.2f deg outside [%.2f, %.2f]", level, dir, mom, rot, lo, hi);
        }
        checked++;
    }
    assert_int_equal(checked, 26);
    assert_int_equal(outside, 1);
    cJSON_Delete(root);
    nm_model_free(m);
}

// the stiffness range of an axial target (test, column) in the targets file
static void axial_target(const cJSON *root, const char *test, const char *column, double *lo, double *hi)
{
    const cJSON *t;
    *lo = *hi = NAN;
    cJSON_ArrayForEach(t, cJSON_GetObjectItem(root, "axial"))
    {
        const cJSON *tt = cJSON_GetObjectItem(t, "test"), *tc = cJSON_GetObjectItem(t, "column");
        if (cJSON_IsString(tt) && cJSON_IsString(tc) && !strcmp(tt->valuestring, test) &&
            !strcmp(tc->valuestring, column)) {
            *lo = num(t, "stiffness_lower_N_per_mm");
            *hi = num(t, "stiffness_upper_N_per_mm");
        }
    }
}

/* the whole spine (T1 fixed, the head moved along z) in tension within TIP2004's 48-51 N/mm; the
 * C1-C7 column of seed 001's compression test (C7 fixed, C1 moved along C7's axis) reported against
 * its 500-555 N/mm (outside: neckmodel/README.md), stiffer than the whole spine, which has two
 * more joints, the soft upper cervical ones among them */
static void test_axial_stiffness_tension_in_corridor_compression_reported(void **state)
{
    (void)state;
    nm_model *m;
    nm_error err;
    nm_assert_ok(nm_model_load("neckmodel/male50.json", &m, &err), &err);
    cJSON *root = load_targets();
    double d[2] = {1.0, -1.0}, f[2], fc;
    nm_assert_ok(nm_fsu_axial(m, &d[0], 1, &f[0], &err), &err);
    nm_assert_ok(nm_fsu_axial(m, &d[1], 1, &f[1], &err), &err);
    nm_fsu_column c17 = {1, 7, {0, 0, 0}};
    nm_fsu_vertebra_axis(m, 1, c17.axis);
    nm_assert_ok(nm_fsu_column_axial(m, &c17, &d[0], 1, &fc, &err), &err);
    double tlo, thi, clo, chi;
    axial_target(root, "tension", "T1-head", &tlo, &thi);
    axial_target(root, "compression", "C1-C7", &clo, &chi);
    print_message("whole spine: tension %.1f N/mm (experiment %.0f-%.0f), compression %.1f N/mm (no "
                  "target); C1-C7 column: compression %.1f N/mm (experiment %.0f-%.0f, not reached)\n",
                  -f[1], tlo, thi, f[0], fc, clo, chi);
    assert_true(tlo == 48.0 && thi == 51.0 && clo == 500.0 && chi == 555.0);
    assert_true(-f[1] >= tlo && -f[1] <= thi);
    assert_true(f[0] > 0 && f[1] < 0); // compression pushes back, tension pulls back
    assert_true(fc > 1.5 * f[0] && fc < clo);
    cJSON_Delete(root);
    nm_model_free(m);
}

// a linear curve through the origin: load = slope x deflection (SI)
static void set_linear(nm_curve *c, double slope)
{
    c->n = 3;
    c->x[0] = -1;
    c->x[1] = 0;
    c->x[2] = 1;
    c->y[0] = -slope;
    c->y[1] = 0;
    c->y[2] = slope;
    nm_curve_prepare(c);
}

/* two joints with the same linear stiffness k in every translation (isotropic) and stiff in
 * rotation, no ligaments: in series, k / 2 along any axis */
static void test_column_of_two_joints_is_their_series_stiffness(void **state)
{
    (void)state;
    nm_model *m;
    nm_error err;
    nm_assert_ok(nm_model_load("neckmodel/male50.json", &m, &err), &err);
    m->nlig = 0;
    for (int j = 2; j <= 3; j++) // C5-C6 and C4-C5: C6 fixed, C5 free, C4 held
        for (int k = 0; k < 6; k++)
            set_linear(&m->joint[j].curve[k], k < 3 ? 1e6 : 1e5); // N/m (1000 N/mm), N m/rad
    nm_fsu_column col = {2, 4, {0, 0, 0}};
    nm_fsu_vertebra_axis(m, 3, col.axis); // C5's axis
    double d = 0.5, f;
    nm_assert_ok(nm_fsu_column_axial(m, &col, &d, 1, &f, &err), &err);
    nm_assert_near(f / d, 500.0, 1.0); // N/mm: two 1000 N/mm joints in series
    nm_model_free(m);
}

// C7's axis is the line between the C7-T1 and C6-C7 centres, pointing down: the C7-T1 joint's z'
static void test_vertebra_axis_of_c7_is_the_c7_t1_joint_axis(void **state)
{
    (void)state;
    nm_model *m;
    nm_error err;
    nm_assert_ok(nm_model_load("neckmodel/male50.json", &m, &err), &err);
    double a[3];
    nm_fsu_vertebra_axis(m, 1, a);
    double t = m->joint[0].tilt;
    nm_assert_near(a[0], sin(t), 1e-6);
    nm_assert_near(a[1], 0.0, 1e-12);
    nm_assert_near(a[2], cos(t), 1e-6);
    assert_true(a[0] < -0.3); // the lordosis: C7 leans forward by about 20 deg
    nm_model_free(m);
}

// a pure moment at a level with no ligaments and a known linear joint gives theta = M / k
static void test_fsu_single_joint_matches_its_curve(void **state)
{
    (void)state;
    nm_model *m;
    nm_error err;
    nm_assert_ok(nm_model_load("neckmodel/male50.json", &m, &err), &err);
    m->nlig = 0; // the joint alone
    nm_joint *j = &m->joint[3];
    for (int k = 3; k < 6; k++)
        set_linear(&j->curve[k], 20.0); // 20 N m/rad
    double mom = 1.0, rot;
    nm_assert_ok(nm_fsu_run(m, j->name, NM_FSU_FLEXION, &mom, 1, &rot, &err), &err);
    // the joint frame is tilted about y only, so flexion stays about y: 1/20 rad
    nm_assert_near(rot, 1.0 / 20.0 * 180 / 3.14159265358979323846, 0.02);
    nm_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fsu_flexion_extension_within_corridors),
        cmocka_unit_test(test_axial_stiffness_tension_in_corridor_compression_reported),
        cmocka_unit_test(test_column_of_two_joints_is_their_series_stiffness),
        cmocka_unit_test(test_vertebra_axis_of_c7_is_the_c7_t1_joint_axis),
        cmocka_unit_test(test_fsu_single_joint_matches_its_curve),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
