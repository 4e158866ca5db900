/* neckmon core: status codes, the error object, atomic file writes.
 *
 * The library never exits and never prints: a function that can fail returns an
 * nm_status and, on failure, fills the caller's nm_error with the file, the line (or
 * channel / variable) and what was expected. Only the command line turns that into
 * a message and an exit code. */
#ifndef NECKMON_CORE_H
#define NECKMON_CORE_H

#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

#define NM_VERSION "0.1.0"

typedef enum {
    NM_OK = 0,
    NM_ERR_USAGE = 2,    /* a bad argument from the caller */
    NM_ERR_INPUT = 3,    /* a bad input file or channel */
    NM_ERR_IO = 4,       /* the file system refused */
    NM_ERR_NOMEM = 5,    /* out of memory */
    NM_ERR_SOLVER = 6,   /* the integrator failed */
    NM_ERR_INTERNAL = 7  /* a broken invariant */
} nm_status;

typedef struct {
    nm_status status;
    char file[512];   /* the input file, or "" */
    long line;        /* 1-based line in that file, or 0 */
    char where[128];  /* a channel, variable or element name, or "" */
    char msg[1024];   /* what was wrong and what was expected */
} nm_error;

/* reset an error to "no error" */
void nm_error_clear(nm_error *err);

/* fill err (if not NULL) and return st; file and where may be NULL, line may be 0 */
nm_status nm_error_set(nm_error *err, nm_status st, const char *file, long line,
                       const char *where, const char *fmt, ...)
    __attribute__((format(printf, 6, 7)));
/* the same with a va_list, for the readers' own printf-style error helpers */
nm_status nm_error_setv(nm_error *err, nm_status st, const char *file, long line,
                        const char *where, const char *fmt, va_list ap)
    __attribute__((format(printf, 6, 0)));

/* "file:line: [where] msg" into buf; returns buf */
const char *nm_error_format(const nm_error *err, char *buf, size_t n);

/* name of a status ("bad input", ...) */
const char *nm_status_name(nm_status st);

/* ---- allocation that refuses absurd sizes ---- */

/* the largest number of samples any importer accepts for one channel (refused before allocating) */
#define NM_MAX_SAMPLES ((size_t)100000000)

/* calloc(n, size) with overflow check; NULL on failure */
void *nm_calloc(size_t n, size_t size);

/* ---- atomic writes: write to a temporary name in the same folder, then rename ---- */

typedef struct {
    FILE *fp;
    char path[1024];
    char tmp[1100];
} nm_atomic_file;

/* open a temporary file beside path for writing */
nm_status nm_atomic_open(nm_atomic_file *af, const char *path, nm_error *err);
/* flush, fsync and rename onto path; closes af */
nm_status nm_atomic_commit(nm_atomic_file *af, nm_error *err);
/* text and a newline, atomically onto path */
nm_status nm_atomic_write_text(const char *path, const char *text, nm_error *err);
/* the same into af's temporary file, closed by nm_atomic_close, for nm_atomic_place_all */
nm_status nm_atomic_write_text_unsynced(nm_atomic_file *af, const char *path, const char *text,
                                        nm_error *err);
/* close and remove the temporary file (after nm_atomic_close too) */
void nm_atomic_abort(nm_atomic_file *af);
/* flush and close, the temporary file kept for nm_atomic_place_all: the kernel starts writing
 * it to disk at once (Linux), without waiting; removed on failure */
nm_status nm_atomic_close(nm_atomic_file *af, nm_error *err);
/* the n files closed by nm_atomic_close synced to disk, all of them, then renamed onto their
 * paths in the order given (the last appears last); on a failure every temporary file not yet
 * renamed is removed */
nm_status nm_atomic_place_all(nm_atomic_file *const *af, int n, nm_error *err);

/* a temporary path beside path (for libraries that open the file themselves) */
void nm_atomic_tmp_name(const char *path, char *tmp, size_t n);
/* sync tmp to disk and rename it onto path, removing tmp on failure */
nm_status nm_atomic_rename(const char *tmp, const char *path, nm_error *err);

/* the line (1-based) of position at in text[0..len) (1 when at is NULL), for parse errors */
long nm_text_line(const char *text, size_t len, const char *at);

/* Pearson's correlation coefficient of x and y (n samples); NAN when either is constant */
double nm_pearson(const double *x, const double *y, size_t n);

/* create a directory and its parents (mkdir -p); ok if it exists */
nm_status nm_mkdir_p(const char *dir, nm_error *err);

/* read a whole file into a NUL-terminated buffer (caller frees); refuses files over max_bytes */
nm_status nm_read_file(const char *path, size_t max_bytes, char **out, size_t *len, nm_error *err);

/* the extension of a path, lower case, without the dot ("" if none) */
void nm_path_ext(const char *path, char *ext, size_t n);

#endif
