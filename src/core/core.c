/* neckmon core: errors, checked allocation, atomic writes, small path helpers */
#define _GNU_SOURCE /* sync_file_range (Linux) */
#include "neckmon/core.h"

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

// reset an error
void nm_error_clear(nm_error *err)
{
    if (err)
        memset(err, 0, sizeof *err);
}

// fill an error and return its status
nm_status nm_error_setv(nm_error *err, nm_status st, const char *file, long line,
                        const char *where, const char *fmt, va_list ap)
{
    if (!err)
        return st;
    err->status = st;
    snprintf(err->file, sizeof err->file, "%s", file ? file : "");
    err->line = line;
    snprintf(err->where, sizeof err->where, "%s", where ? where : "");
    vsnprintf(err->msg, sizeof err->msg, fmt, ap);
    return st;
}

nm_status nm_error_set(nm_error *err, nm_status st, const char *file, long line,
                       const char *where, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    nm_error_setv(err, st, file, line, where, fmt, ap);
    va_end(ap);
    return st;
}

// "file:line: channel 'x': message"
const char *nm_error_format(const nm_error *err, char *buf, size_t n)
{
    size_t k = 0;
    buf[0] = '\0';
    if (err->file[0])
        k += (size_t)snprintf(buf + k, n - k, "%s:", err->file);
    if (err->line > 0 && k < n)
        k += (size_t)snprintf(buf + k, n - k, "%ld:", err->line);
    if (k > 0 && k < n)
        k += (size_t)snprintf(buf + k, n - k, " ");
    if (err->where[0] && k < n)
        k += (size_t)snprintf(buf + k, n - k, "%s: ", err->where);
    if (k < n)
        snprintf(buf + k, n - k, "%s", err->msg);
    return buf;
}

const char *nm_status_name(nm_status st)
{
    switch (st) {
    case NM_OK: return "ok";
    case NM_ERR_USAGE: return "usage error";
    case NM_ERR_INPUT: return "bad input";
    case NM_ERR_IO: return "i/o error";
    case NM_ERR_NOMEM: return "out of memory";
    case NM_ERR_SOLVER: return "solver failure";
    case NM_ERR_INTERNAL: return "internal error";
    }
    return "unknown status";
}

// calloc with an overflow check
void *nm_calloc(size_t n, size_t size)
{
    if (n == 0 || size == 0)
        return calloc(1, 1);
    if (n > SIZE_MAX / size)
        return NULL;
    return calloc(n, size);
}

// ---------------------------------------------------------------- atomic writes

void nm_atomic_tmp_name(const char *path, char *tmp, size_t n)
{
    snprintf(tmp, n, "%s.tmp.%ld", path, (long)getpid());
}

// flush tmp to disk, rename it onto path; tmp is removed on failure
nm_status nm_atomic_rename(const char *tmp, const char *path, nm_error *err)
{
    int fd = open(tmp, O_RDONLY);
    if (fd < 0) {
        int e = errno;
        remove(tmp);
        return nm_error_set(err, NM_ERR_IO, path, 0, NULL, "cannot reopen %s: %s", tmp, strerror(e));
    }
    int bad = fsync(fd) != 0;
    close(fd);
    if (bad) {
        remove(tmp);
        return nm_error_set(err, NM_ERR_IO, path, 0, NULL, "cannot sync %s", tmp);
    }
    if (rename(tmp, path) != 0) {
        int e = errno;
        remove(tmp);
        return nm_error_set(err, NM_ERR_IO, path, 0, NULL, "cannot rename %s: %s", tmp,
                            strerror(e));
    }
    return NM_OK;
}

nm_status nm_atomic_open(nm_atomic_file *af, const char *path, nm_error *err)
{
    memset(af, 0, sizeof *af);
    snprintf(af->path, sizeof af->path, "%s", path);
    nm_atomic_tmp_name(path, af->tmp, sizeof af->tmp);
    af->fp = fopen(af->tmp, "wb");
    if (!af->fp)
        return nm_error_set(err, NM_ERR_IO, path, 0, NULL, "cannot create %s: %s", af->tmp,
                            strerror(errno));
    return NM_OK;
}

nm_status nm_atomic_commit(nm_atomic_file *af, nm_error *err)
{
    nm_status st = nm_atomic_close(af, err);
    return st == NM_OK ? nm_atomic_rename(af->tmp, af->path, err) : st; // synced there
}

nm_status nm_atomic_close(nm_atomic_file *af, nm_error *err)
{
    if (!af->fp)
        return nm_error_set(err, NM_ERR_INTERNAL, af->path, 0, NULL, "file not open");
    int bad = ferror(af->fp) || fflush(af->fp) != 0;
#ifdef SYNC_FILE_RANGE_WRITE
    if (!bad) // the disk starts on it now, while the caller goes on; nm_atomic_place_all waits
        (void)sync_file_range(fileno(af->fp), 0, 0, SYNC_FILE_RANGE_WRITE);
#endif
    bad |= fclose(af->fp) != 0;
    af->fp = NULL;
    if (bad) {
        remove(af->tmp);
        return nm_error_set(err, NM_ERR_IO, af->path, 0, NULL, "write failed");
    }
    return NM_OK;
}

nm_status nm_atomic_place_all(nm_atomic_file *const *af, int n, nm_error *err)
{
    nm_status st = NM_OK;
    int placed = 0;
    for (int i = 0; i < n && st == NM_OK; i++) {
        int fd = open(af[i]->tmp, O_RDONLY);
        if (fd < 0 || fsync(fd) != 0)
            st = nm_error_set(err, NM_ERR_IO, af[i]->path, 0, NULL, "cannot sync %s: %s",
                              af[i]->tmp, strerror(errno));
        if (fd >= 0)
            close(fd);
    }
    for (; placed < n && st == NM_OK; placed++)
        if (rename(af[placed]->tmp, af[placed]->path) != 0)
            st = nm_error_set(err, NM_ERR_IO, af[placed]->path, 0, NULL, "cannot rename %s: %s",
                              af[placed]->tmp, strerror(errno));
    for (int i = placed; st != NM_OK && i < n; i++)
        remove(af[i]->tmp);
    return st;
}

nm_status nm_atomic_write_text_unsynced(nm_atomic_file *af, const char *path, const char *text,
                                        nm_error *err)
{
    nm_status st = nm_atomic_open(af, path, err);
    if (st != NM_OK)
        return st;
    if (fputs(text, af->fp) == EOF || fputc('\n', af->fp) == EOF) {
        nm_atomic_abort(af);
        return nm_error_set(err, NM_ERR_IO, path, 0, NULL, "write failed: %s", strerror(errno));
    }
    return nm_atomic_close(af, err);
}

nm_status nm_atomic_write_text(const char *path, const char *text, nm_error *err)
{
    nm_atomic_file af;
    nm_status st = nm_atomic_write_text_unsynced(&af, path, text, err);
    return st == NM_OK ? nm_atomic_rename(af.tmp, af.path, err) : st;
}

long nm_text_line(const char *text, size_t len, const char *at)
{
    long line = 1;
    for (const char *p = text; at && p < at && p < text + len; p++)
        line += *p == '\n';
    return line;
}

double nm_pearson(const double *x, const double *y, size_t n)
{
    double mx = 0.0, my = 0.0;
    for (size_t i = 0; i < n; i++) {
        mx += x[i];
        my += y[i];
    }
    mx /= (double)n;
    my /= (double)n;
    double sxy = 0.0, sxx = 0.0, syy = 0.0;
    for (size_t i = 0; i < n; i++) {
        sxy += (x[i] - mx) * (y[i] - my);
        sxx += (x[i] - mx) * (x[i] - mx);
        syy += (y[i] - my) * (y[i] - my);
    }
    if (!(sxx > 0.0) || !(syy > 0.0))
        return NAN;
    return sxy / sqrt(sxx * syy);
}

void nm_atomic_abort(nm_atomic_file *af)
{
    if (af->fp) {
        fclose(af->fp);
        af->fp = NULL;
    }
    if (af->tmp[0])
        remove(af->tmp);
}

// ---------------------------------------------------------------- files and paths

nm_status nm_mkdir_p(const char *dir, nm_error *err)
{
    char buf[1024];
    if (snprintf(buf, sizeof buf, "%s", dir) >= (int)sizeof buf)
        return nm_error_set(err, NM_ERR_USAGE, dir, 0, NULL, "path too long");
    for (char *p = buf + 1; *p; p++) {
        if (*p != '/')
            continue;
        *p = '\0';
        if (mkdir(buf, 0777) != 0 && errno != EEXIST)
            return nm_error_set(err, NM_ERR_IO, buf, 0, NULL, "cannot create folder: %s",
                                strerror(errno));
        *p = '/';
    }
    if (mkdir(buf, 0777) != 0 && errno != EEXIST)
        return nm_error_set(err, NM_ERR_IO, buf, 0, NULL, "cannot create folder: %s",
                            strerror(errno));
    return NM_OK;
}

nm_status nm_read_file(const char *path, size_t max_bytes, char **out, size_t *len, nm_error *err)
{
    *out = NULL;
    if (len)
        *len = 0;
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return nm_error_set(err, NM_ERR_INPUT, path, 0, NULL, "cannot open: %s", strerror(errno));
    struct stat st;
    if (fstat(fileno(fp), &st) != 0 || !S_ISREG(st.st_mode)) {
        fclose(fp);
        return nm_error_set(err, NM_ERR_INPUT, path, 0, NULL, "not a regular file");
    }
    if ((size_t)st.st_size > max_bytes) {
        fclose(fp);
        return nm_error_set(err, NM_ERR_INPUT, path, 0, NULL,
                            "file is %lld bytes, more than the %zu accepted",
                            (long long)st.st_size, max_bytes);
    }
    size_t n = (size_t)st.st_size;
    char *buf = malloc(n + 1);
    if (!buf) {
        fclose(fp);
        return nm_error_set(err, NM_ERR_NOMEM, path, 0, NULL, "out of memory");
    }
    size_t got = fread(buf, 1, n, fp);
    fclose(fp);
    if (got != n) {
        free(buf);
        return nm_error_set(err, NM_ERR_IO, path, 0, NULL, "short read");
    }
    buf[n] = '\0';
    *out = buf;
    if (len)
        *len = n;
    return NM_OK;
}

void nm_path_ext(const char *path, char *ext, size_t n)
{
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    const char *dot = strrchr(base, '.');
    size_t k = 0;
    if (dot && dot != base)
        for (const char *p = dot + 1; *p && k + 1 < n; p++)
            ext[k++] = (char)tolower((unsigned char)*p);
    ext[k] = '\0';
}
