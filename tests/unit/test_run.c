/* The run record (src/report): head pitch relative to T1 with the SAE sign, ligament peaks,
 * timeseries.h5 read back with the HDF5 C API (shapes, numbers and unit attributes, the
 * criteria's histories and the ligaments' limit crossings), and results.mat read back with
 * libmatio and compared, array by array, with timeseries.h5. The model is
 * neckmodel/male50.json; the states, criteria histories and crossings are made up so every
 * number is known. */
#include <hdf5.h>
#include <hdf5_hl.h>
#include <math.h>
#include <matio.h>
#include <unistd.h>

#include "neckmon/injury.h"
#include "neckmon/model.h"
#include "neckmon/report.h"
#include "nm_test.h"

#define PI 3.14159265358979323846
#define NS 5

typedef struct {
    nm_model *m;
    nm_dyn d;
    nm_run_record rec;
    nm_criteria_result cr;
    nm_injury_result ir;
    char dir[64];
    char path[128];
    char mat[128];
} fixture;

// sample k: T1 pitched by -0.1 k rad (flexion), the head by +0.3 k rad, ligament i strained
// 0.01 (i + 1) sin(k) and joint j loaded by j + k
static void fill_state(fixture *f, int k)
{
    nm_dyn *d = &f->d;
    for (int b = 0; b < NM_NBODY; b++) {
        double a = b == NM_BODY_T1 ? -0.1 * k : b == NM_BODY_HEAD ? 0.3 * k : 0.0;
        d->bs[b].q[0] = cos(a / 2);
        d->bs[b].q[1] = 0;
        d->bs[b].q[2] = sin(a / 2);
        d->bs[b].q[3] = 0;
        for (int i = 0; i < 3; i++) {
            d->bs[b].r[i] = b + 0.1 * i + k;
            d->bs[b].v[i] = -k;
            d->bs[b].w[i] = 0.5 * k;
        }
    }
    for (int i = 0; i < f->m->nlig; i++) {
        d->lig_strain[i] = 0.01 * (i + 1) * sin((double)k);
        d->lig_force[i] = 10.0 * (i + 1) * k;
    }
    for (int j = 0; j < NM_NJOINT; j++)
        for (int i = 0; i < 3; i++) {
            d->joint_force[j][i] = j + k;
            d->joint_moment[j][i] = -(j + k);
        }
}

// the criteria's histories, NS samples from -2 ms at 1 ms: Fz = 100 k N, My_oc = -10 k N m,
// Nij = 0.1 k in mode NCE; no Fx and no Nkm (so absent); NIC = 2 k m^2/s^2 (NaN at k = 0) on
// its own grid of NS - 1 samples at 2 ms, window 2..6 ms
static int fill_criteria(nm_criteria_result *c)
{
    memset(c, 0, sizeof *c);
    snprintf(c->dummy.id, sizeof c->dummy.id, "H3_50M");
    c->h_n = NS;
    c->h_t0 = -0.002;
    c->h_dt = 0.001;
    c->h_fz = calloc(NS, sizeof(double));
    c->h_my_oc = calloc(NS, sizeof(double));
    c->h_nij = calloc(NS, sizeof(double));
    c->h_nij_mode = calloc(NS, sizeof(int));
    c->nij.max.computed = 1;
    c->h_nic_n = NS - 1;
    c->h_nic_t0 = 0.0;
    c->h_nic_dt = 0.002;
    c->h_nic = calloc(NS - 1, sizeof(double));
    c->nic.computed = 1;
    c->nic_window_s[0] = 0.002;
    c->nic_window_s[1] = 0.006;
    if (!c->h_fz || !c->h_my_oc || !c->h_nij || !c->h_nij_mode || !c->h_nic)
        return -1;
    for (int k = 0; k < NS; k++) {
        c->h_fz[k] = 100.0 * k;
        c->h_my_oc[k] = -10.0 * k;
        c->h_nij[k] = 0.1 * k;
        c->h_nij_mode[k] = NM_NIJ_NCE;
        if (k < NS - 1)
            c->h_nic[k] = k == 0 ? NAN : 2.0 * k;
    }
    return 0;
}

// ligament 2 reached its physiological level (strain 0.1) at 1 ms and its sub-catastrophic one
// (strain 0.5) at 2.5 ms; its catastrophic limit is a force of 300 N, never reached. The other
// ligaments have no limits and no crossings
static int fill_injury(nm_injury_result *ir, int nlig)
{
    memset(ir, 0, sizeof *ir);
    ir->nlig = nlig;
    ir->lig = calloc((size_t)nlig, sizeof *ir->lig);
    if (!ir->lig || nlig < 3)
        return -1;
    for (int i = 0; i < nlig; i++) {
        ir->lig[i].limit.e_phys = NAN;
        for (int k = 0; k < NM_INJ_NLEVELS; k++)
            ir->lig[i].t_cross[k] = NAN;
    }
    nm_injury_lig_result *l = &ir->lig[2];
    l->limit.e_phys = 0.1;
    l->limit.sub = (nm_injury_dist){.form = NM_INJ_FORM_NORMAL_TRUNC, .quantity = NM_INJ_STRAIN,
                                    .mean = 0.5, .sd = 0.1};
    l->limit.cat = (nm_injury_dist){.form = NM_INJ_FORM_NORMAL, .quantity = NM_INJ_FORCE,
                                    .mean = 300.0, .sd = 50.0};
    l->t_cross[NM_INJ_LEVEL_PHYS] = 0.001;
    l->t_cross[NM_INJ_LEVEL_SUB] = 0.0025;
    return 0;
}

static int setup(void **state)
{
    fixture *f = calloc(1, sizeof *f);
    nm_error err;
    if (nm_model_load("neckmodel/male50.json", &f->m, &err) != NM_OK)
        return -1;
    nm_dyn_options o = nm_dyn_defaults();
    if (nm_dyn_init(&f->d, f->m, &o, &err) != NM_OK || nm_run_record_alloc(&f->rec, f->m, NS, &err) != NM_OK)
        return -1;
    for (int k = 0; k < NS; k++) {
        fill_state(f, k);
        if (nm_run_record_add(&f->rec, 0.001 * k, &f->d, &err) != NM_OK)
            return -1;
    }
    snprintf(f->dir, sizeof f->dir, "/tmp/nm_test_run_XXXXXX");
    if (!mkdtemp(f->dir))
        return -1;
    snprintf(f->path, sizeof f->path, "%s/timeseries.h5", f->dir);
    snprintf(f->mat, sizeof f->mat, "%s/results.mat", f->dir);
    if (fill_criteria(&f->cr) != 0 || fill_injury(&f->ir, f->m->nlig) != 0)
        return -1;
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    *state = f;
    return 0;
}

static int teardown(void **state)
{
    fixture *f = *state;
    unlink(f->path);
    unlink(f->mat);
    rmdir(f->dir);
    nm_criteria_result_free(&f->cr);
    free(f->ir.lig);
    nm_run_record_free(&f->rec);
    nm_dyn_free(&f->d);
    nm_model_free(f->m);
    free(f);
    return 0;
}

static void test_head_pitch_is_relative_to_t1_and_positive_in_extension(void **state)
{
    fixture *f = *state;
    for (size_t k = 0; k < NS; k++)
        assert_float_equal(nm_run_head_pitch(&f->rec, k), 0.4 * (double)k, 1e-12);
}

static void test_record_is_full_after_its_capacity(void **state)
{
    fixture *f = *state;
    nm_error err;
    assert_int_equal(nm_run_record_add(&f->rec, 1.0, &f->d, &err), NM_ERR_INTERNAL);
    assert_int_equal(f->rec.n, NS);
}

static void test_ligament_peak_strain_time_and_force(void **state)
{
    fixture *f = *state;
    double e, t, force;
    // sin k over k = 0..4 peaks at k = 2 (0.909); the force grows with k
    nm_run_ligament_peak(&f->rec, 3, &e, &t, &force);
    assert_float_equal(e, 0.04 * sin(2.0), 1e-12);
    assert_float_equal(t, 0.002, 1e-12);
    assert_float_equal(force, 40.0 * 4, 1e-9);
}

// a dataset's dimensions and its unit attribute
static void expect_dataset(hid_t file, const char *name, int rank, hsize_t d0, hsize_t d1, const char *unit)
{
    int r = -1;
    assert_true(H5LTget_dataset_ndims(file, name, &r) >= 0);
    assert_int_equal(r, rank);
    hsize_t dims[2] = {0, 0};
    H5T_class_t cl;
    size_t sz;
    assert_true(H5LTget_dataset_info(file, name, dims, &cl, &sz) >= 0);
    assert_int_equal(dims[0], d0);
    if (rank == 2)
        assert_int_equal(dims[1], d1);
    char u[32] = "";
    assert_true(H5LTget_attribute_string(file, name, "unit", u) >= 0);
    assert_string_equal(u, unit);
}

// an HDF5 file opened to read
static hid_t open_h5(const char *path)
{
    hid_t file = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(file >= 0);
    return file;
}

// the atomic write left no temporary file beside path
static void expect_no_temporary(const char *path)
{
    char tmp[1200];
    nm_atomic_tmp_name(path, tmp, sizeof tmp);
    assert_int_equal(access(tmp, F_OK), -1);
}

static void test_timeseries_h5_layout_and_numbers_read_back(void **state)
{
    fixture *f = *state;
    nm_error err;
    nm_chset set;
    nm_chset_init(&set);
    nm_channel c;
    memset(&c, 0, sizeof c);
    snprintf(c.name, sizeof c.name, "T1 x");
    snprintf(c.role, sizeof c.role, "t1.x");
    snprintf(c.unit, sizeof c.unit, "m");
    c.dt = 0.001;
    c.n = 3;
    c.y = calloc(3, sizeof *c.y);
    c.y[2] = 0.25;
    assert_int_equal(nm_chset_add(&set, &c, &err), NM_OK);
    const nm_run_extras inputs = {&set, NULL, NULL};
    assert_int_equal(nm_run_write_timeseries(&f->rec, f->m, &inputs, f->path, &err), NM_OK);
    nm_chset_free(&set);

    hid_t file = open_h5(f->path);
    size_t nl = (size_t)f->m->nlig;
    expect_dataset(file, "/time", 1, NS, 0, "s");
    expect_dataset(file, "/bodies/head/position", 2, NS, 3, "m");
    expect_dataset(file, "/bodies/T1/quaternion", 2, NS, 4, "1");
    expect_dataset(file, "/bodies/C4/velocity", 2, NS, 3, "m/s");
    expect_dataset(file, "/bodies/C1/angular_velocity", 2, NS, 3, "rad/s");
    expect_dataset(file, "/ligaments/strain", 2, NS, nl, "1");
    expect_dataset(file, "/ligaments/force", 2, NS, nl, "N");
    expect_dataset(file, "/ligaments/names", 1, nl, 0, "-");
    expect_dataset(file, "/joints/C0-C1/moment", 2, NS, 3, "N m");
    expect_dataset(file, "/input/t1.x", 1, 3, 0, "m");

    double t[NS], pos[NS * 3], jf[NS * 3], x[3];
    assert_true(H5LTread_dataset_double(file, "/time", t) >= 0);
    assert_float_equal(t[4], 0.004, 1e-15);
    // the head is body 8: r = 8 + 0.1 i + k
    assert_true(H5LTread_dataset_double(file, "/bodies/head/position", pos) >= 0);
    assert_float_equal(pos[3 * 2 + 1], 8.1 + 2, 1e-12);
    const char *jname = f->m->joint[5].name;
    char p[64];
    snprintf(p, sizeof p, "/joints/%s/force", jname);
    assert_true(H5LTread_dataset_double(file, p, jf) >= 0);
    assert_float_equal(jf[3 * 3 + 2], 5 + 3, 1e-12);
    assert_true(H5LTread_dataset_double(file, "/input/t1.x", x) >= 0);
    assert_float_equal(x[2], 0.25, 0);
    // names in model order, fixed-length strings
    hid_t ds = H5Dopen2(file, "/ligaments/names", H5P_DEFAULT);
    hid_t ty = H5Dget_type(ds);
    size_t len = H5Tget_size(ty);
    char *names = calloc(nl, len);
    assert_true(H5Dread(ds, ty, H5S_ALL, H5S_ALL, H5P_DEFAULT, names) >= 0);
    assert_string_equal(&names[(nl - 1) * len], f->m->lig[nl - 1].name);
    free(names);
    H5Tclose(ty);
    H5Dclose(ds);
    H5Fclose(file);
    expect_no_temporary(f->path);
}

static void test_timeseries_refuses_an_unwritable_folder(void **state)
{
    fixture *f = *state;
    nm_error err;
    nm_error_clear(&err);
    assert_int_equal(nm_run_write_timeseries(&f->rec, f->m, NULL, "/nonexistent_dir/x.h5", &err), NM_ERR_IO);
    assert_non_null(strstr(err.file, "/nonexistent_dir/x.h5"));
}

// a 1-D dataset read whole (n doubles at most)
static void read_vector(hid_t file, const char *name, double *y, size_t n)
{
    hsize_t dims[2] = {0, 0};
    H5T_class_t cl;
    size_t sz;
    assert_true(H5LTget_dataset_info(file, name, dims, &cl, &sz) >= 0);
    assert_true(dims[0] <= n);
    assert_true(H5LTread_dataset_double(file, name, y) >= 0);
}

static void test_timeseries_h5_criteria_histories_read_back(void **state)
{
    fixture *f = *state;
    nm_error err;
    const nm_run_extras x = {NULL, &f->cr, NULL};
    nm_assert_ok(nm_run_write_timeseries(&f->rec, f->m, &x, f->path, &err), &err);
    hid_t file = open_h5(f->path);
    expect_dataset(file, "/criteria/time", 1, NS, 0, "s");
    expect_dataset(file, "/criteria/fz", 1, NS, 0, "N");
    expect_dataset(file, "/criteria/my_oc", 1, NS, 0, "N m");
    expect_dataset(file, "/criteria/nij", 1, NS, 0, "1");
    expect_dataset(file, "/criteria/nij_mode", 1, NS, 0, "-");
    expect_dataset(file, "/criteria/nic_time", 1, NS - 1, 0, "s");
    expect_dataset(file, "/criteria/nic", 1, NS - 1, 0, "m^2/s^2");
    // not kept: absent
    assert_true(H5Lexists(file, "/criteria/fx", H5P_DEFAULT) == 0);
    assert_true(H5Lexists(file, "/criteria/nkm", H5P_DEFAULT) == 0);
    double y[NS];
    read_vector(file, "/criteria/time", y, NS);
    assert_float_equal(y[0], -0.002, 1e-15);
    assert_float_equal(y[4], 0.002, 1e-15);
    read_vector(file, "/criteria/fz", y, NS);
    assert_float_equal(y[3], 300.0, 0);
    read_vector(file, "/criteria/my_oc", y, NS);
    assert_float_equal(y[4], -40.0, 0);
    read_vector(file, "/criteria/nij", y, NS);
    assert_float_equal(y[4], 0.4, 1e-15);
    read_vector(file, "/criteria/nij_mode", y, NS);
    assert_float_equal(y[1], NM_NIJ_NCE, 0);
    read_vector(file, "/criteria/nic_time", y, NS);
    assert_float_equal(y[3], 0.006, 1e-15);
    read_vector(file, "/criteria/nic", y, NS);
    assert_true(isnan(y[0]));
    assert_float_equal(y[3], 6.0, 0);
    double wend = 0;
    assert_true(H5LTget_attribute_double(file, "/criteria/nic", "window_end_s", &wend) >= 0);
    assert_float_equal(wend, 0.006, 0);
    char dummy[32] = "";
    assert_true(H5LTget_attribute_string(file, "/criteria", "dummy", dummy) >= 0);
    assert_string_equal(dummy, "H3_50M");
    H5Fclose(file);
}

static void test_timeseries_h5_ligament_crossings_and_levels_read_back(void **state)
{
    fixture *f = *state;
    nm_error err;
    const nm_run_extras x = {NULL, NULL, &f->ir};
    nm_assert_ok(nm_run_write_timeseries(&f->rec, f->m, &x, f->path, &err), &err);
    hid_t file = open_h5(f->path);
    size_t nl = (size_t)f->m->nlig;
    expect_dataset(file, "/ligaments/crossings", 2, nl, 3, "s");
    expect_dataset(file, "/ligaments/crossing_levels", 2, nl, 3, "1");
    expect_dataset(file, "/ligaments/crossing_force_levels", 2, nl, 3, "N");
    double *t = calloc(nl * 3, sizeof *t), *e = calloc(nl * 3, sizeof *e),
           *F = calloc(nl * 3, sizeof *F);
    assert_true(H5LTread_dataset_double(file, "/ligaments/crossings", t) >= 0);
    assert_true(H5LTread_dataset_double(file, "/ligaments/crossing_levels", e) >= 0);
    assert_true(H5LTread_dataset_double(file, "/ligaments/crossing_force_levels", F) >= 0);
    // ligament 2: physiological at 1 ms, sub-catastrophic at 2.5 ms, catastrophic never
    assert_float_equal(t[2 * 3 + 0], 0.001, 0);
    assert_float_equal(t[2 * 3 + 1], 0.0025, 0);
    assert_true(isnan(t[2 * 3 + 2]));
    // its levels: two strains and a force
    assert_float_equal(e[2 * 3 + 0], 0.1, 0);
    assert_float_equal(e[2 * 3 + 1], 0.5, 0);
    assert_true(isnan(e[2 * 3 + 2]));
    assert_true(isnan(F[2 * 3 + 0]) && isnan(F[2 * 3 + 1]));
    assert_float_equal(F[2 * 3 + 2], 300.0, 0);
    // a ligament without limits: NaN throughout
    for (int k = 0; k < 3; k++)
        assert_true(isnan(t[k]) && isnan(e[k]) && isnan(F[k]));
    char cols[96] = "";
    assert_true(H5LTget_attribute_string(file, "/ligaments/crossings", "columns", cols) >= 0);
    assert_string_equal(cols, "physiological, sub-catastrophic, catastrophic");
    free(t);
    free(e);
    free(F);
    H5Fclose(file);
}

static void test_timeseries_h5_without_histories_or_injury_has_neither(void **state)
{
    fixture *f = *state;
    nm_error err;
    nm_criteria_result none;
    memset(&none, 0, sizeof none); // criteria computed without keep_histories
    const nm_run_extras x = {NULL, &none, NULL};
    nm_assert_ok(nm_run_write_timeseries(&f->rec, f->m, &x, f->path, &err), &err);
    hid_t file = open_h5(f->path);
    assert_true(H5Lexists(file, "/criteria", H5P_DEFAULT) == 0);
    assert_true(H5Lexists(file, "/ligaments/crossings", H5P_DEFAULT) == 0);
    assert_true(H5Lexists(file, "/ligaments/strain", H5P_DEFAULT) > 0);
    assert_true(H5Lexists(file, "/input", H5P_DEFAULT) > 0);
    H5Fclose(file);
}

/* ---------------------------------------------------------------- results.mat */

// the top-level variables of a MAT file, read once each
typedef struct {
    mat_t *mat;
    matvar_t *var[32];
    size_t n;
} mat_file;

static matvar_t *mat_top(mat_file *mf, const char *name)
{
    for (size_t i = 0; i < mf->n; i++)
        if (strcmp(mf->var[i]->name, name) == 0)
            return mf->var[i];
    assert_true(mf->n < 32);
    matvar_t *v = Mat_VarRead(mf->mat, name);
    if (v)
        mf->var[mf->n++] = v;
    return v;
}

// the variable at the dotted MATLAB path ml ("bodies.head.position"); NULL if absent
static matvar_t *mat_at(mat_file *mf, const char *ml)
{
    char buf[512];
    snprintf(buf, sizeof buf, "%s", ml);
    char *name = strtok(buf, ".");
    matvar_t *v = mat_top(mf, name);
    while (v && (name = strtok(NULL, ".")))
        v = v->class_type == MAT_C_STRUCT ? Mat_VarGetStructFieldByName(v, name, 0) : NULL;
    return v;
}

// a char variable as a C string (matio reads v7.3 text as 16-bit characters)
static const char *mat_text(const matvar_t *v, char *out, size_t n)
{
    assert_non_null(v);
    assert_int_equal(v->class_type, MAT_C_CHAR);
    size_t len = v->rank == 2 && v->dims[0] ? v->dims[1] : 0;
    assert_true(len < n);
    for (size_t i = 0; i < len; i++)
        out[i] = Mat_SizeOf(v->data_type) == 2 ? (char)((const uint16_t *)v->data)[i]
                                                : ((const char *)v->data)[i];
    out[len] = '\0';
    return out;
}

// a MAT file opened to read, no variable read yet
static mat_file mat_open(const char *path)
{
    mat_file mf = {Mat_Open(path, MAT_ACC_RDONLY), {NULL}, 0};
    assert_non_null(mf.mat);
    return mf;
}

static void mat_close(mat_file *mf)
{
    for (size_t i = 0; i < mf->n; i++)
        Mat_VarFree(mf->var[i]);
    Mat_Close(mf->mat);
}

static herr_t count_dataset(hid_t o, const char *name, const H5O_info_t *info, void *n)
{
    (void)o;
    (void)name;
    if (info->type == H5O_TYPE_DATASET)
        ++*(size_t *)n;
    return 0;
}

// the HDF5 dataset h5 and the MAT variable v hold the same numbers in the same shape
static void expect_same_matrix(hid_t file, const char *h5, const matvar_t *v)
{
    int rank = 0;
    hsize_t dims[2] = {0, 1};
    H5T_class_t cl;
    size_t sz;
    assert_true(H5LTget_dataset_ndims(file, h5, &rank) >= 0);
    assert_true(H5LTget_dataset_info(file, h5, dims, &cl, &sz) >= 0);
    size_t rows = dims[0], cols = rank == 2 ? dims[1] : 1;
    assert_int_equal(v->class_type, MAT_C_DOUBLE);
    assert_int_equal(v->dims[0], rows);
    assert_int_equal(v->dims[1], cols);
    double *y = calloc(rows * cols + 1, sizeof *y);
    assert_true(H5LTread_dataset_double(file, h5, y) >= 0);
    const double *m = v->data;
    for (size_t i = 0; i < rows; i++)
        for (size_t j = 0; j < cols; j++) {
            double a = y[i * cols + j], b = m[j * rows + i]; // MATLAB is column-major
            if (!(a == b || (isnan(a) && isnan(b))))
                fail_msg("%s(%zu, %zu): %.17g in HDF5, %.17g in MAT", h5, i + 1, j + 1, a, b);
        }
    free(y);
}

// the HDF5 string dataset h5 and the MAT cell v hold the same strings in order
static void expect_same_strings(hid_t file, const char *h5, const matvar_t *v)
{
    hid_t ds = H5Dopen2(file, h5, H5P_DEFAULT);
    hid_t ty = H5Dget_type(ds), sp = H5Dget_space(ds);
    size_t len = H5Tget_size(ty), n = (size_t)H5Sget_simple_extent_npoints(sp);
    char *s = calloc(n + 1, len), text[256];
    assert_true(n == 0 || H5Dread(ds, ty, H5S_ALL, H5S_ALL, H5P_DEFAULT, s) >= 0);
    assert_int_equal(v->class_type, MAT_C_CELL);
    assert_int_equal(v->dims[0], n);
    for (size_t i = 0; i < n; i++)
        assert_string_equal(mat_text(((matvar_t *const *)v->data)[i], text, sizeof text),
                            &s[i * len]);
    free(s);
    H5Sclose(sp);
    H5Tclose(ty);
    H5Dclose(ds);
}

// one channel with a role into set (y: 0, 0.5, 1)
static void add_role(nm_chset *set, const char *name, const char *role, int cfc)
{
    nm_channel c;
    nm_error err;
    memset(&c, 0, sizeof c);
    snprintf(c.name, sizeof c.name, "%s", name);
    snprintf(c.role, sizeof c.role, "%s", role);
    snprintf(c.unit, sizeof c.unit, "m");
    c.dt = 0.001;
    c.cfc = cfc;
    c.n = 3;
    c.y = calloc(3, sizeof *c.y);
    c.y[1] = 0.5;
    c.y[2] = 1.0;
    nm_assert_ok(nm_chset_add(set, &c, &err), &err);
}

/* the fixture's record written with the n input channels ch (name, role; class cfc, samples as
 * add_role): to results.mat alone, or if all with the criteria and injury results to
 * timeseries.h5 and results.mat */
static void write_with_inputs(fixture *f, const char *const ch[][2], size_t n, int cfc, int all)
{
    nm_error err;
    nm_chset set;
    nm_chset_init(&set);
    for (size_t i = 0; i < n; i++)
        add_role(&set, ch[i][0], ch[i][1], cfc);
    const nm_run_extras x = {&set, all ? &f->cr : NULL, all ? &f->ir : NULL};
    if (all)
        nm_assert_ok(nm_run_write_timeseries(&f->rec, f->m, &x, f->path, &err), &err);
    nm_assert_ok(nm_run_write_results_mat(&f->rec, f->m, &x, f->mat, &err), &err);
    nm_chset_free(&set);
}

static void test_results_mat_holds_every_array_of_timeseries_h5(void **state)
{
    fixture *f = *state;
    static const char *const input[][2] = {{"T1 x", "t1.x"}};
    write_with_inputs(f, input, sizeof input / sizeof *input, 180, 1);

    FILE *fp = fopen(f->mat, "rb");
    char hdr[20] = "";
    assert_non_null(fp);
    assert_int_equal(fread(hdr, 1, 19, fp), 19);
    fclose(fp);
    assert_string_equal(hdr, "MATLAB 7.3 MAT-file");
    mat_file mf = mat_open(f->mat);
    assert_int_equal(Mat_GetVersion(mf.mat), MAT_FT_MAT73);
    hid_t file = open_h5(f->path);

    // `paths` lists every dataset of the HDF5 file once, and each holds the same there
    size_t n_h5 = 0;
    assert_true(H5Ovisit(file, H5_INDEX_NAME, H5_ITER_INC, count_dataset, &n_h5) >= 0);
    matvar_t *paths = mat_top(&mf, "paths");
    assert_non_null(paths);
    assert_int_equal(paths->class_type, MAT_C_CELL);
    assert_int_equal(paths->dims[1], 2);
    size_t n = paths->dims[0];
    assert_int_equal(n, n_h5);
    int seen_joint = 0, seen_role = 0;
    for (size_t i = 0; i < n; i++) {
        char h5[256], ml[256], unit_mat[64], unit_h5[64] = "", key[300];
        mat_text(((matvar_t *const *)paths->data)[i], h5, sizeof h5);
        mat_text(((matvar_t *const *)paths->data)[n + i], ml, sizeof ml);
        const matvar_t *v = mat_at(&mf, ml);
        if (!v)
            fail_msg("%s: no %s in results.mat", h5, ml);
        H5T_class_t cl;
        hsize_t dims[2];
        size_t sz;
        assert_true(H5LTget_dataset_info(file, h5, dims, &cl, &sz) >= 0);
        if (cl == H5T_STRING)
            expect_same_strings(file, h5, v);
        else
            expect_same_matrix(file, h5, v);
        snprintf(key, sizeof key, "units.%s", ml);
        assert_true(H5LTget_attribute_string(file, h5, "unit", unit_h5) >= 0);
        assert_string_equal(mat_text(mat_at(&mf, key), unit_mat, sizeof unit_mat), unit_h5);
        seen_joint += strcmp(h5, "/joints/C0-C1/moment") == 0 && strcmp(ml, "joints.C0_C1.moment") == 0;
        seen_role += strcmp(h5, "/input/t1.x") == 0 && strcmp(ml, "input.t1_x") == 0;
    }
    assert_int_equal(seen_joint, 1);
    assert_int_equal(seen_role, 1);

    // attributes beside: the file's format, an input's cfc and t0, a criterion's description
    char text[128];
    assert_string_equal(mat_text(mat_at(&mf, "neckmon_format"), text, sizeof text), "timeseries-1");
    const matvar_t *cfc = mat_at(&mf, "attributes.input.t1_x.cfc");
    assert_non_null(cfc);
    assert_float_equal(((const double *)cfc->data)[0], 180.0, 0);
    assert_non_null(mat_at(&mf, "attributes.input.t1_x.t0"));
    mat_text(mat_at(&mf, "attributes.criteria.fz.description"), text, sizeof text);
    assert_non_null(strstr(text, "tension"));
    mat_text(mat_at(&mf, "attributes.bodies.head.quaternion.layout"), text, sizeof text);
    assert_string_equal(text, "w x y z, body to world");
    // and a number read straight: the head is body 8, r = 8 + 0.1 i + k
    const matvar_t *pos = mat_at(&mf, "bodies.head.position");
    assert_float_equal(((const double *)pos->data)[1 * NS + 2], 8.1 + 2, 1e-12);
    mat_close(&mf);
    H5Fclose(file);
    expect_no_temporary(f->mat);
}

static void test_results_mat_names_are_made_valid_and_unique(void **state)
{
    fixture *f = *state;
    static const char *const input[][2] = {
        {"a", "t1.x"},
        {"b", "t1_x"},     // the same MATLAB name as t1.x
        {"c", "1st-role"}, // a leading digit and a dash
        {"d", "paths"},    // fine below input, reserved only at the top
    };
    write_with_inputs(f, input, sizeof input / sizeof *input, 0, 0);
    mat_file mf = mat_open(f->mat);
    char text[64];
    const char *want[][2] = {{"input.t1_x", "a"}, {"input.t1_x_2", "b"},
                             {"input.x1st_role", "c"}, {"input.paths", "d"}};
    for (size_t i = 0; i < 4; i++) {
        char key[96];
        assert_non_null(mat_at(&mf, want[i][0]));
        snprintf(key, sizeof key, "attributes.%s.name", want[i][0]);
        assert_string_equal(mat_text(mat_at(&mf, key), text, sizeof text), want[i][1]);
    }
    // no criteria kept and no injury result: neither is there
    assert_null(mat_at(&mf, "criteria"));
    assert_null(mat_at(&mf, "ligaments.crossings"));
    assert_non_null(mat_at(&mf, "ligaments.strain"));
    mat_close(&mf);
}

static void test_results_mat_refuses_an_unwritable_folder(void **state)
{
    fixture *f = *state;
    nm_error err;
    nm_error_clear(&err);
    assert_int_equal(nm_run_write_results_mat(&f->rec, f->m, NULL, "/nonexistent_dir/r.mat", &err),
                     NM_ERR_IO);
    assert_non_null(strstr(err.file, "/nonexistent_dir/r.mat"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_head_pitch_is_relative_to_t1_and_positive_in_extension, setup, teardown),
        cmocka_unit_test_setup_teardown(test_record_is_full_after_its_capacity, setup, teardown),
        cmocka_unit_test_setup_teardown(test_ligament_peak_strain_time_and_force, setup, teardown),
        cmocka_unit_test_setup_teardown(test_timeseries_h5_layout_and_numbers_read_back, setup, teardown),
        cmocka_unit_test_setup_teardown(test_timeseries_refuses_an_unwritable_folder, setup, teardown),
        cmocka_unit_test_setup_teardown(test_timeseries_h5_criteria_histories_read_back, setup, teardown),
        cmocka_unit_test_setup_teardown(test_timeseries_h5_ligament_crossings_and_levels_read_back, setup, teardown),
        cmocka_unit_test_setup_teardown(test_timeseries_h5_without_histories_or_injury_has_neither, setup, teardown),
        cmocka_unit_test_setup_teardown(test_results_mat_holds_every_array_of_timeseries_h5, setup, teardown),
        cmocka_unit_test_setup_teardown(test_results_mat_names_are_made_valid_and_unique, setup, teardown),
        cmocka_unit_test_setup_teardown(test_results_mat_refuses_an_unwritable_folder, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
