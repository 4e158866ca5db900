/* model: the male50 deck loads with the sourced numbers, its geometry holds what the deck builder
 * promises, every number is traceable, every validation error names its element and field, and
 * the curve interpolant and the checksum behave. Tests run from the repository root. */
#include <cjson/cJSON.h>
#include <math.h>

#include "neckmon/model.h"
#include "nm_test.h"

/* internal to src/model/model.c (not in the public header) */
void nm_model_sha256_hex(const void *data, size_t n, char hex[65]);
void nm_model_sha256_hex_portable(const void *data, size_t n, char hex[65]);
int nm_model_sha256_file(const char *path, char hex[65]);

#define DECK "neckmodel/male50.json"
#define SMALL "fuzz/corpus/model/small.json"

static nm_model *load_male50(void)
{
    nm_model *m = NULL;
    nm_error err;
    nm_assert_ok(nm_model_load(DECK, &m, &err), &err);
    assert_non_null(m);
    return m;
}

static const nm_ligament *lig_named(const nm_model *m, const char *name)
{
    for (int i = 0; i < m->nlig; i++)
        if (strcmp(m->lig[i].name, name) == 0)
            return &m->lig[i];
    fail_msg("no ligament '%s'", name);
    return NULL;
}

static const nm_joint *joint_named(const nm_model *m, const char *name)
{
    for (int j = 0; j < NM_NJOINT; j++)
        if (strcmp(m->joint[j].name, name) == 0)
            return &m->joint[j];
    fail_msg("no joint '%s'", name);
    return NULL;
}

// world position of a point given in a body frame (frames parallel to the world at neutral)
static void world(const nm_model *m, int body, const double p[3], double out[3])
{
    for (int i = 0; i < 3; i++)
        out[i] = m->body[body].com0[i] + p[i];
}

// a ligament's midpoint in its joint frame (x' anterior along the disc, y' right, z' down)
static void mid_in_joint(const nm_model *m, const nm_ligament *l, const nm_joint *jt, double q[3])
{
    double a[3], b[3], c[3];
    world(m, l->body_a, l->pa, a);
    world(m, l->body_b, l->pb, b);
    world(m, jt->lower, jt->centre_lower, c);
    double r[3];
    for (int i = 0; i < 3; i++)
        r[i] = 0.5 * (a[i] + b[i]) - c[i];
    double ct = cos(jt->tilt), st = sin(jt->tilt);
    q[0] = ct * r[0] - st * r[2];
    q[1] = r[1];
    q[2] = st * r[0] + ct * r[2];
}

/* ================================================================ the male50 deck */

// 9 bodies in chain order with the Table S1 masses, the head 4.30 kg, T1 prescribed
static void test_male50_bodies_are_table_s1(void **state)
{
    (void)state;
    nm_model *m = load_male50();
    static const char *names[NM_NBODY] = {"T1", "C7", "C6", "C5", "C4", "C3", "C2", "C1", "head"};
    static const double mass[NM_NBODY] = {60.0, 0.400, 0.226, 0.269, 0.205, 0.156, 0.156, 0.156,
                                          4.30};
    for (int b = 0; b < NM_NBODY; b++) {
        assert_string_equal(m->body[b].name, names[b]);
        nm_assert_near(m->body[b].mass, mass[b], 1e-12);
        assert_int_equal(nm_model_body(m, names[b]), b);
    }
    nm_assert_near(m->body[NM_BODY_HEAD].mass, 4.30, 1e-12);
    nm_assert_near(m->body[NM_BODY_HEAD].inertia[0], 207.3e-4, 1e-12); /* about AP (x) */
    nm_assert_near(m->body[NM_BODY_HEAD].inertia[1], 226.1e-4, 1e-12); /* about LR (y) */
    nm_assert_near(m->body[NM_BODY_HEAD].inertia[2], 150.0e-4, 1e-12); /* about SI (z) */
    nm_assert_near(m->body[1].inertia[0], 21.0e-4, 1e-12);             /* C7 Ixx */
    nm_assert_near(m->body[3].inertia[2], 14.0e-4, 1e-12);             /* C5 Izz */
    assert_true(m->body[NM_BODY_T1].prescribed);
    for (int b = 1; b < NM_NBODY; b++)
        assert_false(m->body[b].prescribed);
    assert_int_equal(nm_model_body(m, "C9"), -1);
    nm_assert_near(m->gravity[2], 9.80665, 1e-12);
    nm_assert_near(m->gravity[0], 0.0, 0.0);
    nm_model_free(m);
}

// the head CoM sits 17.3 mm anterior and 63.0 mm superior of the C0-C1 centre (HYOID)
static void test_head_com_from_the_condyles(void **state)
{
    (void)state;
    nm_model *m = load_male50();
    const nm_joint *oc = joint_named(m, "C0-C1");
    assert_int_equal(oc->lower, 7);
    assert_int_equal(oc->upper, NM_BODY_HEAD);
    double c_lo[3], c_up[3];
    world(m, oc->lower, oc->centre_lower, c_lo);
    world(m, oc->upper, oc->centre_upper, c_up);
    for (int i = 0; i < 3; i++)
        nm_assert_near(c_lo[i], c_up[i], 1e-12);
    const double *h = m->body[NM_BODY_HEAD].com0;
    nm_assert_near(h[0] - c_up[0], 17.3e-3, 1e-9);
    nm_assert_near(h[1] - c_up[1], 0.0, 1e-9);
    nm_assert_near(h[2] - c_up[2], -63.0e-3, 1e-9); /* z down: superior is negative */
    nm_assert_near(m->condyle_head[0], -17.3e-3, 1e-9);
    nm_assert_near(m->condyle_head[2], 63.0e-3, 1e-9);
    /* world origin at the C7-T1 centre */
    const nm_joint *ct = joint_named(m, "C7-T1");
    double o[3];
    world(m, ct->lower, ct->centre_lower, o);
    for (int i = 0; i < 3; i++)
        nm_assert_near(o[i], 0.0, 1e-12);
    nm_model_free(m);
}

// 10 elements at each of C2-T1 (60), 6 at C1-C2, 5 at C0-C1, 4 from C2 to the skull: 75
static void test_ligament_count_per_type(void **state)
{
    (void)state;
    nm_model *m = load_male50();
    assert_int_equal(m->nlig, 75);
    int count[NM_LIG_NTYPES] = {0};
    for (int i = 0; i < m->nlig; i++)
        count[m->lig[i].type]++;
    static const int want[NM_LIG_NTYPES] = {
        [NM_LIG_ALL] = 6,  [NM_LIG_PLL] = 6,  [NM_LIG_LF] = 12,  [NM_LIG_CL] = 16,
        [NM_LIG_ISL] = 6,  [NM_LIG_LN] = 8,   [NM_LIG_AF] = 12,  [NM_LIG_AAOM] = 1,
        [NM_LIG_PAOM] = 1, [NM_LIG_AAAM] = 1, [NM_LIG_PAAM] = 1, [NM_LIG_TL] = 1,
        [NM_LIG_ALAR] = 2, [NM_LIG_APICAL] = 1, [NM_LIG_TM] = 1};
    for (int t = 0; t < NM_LIG_NTYPES; t++)
        if (count[t] != want[t])
            fail_msg("%d %s elements, expected %d", count[t], nm_ligament_type_name(t), want[t]);
    /* the C0-C2 ligaments cross from C2 to the skull */
    const nm_ligament *alar = lig_named(m, "C0-C2 ALAR L");
    assert_int_equal(alar->body_a, nm_model_body(m, "C2"));
    assert_int_equal(alar->body_b, NM_BODY_HEAD);
    assert_string_equal(alar->level, "C0-C2");
    assert_int_equal(alar->side, 'L');
    nm_model_free(m);
}

// Table S2/S3 numbers read back in SI
static void test_table_s2_s3_values_read_back(void **state)
{
    (void)state;
    nm_model *m = load_male50();
    const nm_ligament *cl = lig_named(m, "C5-C6 CL L");
    nm_assert_near(cl->l0, 3.839e-3, 1e-12);
    nm_assert_near(cl->area, 47.19e-6, 1e-15);
    nm_assert_near(cl->E_lin, 1.53e6, 1e-6);
    nm_assert_near(cl->E_toe, 0.77e6, 1e-6);
    nm_assert_near(cl->e_toe, 0.17, 1e-12);
    nm_assert_near(cl->m_rate, 1.23, 1e-12);
    nm_assert_near(cl->v_ref, 0.010, 1e-15);
    const nm_ligament *all = lig_named(m, "C7-T1 ALL");
    nm_assert_near(all->l0, 4.085e-3, 1e-12);
    nm_assert_near(all->area, 12.3e-6, 1e-15);
    nm_assert_near(all->E_toe, 4.26e6, 1e-6);
    const nm_ligament *tl = lig_named(m, "C1-C2 TL");
    nm_assert_near(tl->l0, 20.309e-3, 1e-12);
    nm_assert_near(tl->E_lin, 53.83e6, 1e-6);
    nm_assert_near(tl->e_toe, 0.11, 1e-12);
    const nm_ligament *tm = lig_named(m, "C0-C2 TM");
    nm_assert_near(tm->l0, 18.520e-3, 1e-12);
    nm_assert_near(tm->area, 32.32e-6, 1e-15);
    nm_assert_near(tm->m_rate, 1.75, 1e-12);
    const nm_ligament *ln = lig_named(m, "C0-C1 LN");
    nm_assert_near(ln->l0, 40.050e-3, 1e-12);
    const nm_ligament *af = lig_named(m, "C2-C3 AF R");
    nm_assert_near(af->area, 20.0e-6, 1e-15);
    nm_assert_near(af->E_lin, 50e6, 1e-6);
    nm_model_free(m);
}

// failure zone: Table 4 of seed 004 for ALL/PLL/LF, capsule 35 % / 103.6 %, order toe < trauma < fail
static void test_failure_zone_strains(void **state)
{
    (void)state;
    nm_model *m = load_male50();
    nm_assert_near(lig_named(m, "C4-C5 ALL")->e_fail, 0.80, 1e-12);
    nm_assert_near(lig_named(m, "C4-C5 PLL")->e_fail, 0.77, 1e-12);
    nm_assert_near(lig_named(m, "C4-C5 LF R")->e_fail, 1.00, 1e-12);
    nm_assert_near(lig_named(m, "C4-C5 CL R")->e_trauma, 0.35, 1e-12);
    nm_assert_near(lig_named(m, "C4-C5 CL R")->e_fail, 1.036, 1e-12);
    /* ALL: end of the Mattucci linear region 2.7 mm over the C4-C5 l0 4.268 mm */
    nm_assert_near(lig_named(m, "C4-C5 ALL")->e_trauma, 2.7 / 4.268, 1e-4);
    /* C0-C1 capsule: midpoint of 9.3-11.4 mm over l0 19.088 mm */
    nm_assert_near(lig_named(m, "C0-C1 CL L")->e_fail, 10.35 / 19.088, 1e-4);
    for (int i = 0; i < m->nlig; i++) {
        const nm_ligament *l = &m->lig[i];
        if (!(l->e_toe < l->e_trauma && l->e_trauma < l->e_fail))
            fail_msg("%s: e_toe %g e_trauma %g e_fail %g", l->name, l->e_toe, l->e_trauma,
                     l->e_fail);
    }
    nm_model_free(m);
}

// every element's neutral length is l0 (1 + prestrain), and the deck's pre-strain is zero
static void test_neutral_length_is_rest_length(void **state)
{
    (void)state;
    nm_model *m = load_male50();
    for (int i = 0; i < m->nlig; i++) {
        const nm_ligament *l = &m->lig[i];
        double a[3], b[3];
        world(m, l->body_a, l->pa, a);
        world(m, l->body_b, l->pb, b);
        double len = sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) +
                          (b[2] - a[2]) * (b[2] - a[2]));
        if (fabs(len - l->l0 * (1.0 + l->prestrain)) > 1e-6 * l->l0)
            fail_msg("%s: neutral length %.9g m, l0 (1 + prestrain) %.9g m", l->name, len,
                     l->l0 * (1.0 + l->prestrain));
        if (fabs(l->prestrain) > 1e-4)
            fail_msg("%s: prestrain %g, the deck places every element at its rest length", l->name,
                     l->prestrain);
    }
    nm_model_free(m);
}

// anterior/posterior placement about each joint centre, and left/right sides
static void test_moment_arm_signs(void **state)
{
    (void)state;
    nm_model *m = load_male50();
    for (int i = 0; i < m->nlig; i++) {
        const nm_ligament *l = &m->lig[i];
        const char *jn = strcmp(l->level, "C0-C2") == 0 ? "C1-C2" : l->level;
        double q[3];
        mid_in_joint(m, l, joint_named(m, jn), q);
        switch (l->type) {
        case NM_LIG_ALL: case NM_LIG_AF: case NM_LIG_AAOM: case NM_LIG_AAAM:
            if (!(q[0] > 5e-3))
                fail_msg("%s: x' = %g m, expected anterior of the joint centre", l->name, q[0]);
            break;
        case NM_LIG_LF: case NM_LIG_ISL: case NM_LIG_LN: case NM_LIG_PAOM: case NM_LIG_PAAM:
        case NM_LIG_TM: case NM_LIG_TL:
            if (!(q[0] < -5e-3))
                fail_msg("%s: x' = %g m, expected posterior of the joint centre", l->name, q[0]);
            break;
        default:
            break;
        }
        if (l->side == 'L' && l->type != NM_LIG_AF && !(q[1] < -2e-3))
            fail_msg("%s: y' = %g m, expected on the left (y < 0)", l->name, q[1]);
        if (l->side == 'R' && l->type != NM_LIG_AF && !(q[1] > 2e-3))
            fail_msg("%s: y' = %g m, expected on the right (y > 0)", l->name, q[1]);
        if (l->side == 'M' && fabs(q[1]) > 1e-9)
            fail_msg("%s: y' = %g m, expected on the midline", l->name, q[1]);
    }
    /* at every lower level: ALL in front of PLL in front of the canal (LF), ISL behind LF, LN behind ISL */
    static const char *levels[] = {"C7-T1", "C6-C7", "C5-C6", "C4-C5", "C3-C4", "C2-C3"};
    for (size_t k = 0; k < sizeof levels / sizeof levels[0]; k++) {
        const nm_joint *jt = joint_named(m, levels[k]);
        char name[40];
        double all[3], pll[3], lf[3], isl[3], ln[3], cl[3], af[3];
        snprintf(name, sizeof name, "%s ALL", levels[k]);
        mid_in_joint(m, lig_named(m, name), jt, all);
        snprintf(name, sizeof name, "%s PLL", levels[k]);
        mid_in_joint(m, lig_named(m, name), jt, pll);
        snprintf(name, sizeof name, "%s LF R", levels[k]);
        mid_in_joint(m, lig_named(m, name), jt, lf);
        snprintf(name, sizeof name, "%s ISL", levels[k]);
        mid_in_joint(m, lig_named(m, name), jt, isl);
        snprintf(name, sizeof name, "%s LN", levels[k]);
        mid_in_joint(m, lig_named(m, name), jt, ln);
        snprintf(name, sizeof name, "%s CL R", levels[k]);
        mid_in_joint(m, lig_named(m, name), jt, cl);
        snprintf(name, sizeof name, "%s AF R", levels[k]);
        mid_in_joint(m, lig_named(m, name), jt, af);
        assert_true(all[0] > pll[0]);
        nm_assert_near(all[0] - pll[0], 15.175e-3, 1e-6); /* body depth, EJA2020 */
        assert_true(pll[0] > lf[0]);
        nm_assert_near(pll[0] - lf[0], 12.33e-3, 1e-6);   /* canal AP, EJA2020 */
        assert_true(lf[0] > isl[0] && isl[0] > ln[0]);
        assert_true(cl[1] > lf[1]);                       /* capsules lateral of the laminae */
        assert_true(af[0] < all[0] && af[0] > 0.0);
    }
    nm_model_free(m);
}

/* the annulus pair crosses on the midline and spans the disc height the ALL spans at its level
 * (24-28 deg from the disc plane: seed 002's "60-65 deg" is from the disc axis, seed 000: 30 deg) */
static void test_annulus_fibres_span_the_anterior_disc_height(void **state)
{
    (void)state;
    nm_model *m = load_male50();
    for (int i = 0; i < m->nlig; i++) {
        const nm_ligament *l = &m->lig[i];
        if (l->type != NM_LIG_AF)
            continue;
        const nm_joint *jt = joint_named(m, l->level);
        double a[3], b[3], d[3];
        world(m, l->body_a, l->pa, a);
        world(m, l->body_b, l->pb, b);
        for (int k = 0; k < 3; k++)
            d[k] = b[k] - a[k];
        double ct = cos(jt->tilt), st = sin(jt->tilt);
        double dz = st * d[0] + ct * d[2]; /* along the joint z' axis */
        double len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        char all[40];
        snprintf(all, sizeof all, "%s ALL", l->level);
        nm_assert_near(-dz, lig_named(m, all)->l0, 1e-6); /* positions rounded to 0.1 um */
        nm_assert_near(len, l->l0, 1e-6);
        assert_true(l->side == 'R' ? d[1] > 0.0 : d[1] < 0.0);
        double q[3];
        mid_in_joint(m, l, jt, q);
        nm_assert_near(q[1], 0.0, 1e-9);
    }
    nm_model_free(m);
}

// joint curves: through the origin, restoring, in SI; damping from the HYOID bushings
static void test_joint_curves_and_damping(void **state)
{
    (void)state;
    nm_model *m = load_male50();
    for (int j = 0; j < NM_NJOINT; j++)
        for (int k = 0; k < 6; k++) {
            const nm_curve *c = &m->joint[j].curve[k];
            nm_assert_near(nm_curve_eval(c, 0.0, NULL), 0.0, 1e-9);
            assert_true(nm_curve_eval(c, c->x[c->n - 1], NULL) > 0.0);
            assert_true(nm_curve_eval(c, c->x[0], NULL) < 0.0);
            assert_true(c->n >= 3 && c->n <= NM_CURVE_MAX);
        }
    const nm_joint *j56 = joint_named(m, "C5-C6");
    assert_int_equal(j56->lower, 2);
    assert_int_equal(j56->upper, 3);
    /* compression: 8 x 527.5 N/mm = 4.22e6 N/m, +z = compression */
    double f1 = nm_curve_eval(&j56->curve[2], 1.0e-3, NULL);
    nm_assert_near(f1, 4220.0, 1e-3);
    nm_assert_near((nm_curve_eval(&j56->curve[2], 1.5e-3, NULL) - f1) / 0.5e-3, 4.22e6, 4.22e3);
    /* AP shear estimate: 100 N at 1 mm */
    nm_assert_near(nm_curve_eval(&j56->curve[0], 1.0e-3, NULL), 100.0, 1e-9);
    /* rotations in rad: the extension curve's last point lies below 0.2 rad */
    assert_true(j56->curve[4].x[j56->curve[4].n - 1] < 0.2);
    nm_assert_near(j56->damping[4], 2.75, 1e-12); /* flexion-extension, HYOID C6_C5 */
    nm_assert_near(j56->damping[5], 1.375, 1e-12);
    nm_assert_near(joint_named(m, "C0-C1")->damping[4], 0.78, 1e-12);
    /* tilt of C7-T1 from the HYOID lordosis, negative (anterior edge of the disc lower) */
    assert_true(joint_named(m, "C7-T1")->tilt < -0.2);
    nm_model_free(m);
}

// the checksum is the SHA-256 of the file text
static void test_checksum_is_of_the_file(void **state)
{
    (void)state;
    nm_model *m = load_male50();
    char *text = NULL;
    size_t len = 0;
    nm_error err;
    nm_assert_ok(nm_read_file(DECK, (size_t)1 << 26, &text, &len, &err), &err);
    char hex[65];
    nm_model_sha256_hex(text, len, hex);
    assert_string_equal(m->sha256, hex);
    assert_int_equal(strlen(m->sha256), 64);
    assert_string_equal(m->path, DECK);
    assert_string_equal(m->name, "male50");
    free(text);
    nm_model_free(m);
}

// a file's checksum read a few pages at a time is the checksum of its text, at every length
// around the 64-byte blocks and the 16 KiB reads
static void test_checksum_of_a_file_read_in_pieces(void **state)
{
    (void)state;
    static const size_t len[] = {0, 1, 55, 56, 63, 64, 65, 119, 120, 16383, 16384, 16385,
                                 32768, 32831, 100000};
    char path[] = "/tmp/nm_sha_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    unsigned char *buf = malloc(100000);
    assert_non_null(buf);
    for (size_t i = 0; i < 100000; i++)
        buf[i] = (unsigned char)(i * 2654435761u >> 13);
    for (size_t i = 0; i < sizeof len / sizeof *len; i++) {
        FILE *f = fopen(path, "wb");
        assert_non_null(f);
        assert_int_equal(fwrite(buf, 1, len[i], f), len[i]);
        fclose(f);
        char whole[65], pieces[65];
        nm_model_sha256_hex(buf, len[i], whole);
        assert_int_equal(nm_model_sha256_file(path, pieces), 1);
        assert_string_equal(pieces, whole);
    }
    char empty[65];
    nm_model_sha256_hex("", 0, empty); // the digest of nothing (FIPS 180-4 example)
    assert_string_equal(empty, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    assert_int_equal(nm_model_sha256_file("/nonexistent/deck.json", empty), 0);
    unlink(path);
    free(buf);
}

/* ================================================================ traceability */

static char used_keys[64][64];
static int n_used_keys;

// the keys of a "source" string, each in "sources"; remembers which keys are cited
static void check_source_keys(const cJSON *sources, const char *src, const char *where)
{
    char buf[512];
    snprintf(buf, sizeof buf, "%s", src);
    int n = 0;
    for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
        while (*tok == ' ')
            tok++;
        char *e = tok + strlen(tok);
        while (e > tok && e[-1] == ' ')
            *--e = '\0';
        if (!cJSON_GetObjectItemCaseSensitive(sources, tok))
            fail_msg("%s: source key '%s' is not in 'sources'", where, tok);
        int k = 0;
        while (k < n_used_keys && strcmp(used_keys[k], tok) != 0)
            k++;
        if (k == n_used_keys && n_used_keys < 64)
            snprintf(used_keys[n_used_keys++], sizeof used_keys[0], "%s", tok);
        n++;
    }
    if (n == 0)
        fail_msg("%s: empty source", where);
}

// walk the JSON: every number needs an enclosing object with a resolvable "source"
static int walk_numbers(const cJSON *node, const cJSON *sources, const char *src, char *path,
                        size_t cap)
{
    int count = 0;
    if (cJSON_IsNumber(node)) {
        if (!src)
            fail_msg("%s: a number without a source", path);
        check_source_keys(sources, src, path);
        return 1;
    }
    if (cJSON_IsObject(node)) {
        const cJSON *s = cJSON_GetObjectItemCaseSensitive(node, "source");
        if (cJSON_IsString(s))
            src = s->valuestring;
        const cJSON *est = cJSON_GetObjectItemCaseSensitive(node, "estimated");
        if (cJSON_IsTrue(est)) {
            const cJSON *why = cJSON_GetObjectItemCaseSensitive(node, "reason");
            if (!cJSON_IsString(why) || strlen(why->valuestring) < 10)
                fail_msg("%s: estimated without a reason", path);
        }
        const cJSON *fs = cJSON_GetObjectItemCaseSensitive(node, "field_sources");
        for (const cJSON *f = fs ? fs->child : NULL; f; f = f->next)
            check_source_keys(sources, f->valuestring, path);
    }
    size_t len = strlen(path);
    int i = 0;
    for (const cJSON *c = node->child; c; c = c->next, i++) {
        if (c->string && strcmp(c->string, "sources") == 0)
            continue;
        if (c->string)
            snprintf(path + len, cap - len, ".%s", c->string);
        else
            snprintf(path + len, cap - len, "[%d]", i);
        count += walk_numbers(c, sources, src, path, cap);
        path[len] = '\0';
    }
    return count;
}

static void test_every_number_has_a_source(void **state)
{
    (void)state;
    char *text = NULL;
    size_t len = 0;
    nm_error err;
    nm_assert_ok(nm_read_file(DECK, (size_t)1 << 26, &text, &len, &err), &err);
    cJSON *root = cJSON_ParseWithLength(text, len);
    assert_non_null(root);
    const cJSON *sources = cJSON_GetObjectItemCaseSensitive(root, "sources");
    assert_true(cJSON_IsObject(sources));
    char path[512] = "deck";
    int n = walk_numbers(root, sources, NULL, path, sizeof path);
    assert_true(n > 3500); /* bodies, joint curves and 75 ligaments: about 4000 numbers */
    /* every source listed is cited somewhere and is a full citation */
    for (const cJSON *s = sources->child; s; s = s->next) {
        assert_true(cJSON_IsString(s));
        if (strlen(s->valuestring) < 40)
            fail_msg("source %s: '%s' is not a full citation", s->string, s->valuestring);
        int k = 0;
        while (k < n_used_keys && strcmp(used_keys[k], s->string) != 0)
            k++;
        if (k == n_used_keys)
            fail_msg("source %s is listed but no number cites it", s->string);
    }
    cJSON_Delete(root);
    free(text);
}

/* ================================================================ validation errors */

static char *small_text;

static int setup_small(void **state)
{
    (void)state;
    size_t len;
    nm_error err;
    if (nm_read_file(SMALL, (size_t)1 << 20, &small_text, &len, &err) != NM_OK)
        return -1;
    return 0;
}

static int teardown_small(void **state)
{
    (void)state;
    free(small_text);
    small_text = NULL;
    return 0;
}

static cJSON *array_named(cJSON *root, const char *arr, const char *name)
{
    cJSON *a = cJSON_GetObjectItemCaseSensitive(root, arr);
    for (cJSON *o = a ? a->child : NULL; o; o = o->next) {
        const cJSON *n = cJSON_GetObjectItemCaseSensitive(o, "name");
        if (cJSON_IsString(n) && strcmp(n->valuestring, name) == 0)
            return o;
    }
    fail_msg("no %s '%s' in the small deck", arr, name);
    return NULL;
}

static void set_num(cJSON *o, const char *key, double v)
{
    cJSON *it = cJSON_GetObjectItemCaseSensitive(o, key);
    if (it)
        cJSON_SetNumberValue(it, v);
    else
        cJSON_AddNumberToObject(o, key, v);
}

static void set_str(cJSON *o, const char *key, const char *v)
{
    cJSON_DeleteItemFromObjectCaseSensitive(o, key);
    cJSON_AddStringToObject(o, key, v);
}

static cJSON *curve_of(cJSON *root, const char *joint, const char *key)
{
    cJSON *j = array_named(root, "joints", joint);
    return cJSON_GetObjectItemCaseSensitive(cJSON_GetObjectItemCaseSensitive(j, "curves"), key);
}

typedef void (*mutator)(cJSON *root);

// parse the mutated small deck; expect NM_ERR_INPUT naming the element and the field
static void expect_error(mutator mut, const char *replace_from, const char *replace_to,
                         const char *element, const char *field)
{
    cJSON *root = cJSON_Parse(small_text);
    assert_non_null(root);
    if (mut)
        mut(root);
    char *text = cJSON_Print(root);
    cJSON_Delete(root);
    if (replace_from) {
        char *p = strstr(text, replace_from);
        assert_non_null(p);
        size_t a = (size_t)(p - text), lf = strlen(replace_from), lt = strlen(replace_to);
        char *t2 = malloc(strlen(text) - lf + lt + 1);
        memcpy(t2, text, a);
        memcpy(t2 + a, replace_to, lt);
        strcpy(t2 + a + lt, p + lf);
        free(text);
        text = t2;
    }
    nm_model *m = (nm_model *)1;
    nm_error err;
    nm_error_clear(&err);
    nm_status st = nm_model_parse(text, strlen(text), "mutated.json", &m, &err);
    free(text);
    char msg[2048];
    nm_error_format(&err, msg, sizeof msg);
    if (st != NM_ERR_INPUT)
        fail_msg("expected NM_ERR_INPUT for %s / %s, got %d (%s)", element, field, (int)st, msg);
    assert_null(m);
    assert_int_equal(err.status, NM_ERR_INPUT);
    if (!strstr(msg, element) || !strstr(msg, field) || !strstr(msg, "mutated.json"))
        fail_msg("message '%s' does not name '%s' and '%s'", msg, element, field);
}

static void m_neg_mass(cJSON *r) { set_num(array_named(r, "bodies", "C5"), "mass", -0.2); }
static void m_zero_inertia(cJSON *r)
{
    cJSON *in = cJSON_GetObjectItemCaseSensitive(array_named(r, "bodies", "C5"), "inertia");
    cJSON_SetNumberValue(cJSON_GetArrayItem(in, 1), 0.0);
}
static void m_inf_mass(cJSON *r) { set_num(array_named(r, "bodies", "C5"), "mass", 123456.5); }
static void m_unknown_body(cJSON *r) { set_str(array_named(r, "bodies", "C5"), "name", "C9"); }
static void m_dup_body(cJSON *r) { set_str(array_named(r, "bodies", "C4"), "name", "C5"); }
static void m_missing_body(cJSON *r)
{
    cJSON *a = cJSON_GetObjectItemCaseSensitive(r, "bodies");
    cJSON_DeleteItemFromArray(a, 3);
}
static void m_mass_string(cJSON *r) { set_str(array_named(r, "bodies", "C5"), "mass", "heavy"); }
static void m_t1_free(cJSON *r)
{
    cJSON *b = array_named(r, "bodies", "T1");
    cJSON_ReplaceItemInObjectCaseSensitive(b, "prescribed", cJSON_CreateFalse());
}
static void m_unknown_source(cJSON *r) { set_str(array_named(r, "bodies", "C3"), "source", "NOPE"); }
static void m_no_reason(cJSON *r)
{
    cJSON *b = array_named(r, "bodies", "T1");
    cJSON_DeleteItemFromObjectCaseSensitive(b, "reason");
    cJSON_ReplaceItemInObjectCaseSensitive(b, "estimated", cJSON_CreateTrue());
}
static void m_lig_unknown_lower(cJSON *r) { set_str(array_named(r, "ligaments", "C5-C6 ALL"), "lower", "C9"); }
static void m_lig_wrong_lower(cJSON *r) { set_str(array_named(r, "ligaments", "C5-C6 ALL"), "lower", "C4"); }
static void m_lig_wrong_upper(cJSON *r) { set_str(array_named(r, "ligaments", "C0-C2 ALAR L"), "upper", "C1"); }
static void m_lig_area(cJSON *r) { set_num(array_named(r, "ligaments", "C5-C6 ALL"), "area", -1.0); }
static void m_lig_l0(cJSON *r) { set_num(array_named(r, "ligaments", "C5-C6 ALL"), "l0", 0.0); }
static void m_lig_etoe_mod(cJSON *r) { set_num(array_named(r, "ligaments", "C5-C6 CL L"), "E_toe", 0.0); }
static void m_lig_elin(cJSON *r) { set_num(array_named(r, "ligaments", "C5-C6 CL L"), "E_lin", -2.0); }
static void m_lig_etoe(cJSON *r) { set_num(array_named(r, "ligaments", "C5-C6 CL L"), "e_toe", 120.0); }
static void m_lig_efail(cJSON *r) { set_num(array_named(r, "ligaments", "C5-C6 CL L"), "e_fail", 20.0); }
static void m_lig_long(cJSON *r)
{
    cJSON *l = array_named(r, "ligaments", "C5-C6 ALL");
    cJSON_DeleteItemFromObjectCaseSensitive(l, "prestrain");
    set_num(l, "l0", 4.074 / 1.08); /* neutral length 8 % over l0 */
}
static void m_lig_prestrain_wrong(cJSON *r) { set_num(array_named(r, "ligaments", "C5-C6 ALL"), "prestrain", 10.0); }
static void m_lig_missing_area(cJSON *r)
{
    cJSON_DeleteItemFromObjectCaseSensitive(array_named(r, "ligaments", "C5-C6 CL R"), "area");
}
static void m_lig_dup(cJSON *r) { set_str(array_named(r, "ligaments", "C5-C6 CL R"), "name", "C5-C6 CL L"); }
static void m_lig_side(cJSON *r) { set_str(array_named(r, "ligaments", "C5-C6 CL R"), "side", "X"); }
static void m_lig_level(cJSON *r) { set_str(array_named(r, "ligaments", "C5-C6 CL R"), "level", "C5C6"); }
static void m_lig_type(cJSON *r) { set_str(array_named(r, "ligaments", "C5-C6 CL R"), "type", "XYZ"); }
static void m_lig_a_type(cJSON *r) { set_str(array_named(r, "ligaments", "C0-C1 AAOM"), "a", "here"); }
static void m_curve_x_order(cJSON *r)
{
    cJSON *x = cJSON_GetObjectItemCaseSensitive(curve_of(r, "C5-C6", "ry"), "x");
    cJSON_SetNumberValue(cJSON_GetArrayItem(x, 0), 1.0); /* after 0 comes 0 again... */
}
static void m_curve_one_point(cJSON *r)
{
    cJSON *c = curve_of(r, "C3-C4", "rz");
    cJSON_ReplaceItemInObjectCaseSensitive(c, "x", cJSON_CreateDoubleArray((double[]){0.0}, 1));
    cJSON_ReplaceItemInObjectCaseSensitive(c, "y", cJSON_CreateDoubleArray((double[]){0.0}, 1));
}
static void m_curve_too_many(cJSON *r)
{
    double x[NM_CURVE_MAX + 1], y[NM_CURVE_MAX + 1];
    for (int i = 0; i <= NM_CURVE_MAX; i++)
        x[i] = y[i] = i - NM_CURVE_MAX / 2;
    cJSON *c = curve_of(r, "C3-C4", "rz");
    cJSON_ReplaceItemInObjectCaseSensitive(c, "x", cJSON_CreateDoubleArray(x, NM_CURVE_MAX + 1));
    cJSON_ReplaceItemInObjectCaseSensitive(c, "y", cJSON_CreateDoubleArray(y, NM_CURVE_MAX + 1));
}
static void m_curve_offset(cJSON *r)
{
    cJSON *y = cJSON_GetObjectItemCaseSensitive(curve_of(r, "C2-C3", "x"), "y");
    for (cJSON *v = y->child; v; v = v->next)
        cJSON_SetNumberValue(v, v->valuedouble + 5.0);
}
static void m_curve_decreasing(cJSON *r)
{
    cJSON *y = cJSON_GetObjectItemCaseSensitive(curve_of(r, "C2-C3", "y"), "y");
    cJSON_SetNumberValue(cJSON_GetArrayItem(y, 2), -1.0);
}
static void m_curve_missing(cJSON *r)
{
    cJSON *j = array_named(r, "joints", "C6-C7");
    cJSON_DeleteItemFromObjectCaseSensitive(cJSON_GetObjectItemCaseSensitive(j, "curves"), "rx");
}
static void m_joint_lower(cJSON *r) { set_str(array_named(r, "joints", "C5-C6"), "lower", "C4"); }
static void m_joint_unknown_body(cJSON *r) { set_str(array_named(r, "joints", "C5-C6"), "upper", "C55"); }
static void m_joint_name(cJSON *r) { set_str(array_named(r, "joints", "C5-C6"), "name", "C5-C7"); }
static void m_joint_missing(cJSON *r)
{
    cJSON *a = cJSON_GetObjectItemCaseSensitive(r, "joints");
    cJSON_DeleteItemFromArray(a, 7);
}
static void m_joint_damping(cJSON *r)
{
    cJSON *d = cJSON_GetObjectItemCaseSensitive(array_named(r, "joints", "C2-C3"), "damping");
    cJSON *t = cJSON_GetObjectItemCaseSensitive(d, "rotational");
    cJSON_SetNumberValue(cJSON_GetArrayItem(t, 1), -1.0);
}
static void m_units(cJSON *r)
{
    set_str(cJSON_GetObjectItemCaseSensitive(r, "units"), "length", "furlong");
}
static void m_bodies_type(cJSON *r)
{
    cJSON_ReplaceItemInObjectCaseSensitive(r, "bodies", cJSON_CreateString("none"));
}

static void test_validation_errors_name_element_and_field(void **state)
{
    (void)state;
    /* the unmutated small deck is valid */
    nm_model *m = NULL;
    nm_error err;
    nm_assert_ok(nm_model_parse(small_text, strlen(small_text), SMALL, &m, &err), &err);
    assert_int_equal(m->nlig, 5);
    nm_model_free(m);

    expect_error(m_neg_mass, NULL, NULL, "body 'C5'", "'mass'");
    expect_error(m_zero_inertia, NULL, NULL, "body 'C5'", "'inertia' component 2");
    expect_error(m_inf_mass, "123456.5", "1e999", "body 'C5'", "'mass' is not a finite number");
    expect_error(m_unknown_body, NULL, NULL, "unknown body 'C9'", "'name'");
    expect_error(m_dup_body, NULL, NULL, "body 'C5'", "appears twice");
    expect_error(m_missing_body, NULL, NULL, "body 'C5' is missing", "bodies");
    expect_error(m_mass_string, NULL, NULL, "body 'C5'", "'mass' is a string, expected a number");
    expect_error(m_t1_free, NULL, NULL, "body 'T1'", "'prescribed'");
    expect_error(m_unknown_source, NULL, NULL, "body 'C3'", "'source': key 'NOPE'");
    expect_error(m_no_reason, NULL, NULL, "body 'T1'", "'reason'");
    expect_error(m_lig_unknown_lower, NULL, NULL, "ligament 'C5-C6 ALL'", "'lower': unknown body 'C9'");
    expect_error(m_lig_wrong_lower, NULL, NULL, "ligament 'C5-C6 ALL'", "'lower' is 'C4'");
    expect_error(m_lig_wrong_upper, NULL, NULL, "ligament 'C0-C2 ALAR L'", "'upper' is 'C1'");
    expect_error(m_lig_area, NULL, NULL, "ligament 'C5-C6 ALL'", "'area'");
    expect_error(m_lig_l0, NULL, NULL, "ligament 'C5-C6 ALL'", "'l0'");
    expect_error(m_lig_etoe_mod, NULL, NULL, "ligament 'C5-C6 CL L'", "'E_toe'");
    expect_error(m_lig_elin, NULL, NULL, "ligament 'C5-C6 CL L'", "'E_lin'");
    expect_error(m_lig_etoe, NULL, NULL, "ligament 'C5-C6 CL L'", "'e_toe' is 120 %");
    expect_error(m_lig_efail, NULL, NULL, "ligament 'C5-C6 CL L'", "'e_fail' is 20 %");
    expect_error(m_lig_long, NULL, NULL, "ligament 'C5-C6 ALL'", "8.0 % from field 'l0'");
    expect_error(m_lig_prestrain_wrong, NULL, NULL, "ligament 'C5-C6 ALL'", "'prestrain' is 10 %");
    expect_error(m_lig_missing_area, NULL, NULL, "ligament 'C5-C6 CL R'", "missing field 'area'");
    expect_error(m_lig_dup, NULL, NULL, "ligament 'C5-C6 CL L'", "appears twice");
    expect_error(m_lig_side, NULL, NULL, "ligament 'C5-C6 CL R'", "'side'");
    expect_error(m_lig_level, NULL, NULL, "ligament 'C5-C6 CL R'", "'level'");
    expect_error(m_lig_type, NULL, NULL, "ligament 'C5-C6 CL R'", "'type'");
    expect_error(m_lig_a_type, NULL, NULL, "ligament 'C0-C1 AAOM'", "'a' is a string");
    expect_error(m_curve_x_order, NULL, NULL, "joint 'C5-C6' curve 'ry'", "'x' is not strictly increasing");
    expect_error(m_curve_one_point, NULL, NULL, "joint 'C3-C4' curve 'rz'", "at least 2 points");
    expect_error(m_curve_too_many, NULL, NULL, "joint 'C3-C4' curve 'rz'", "at most 48 points");
    expect_error(m_curve_offset, NULL, NULL, "joint 'C2-C3' curve 'x'", "(0, 0)");
    expect_error(m_curve_decreasing, NULL, NULL, "joint 'C2-C3' curve 'y'", "'y' decreases");
    expect_error(m_curve_missing, NULL, NULL, "joint 'C6-C7'", "curve 'rx'");
    expect_error(m_joint_lower, NULL, NULL, "joint 'C5-C6'", "'lower' is 'C4', expected 'C6'");
    expect_error(m_joint_unknown_body, NULL, NULL, "joint 'C5-C6'", "'upper': unknown body 'C55'");
    expect_error(m_joint_name, NULL, NULL, "unknown joint 'C5-C7'", "'name'");
    expect_error(m_joint_missing, NULL, NULL, "joint 'C0-C1' is missing", "joints");
    expect_error(m_joint_damping, NULL, NULL, "joint 'C2-C3' damping", "'rotational' component 2");
    expect_error(m_units, NULL, NULL, "units", "'length' is 'furlong'");
    expect_error(m_bodies_type, NULL, NULL, "deck", "'bodies' is a string");
}

// a declared pre-strain lets the geometry sit off l0, and is stored as the geometry gives it
static void m_lig_prestrained(cJSON *r)
{
    cJSON *l = array_named(r, "ligaments", "C5-C6 ALL");
    set_num(l, "l0", 4.074 / 1.08);
    set_num(l, "prestrain", 8.0);
}

static void test_declared_prestrain_is_accepted(void **state)
{
    (void)state;
    cJSON *root = cJSON_Parse(small_text);
    m_lig_prestrained(root);
    char *text = cJSON_Print(root);
    cJSON_Delete(root);
    nm_model *m = NULL;
    nm_error err;
    nm_assert_ok(nm_model_parse(text, strlen(text), "prestrained.json", &m, &err), &err);
    const nm_ligament *l = lig_named(m, "C5-C6 ALL");
    nm_assert_near(l->prestrain, 0.08, 1e-4);
    nm_model_free(m);
    free(text);
}

// invalid JSON: the error gives the line
static void test_invalid_json_names_the_line(void **state)
{
    (void)state;
    const char *text = "{\n  \"name\": \"x\",\n  \"units\": {\n    \"length\": mm\n  }\n}\n";
    nm_model *m = NULL;
    nm_error err;
    assert_int_equal(nm_model_parse(text, strlen(text), "broken.json", &m, &err), NM_ERR_INPUT);
    assert_null(m);
    assert_int_equal(err.line, 4);
    assert_string_equal(err.file, "broken.json");
    assert_non_null(strstr(err.msg, "not valid JSON"));
    assert_int_equal(nm_model_parse("[1, 2]", 6, "array.json", &m, &err), NM_ERR_INPUT);
    assert_non_null(strstr(err.msg, "top level is an array"));
    assert_int_equal(nm_model_load("neckmodel/no-such-deck.json", &m, &err), NM_ERR_INPUT);
    assert_null(m);
    nm_model_free(NULL);
}

/* ================================================================ curves */

// through the data points exactly, monotone between them, linear outside with the end slopes
static void check_curve(const nm_curve *c)
{
    for (int i = 0; i < c->n; i++)
        nm_assert_near(nm_curve_eval(c, c->x[i], NULL), c->y[i], 1e-12 * (1.0 + fabs(c->y[i])));
    for (int i = 0; i + 1 < c->n; i++) {
        double prev = c->y[i];
        for (int k = 1; k <= 50; k++) {
            double x = c->x[i] + (c->x[i + 1] - c->x[i]) * k / 50.0;
            double s, y = nm_curve_eval(c, x, &s);
            if (y < prev - 1e-9 * (1.0 + fabs(prev)) || s < -1e-9)
                fail_msg("not monotone at x = %g: %g after %g (slope %g)", x, y, prev, s);
            if (y < fmin(c->y[i], c->y[i + 1]) - 1e-9 || y > fmax(c->y[i], c->y[i + 1]) + 1e-9)
                fail_msg("overshoot at x = %g", x);
            prev = y;
        }
    }
    double s0, s1, sa, sb;
    double x0 = c->x[0], xn = c->x[c->n - 1], h = xn - x0;
    nm_curve_eval(c, x0, &s0);
    nm_curve_eval(c, xn, &s1);
    double ya = nm_curve_eval(c, x0 - h, &sa), yb = nm_curve_eval(c, xn + 2 * h, &sb);
    nm_assert_near(sa, s0, 1e-12 * (1 + fabs(s0)));
    nm_assert_near(sb, s1, 1e-12 * (1 + fabs(s1)));
    nm_assert_near(ya, c->y[0] - h * s0, 1e-9 * (1 + fabs(ya)));
    nm_assert_near(yb, c->y[c->n - 1] + 2 * h * s1, 1e-9 * (1 + fabs(yb)));
}

static void test_curve_eval_interpolates_monotone_and_extends_linearly(void **state)
{
    (void)state;
    nm_curve c = {.n = 6, .x = {-3, -1, 0, 0.5, 2, 5}, .y = {-40, -2, 0, 0.1, 10, 11}};
    check_curve(&c);
    /* slope from a finite difference inside a segment */
    double s, h = 1e-6;
    nm_curve_eval(&c, 1.3, &s);
    nm_assert_near(s, (nm_curve_eval(&c, 1.3 + h, NULL) - nm_curve_eval(&c, 1.3 - h, NULL)) / (2 * h),
                   1e-5);
    /* a flat stretch stays flat: no overshoot of a neutral zone */
    nm_curve flat = {.n = 5, .x = {-2, -1, 0, 1, 2}, .y = {-5, 0, 0, 0, 5}};
    check_curve(&flat);
    nm_assert_near(nm_curve_eval(&flat, 0.5, NULL), 0.0, 1e-15);
    /* two points: a straight line */
    nm_curve line = {.n = 2, .x = {0, 2}, .y = {0, 3}};
    nm_assert_near(nm_curve_eval(&line, 5, &s), 7.5, 1e-12);
    nm_assert_near(s, 1.5, 1e-12);
    /* every curve of the male50 deck; the parser prepared their slopes, and the prepared curve
     * gives what the same curve unprepared (slopes computed per call) gives, to the bit */
    nm_model *m = load_male50();
    for (int j = 0; j < NM_NJOINT; j++)
        for (int k = 0; k < 6; k++) {
            const nm_curve *pc = &m->joint[j].curve[k];
            check_curve(pc);
            assert_int_equal(pc->prepared, 1);
            nm_curve u = *pc;
            u.prepared = 0;
            double lo = pc->x[0], span = pc->x[pc->n - 1] - lo;
            for (int i = -10; i <= 110; i++) {
                double x = lo + span * i / 100.0, sp, su;
                double yp = nm_curve_eval(pc, x, &sp), yu = nm_curve_eval(&u, x, &su);
                assert_true(yp == yu && sp == su);
            }
            /* nm_curve_eval_near gives the same to the bit from any hint: the last interval,
             * a wrong one, one out of range; on the knots themselves too */
            int near = 0, hints[4] = {-7, pc->n / 2, pc->n - 1, 1000};
            for (int i = -10; i <= 110 + pc->n; i++)
                for (int hk = -1; hk < 4; hk++) {
                    double x = i <= 110 ? lo + span * i / 100.0 : pc->x[i - 111];
                    int h = hk < 0 ? near : hints[hk];
                    double sn, s0, y0 = nm_curve_eval(pc, x, &s0);
                    double yn = nm_curve_eval_near(pc, x, &sn, &h);
                    assert_true(yn == y0 && sn == s0);
                    if (hk < 0)
                        near = h;
                }
        }
    nm_model_free(m);
}

/* ================================================================ names and checksum */

static void test_ligament_type_names_round_trip(void **state)
{
    (void)state;
    for (int t = 0; t < NM_LIG_NTYPES; t++)
        assert_int_equal(nm_ligament_type_from_name(nm_ligament_type_name(t)), t);
    assert_string_equal(nm_ligament_type_name(NM_LIG_TL), "TL");
    assert_string_equal(nm_ligament_type_name(NM_LIG_APICAL), "APICAL");
    assert_int_equal(nm_ligament_type_from_name("all"), -1);
    assert_int_equal(nm_ligament_type_from_name(NULL), -1);
    assert_string_equal(nm_ligament_type_name(NM_LIG_NTYPES), "?");
}

/* FIPS 180-2 examples: "abc", the empty string, a two-block message, and 1,000,000 x 'a', by
 * the digest a run uses (the processor's SHA extensions where it has them) and by the portable
 * C alone */
static void test_sha256_known_vectors(void **state)
{
    (void)state;
    char *a = malloc(1000000);
    memset(a, 'a', 1000000);
    const char *two = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
    for (int portable = 0; portable < 2; portable++) {
        void (*sha)(const void *, size_t, char *) =
            portable ? nm_model_sha256_hex_portable : nm_model_sha256_hex;
        char hex[65];
        sha("abc", 3, hex);
        assert_string_equal(hex, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
        sha("", 0, hex);
        assert_string_equal(hex, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
        sha(two, strlen(two), hex);
        assert_string_equal(hex, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
        sha(a, 1000000, hex);
        assert_string_equal(hex, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
    }
    free(a);
}

/* the two digests agree on every length from 0 to 600 bytes (every padding case and block
 * count) of pseudo-random data, and on the deck itself (on a processor without the SHA
 * extensions both are the portable C, and only the vectors above test it) */
static void test_sha256_the_fast_and_portable_digests_agree(void **state)
{
    (void)state;
    unsigned char buf[600];
    unsigned x = 12345;
    for (size_t i = 0; i < sizeof buf; i++) {
        x = x * 1103515245u + 12345u;
        buf[i] = (unsigned char)(x >> 16);
    }
    char h1[65], h2[65];
    for (size_t n = 0; n <= sizeof buf; n++) {
        nm_model_sha256_hex(buf, n, h1);
        nm_model_sha256_hex_portable(buf, n, h2);
        assert_string_equal(h1, h2);
    }
    char *text = NULL;
    size_t len = 0;
    nm_error err;
    nm_assert_ok(nm_read_file(DECK, (size_t)1 << 26, &text, &len, &err), &err);
    nm_model_sha256_hex(text, len, h1);
    nm_model_sha256_hex_portable(text, len, h2);
    assert_string_equal(h1, h2);
    free(text);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_male50_bodies_are_table_s1),
        cmocka_unit_test(test_head_com_from_the_condyles),
        cmocka_unit_test(test_ligament_count_per_type),
        cmocka_unit_test(test_table_s2_s3_values_read_back),
        cmocka_unit_test(test_failure_zone_strains),
        cmocka_unit_test(test_neutral_length_is_rest_length),
        cmocka_unit_test(test_moment_arm_signs),
        cmocka_unit_test(test_annulus_fibres_span_the_anterior_disc_height),
        cmocka_unit_test(test_joint_curves_and_damping),
        cmocka_unit_test(test_checksum_is_of_the_file),
        cmocka_unit_test(test_checksum_of_a_file_read_in_pieces),
        cmocka_unit_test(test_every_number_has_a_source),
        cmocka_unit_test_setup_teardown(test_validation_errors_name_element_and_field, setup_small,
                                        teardown_small),
        cmocka_unit_test_setup_teardown(test_declared_prestrain_is_accepted, setup_small,
                                        teardown_small),
        cmocka_unit_test(test_invalid_json_names_the_line),
        cmocka_unit_test(test_curve_eval_interpolates_monotone_and_extends_linearly),
        cmocka_unit_test(test_ligament_type_names_round_trip),
        cmocka_unit_test(test_sha256_known_vectors),
        cmocka_unit_test(test_sha256_the_fast_and_portable_digests_agree),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
