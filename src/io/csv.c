/* CSV channel tables: a header row, time in the first column, one channel per other column.
 *
 *   # comment lines start with '#'
 *   time_ms, t1.ax [g], 11HEAD0000H3ACXA [m/s^2]
 *   0.0, 0.01, 0.2
 *
 * The first column is the time: `time` or `time_s` (seconds), `time_ms` (milliseconds), or any
 * name with a unit in brackets (`t [ms]`). Every other column names an ISO 13499 code, a role or
 * any other name (a mapping file can give it a role), with its unit in brackets. A column of any
 * other name may leave its unit out (`time_ms,mean,mean_plus_1sd`, as in tables of published
 * curves): it is read as dimensionless, unit "1", with a warning; a code or a role must give its
 * unit. Comma or semicolon separated; the sample interval must be uniform. */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "core/decimal.h"
#include "neckmon/io.h"

#define CSV_MAX_COLS 4096

typedef struct {
    const char *p, *end; /* cursor into the buffer */
    long line;           /* line number of the line being read */
    const char *name;
} csv_reader;

// next line (without its line end) that is not blank or a comment; 0 at the end
static int next_line(csv_reader *r, const char **s, size_t *len)
{
    while (r->p < r->end) {
        const char *b = r->p;
        const char *e = memchr(b, '\n', (size_t)(r->end - b));
        if (!e)
            e = r->end;
        r->p = e < r->end ? e + 1 : e;
        r->line++;
        size_t n = (size_t)(e - b);
        if (n && b[n - 1] == '\r')
            n--;
        size_t k = 0;
        while (k < n && isspace((unsigned char)b[k]))
            k++;
        if (k == n || b[k] == '#')
            continue;
        *s = b;
        *len = n;
        return 1;
    }
    return 0;
}

// copy field i of a line into out, trimmed; returns the number of fields on the line
static size_t split_fields(const char *s, size_t len, char sep, char **out, size_t max, char *buf,
                           size_t bufn)
{
    size_t nf = 0, k = 0;
    const char *f = s;
    for (size_t i = 0; i <= len; i++) {
        if (i < len && s[i] != sep)
            continue;
        const char *a = f, *b = s + i;
        while (a < b && isspace((unsigned char)*a)) a++;
        while (b > a && isspace((unsigned char)b[-1])) b--;
        if (a < b && *a == '"' && b[-1] == '"' && b - a >= 2) { a++; b--; }
        if (nf < max && k + (size_t)(b - a) + 1 <= bufn) {
            out[nf] = buf + k;
            memcpy(buf + k, a, (size_t)(b - a));
            k += (size_t)(b - a);
            buf[k++] = '\0';
        }
        nf++;
        f = s + i + 1;
    }
    return nf;
}

// split "name [unit]" into its parts; unit "" if there are no brackets
static int split_unit(const char *field, char *name, size_t nn, char *unit, size_t nu)
{
    const char *lb = strchr(field, '[');
    if (!lb) {
        snprintf(name, nn, "%s", field);
        unit[0] = '\0';
        return 0;
    }
    const char *rb = strchr(lb, ']');
    if (!rb || rb[1] != '\0')
        return -1;
    size_t k = (size_t)(lb - field);
    while (k > 0 && isspace((unsigned char)field[k - 1]))
        k--;
    snprintf(name, nn, "%.*s", (int)k, field);
    snprintf(unit, nu, "%.*s", (int)(rb - lb - 1), lb + 1);
    return 0;
}

// strict number: the whole field, finite
static int parse_number(const char *s, double *v)
{
    if (!*s)
        return -1;
    if (nm_decimal_fast(s, strlen(s), v))
        return 0; // the common case: the value strtod gives, without strtod
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    if (end == s || *end != '\0' || !isfinite(*v))
        return -1;
    return 0;
}

// the time column's scale to seconds from its header
static int time_scale(const char *name, const char *unit, double *scale)
{
    if (unit[0]) {
        const char *si;
        if (nm_unit_to_si(unit, scale, &si, NULL) != NM_OK || strcmp(si, "s") != 0)
            return -1;
        return 0;
    }
    if (strcasecmp(name, "time") == 0 || strcasecmp(name, "time_s") == 0 || strcasecmp(name, "t") == 0)
        *scale = 1.0;
    else if (strcasecmp(name, "time_ms") == 0)
        *scale = 1e-3;
    else
        return -1;
    return 0;
}

typedef struct {
    size_t ncol;       /* columns including time */
    char **names;      /* per column */
    double *scale;     /* to SI, per column */
    double *data;      /* rows x ncol */
    size_t rows, cap;
    long *col_line;    /* unused: header line for all */
} csv_table;

static void table_free(csv_table *t)
{
    if (t->names)
        for (size_t i = 0; i < t->ncol; i++)
            free(t->names[i]);
    free(t->names);
    free(t->scale);
    free(t->data);
    memset(t, 0, sizeof *t);
}

// the header row: time column and channel columns with units
static nm_status parse_header(csv_reader *r, char sep, const char *s, size_t len, csv_table *t,
                              nm_chset *set, nm_error *err)
{
    char *buf = malloc(len + 1), **f = malloc(CSV_MAX_COLS * sizeof *f);
    nm_status st = NM_OK;
    if (!buf || !f) {
        st = nm_error_set(err, NM_ERR_NOMEM, r->name, r->line, NULL, "out of memory");
        goto done;
    }
    size_t nf = split_fields(s, len, sep, f, CSV_MAX_COLS, buf, len + 1);
    if (nf > CSV_MAX_COLS) {
        st = nm_error_set(err, NM_ERR_INPUT, r->name, r->line, NULL, "%zu columns, more than %d",
                          nf, CSV_MAX_COLS);
        goto done;
    }
    if (nf < 2) {
        st = nm_error_set(err, NM_ERR_INPUT, r->name, r->line, NULL,
                          "header has %zu column(s); expected time and at least one channel "
                          "(separator ',' or ';')", nf);
        goto done;
    }
    char unitless[600] = "";
    size_t n_unitless = 0, k_unitless = 0;
    t->ncol = nf;
    t->names = calloc(nf, sizeof *t->names);
    t->scale = calloc(nf, sizeof *t->scale);
    if (!t->names || !t->scale) {
        st = nm_error_set(err, NM_ERR_NOMEM, r->name, r->line, NULL, "out of memory");
        goto done;
    }
    for (size_t c = 0; c < nf; c++) {
        char name[128], unit[32];
        if (split_unit(f[c], name, sizeof name, unit, sizeof unit) != 0 || !name[0]) {
            st = nm_error_set(err, NM_ERR_INPUT, r->name, r->line, NULL,
                              "column %zu header '%.60s': expected 'name [unit]'", c + 1, f[c]);
            goto done;
        }
        t->names[c] = strdup(name);
        if (c == 0) {
            if (time_scale(name, unit, &t->scale[0]) != 0) {
                st = nm_error_set(err, NM_ERR_INPUT, r->name, r->line, NULL,
                                  "first column '%.60s' is not a time: expected time, time_s, "
                                  "time_ms or a time unit in brackets", f[c]);
                goto done;
            }
            continue;
        }
        int is_code = nm_iso_code_valid(name), is_role = nm_role_valid(name);
        if (!unit[0] && (is_code || is_role)) {
            st = nm_error_set(err, NM_ERR_INPUT, r->name, r->line, name,
                              "column %zu has no unit: expected '%s [unit]'", c + 1, name);
            goto done;
        }
        if (!unit[0] && n_unitless++ < 8) // names of the first few for the warning
            k_unitless += (size_t)snprintf(unitless + k_unitless, sizeof unitless - k_unitless,
                                           "%s'%.60s'", k_unitless ? ", " : "", name);
        const char *si;
        nm_error uerr;
        if (nm_unit_to_si(unit[0] ? unit : "1", &t->scale[c], &si, &uerr) != NM_OK) {
            st = nm_error_set(err, NM_ERR_INPUT, r->name, r->line, name, "%s", uerr.msg);
            goto done;
        }
        for (size_t j = 1; j < c; j++)
            if (strcmp(t->names[j], name) == 0) {
                st = nm_error_set(err, NM_ERR_INPUT, r->name, r->line, name,
                                  "duplicate column (also column %zu)", j + 1);
                goto done;
            }
        nm_channel ch = {0};
        snprintf(ch.name, sizeof ch.name, "%s", name);
        snprintf(ch.unit, sizeof ch.unit, "%.15s", si);
        snprintf(ch.unit_in, sizeof ch.unit_in, "%.23s", unit);
        snprintf(ch.src_file, sizeof ch.src_file, "%s", r->name);
        ch.src_line = r->line;
        if (is_code) {
            snprintf(ch.code, sizeof ch.code, "%.16s", name);
            nm_iso_code_parse(name, &ch.iso, NULL);
            ch.has_code = 1;
            int cfc = nm_filter_class_cfc(ch.iso.filter_class);
            ch.cfc = cfc > 0 ? cfc : 0;
        } else if (is_role) {
            snprintf(ch.role, sizeof ch.role, "%.23s", name);
        }
        if ((st = nm_chset_add(set, &ch, err)) != NM_OK)
            goto done;
    }
    if (n_unitless)
        nm_chset_warn(set, "%s:%ld: %zu column(s) without a unit read as dimensionless (1): %s%s; "
                      "write 'name [unit]' or give the unit in a mapping file", r->name, r->line,
                      n_unitless, unitless, n_unitless > 8 ? ", ..." : "");
done:
    free(buf);
    free(f);
    return st;
}

// the data rows: numbers only, as many as the header has columns
static nm_status parse_rows(csv_reader *r, char sep, csv_table *t, nm_error *err)
{
    const char *s;
    size_t len;
    while (next_line(r, &s, &len)) {
        if (t->rows == t->cap) {
            size_t cap = t->cap ? 2 * t->cap : 1024;
            if (cap > NM_MAX_SAMPLES || cap > ((size_t)-1) / (t->ncol * sizeof(double)))
                return nm_error_set(err, NM_ERR_INPUT, r->name, r->line, NULL,
                                    "more than %zu rows", NM_MAX_SAMPLES);
            double *d = realloc(t->data, cap * t->ncol * sizeof *d);
            if (!d)
                return nm_error_set(err, NM_ERR_NOMEM, r->name, r->line, NULL, "out of memory");
            t->data = d;
            t->cap = cap;
        }
        double *row = t->data + t->rows * t->ncol;
        size_t c = 0;
        const char *f = s;
        for (size_t i = 0; i <= len; i++) {
            if (i < len && s[i] != sep)
                continue;
            char tok[64];
            const char *a = f, *b = s + i;
            while (a < b && isspace((unsigned char)*a)) a++;
            while (b > a && isspace((unsigned char)b[-1])) b--;
            if (c >= t->ncol)
                return nm_error_set(err, NM_ERR_INPUT, r->name, r->line, NULL,
                                    "more than the %zu columns of the header", t->ncol);
            size_t n = (size_t)(b - a);
            if (n >= sizeof tok || (memcpy(tok, a, n), tok[n] = '\0', parse_number(tok, &row[c]) != 0))
                return nm_error_set(err, NM_ERR_INPUT, r->name, r->line, c ? t->names[c] : "time",
                                    "column %zu: '%.*s' is not a finite number", c + 1,
                                    (int)(n > 40 ? 40 : n), a);
            c++;
            f = s + i + 1;
        }
        if (c != t->ncol)
            return nm_error_set(err, NM_ERR_INPUT, r->name, r->line, NULL,
                                "%zu values, expected %zu (one per header column)", c, t->ncol);
        t->rows++;
    }
    return NM_OK;
}

// uniform time check and hand the columns to the channels
static nm_status columns_to_channels(csv_reader *r, csv_table *t, long first_data_line,
                                     nm_chset *set, nm_error *err)
{
    if (t->rows < 2)
        return nm_error_set(err, NM_ERR_INPUT, r->name, first_data_line, NULL,
                            "%zu data row(s); expected at least 2", t->rows);
    double t0 = t->data[0] * t->scale[0];
    double dt = (t->data[(t->rows - 1) * t->ncol] - t->data[0]) * t->scale[0] / (double)(t->rows - 1);
    if (!(dt > 0))
        return nm_error_set(err, NM_ERR_INPUT, r->name, first_data_line, "time",
                            "time does not increase");
    for (size_t i = 1; i < t->rows; i++) {
        double ti = t->data[i * t->ncol] * t->scale[0];
        if (fabs(ti - (t0 + (double)i * dt)) > 1e-6 * dt + 1e-9 * fabs(ti))
            return nm_error_set(err, NM_ERR_INPUT, r->name, 0, "time",
                                "row %zu: time %.9g s breaks the uniform interval %.9g s "
                                "(neckmon needs uniformly sampled channels)", i + 1, ti, dt);
    }
    for (size_t c = 1; c < t->ncol; c++) {
        nm_channel *ch = &set->ch[c - 1];
        ch->y = nm_calloc(t->rows, sizeof(double));
        if (!ch->y)
            return nm_error_set(err, NM_ERR_NOMEM, r->name, 0, NULL, "out of memory");
        for (size_t i = 0; i < t->rows; i++)
            ch->y[i] = t->data[i * t->ncol + c] * t->scale[c];
        ch->n = t->rows;
        ch->t0 = t0;
        ch->dt = dt;
    }
    return NM_OK;
}

nm_status nm_parse_csv(const char *buf, size_t len, const char *name, nm_chset *set, nm_error *err)
{
    csv_reader r = {buf, buf + len, 0, name};
    csv_table t = {0};
    const char *s;
    size_t n;
    nm_status st;
    if (len > 0 && memchr(buf, '\0', len))
        return nm_error_set(err, NM_ERR_INPUT, name, 0, NULL, "binary data: expected a text table");
    if (!next_line(&r, &s, &n))
        return nm_error_set(err, NM_ERR_INPUT, name, 0, NULL, "no header row: the file is empty");
    char sep = memchr(s, ';', n) && !memchr(s, ',', n) ? ';' : ',';
    if ((st = parse_header(&r, sep, s, n, &t, set, err)) != NM_OK)
        goto fail;
    long first = r.line + 1;
    if ((st = parse_rows(&r, sep, &t, err)) != NM_OK)
        goto fail;
    if ((st = columns_to_channels(&r, &t, first, set, err)) != NM_OK)
        goto fail;
    table_free(&t);
    snprintf(set->source, sizeof set->source, "%s", name);
    snprintf(set->format, sizeof set->format, "csv");
    nm_chset_assign_roles(set);
    return NM_OK;
fail:
    table_free(&t);
    nm_chset_free(set);
    return st;
}

nm_status nm_read_csv(const char *path, nm_chset *set, nm_error *err)
{
    char *buf;
    size_t len;
    nm_status st = nm_read_file(path, NM_MAX_FILE_BYTES, &buf, &len, err);
    if (st != NM_OK)
        return st;
    st = nm_parse_csv(buf, len, path, set, err);
    free(buf);
    return st;
}

// ---------------------------------------------------------------- writer

// the column header of a channel: its code, else its role, else its name
static const char *column_name(const nm_channel *c)
{
    return c->code[0] ? c->code : c->role[0] ? c->role : c->name;
}

nm_status nm_write_csv(const nm_chset *set, const char *path, nm_error *err)
{
    if (set->n == 0)
        return nm_error_set(err, NM_ERR_USAGE, path, 0, NULL, "no channels to write");
    if (!nm_chset_uniform(set))
        return nm_error_set(err, NM_ERR_USAGE, path, 0, NULL,
                            "CSV needs one time base: the channels differ in t0, dt or length");
    for (size_t c = 0; c < set->n; c++)
        if (strpbrk(column_name(&set->ch[c]), ",;[]\"\n"))
            return nm_error_set(err, NM_ERR_USAGE, path, 0, set->ch[c].name,
                                "channel name holds a CSV separator or bracket");
    nm_atomic_file af;
    nm_status st = nm_atomic_open(&af, path, err);
    if (st != NM_OK)
        return st;
    fprintf(af.fp, "# neckmon channels, SI units; source: %s\n", set->source);
    fprintf(af.fp, "time [s]");
    for (size_t c = 0; c < set->n; c++)
        fprintf(af.fp, ",%s [%s]", column_name(&set->ch[c]), set->ch[c].unit);
    fputc('\n', af.fp);
    for (size_t i = 0; i < set->ch[0].n; i++) {
        fprintf(af.fp, "%.17g", nm_channel_time(&set->ch[0], i));
        for (size_t c = 0; c < set->n; c++)
            fprintf(af.fp, ",%.17g", set->ch[c].y[i]);
        fputc('\n', af.fp);
    }
    return nm_atomic_commit(&af, err);
}
