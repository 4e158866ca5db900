/* Shared helpers for neckmon's cmocka tests.
 *
 * Tests run from the repository root. Reference data come from ../shared (the project's
 * shared folder beside the checkout; override with NM_SHARED=path). */
#ifndef NM_TEST_H
#define NM_TEST_H

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "neckmon/channel.h"
#include "neckmon/core.h"

/* path of a file under the shared folder, in a static buffer of the caller's */
static inline const char *nm_test_shared(char *buf, size_t n, const char *rel)
{
    const char *root = getenv("NM_SHARED");
    snprintf(buf, n, "%s/%s", root && *root ? root : NM_SHARED_DEFAULT, rel);
    return buf;
}

/* splitmix64: a deterministic stream of 64-bit numbers from the state *s */
static inline uint64_t nm_test_next_u64(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

/* a numeric CSV table: header names and rows of doubles */
typedef struct {
    char names[64][64];
    int ncol;
    double *v; /* nrow x ncol, row-major */
    size_t nrow;
} nm_test_table;

/* read a comma-separated table with one header row; non-numbers read as NAN */
static inline int nm_test_table_read(const char *path, nm_test_table *t)
{
    memset(t, 0, sizeof *t);
    FILE *fp = fopen(path, "r");
    if (!fp)
        return -1;
    char line[8192];
    if (!fgets(line, sizeof line, fp)) {
        fclose(fp);
        return -1;
    }
    for (char *tok = strtok(line, ",\r\n"); tok && t->ncol < 64; tok = strtok(NULL, ",\r\n"))
        snprintf(t->names[t->ncol++], 64, "%s", tok);
    size_t cap = 1024;
    t->v = malloc(cap * (size_t)t->ncol * sizeof(double));
    while (fgets(line, sizeof line, fp)) {
        if (t->nrow == cap) {
            cap *= 2;
            t->v = realloc(t->v, cap * (size_t)t->ncol * sizeof(double));
        }
        char *p = line;
        for (int c = 0; c < t->ncol; c++) {
            char *end;
            double x = strtod(p, &end);
            t->v[t->nrow * (size_t)t->ncol + (size_t)c] = end == p ? NAN : x;
            p = strchr(end, ',');
            if (!p)
                break;
            p++;
        }
        t->nrow++;
    }
    fclose(fp);
    return 0;
}

/* column index by name, -1 if absent */
static inline int nm_test_table_col(const nm_test_table *t, const char *name)
{
    for (int c = 0; c < t->ncol; c++)
        if (strcmp(t->names[c], name) == 0)
            return c;
    return -1;
}

static inline double nm_test_table_at(const nm_test_table *t, size_t row, int col)
{
    return t->v[row * (size_t)t->ncol + (size_t)col];
}

static inline void nm_test_table_free(nm_test_table *t)
{
    free(t->v);
    t->v = NULL;
}

/* assert two doubles agree to within tol, printing both on failure */
#define nm_assert_near(a, b, tol)                                                             \
    do {                                                                                      \
        double nm_a_ = (a), nm_b_ = (b), nm_t_ = (tol);                                       \
        if (!(fabs(nm_a_ - nm_b_) <= nm_t_))                                                  \
            fail_msg("%s = %.12g, expected %s = %.12g (tolerance %g)", #a, nm_a_, #b, nm_b_, \
                     nm_t_);                                                                  \
    } while (0)

/* assert a status is NM_OK, printing the error on failure */
#define nm_assert_ok(st, err)                                                                 \
    do {                                                                                      \
        nm_status nm_s_ = (st);                                                               \
        if (nm_s_ != NM_OK) {                                                                 \
            char nm_b_[2048];                                                                 \
            fail_msg("status %d: %s", (int)nm_s_, nm_error_format((err), nm_b_, sizeof nm_b_)); \
        }                                                                                     \
    } while (0)

/* add a channel of n samples y (copied) to set; code and role may be NULL */
static inline void nm_test_add_samples(nm_chset *set, const char *name, const char *code,
                                       const char *role, const char *unit, double t0, double dt,
                                       size_t n, int cfc, const double *y)
{
    nm_channel c;
    nm_error err;
    memset(&c, 0, sizeof c);
    snprintf(c.name, sizeof c.name, "%s", name);
    if (code) {
        snprintf(c.code, sizeof c.code, "%s", code);
        nm_assert_ok(nm_iso_code_parse(code, &c.iso, &err), &err);
        c.has_code = 1;
    }
    if (role)
        snprintf(c.role, sizeof c.role, "%s", role);
    snprintf(c.unit, sizeof c.unit, "%s", unit);
    snprintf(c.unit_in, sizeof c.unit_in, "%s", unit);
    c.t0 = t0;
    c.dt = dt;
    c.n = n;
    c.cfc = cfc;
    c.y = malloc(n * sizeof *c.y);
    assert_non_null(c.y);
    memcpy(c.y, y, n * sizeof *c.y);
    nm_assert_ok(nm_chset_add(set, &c, &err), &err);
}

/* add a channel of n samples to set: kind 0 a 50 Hz sine of amplitude 300 plus 0.125, kind 1 a
 * ramp 10 i - 3.25; code may be NULL */
static inline void nm_test_add_channel(nm_chset *set, const char *name, const char *code,
                                       const char *unit, double t0, double dt, size_t n, int cfc,
                                       int kind)
{
    double *y = malloc(n * sizeof *y);
    assert_non_null(y);
    for (size_t i = 0; i < n; i++)
        y[i] = kind == 0 ? 300.0 * sin(2 * 3.14159265358979323846 * 50.0 * (t0 + (double)i * dt)) + 0.125
                         : 10.0 * (double)i - 3.25;
    nm_test_add_samples(set, name, code, NULL, unit, t0, dt, n, cfc, y);
    free(y);
}

// b equals a channel by channel: names, codes, units, time base, filter class, samples
static inline void nm_test_assert_sets_equal(const nm_chset *a, const nm_chset *b)
{
    assert_int_equal(b->n, a->n);
    for (size_t i = 0; i < a->n; i++) {
        const nm_channel *x = &a->ch[i], *y = &b->ch[i];
        assert_string_equal(y->name, x->name);
        assert_string_equal(y->code, x->code);
        assert_int_equal(y->has_code, x->has_code);
        assert_string_equal(y->unit, x->unit);
        assert_int_equal(y->n, x->n);
        assert_int_equal(y->cfc, x->cfc);
        nm_assert_near(y->t0, x->t0, 1e-12);
        nm_assert_near(y->dt, x->dt, 1e-12 * x->dt);
        for (size_t k = 0; k < x->n; k++)
            nm_assert_near(y->y[k], x->y[k], 1e-12 * fmax(1.0, fabs(x->y[k])));
    }
}

/* ---- a temporary folder per test (cmocka setup/teardown) ---- */

#include <dirent.h>
#include <unistd.h>

typedef struct {
    char dir[256];
    char path[512];
} nm_test_tmpdir;

// a fresh temporary folder /tmp/nm_test_<tag>_XXXXXX in *state
static inline int nm_test_tmpdir_setup(void **state, const char *tag)
{
    nm_test_tmpdir *f = calloc(1, sizeof *f);
    snprintf(f->dir, sizeof f->dir, "/tmp/nm_test_%s_XXXXXX", tag);
    if (!mkdtemp(f->dir))
        return -1;
    *state = f;
    return 0;
}

// remove the folder and the files in it
static inline int nm_test_tmpdir_teardown(void **state)
{
    nm_test_tmpdir *f = *state;
    DIR *d = opendir(f->dir);
    struct dirent *e;
    while (d && (e = readdir(d))) {
        char p[600];
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) {
            snprintf(p, sizeof p, "%s/%s", f->dir, e->d_name);
            unlink(p);
        }
    }
    if (d)
        closedir(d);
    rmdir(f->dir);
    free(f);
    return 0;
}

// path of a file in the test's folder (valid until the next call)
static inline const char *nm_test_tmpdir_path(void **state, const char *name)
{
    nm_test_tmpdir *f = *state;
    snprintf(f->path, sizeof f->path, "%s/%s", f->dir, name);
    return f->path;
}

#endif
