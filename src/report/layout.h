/* The content of a run's result files, described once (layout.c) and written through a sink:
 * the HDF5 sink makes timeseries.h5 (write_h5.c), the MAT sink results.mat (write_mat.c).
 *
 * The walker calls the sink in file order: a group before what it holds, an array before its
 * attributes. Paths are HDF5 paths ("/bodies/head/position", "/" the file itself) with
 * neckmon's names in them (roles with dots, joints with dashes); a sink whose format cannot
 * hold such names maps them itself. Data handed to a sink is valid during the call only. */
#ifndef NM_REPORT_LAYOUT_H
#define NM_REPORT_LAYOUT_H

#include "neckmon/report.h"

typedef struct {
    void *ctx; /* the sink's state, first argument of every call */
    /* a group at path (its parent exists) */
    nm_status (*group)(void *ctx, const char *path);
    /* a rows x cols array of doubles, row-major (cols 0: a vector of rows), with its unit */
    nm_status (*matrix)(void *ctx, const char *path, const double *data, size_t rows,
                        size_t cols, const char *unit);
    /* n strings, string i at base + i * stride in len bytes (NUL-padded), with its unit */
    nm_status (*strings)(void *ctx, const char *path, const char *base, size_t stride,
                         size_t len, size_t n, const char *unit);
    /* an attribute of the array or group at path */
    nm_status (*attr_text)(void *ctx, const char *path, const char *key, const char *value);
    nm_status (*attr_double)(void *ctx, const char *path, const char *key, double value);
    nm_status (*attr_int)(void *ctx, const char *path, const char *key, int value);
} nm_layout_sink;

/* hand the whole content of a run to the sink (x may be NULL); stops at the first error */
nm_status nm_layout_walk(const nm_run_record *r, const nm_model *m, const nm_run_extras *x,
                         const nm_layout_sink *sink, nm_error *err);

/* The walk in two parts, so that a writer can begin on the record while the injury assessment
 * is still running: NM_LAYOUT_BEFORE_INJURY is everything before x->injury is first needed
 * (the file's attribute, /time, /bodies, /ligaments/{names,strain,force}), and
 * NM_LAYOUT_FROM_INJURY the rest (the crossings, /joints, /muscles, /input, /criteria). The
 * two in turn make the same calls, in the same order, as the whole walk. */
typedef enum { NM_LAYOUT_ALL, NM_LAYOUT_BEFORE_INJURY, NM_LAYOUT_FROM_INJURY } nm_layout_part;

nm_status nm_layout_walk_part(const nm_run_record *r, const nm_model *m, const nm_run_extras *x,
                              const nm_layout_sink *sink, nm_layout_part part, nm_error *err);

/* ---- timeseries.h5 in stages (write_h5.c), for a writer that sets HDF5 up before the
 * results exist. The file is built in memory and written out whole, atomically, by
 * nm_timeseries_finish (its folder must exist by then); HDF5 is not thread-safe, so one thread
 * makes all four calls (and no other thread calls HDF5 or matio meanwhile). */
typedef struct nm_timeseries_file nm_timeseries_file;

/* HDF5 set up (its library initialised on first use) and an empty file for path in memory;
 * nothing is written to disk */
nm_status nm_timeseries_begin(const char *path, nm_timeseries_file **f, nm_error *err);
/* one part of a run's content into the file (nm_layout_walk_part) */
nm_status nm_timeseries_add(nm_timeseries_file *f, const nm_run_record *r, const nm_model *m,
                            const nm_run_extras *x, nm_layout_part part, nm_error *err);
/* the file onto its path (temporary name, fsync, rename); frees f, also on failure */
nm_status nm_timeseries_finish(nm_timeseries_file *f, nm_error *err);
/* the file written under its temporary name and closed, not synced nor renamed: af for
 * nm_atomic_place_all (or nm_atomic_abort); frees f, also on failure */
nm_status nm_timeseries_finish_unsynced(nm_timeseries_file *f, nm_atomic_file *af,
                                        nm_error *err);
/* close the file without writing it and free f (NULL: nothing) */
void nm_timeseries_discard(nm_timeseries_file *f);

#endif
