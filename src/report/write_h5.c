/* timeseries.h5: the HDF5 sink of the result layout (layout.h).
 *
 * The file is made with the HDF5 C library (high-level H5LT calls for the numbers) in memory,
 * by the core driver, and its image written once under a temporary name beside the target,
 * synced and renamed onto it. The stages (layout.h) let a run set HDF5 up while it still loads
 * and write the record before the injury assessment is done. HDF5's own error printing is
 * switched off and its failures become nm_error values naming the file and the dataset. */
#include <errno.h>
#include <hdf5.h>
#include <hdf5_hl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "report/layout.h"

typedef struct {
    hid_t file;
    const char *path;
    nm_error *err;
    hid_t gcpl, dcpl; /* groups' and datasets' creation properties: no time stamps, so that a
                         run's file is the same byte for byte whenever it is made */
} h5_out;

// an error naming the dataset, with HDF5's innermost message
static herr_t h5_walk(unsigned n, const H5E_error2_t *e, void *data)
{
    (void)n;
    if (e && e->desc)
        snprintf((char *)data, 256, "%s", e->desc);
    return 0;
}

static nm_status h5_fail(h5_out *o, const char *where)
{
    char why[256] = "no reason given";
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, h5_walk, why);
    return nm_error_set(o->err, NM_ERR_IO, o->path, 0, where, "HDF5 write failed: %s", why);
}

// a group at path (its parent must exist)
static nm_status h5_group(void *ctx, const char *path)
{
    h5_out *o = ctx;
    hid_t g = H5Gcreate2(o->file, path, H5P_DEFAULT, o->gcpl, H5P_DEFAULT);
    if (g < 0)
        return h5_fail(o, path);
    H5Gclose(g);
    return NM_OK;
}

// a string attribute key = value on the open object obj
static herr_t attr_text(hid_t obj, const char *key, const char *value)
{
    hid_t t = H5Tcopy(H5T_C_S1), sp = H5Screate(H5S_SCALAR), a = -1;
    herr_t rc = -1;
    if (t >= 0 && sp >= 0 && H5Tset_size(t, strlen(value) + 1) >= 0 &&
        (a = H5Acreate2(obj, key, t, sp, H5P_DEFAULT, H5P_DEFAULT)) >= 0)
        rc = H5Awrite(a, t, value);
    if (a >= 0)
        H5Aclose(a);
    if (sp >= 0)
        H5Sclose(sp);
    if (t >= 0)
        H5Tclose(t);
    return rc;
}

// a rows x cols (cols 0: 1-D) double dataset with a unit attribute
static nm_status h5_matrix(void *ctx, const char *path, const double *data, size_t rows,
                           size_t cols, const char *unit)
{
    h5_out *o = ctx;
    hsize_t dims[2] = {rows, cols};
    hid_t sp = H5Screate_simple(cols ? 2 : 1, dims, NULL), ds = -1;
    nm_status st = NM_OK;
    if (sp < 0 ||
        (ds = H5Dcreate2(o->file, path, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, o->dcpl,
                         H5P_DEFAULT)) < 0 ||
        H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0 ||
        attr_text(ds, "unit", unit) < 0)
        st = h5_fail(o, path);
    if (ds >= 0)
        H5Dclose(ds);
    if (sp >= 0)
        H5Sclose(sp);
    return st;
}

// n fixed-length strings (string i at base + i * stride, len bytes) with a unit attribute
static nm_status h5_strings(void *ctx, const char *path, const char *base, size_t stride,
                            size_t len, size_t n, const char *unit)
{
    h5_out *o = ctx;
    char *buf = nm_calloc(n ? n : 1, len);
    if (!buf)
        return nm_error_set(o->err, NM_ERR_NOMEM, o->path, 0, NULL, "out of memory");
    for (size_t i = 0; i < n; i++)
        memcpy(&buf[i * len], base + i * stride, len);
    hsize_t dims[1] = {n};
    hid_t t = H5Tcopy(H5T_C_S1);
    hid_t sp = H5Screate_simple(1, dims, NULL);
    hid_t ds = -1;
    nm_status st = NM_OK;
    if (t < 0 || H5Tset_size(t, len) < 0 || H5Tset_strpad(t, H5T_STR_NULLTERM) < 0 || sp < 0 ||
        (ds = H5Dcreate2(o->file, path, t, sp, H5P_DEFAULT, o->dcpl, H5P_DEFAULT)) < 0 ||
        (n && H5Dwrite(ds, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0))
        st = h5_fail(o, path);
    if (st == NM_OK && attr_text(ds, "unit", unit) < 0)
        st = h5_fail(o, path);
    if (ds >= 0)
        H5Dclose(ds);
    if (sp >= 0)
        H5Sclose(sp);
    if (t >= 0)
        H5Tclose(t);
    free(buf);
    return st;
}

static nm_status h5_attr_text(void *ctx, const char *path, const char *key, const char *value)
{
    h5_out *o = ctx;
    return H5LTset_attribute_string(o->file, path, key, value) < 0 ? h5_fail(o, path) : NM_OK;
}

static nm_status h5_attr_double(void *ctx, const char *path, const char *key, double value)
{
    h5_out *o = ctx;
    return H5LTset_attribute_double(o->file, path, key, &value, 1) < 0 ? h5_fail(o, path) : NM_OK;
}

static nm_status h5_attr_int(void *ctx, const char *path, const char *key, int value)
{
    h5_out *o = ctx;
    return H5LTset_attribute_int(o->file, path, key, &value, 1) < 0 ? h5_fail(o, path) : NM_OK;
}

/* ================================================================ the file in stages */

/* superblock versions 0 and 1 (HDF5 file format specification, "Superblock"): after the
 * signature (8 bytes), the version (byte 8) and eleven bytes of versions, sizes and node
 * widths, the file consistency flags, 4 bytes */
#define SUPER_FLAGS_OFF 20
#define SUPER_FLAGS_END 24

/* the core driver's buffer, as its allocation callbacks leave it (H5Pset_file_image_callbacks) */
typedef struct {
    void *mem;
    size_t size;
} core_buffer;

struct nm_timeseries_file {
    hid_t file;
    core_buffer core; /* the file's image in memory: written from here, not copied */
    char path[1200]; /* the target */
    char tmp[1200];  /* the in-memory file's name: the temporary one, which does not exist yet
                        (the core driver would read an existing file in) */
};

/* HDF5 initialised and the file made in memory by the core driver, without a backing store, its
 * buffer allocated through callbacks that keep its address (one allocation of 4 MiB steps: a 300 ms, 2 kHz test's 2.7 MB in one), some hundred datasets
 * and attributes without a write each; nm_timeseries_finish writes its image out */
static void *core_malloc(size_t size, H5FD_file_image_op_t op, void *udata)
{
    (void)op;
    core_buffer *b = udata;
    b->mem = malloc(size);
    b->size = b->mem ? size : 0;
    return b->mem;
}

static void *core_realloc(void *ptr, size_t size, H5FD_file_image_op_t op, void *udata)
{
    (void)op;
    core_buffer *b = udata;
    void *p = realloc(ptr, size);
    if (p || size == 0) {
        b->mem = p;
        b->size = p ? size : 0;
    }
    return p;
}

static void *core_memcpy(void *dst, const void *src, size_t size, H5FD_file_image_op_t op,
                         void *udata)
{
    (void)op;
    (void)udata;
    return memcpy(dst, src, size);
}

static herr_t core_free(void *ptr, H5FD_file_image_op_t op, void *udata)
{
    (void)op;
    core_buffer *b = udata;
    if (ptr == b->mem) {
        b->mem = NULL;
        b->size = 0;
    }
    free(ptr);
    return 0;
}

/* the property list's copies of the callbacks' data all point to the one core_buffer */
static void *core_udata_copy(void *udata)
{
    return udata;
}

static herr_t core_udata_free(void *udata)
{
    (void)udata;
    return 0;
}

nm_status nm_timeseries_begin(const char *path, nm_timeseries_file **out, nm_error *err)
{
    *out = NULL;
    nm_timeseries_file *f = nm_calloc(1, sizeof *f);
    if (!f)
        return nm_error_set(err, NM_ERR_NOMEM, path, 0, NULL, "out of memory");
    snprintf(f->path, sizeof f->path, "%s", path);
    nm_atomic_tmp_name(path, f->tmp, sizeof f->tmp);
    h5_out o = {-1, f->path, err, H5P_DEFAULT, H5P_DEFAULT};
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL); // the first HDF5 call initialises the library
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    f->file = -1;
    H5FD_file_image_callbacks_t cb = {core_malloc,  core_memcpy,     core_realloc, core_free,
                                      core_udata_copy, core_udata_free, &f->core};
    if (fapl >= 0 && H5Pset_fapl_core(fapl, (size_t)4 << 20, 0) >= 0 &&
        H5Pset_file_image_callbacks(fapl, &cb) >= 0)
        f->file = H5Fcreate(f->tmp, H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
    if (fapl >= 0)
        H5Pclose(fapl);
    if (f->file < 0) {
        nm_status st = h5_fail(&o, NULL);
        free(f);
        return st;
    }
    *out = f;
    return NM_OK;
}

nm_status nm_timeseries_add(nm_timeseries_file *f, const nm_run_record *r, const nm_model *m,
                            const nm_run_extras *x, nm_layout_part part, nm_error *err)
{
    if (r->n == 0)
        return nm_error_set(err, NM_ERR_USAGE, f->path, 0, NULL, "no samples to write");
    h5_out o = {f->file, f->path, err, H5Pcreate(H5P_GROUP_CREATE), H5Pcreate(H5P_DATASET_CREATE)};
    if (o.gcpl < 0 || o.dcpl < 0 || H5Pset_obj_track_times(o.gcpl, 0) < 0 ||
        H5Pset_obj_track_times(o.dcpl, 0) < 0) {
        nm_status st = h5_fail(&o, NULL);
        H5Pclose(o.gcpl);
        H5Pclose(o.dcpl);
        return st;
    }
    const nm_layout_sink sink = {&o, h5_group, h5_matrix, h5_strings, h5_attr_text,
                                 h5_attr_double, h5_attr_int};
    nm_status st = nm_layout_walk_part(r, m, x, &sink, part, err);
    H5Pclose(o.gcpl);
    H5Pclose(o.dcpl);
    return st;
}

nm_status nm_timeseries_finish_unsynced(nm_timeseries_file *f, nm_atomic_file *af,
                                        nm_error *err)
{
    h5_out o = {f->file, f->path, err, H5P_DEFAULT, H5P_DEFAULT};
    nm_status st = NM_OK;
    /* the image is what the core driver holds once the metadata HDF5 still caches (object
     * headers, the superblock's end of file) is flushed into it: its first n bytes, with the
     * superblock's file consistency flags cleared, as H5Fget_file_image leaves them in its copy
     * (the open file's flags say "open for writing"). Written from the driver's own buffer
     * before the file is closed (which frees it), the superblock's first bytes from a patched
     * copy; the image is copied out by H5Fget_file_image only where that would not do: a
     * superblock of another version than 0 or 1 (whose flags sit elsewhere, under a checksum),
     * or a buffer shorter than the image (the library reads zeros past its end) */
    ssize_t n = H5Fflush(f->file, H5F_SCOPE_LOCAL) < 0 ? -1 : H5Fget_file_image(f->file, NULL, 0);
    unsigned char head[SUPER_FLAGS_END];
    const unsigned char *bytes = f->core.mem;
    void *image = NULL;
    if (n <= 0) {
        st = h5_fail(&o, NULL);
    } else if (!bytes || (size_t)n > f->core.size || n < SUPER_FLAGS_END || bytes[8] > 1) {
        if (!(image = malloc((size_t)n)))
            st = nm_error_set(err, NM_ERR_NOMEM, f->path, 0, NULL, "out of memory");
        else if (H5Fget_file_image(f->file, image, (size_t)n) != n)
            st = h5_fail(&o, NULL);
        bytes = image;
    } else {
        memcpy(head, bytes, sizeof head);
        memset(head + SUPER_FLAGS_OFF, 0, SUPER_FLAGS_END - SUPER_FLAGS_OFF);
    }
    if (st == NM_OK && (st = nm_atomic_open(af, f->path, err)) == NM_OK) {
        size_t k = image ? 0 : sizeof head;
        if ((k && fwrite(head, 1, k, af->fp) != k) ||
            fwrite(bytes + k, 1, (size_t)n - k, af->fp) != (size_t)n - k) {
            int e = errno;
            nm_atomic_abort(af);
            st = nm_error_set(err, NM_ERR_IO, f->path, 0, NULL, "cannot write %s: %s", af->tmp,
                              strerror(e));
        } else {
            st = nm_atomic_close(af, err);
        }
    }
    if (H5Fclose(f->file) < 0 && st == NM_OK) {
        nm_atomic_abort(af); // written, but HDF5 reports a failure: no file
        st = h5_fail(&o, NULL);
    }
    free(image);
    free(f);
    return st;
}

nm_status nm_timeseries_finish(nm_timeseries_file *f, nm_error *err)
{
    nm_atomic_file af;
    nm_status st = nm_timeseries_finish_unsynced(f, &af, err);
    return st == NM_OK ? nm_atomic_rename(af.tmp, af.path, err) : st;
}

void nm_timeseries_discard(nm_timeseries_file *f)
{
    if (!f)
        return;
    H5Fclose(f->file); // in memory only: nothing on disk
    free(f);
}

nm_status nm_run_write_timeseries(const nm_run_record *r, const nm_model *m,
                                  const nm_run_extras *x, const char *path, nm_error *err)
{
    if (r->n == 0)
        return nm_error_set(err, NM_ERR_USAGE, path, 0, NULL, "no samples to write");
    nm_timeseries_file *f;
    nm_status st = nm_timeseries_begin(path, &f, err);
    if (st != NM_OK)
        return st;
    if ((st = nm_timeseries_add(f, r, m, x, NM_LAYOUT_ALL, err)) != NM_OK) {
        nm_timeseries_discard(f);
        return st;
    }
    return nm_timeseries_finish(f, err);
}
