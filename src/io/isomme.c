/* ISO-MME (ISO/TS 13499) test folders: reader and writer (standards.md section 2).
 *
 * Paths read: a test folder <test>/ (with <test>.mme and Channel/<test>.chn), the .mme, the
 * .chn, or one channel file <test>.NNN. Decisions where the standard leaves room:
 *
 * - A line "key : value" splits at its first ':'; the key is trimmed (the 28-character padding
 *   is not required) and matched without regard to case. A channel file's header ends at the
 *   first non-blank line without a ':'; one value per line follows. A kept key given twice is
 *   an error; unknown keys and repeated 'Comments' are ignored.
 * - CR/LF or LF line ends. Names and titles are kept as UTF-8: bytes that are not valid UTF-8
 *   are read as ISO-8859-1 (its C1 range 0x80-0x9f and control bytes become '?').
 * - NOVALUE (or an empty value) in the header is a missing value. NOVALUE among the samples is
 *   refused: neckmon needs complete channels (no documented fill-in rule exists).
 * - Channel files are named from the number in "Name of channel NNN" (<stem>.NNN, stem from
 *   the .chn's own name), never from a listed text, so no .chn line can name a file outside
 *   the Channel folder. A listed code that looks like a path ('..', '\', a leading '/') or a
 *   non-numeric NNN is refused all the same. The code written in a channel file's own
 *   'Channel code' is authoritative; the .chn code is used only to find an explicit-time
 *   reference when a single channel file is read.
 * - Listed channels whose file is missing are skipped with one warning; a folder without a
 *   .mme gets a warning too.
 * - Explicit time: the channel named by 'Reference channel name' (its code, name or file name)
 *   supplies the times; it must itself have implicit time, be in a time unit, have the same
 *   number of samples and lie on a uniform grid to 1e-6 of its span.
 * - Header check values (maximum, minimum and their times) are compared with the data after
 *   reading; a mismatch is a warning, as is a 'Data status' other than ok.
 * - Filter class: the numeric 'Channel frequency class' wins over the code's filter letter
 *   (a writer that filtered after the code was given records the class there).
 * - Numbers are read as strtod reads them (most by nm_decimal_fast, exactly the same value), so
 *   the C locale's '.' decimal point is assumed (the library never calls setlocale).
 */
#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "core/decimal.h"
#include "isomme_internal.h"
#include "neckmon/channel.h"
#include "neckmon/core.h"
#include "neckmon/io.h"

#define PATH_BUF 1024
#define QUOTE_BUF 48
#define MAX_CHANNEL_INDEX 99999u /* NNN of "Name of channel NNN": up to 5 digits */
#define MISSING_NAMED 3          /* missing channel files named in the warning */

// ---------------------------------------------------------------- text spans and lines

/* a piece of the input buffer: not NUL-terminated */
typedef struct {
    const char *s;
    size_t n;
} span;

/* a cursor over the lines of a buffer */
typedef struct {
    const char *p, *end;
    long line; /* number of the line last returned */
} line_cursor;

// blanks inside a line (line ends are handled by next_line)
static int is_blank(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

// v without leading and trailing blanks
static span span_trim(span v)
{
    while (v.n && is_blank(v.s[0])) {
        v.s++;
        v.n--;
    }
    while (v.n && is_blank(v.s[v.n - 1]))
        v.n--;
    return v;
}

// 1 if v equals word, ignoring case
static int span_is(span v, const char *word)
{
    size_t k = strlen(word);
    return v.n == k && strncasecmp(v.s, word, k) == 0;
}

// 1 if v holds no value: empty or NOVALUE
static int span_missing(span v)
{
    v = span_trim(v);
    return v.n == 0 || span_is(v, "NOVALUE");
}

// 1 if the whole buffer is white space
static int buffer_empty(const char *buf, size_t len)
{
    for (size_t i = 0; i < len; i++)
        if (!is_blank(buf[i]) && buf[i] != '\n')
            return 0;
    return 1;
}

// the next line without its line end (LF, CR/LF); 0 at the end of the buffer
static int next_line(line_cursor *c, span *out)
{
    if (c->p >= c->end)
        return 0;
    const char *b = c->p;
    const char *e = memchr(b, '\n', (size_t)(c->end - b));
    c->p = e ? e + 1 : c->end;
    if (!e)
        e = c->end;
    while (e > b && e[-1] == '\r')
        e--;
    c->line++;
    out->s = b;
    out->n = (size_t)(e - b);
    return 1;
}

// split "key : value" at the first ':' (both trimmed); 0 if the line has no ':'
static int split_key_value(span line, span *key, span *val)
{
    const char *colon = memchr(line.s, ':', line.n);
    if (!colon)
        return 0;
    key->s = line.s;
    key->n = (size_t)(colon - line.s);
    val->s = colon + 1;
    val->n = line.n - key->n - 1;
    *key = span_trim(*key);
    *val = span_trim(*val);
    return 1;
}

// ---------------------------------------------------------------- numbers

enum { NUM_OK = 0, NUM_BAD = -1, NUM_NONFINITE = -2, NUM_RANGE = -3 };

// 1 if v spells NaN or Inf in any case, signed or not
static int spells_nonfinite(span v)
{
    if (v.n && (v.s[0] == '+' || v.s[0] == '-')) {
        v.s++;
        v.n--;
    }
    return span_is(v, "nan") || span_is(v, "inf") || span_is(v, "infinity") ||
           (v.n > 3 && strncasecmp(v.s, "nan(", 4) == 0);
}

// a plain decimal number [+-]digits[.digits][e[+-]digits] that fits a finite double
static int parse_number(span v, double *x)
{
    char b[128];
    v = span_trim(v);
    if (v.n < sizeof b && nm_decimal_fast(v.s, v.n, x))
        return NUM_OK; // the common case: the value strtod gives, without strtod
    if (spells_nonfinite(v))
        return NUM_NONFINITE;
    if (v.n == 0 || v.n >= sizeof b)
        return NUM_BAD;
    memcpy(b, v.s, v.n);
    b[v.n] = '\0';
    size_t i = 0, digits = 0;
    if (b[i] == '+' || b[i] == '-')
        i++;
    for (; isdigit((unsigned char)b[i]); i++)
        digits++;
    if (b[i] == '.')
        for (i++; isdigit((unsigned char)b[i]); i++)
            digits++;
    if (digits == 0)
        return NUM_BAD;
    if (b[i] == 'e' || b[i] == 'E') {
        i++;
        if (b[i] == '+' || b[i] == '-')
            i++;
        if (!isdigit((unsigned char)b[i]))
            return NUM_BAD;
        while (isdigit((unsigned char)b[i]))
            i++;
    }
    if (i != v.n) // trailing text, or a NUL byte inside
        return NUM_BAD;
    double r = strtod(b, NULL);
    if (!isfinite(r))
        return NUM_RANGE;
    *x = r;
    return NUM_OK;
}

// a non-negative whole number of decimal digits (an optional leading '+')
static int parse_count(span v, unsigned long long *out)
{
    v = span_trim(v);
    if (v.n && v.s[0] == '+') {
        v.s++;
        v.n--;
    }
    if (v.n == 0)
        return NUM_BAD;
    unsigned long long r = 0;
    for (size_t i = 0; i < v.n; i++) {
        if (!isdigit((unsigned char)v.s[i]))
            return NUM_BAD;
        if (r > (ULLONG_MAX - 9) / 10)
            return NUM_RANGE;
        r = r * 10 + (unsigned)(v.s[i] - '0');
    }
    *out = r;
    return NUM_OK;
}

// what went wrong with a number, for messages
static const char *number_problem(int r)
{
    switch (r) {
    case NUM_NONFINITE: return "is not finite (NaN or Inf)";
    case NUM_RANGE: return "is out of the range of a double";
    default: return "is not a number";
    }
}

// ---------------------------------------------------------------- text as UTF-8

// length of the valid UTF-8 sequence at s (n bytes available), 0 if there is none
static size_t utf8_seq(const unsigned char *s, size_t n)
{
    unsigned c = s[0], min;
    size_t k;
    if (c < 0x80)
        return 1;
    if (c >= 0xc2 && c <= 0xdf)
        k = 2, min = 0x80;
    else if (c >= 0xe0 && c <= 0xef)
        k = 3, min = 0x800;
    else if (c >= 0xf0 && c <= 0xf4)
        k = 4, min = 0x10000;
    else
        return 0;
    if (n < k)
        return 0;
    unsigned cp = c & (0x7fu >> k);
    for (size_t i = 1; i < k; i++) {
        if ((s[i] & 0xc0) != 0x80)
            return 0;
        cp = (cp << 6) | (s[i] & 0x3fu);
    }
    if (cp < min || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff))
        return 0;
    return k;
}

// 1 if v is valid UTF-8 throughout
static int utf8_valid(span v)
{
    for (size_t i = 0; i < v.n;) {
        size_t k = utf8_seq((const unsigned char *)v.s + i, v.n - i);
        if (!k)
            return 0;
        i += k;
    }
    return 1;
}

// v into dst as UTF-8 (kept if UTF-8 already, else read as ISO-8859-1); control bytes become
// '?'; a cut at the end of dst never splits a character. Returns the input bytes taken
static size_t copy_utf8(char *dst, size_t n, span v)
{
    int latin1 = !utf8_valid(v);
    size_t k = 0, i = 0;
    while (i < v.n) {
        unsigned char c = (unsigned char)v.s[i], out[4];
        size_t m = 1, used = 1;
        out[0] = c;
        if (c < 0x20 || c == 0x7f || (latin1 && c >= 0x80 && c < 0xa0)) {
            out[0] = '?';
        } else if (latin1 && c >= 0x80) {
            out[0] = (unsigned char)(0xc0 | (c >> 6));
            out[1] = (unsigned char)(0x80 | (c & 0x3f));
            m = 2;
        } else if (c >= 0x80) {
            m = used = utf8_seq((const unsigned char *)v.s + i, v.n - i);
            memcpy(out, v.s + i, m);
        }
        if (k + m + 1 > n)
            break;
        memcpy(dst + k, out, m);
        k += m;
        i += used;
    }
    if (n)
        dst[k] = '\0';
    return i;
}

// v as UTF-8 text for messages (see copy_utf8), ending in "..." if it had to be cut
static const char *span_quote(span v, char *buf, size_t n)
{
    size_t taken = copy_utf8(buf, n - 3, v);
    if (taken < v.n)
        strcat(buf, "...");
    return buf;
}

// ---------------------------------------------------------------- paths

// the file name part of path (after the last '/')
static const char *path_file(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

// the folder part of path ("." if it has none, "/" for the root)
static void path_dir(const char *path, char *out, size_t n)
{
    const char *s = strrchr(path, '/');
    if (!s)
        snprintf(out, n, ".");
    else if (s == path)
        snprintf(out, n, "/");
    else
        snprintf(out, n, "%.*s", (int)(s - path), path);
}

// the file name of path without its extension
static void path_stem(const char *path, char *out, size_t n)
{
    const char *f = path_file(path);
    const char *dot = strrchr(f, '.');
    size_t k = dot && dot != f ? (size_t)(dot - f) : strlen(f);
    snprintf(out, n, "%.*s", (int)k, f);
}

// "a/b" into out (a "" gives b); -1 if it does not fit
static int path_join(char *out, size_t n, const char *a, const char *b)
{
    int k;
    if (!a[0])
        k = snprintf(out, n, "%s", b);
    else if (a[strlen(a) - 1] == '/')
        k = snprintf(out, n, "%s%s", a, b);
    else
        k = snprintf(out, n, "%s/%s", a, b);
    return k < 0 || (size_t)k >= n ? -1 : 0;
}

// 1 if the file name's stem (before its last '.') equals stem, ignoring case
static int stem_is(const char *file, const char *stem)
{
    const char *dot = strrchr(file, '.');
    size_t k = dot && dot != file ? (size_t)(dot - file) : strlen(file);
    return strlen(stem) == k && strncasecmp(file, stem, k) == 0;
}

// 1 if name matches what find_entry looks for: a folder called what, or a file ending in .what
static int entry_matches(const char *name, const char *what, int want_dir)
{
    if (want_dir)
        return strcasecmp(name, what) == 0;
    const char *dot = strrchr(name, '.');
    return dot && dot != name && strcasecmp(dot + 1, what) == 0;
}

// the entry of dir that is a folder named what (want_dir) or a file ending in .what, any case;
// prefer (a stem, or NULL) picks among several. 0 found, 1 none, 2 several
static int find_entry(const char *dir, const char *what, int want_dir, const char *prefer,
                      char *out, size_t n)
{
    DIR *d = opendir(dir);
    if (!d)
        return 1;
    int count = 0, preferred = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        char full[PATH_BUF];
        struct stat st;
        if (e->d_name[0] == '.' || !entry_matches(e->d_name, what, want_dir) ||
            path_join(full, sizeof full, dir, e->d_name) != 0 || stat(full, &st) != 0 ||
            (want_dir ? !S_ISDIR(st.st_mode) : !S_ISREG(st.st_mode)))
            continue;
        int pref = prefer && (want_dir ? strcmp(e->d_name, prefer) == 0 : stem_is(e->d_name, prefer));
        count++;
        if ((pref && !preferred) || (count == 1 && !preferred))
            snprintf(out, n, "%s", full);
        preferred |= pref;
    }
    closedir(d);
    if (preferred || count == 1)
        return 0;
    return count ? 2 : 1;
}

// 1 if ext (lower case, no dot) is a channel file's number: 1 to 5 digits
static int is_channel_ext(const char *ext)
{
    size_t k = strlen(ext);
    if (k < 1 || k > 5)
        return 0;
    for (size_t i = 0; i < k; i++)
        if (!isdigit((unsigned char)ext[i]))
            return 0;
    return 1;
}

// ---------------------------------------------------------------- channel file: header

/* the header keys neckmon keeps (standards.md 2.5); all others are accepted and ignored */
enum {
    K_CODE, K_REF, K_REF_NAME, K_NAME, K_CFC, K_DT, K_UNIT, K_T0, K_N,
    K_MAX, K_TMAX, K_MIN, K_TMIN, K_STATUS, K_COUNT
};

static const char *const HDR_KEYS[K_COUNT] = {
    "Channel code", "Reference channel", "Reference channel name", "Name of the channel",
    "Channel frequency class", "Sampling interval", "Unit", "Time of first sample",
    "Number of samples", "First global maximum value", "Time of maximum value",
    "First global minimum value", "Time of minimum value", "Data status",
};

typedef struct {
    span v;     /* the value, trimmed */
    long line;  /* its line */
    int given;
} hdr_field;

typedef struct {
    hdr_field f[K_COUNT];
    const char *data; /* the first data line */
    const char *end;  /* end of the buffer */
    long data_line;   /* its number */
} chan_header;

// the index of a kept header key, -1 for one neckmon ignores
static int header_key(span key)
{
    for (int k = 0; k < K_COUNT; k++)
        if (span_is(key, HDR_KEYS[k]))
            return k;
    return -1;
}

// the header lines up to the first line without ':'; each kept key at most once
static nm_status parse_header(const char *buf, size_t len, const char *name, chan_header *h,
                              nm_error *err)
{
    memset(h, 0, sizeof *h);
    line_cursor c = {buf, buf + len, 0};
    h->end = buf + len;
    span l, key, val;
    for (;;) {
        const char *start = c.p;
        if (!next_line(&c, &l))
            break;
        if (span_trim(l).n == 0)
            continue;
        if (!split_key_value(l, &key, &val)) {
            h->data = start;
            h->data_line = c.line;
            return NM_OK;
        }
        int k = header_key(key);
        if (k < 0)
            continue;
        if (h->f[k].given)
            return nm_error_set(err, NM_ERR_INPUT, name, c.line, NULL,
                                "'%s' given twice (first at line %ld)", HDR_KEYS[k], h->f[k].line);
        h->f[k].v = val;
        h->f[k].line = c.line;
        h->f[k].given = 1;
    }
    h->data = buf + len;
    h->data_line = c.line + 1;
    return NM_OK;
}

// 1 if header key k has a value
static int header_has(const chan_header *h, int k)
{
    return h->f[k].given && !span_missing(h->f[k].v);
}

// the error for a required key without a value
static nm_status missing_key(const chan_header *h, int k, const char *name, nm_error *err)
{
    if (h->f[k].given)
        return nm_error_set(err, NM_ERR_INPUT, name, h->f[k].line, NULL,
                            "'%s' is NOVALUE, but neckmon needs it", HDR_KEYS[k]);
    return nm_error_set(err, NM_ERR_INPUT, name, 0, NULL,
                        "the header (which ends before line %ld) has no '%s'", h->data_line,
                        HDR_KEYS[k]);
}

// a required numeric header value
static nm_status header_number(const chan_header *h, int k, const char *name, double *x,
                               nm_error *err)
{
    if (!header_has(h, k))
        return missing_key(h, k, name, err);
    int r = parse_number(h->f[k].v, x);
    if (r != NUM_OK) {
        char q[QUOTE_BUF];
        return nm_error_set(err, NM_ERR_INPUT, name, h->f[k].line, NULL,
                            "'%s' is '%s', which %s; expected a decimal number", HDR_KEYS[k],
                            span_quote(h->f[k].v, q, sizeof q), number_problem(r));
    }
    return NM_OK;
}

// an optional numeric header value; 1 if present and a number
static int header_optional(const chan_header *h, int k, double *x)
{
    return header_has(h, k) && parse_number(h->f[k].v, x) == NUM_OK;
}

// the code as a C string if it is one printable ASCII word that fits, upper-cased when that
// makes it a valid ISO code; 0 if it is not usable as a code
static int take_code(span v, char *code, size_t n)
{
    if (v.n == 0 || v.n >= n)
        return 0;
    for (size_t i = 0; i < v.n; i++)
        if ((unsigned char)v.s[i] <= 0x20 || (unsigned char)v.s[i] >= 0x7f)
            return 0;
    memcpy(code, v.s, v.n);
    code[v.n] = '\0';
    char up[17];
    if (v.n == 16) {
        for (size_t i = 0; i < 16; i++)
            up[i] = (char)toupper((unsigned char)code[i]);
        up[16] = '\0';
        if (nm_iso_code_valid(up))
            memcpy(code, up, 17);
    }
    return 1;
}

// the numeric 'Channel frequency class' ("600", "CFC 600"); 0 if it is not one
static int header_cfc(const chan_header *h)
{
    if (!header_has(h, K_CFC))
        return 0;
    span v = span_trim(h->f[K_CFC].v);
    if (v.n >= 3 && strncasecmp(v.s, "CFC", 3) == 0) {
        v.s += 3;
        v.n -= 3;
    }
    unsigned long long c;
    if (parse_count(v, &c) != NUM_OK || c == 0 || c > 100000)
        return 0;
    return (int)c;
}

// code, name, frequency class and data status of the channel
static void header_identity(const chan_header *h, const char *name, nm_isomme_raw *raw)
{
    nm_channel *ch = &raw->ch;
    const hdr_field *fc = &h->f[K_CODE];
    int code_text = header_has(h, K_CODE);
    if (code_text) {
        raw->code_line = fc->line;
        if (take_code(fc->v, ch->code, sizeof ch->code))
            ch->has_code = nm_iso_code_parse(ch->code, &ch->iso, NULL) == NM_OK;
    }
    if (header_has(h, K_NAME))
        copy_utf8(ch->name, sizeof ch->name, h->f[K_NAME].v);
    else if (ch->code[0])
        snprintf(ch->name, sizeof ch->name, "%s", ch->code);
    else if (code_text)
        copy_utf8(ch->name, sizeof ch->name, fc->v);
    else
        snprintf(ch->name, sizeof ch->name, "%s", path_file(name));
    if (ch->has_code) {
        int c = nm_filter_class_cfc(ch->iso.filter_class);
        ch->cfc = c > 0 ? c : 0;
    }
    int c = header_cfc(h);
    if (c > 0)
        ch->cfc = c;
    if (header_has(h, K_STATUS))
        copy_utf8(raw->status, sizeof raw->status, h->f[K_STATUS].v);
}

// the kind of time base, and t0 and dt for implicit time
static nm_status header_time(const chan_header *h, const char *name, nm_isomme_raw *raw,
                             nm_error *err)
{
    const hdr_field *fr = &h->f[K_REF];
    char q[QUOTE_BUF];
    if (header_has(h, K_REF)) {
        if (span_is(fr->v, "explicit"))
            raw->explicit_time = 1;
        else if (!span_is(fr->v, "implicit"))
            return nm_error_set(err, NM_ERR_INPUT, name, fr->line, NULL,
                                "'Reference channel' is '%s'; expected implicit or explicit",
                                span_quote(fr->v, q, sizeof q));
    }
    if (raw->explicit_time) {
        if (!header_has(h, K_REF_NAME))
            return nm_error_set(err, NM_ERR_INPUT, name,
                                h->f[K_REF_NAME].given ? h->f[K_REF_NAME].line : fr->line, NULL,
                                "'Reference channel' is explicit but 'Reference channel name' "
                                "names no channel to take the time from");
        copy_utf8(raw->ref_name, sizeof raw->ref_name, h->f[K_REF_NAME].v);
        raw->ref_line = h->f[K_REF_NAME].line;
        return NM_OK;
    }
    nm_status st = header_number(h, K_DT, name, &raw->ch.dt, err);
    if (st != NM_OK)
        return st;
    if (!(raw->ch.dt > 0))
        return nm_error_set(err, NM_ERR_INPUT, name, h->f[K_DT].line, NULL,
                            "'Sampling interval' is %s; expected a positive number of seconds",
                            span_quote(h->f[K_DT].v, q, sizeof q));
    return header_number(h, K_T0, name, &raw->ch.t0, err);
}

// the unit, its SI name and the scale to SI
static nm_status header_unit(const chan_header *h, const char *name, nm_isomme_raw *raw,
                             double *scale, nm_error *err)
{
    if (!header_has(h, K_UNIT))
        return missing_key(h, K_UNIT, name, err);
    const hdr_field *f = &h->f[K_UNIT];
    char u[64], q[QUOTE_BUF];
    const char *si = NULL;
    int ok = f->v.n < sizeof u && !memchr(f->v.s, '\0', f->v.n);
    if (ok) {
        memcpy(u, f->v.s, f->v.n);
        u[f->v.n] = '\0';
        ok = nm_unit_to_si(u, scale, &si, NULL) == NM_OK;
    }
    if (!ok)
        return nm_error_set(err, NM_ERR_INPUT, name, f->line, NULL,
                            "unknown unit '%s' (expected e.g. g, m/s**2, N, kN, Nm, deg, rad, "
                            "deg/s, rad/s, mm, m, s)", span_quote(f->v, q, sizeof q));
    snprintf(raw->ch.unit, sizeof raw->ch.unit, "%s", si);
    copy_utf8(raw->ch.unit_in, sizeof raw->ch.unit_in, f->v);
    return NM_OK;
}

// the declared number of samples: at least 1, at most NM_MAX_SAMPLES
static nm_status header_count(const chan_header *h, const char *name, size_t *n, nm_error *err)
{
    if (!header_has(h, K_N))
        return missing_key(h, K_N, name, err);
    const hdr_field *f = &h->f[K_N];
    char q[QUOTE_BUF];
    unsigned long long v = 0;
    int r = parse_count(f->v, &v);
    if (r == NUM_BAD)
        return nm_error_set(err, NM_ERR_INPUT, name, f->line, NULL,
                            "'Number of samples' is '%s'; expected a whole number",
                            span_quote(f->v, q, sizeof q));
    if (r == NUM_RANGE || v > NM_MAX_SAMPLES)
        return nm_error_set(err, NM_ERR_INPUT, name, f->line, NULL,
                            "'Number of samples' is %s, more than the %zu neckmon accepts",
                            span_quote(f->v, q, sizeof q), NM_MAX_SAMPLES);
    if (v == 0)
        return nm_error_set(err, NM_ERR_INPUT, name, f->line, NULL,
                            "'Number of samples' is 0: the channel holds no data");
    *n = (size_t)v;
    return NM_OK;
}

// the header's check values, in SI
static void header_checks(const chan_header *h, double scale, nm_isomme_raw *raw)
{
    raw->has_max = header_optional(h, K_MAX, &raw->max);
    raw->has_min = header_optional(h, K_MIN, &raw->min);
    raw->has_t_max = header_optional(h, K_TMAX, &raw->t_max);
    raw->has_t_min = header_optional(h, K_TMIN, &raw->t_min);
    raw->max *= scale;
    raw->min *= scale;
}

// ---------------------------------------------------------------- channel file: samples

// the number of data lines; blank lines are allowed only at the end
static nm_status count_values(const chan_header *h, const char *name, size_t *count,
                              nm_error *err)
{
    line_cursor c = {h->data, h->end, h->data_line - 1};
    span l;
    size_t m = 0;
    long blank = 0;
    while (next_line(&c, &l)) {
        if (span_trim(l).n == 0) {
            if (!blank)
                blank = c.line;
            continue;
        }
        if (blank)
            return nm_error_set(err, NM_ERR_INPUT, name, blank, NULL,
                                "empty line among the samples; expected one value per line");
        m++;
    }
    *count = m;
    return NM_OK;
}

// the error for sample i that is not a usable number
static nm_status sample_error(const char *name, long line, size_t i, size_t n, span v, int r,
                              nm_error *err)
{
    char q[QUOTE_BUF];
    if (span_missing(v))
        return nm_error_set(err, NM_ERR_INPUT, name, line, NULL,
                            "sample %zu of %zu is NOVALUE (missing); neckmon needs complete "
                            "channels", i + 1, n);
    return nm_error_set(err, NM_ERR_INPUT, name, line, NULL, "sample %zu of %zu: '%s' %s",
                        i + 1, n, span_quote(v, q, sizeof q), number_problem(r));
}

// exactly n values after the header, converted to SI
static nm_status read_samples(const chan_header *h, const char *name, size_t n, double scale,
                              nm_isomme_raw *raw, nm_error *err)
{
    size_t m = 0;
    nm_status st = count_values(h, name, &m, err);
    if (st != NM_OK)
        return st;
    long nline = h->f[K_N].line;
    if (m < n)
        return nm_error_set(err, NM_ERR_INPUT, name, h->data_line + (long)m, NULL,
                            "the file ends after %zu samples, but 'Number of samples' (line %ld) "
                            "declares %zu", m, nline, n);
    if (m > n)
        return nm_error_set(err, NM_ERR_INPUT, name, h->data_line + (long)n, NULL,
                            "%zu values follow the header, more than the %zu 'Number of "
                            "samples' (line %ld) declares", m, n, nline);
    double *y = nm_calloc(n, sizeof *y);
    if (!y)
        return nm_error_set(err, NM_ERR_NOMEM, name, 0, NULL, "out of memory for %zu samples", n);
    line_cursor c = {h->data, h->end, h->data_line - 1};
    span l;
    for (size_t i = 0; i < n && next_line(&c, &l); i++) {
        double x = 0;
        int r = parse_number(l, &x);
        if (r == NUM_OK && !isfinite(x * scale))
            r = NUM_RANGE;
        if (r != NUM_OK) {
            free(y);
            return sample_error(name, c.line, i, n, l, r, err);
        }
        y[i] = x * scale;
    }
    raw->ch.y = y;
    raw->ch.n = n;
    raw->ch.src_line = h->data_line;
    return NM_OK;
}

// one channel file: header, time base (unless explicit), unit, then exactly n samples in SI
nm_status nm_isomme_parse_raw(const char *buf, size_t len, const char *name, nm_isomme_raw *raw,
                              nm_error *err)
{
    memset(raw, 0, sizeof *raw);
    if (!name)
        name = "";
    if (!buf || buffer_empty(buf, len))
        return nm_error_set(err, NM_ERR_INPUT, name, 0, NULL,
                            "empty file; expected an ISO-MME channel file (header lines "
                            "'key :value', then one value per line)");
    chan_header h;
    double scale = 1.0;
    size_t n = 0;
    nm_status st = parse_header(buf, len, name, &h, err);
    if (st == NM_OK) {
        header_identity(&h, name, raw);
        st = header_time(&h, name, raw, err);
    }
    if (st == NM_OK)
        st = header_unit(&h, name, raw, &scale, err);
    if (st == NM_OK)
        st = header_count(&h, name, &n, err);
    if (st == NM_OK) {
        header_checks(&h, scale, raw);
        st = read_samples(&h, name, n, scale, raw, err);
    }
    if (st != NM_OK) {
        memset(raw, 0, sizeof *raw);
        return st;
    }
    snprintf(raw->ch.src_file, sizeof raw->ch.src_file, "%s", name);
    return NM_OK;
}

// the samples a raw still owns
void nm_isomme_raw_free(nm_isomme_raw *raw)
{
    free(raw->ch.y);
    raw->ch.y = NULL;
}

// one channel file with implicit time into ch (the caller frees ch->y)
nm_status nm_parse_isomme_channel(const char *buf, size_t len, const char *name, nm_channel *ch,
                                  nm_error *err)
{
    memset(ch, 0, sizeof *ch);
    nm_isomme_raw raw;
    nm_status st = nm_isomme_parse_raw(buf, len, name, &raw, err);
    if (st != NM_OK)
        return st;
    if (raw.explicit_time) {
        nm_isomme_raw_free(&raw);
        return nm_error_set(err, NM_ERR_INPUT, name, raw.ref_line, NULL,
                            "the time comes from reference channel '%s' (explicit); read the test "
                            "folder or its .chn so that channel can be found", raw.ref_name);
    }
    *ch = raw.ch;
    return NM_OK;
}

// ---------------------------------------------------------------- explicit time, checks

// the raw other than self whose code, name or file name is ref; NULL if none
static const nm_isomme_raw *find_reference(const nm_isomme_raw *raws, size_t n, size_t self,
                                           const char *ref)
{
    for (int pass = 0; pass < 3; pass++)
        for (size_t i = 0; i < n; i++) {
            const nm_channel *c = &raws[i].ch;
            if (i == self)
                continue;
            if ((pass == 0 && c->code[0] && strcasecmp(c->code, ref) == 0) ||
                (pass == 1 && strcmp(c->name, ref) == 0) ||
                (pass == 2 && strcmp(path_file(c->src_file), ref) == 0))
                return &raws[i];
        }
    return NULL;
}

// t0 and dt of a time channel, refused unless its values lie on a uniform grid (1e-6 of span)
static nm_status time_base(const nm_isomme_raw *ref, double *t0, double *dt, nm_error *err)
{
    const nm_channel *c = &ref->ch;
    if (c->n < 2)
        return nm_error_set(err, NM_ERR_INPUT, c->src_file, c->src_line, c->code,
                            "a time reference channel needs at least 2 samples, it has %zu", c->n);
    double a = c->y[0], b = c->y[c->n - 1];
    double step = (b - a) / (double)(c->n - 1);
    if (!(step > 0))
        return nm_error_set(err, NM_ERR_INPUT, c->src_file, c->src_line, c->code,
                            "time reference values do not increase (first %.9g s, last %.9g s)",
                            a, b);
    double tol = 1e-6 * fmax(b - a, fmax(fabs(a), fabs(b)));
    for (size_t i = 1; i < c->n; i++) {
        double grid = a + (double)i * step;
        if (fabs(c->y[i] - grid) > tol)
            return nm_error_set(err, NM_ERR_INPUT, c->src_file, c->src_line + (long)i, c->code,
                                "time %.9g s is off the uniform grid t0 + i*dt (t0 %.9g s, dt "
                                "%.9g s) by %.3g s; neckmon needs uniformly sampled channels",
                                c->y[i], a, step, c->y[i] - grid);
    }
    *t0 = a;
    *dt = step;
    return NM_OK;
}

// the checks of one explicit-time channel against its reference
static nm_status check_reference(const nm_isomme_raw *r, const nm_isomme_raw *ref, nm_error *err)
{
    const char *file = r->ch.src_file;
    if (!ref)
        return nm_error_set(err, NM_ERR_INPUT, file, r->ref_line, NULL,
                            "'Reference channel name' is '%s', but no channel of that code, name "
                            "or file name was read", r->ref_name);
    if (ref->explicit_time)
        return nm_error_set(err, NM_ERR_INPUT, file, r->ref_line, NULL,
                            "reference channel '%s' (%s) has explicit time itself; expected a "
                            "time channel with implicit time", r->ref_name, ref->ch.src_file);
    if (strcmp(ref->ch.unit, "s") != 0)
        return nm_error_set(err, NM_ERR_INPUT, file, r->ref_line, NULL,
                            "reference channel '%s' (%s) is in %s; expected a time unit (s, ms)",
                            r->ref_name, ref->ch.src_file, ref->ch.unit_in);
    if (ref->ch.n != r->ch.n)
        return nm_error_set(err, NM_ERR_INPUT, file, r->ref_line, NULL,
                            "%zu samples, but reference channel '%s' (%s) has %zu", r->ch.n,
                            r->ref_name, ref->ch.src_file, ref->ch.n);
    return NM_OK;
}

// the time base of every explicit-time raw, from its reference among raws
nm_status nm_isomme_resolve_times(nm_isomme_raw *raws, size_t n, nm_error *err)
{
    for (size_t i = 0; i < n; i++) {
        nm_isomme_raw *r = &raws[i];
        if (!r->explicit_time)
            continue;
        const nm_isomme_raw *ref = find_reference(raws, n, i, r->ref_name);
        nm_status st = check_reference(r, ref, err);
        if (st == NM_OK)
            st = time_base(ref, &r->ch.t0, &r->ch.dt, err);
        if (st != NM_OK)
            return st;
    }
    return NM_OK;
}

// warn where the header's extrema, their times or the data status disagree with the data
void nm_isomme_check_header(const nm_isomme_raw *raw, nm_chset *set)
{
    const nm_channel *c = &raw->ch;
    if (c->n == 0 || !c->y)
        return;
    double lo, hi;
    size_t ilo, ihi;
    nm_channel_minmax(c, &lo, &ilo, &hi, &ihi);
    double tol = 1e-5 * fmax(fabs(lo), fabs(hi));
    double t_hi = nm_channel_time(c, ihi), t_lo = nm_channel_time(c, ilo);
    const char *f = c->src_file, *u = c->unit;
    if (raw->has_max && fabs(raw->max - hi) > tol)
        nm_chset_warn(set, "%s: header maximum %.7g %s differs from the data's %.7g %s", f,
                      raw->max, u, hi, u);
    else if (raw->has_max && raw->has_t_max && fabs(raw->t_max - t_hi) > 0.5 * c->dt + 1e-9)
        nm_chset_warn(set, "%s: header time of maximum %.7g s differs from the data's %.7g s", f,
                      raw->t_max, t_hi);
    if (raw->has_min && fabs(raw->min - lo) > tol)
        nm_chset_warn(set, "%s: header minimum %.7g %s differs from the data's %.7g %s", f,
                      raw->min, u, lo, u);
    else if (raw->has_min && raw->has_t_min && fabs(raw->t_min - t_lo) > 0.5 * c->dt + 1e-9)
        nm_chset_warn(set, "%s: header time of minimum %.7g s differs from the data's %.7g s", f,
                      raw->t_min, t_lo);
    if (raw->status[0] && strcasecmp(raw->status, "ok") != 0)
        nm_chset_warn(set, "%s: 'Data status' is '%s'", f, raw->status);
}

// the raws into the set, each checked against its header first
nm_status nm_isomme_add_all(nm_isomme_raw *raws, size_t n, nm_chset *set, nm_error *err)
{
    for (size_t i = 0; i < n; i++) {
        nm_isomme_check_header(&raws[i], set);
        nm_status st = nm_chset_add(set, &raws[i].ch, err);
        if (st != NM_OK)
            return st;
    }
    return NM_OK;
}

// ---------------------------------------------------------------- .chn

// "Name of channel NNN" -> NNN: 1 if the key is one, 0 if not, -1 if its NNN is not a number
static int chn_entry_index(span key, unsigned *index)
{
    static const char prefix[] = "Name of channel";
    size_t k = sizeof prefix - 1;
    if (key.n < k || strncasecmp(key.s, prefix, k) != 0)
        return 0;
    span rest = span_trim((span){key.s + k, key.n - k});
    unsigned long long v = 0;
    if (rest.n == 0 || rest.n > 5 || !isdigit((unsigned char)rest.s[0]) ||
        parse_count(rest, &v) != NUM_OK || v == 0 || v > MAX_CHANNEL_INDEX)
        return -1;
    *index = (unsigned)v;
    return 1;
}

// "CODE / name" of one listed channel; a code that looks like a path is refused
static nm_status chn_entry_value(span v, const char *name, long line, nm_isomme_chn_entry *e,
                                 nm_error *err)
{
    char q[QUOTE_BUF];
    v = span_trim(v);
    if (span_missing(v))
        return NM_OK;
    const char *slash = memchr(v.s, '/', v.n);
    span code = span_trim((span){v.s, slash ? (size_t)(slash - v.s) : v.n});
    int pathlike = code.n == 0 || memchr(code.s, '\\', code.n) != NULL;
    for (size_t i = 0; i + 1 < code.n; i++)
        pathlike |= code.s[i] == '.' && code.s[i + 1] == '.';
    if (pathlike || !take_code(code, e->code, sizeof e->code))
        return nm_error_set(err, NM_ERR_INPUT, name, line, NULL,
                            "'%s' is not a channel code (at most %zu printable characters, no "
                            "path); channel files are named <test>.NNN after the line's number",
                            span_quote(v, q, sizeof q), sizeof e->code - 1);
    if (slash)
        copy_utf8(e->name, sizeof e->name, span_trim((span){slash + 1, v.n - (size_t)(slash + 1 - v.s)}));
    return NM_OK;
}

// append one listed channel; seen marks the numbers already listed
static nm_status chn_add_entry(nm_isomme_chn *chn, unsigned char *seen, unsigned index, span v,
                               const char *name, long line, nm_error *err)
{
    if (seen[index / 8] & (1u << (index % 8))) {
        long first = 0;
        for (size_t i = 0; i < chn->n; i++)
            if (chn->e[i].index == index)
                first = chn->e[i].line;
        return nm_error_set(err, NM_ERR_INPUT, name, line, NULL,
                            "channel %03u listed twice (first at line %ld)", index, first);
    }
    seen[index / 8] |= (unsigned char)(1u << (index % 8));
    if (chn->n == chn->cap) {
        size_t cap = chn->cap ? 2 * chn->cap : 64;
        nm_isomme_chn_entry *ne = realloc(chn->e, cap * sizeof *ne);
        if (!ne)
            return nm_error_set(err, NM_ERR_NOMEM, name, line, NULL, "out of memory");
        chn->e = ne;
        chn->cap = cap;
    }
    nm_isomme_chn_entry *e = &chn->e[chn->n];
    memset(e, 0, sizeof *e);
    e->index = index;
    e->line = line;
    nm_status st = chn_entry_value(v, name, line, e, err);
    if (st == NM_OK)
        chn->n++;
    return st;
}

// one "key : value" line of a .chn
static nm_status chn_line(nm_isomme_chn *chn, unsigned char *seen, span key, span val,
                          const char *name, long line, nm_error *err)
{
    char q[QUOTE_BUF];
    unsigned index = 0;
    int r = chn_entry_index(key, &index);
    if (r < 0)
        return nm_error_set(err, NM_ERR_INPUT, name, line, NULL,
                            "'%s': expected 'Name of channel NNN' with NNN a number from 1 to %u "
                            "(the channel file is <test>.NNN)", span_quote(key, q, sizeof q),
                            MAX_CHANNEL_INDEX);
    if (r > 0)
        return chn_add_entry(chn, seen, index, val, name, line, err);
    if (span_is(key, "Number of channels")) {
        if (chn->declared_line)
            return nm_error_set(err, NM_ERR_INPUT, name, line, NULL,
                                "'Number of channels' given twice (first at line %ld)",
                                chn->declared_line);
        if (parse_count(val, &chn->declared) != NUM_OK)
            return nm_error_set(err, NM_ERR_INPUT, name, line, NULL,
                                "'Number of channels' is '%s'; expected a whole number",
                                span_quote(val, q, sizeof q));
        chn->declared_line = line;
    } else if (span_is(key, "Instrumentation standard") && !span_missing(val)) {
        copy_utf8(chn->standard, sizeof chn->standard, val);
    }
    return NM_OK;
}

// every line of a .chn
static nm_status chn_lines(const char *buf, size_t len, const char *name, nm_isomme_chn *chn,
                           unsigned char *seen, nm_error *err)
{
    line_cursor c = {buf, buf + len, 0};
    span l, key, val;
    char q[QUOTE_BUF];
    while (next_line(&c, &l)) {
        if (span_trim(l).n == 0)
            continue;
        if (!split_key_value(l, &key, &val))
            return nm_error_set(err, NM_ERR_INPUT, name, c.line, NULL,
                                "'%s': expected 'key :value' (a .chn line)",
                                span_quote(l, q, sizeof q));
        nm_status st = chn_line(chn, seen, key, val, name, c.line, err);
        if (st != NM_OK)
            return st;
    }
    return NM_OK;
}

// every line of a .chn, then 'Number of channels' against the list
nm_status nm_isomme_parse_chn(const char *buf, size_t len, const char *name, nm_isomme_chn *chn,
                              nm_error *err)
{
    memset(chn, 0, sizeof *chn);
    if (!name)
        name = "";
    if (!buf || buffer_empty(buf, len))
        return nm_error_set(err, NM_ERR_INPUT, name, 0, NULL,
                            "empty file; expected an ISO-MME .chn ('Number of channels', "
                            "'Name of channel 001', ...)");
    unsigned char *seen = calloc(MAX_CHANNEL_INDEX / 8 + 1, 1);
    if (!seen)
        return nm_error_set(err, NM_ERR_NOMEM, name, 0, NULL, "out of memory");
    nm_status st = chn_lines(buf, len, name, chn, seen, err);
    free(seen);
    if (st != NM_OK)
        return st;
    if (!chn->declared_line)
        return nm_error_set(err, NM_ERR_INPUT, name, 0, NULL,
                            "no 'Number of channels'; expected it before the channel list");
    if (chn->declared != chn->n)
        return nm_error_set(err, NM_ERR_INPUT, name, chn->declared_line, NULL,
                            "'Number of channels' is %llu, but %zu channels are listed",
                            chn->declared, chn->n);
    return NM_OK;
}

// the list of a parsed .chn
void nm_isomme_chn_free(nm_isomme_chn *chn)
{
    free(chn->e);
    memset(chn, 0, sizeof *chn);
}

// ---------------------------------------------------------------- .mme

// keep one .mme value neckmon uses
static void mme_value(nm_isomme_mme *mme, span key, span val)
{
    if (span_missing(val))
        val.n = 0;
    if (span_is(key, "Title"))
        copy_utf8(mme->title, sizeof mme->title, val);
    else if (span_is(key, "Laboratory test ref. number"))
        copy_utf8(mme->lab_test_ref, sizeof mme->lab_test_ref, val);
    else if (span_is(key, "Laboratory name"))
        copy_utf8(mme->lab_name, sizeof mme->lab_name, val);
    else if (span_is(key, "Date of the test"))
        copy_utf8(mme->date, sizeof mme->date, val);
    else if (span_is(key, "Data format edition number"))
        copy_utf8(mme->edition, sizeof mme->edition, val);
    else if (span_is(key, "Number of test objects")) {
        unsigned long long k;
        mme->n_objects = parse_count(val, &k) == NUM_OK && k < 1000000 ? (long)k : -1;
    }
}

// the .mme keys neckmon keeps; every non-blank line must be 'key :value'
nm_status nm_isomme_parse_mme(const char *buf, size_t len, const char *name, nm_isomme_mme *mme,
                              nm_error *err)
{
    memset(mme, 0, sizeof *mme);
    mme->n_objects = -1;
    if (!name)
        name = "";
    if (!buf || buffer_empty(buf, len))
        return nm_error_set(err, NM_ERR_INPUT, name, 0, NULL,
                            "empty file; expected an ISO-MME .mme (test information)");
    line_cursor c = {buf, buf + len, 0};
    span l, key, val;
    char q[QUOTE_BUF];
    while (next_line(&c, &l)) {
        if (span_trim(l).n == 0)
            continue;
        if (!split_key_value(l, &key, &val))
            return nm_error_set(err, NM_ERR_INPUT, name, c.line, NULL,
                                "'%s': expected 'key :value' (a .mme line)",
                                span_quote(l, q, sizeof q));
        mme_value(mme, key, val);
        mme->n_keys++;
    }
    return NM_OK;
}

// ---------------------------------------------------------------- a test from its .chn

/* the missing channel files of one read */
typedef struct {
    size_t n;
    char first[MISSING_NAMED][64];
} missing_list;

// note one missing channel file
static void note_missing(missing_list *m, const char *path)
{
    if (m->n < MISSING_NAMED)
        snprintf(m->first[m->n], sizeof m->first[0], "%.63s", path_file(path));
    m->n++;
}

// the one warning about listed channels without a file
static void warn_missing(nm_chset *set, const char *chn_name, size_t listed, const missing_list *m)
{
    char names[3 * 64 + 16] = "";
    size_t k = 0;
    for (size_t i = 0; i < m->n && i < MISSING_NAMED; i++)
        k += (size_t)snprintf(names + k, sizeof names - k, "%s%s", i ? ", " : "", m->first[i]);
    nm_chset_warn(set, "%s lists %zu channels; %zu channel files are missing and were skipped: "
                  "%s%s", chn_name, listed, m->n, names, m->n > MISSING_NAMED ? ", ..." : "");
}

// load and parse every listed channel file into raws; *nraw counts those read
static nm_status load_listed(const nm_isomme_chn *chn, const char *dir, const char *stem,
                             nm_isomme_load_fn load, void *ctx, nm_isomme_raw *raws,
                             size_t *nraw, missing_list *miss, nm_error *err)
{
    for (size_t i = 0; i < chn->n; i++) {
        char file[PATH_BUF], path[PATH_BUF];
        int k = snprintf(file, sizeof file, "%s.%03u", stem, chn->e[i].index);
        if (k < 0 || (size_t)k >= sizeof file || path_join(path, sizeof path, dir, file) != 0)
            return nm_error_set(err, NM_ERR_INPUT, dir, 0, NULL, "channel file path too long");
        char *buf = NULL;
        size_t len = 0;
        int missing = 0;
        nm_status st = load(ctx, path, &buf, &len, &missing, err);
        if (st != NM_OK)
            return st;
        if (missing) {
            note_missing(miss, path);
            continue;
        }
        st = nm_isomme_parse_raw(buf, len, path, &raws[*nraw], err);
        free(buf);
        if (st != NM_OK)
            return st;
        (*nraw)++;
    }
    return NM_OK;
}

// every listed channel file through load: parse, resolve explicit times, add, warn once
nm_status nm_isomme_read_listed(const nm_isomme_chn *chn, const char *chn_name, const char *dir,
                                const char *stem, nm_isomme_load_fn load, void *ctx,
                                nm_chset *set, nm_error *err)
{
    if (chn->n == 0)
        return nm_error_set(err, NM_ERR_INPUT, chn_name, chn->declared_line, NULL,
                            "lists no channels");
    nm_isomme_raw *raws = nm_calloc(chn->n, sizeof *raws);
    if (!raws)
        return nm_error_set(err, NM_ERR_NOMEM, chn_name, 0, NULL, "out of memory");
    size_t nraw = 0;
    missing_list miss = {0};
    nm_status st = load_listed(chn, dir, stem, load, ctx, raws, &nraw, &miss, err);
    if (st == NM_OK && nraw == 0)
        st = nm_error_set(err, NM_ERR_INPUT, chn_name, 0, NULL,
                          "none of the %zu channel files it lists exists (first: %s in %s)",
                          chn->n, miss.first[0], dir[0] ? dir : ".");
    if (st == NM_OK)
        st = nm_isomme_resolve_times(raws, nraw, err);
    if (st == NM_OK)
        st = nm_isomme_add_all(raws, nraw, set, err);
    if (st == NM_OK && miss.n)
        warn_missing(set, chn_name, chn->n, &miss);
    for (size_t i = 0; i < nraw; i++)
        nm_isomme_raw_free(&raws[i]);
    free(raws);
    return st;
}

// ---------------------------------------------------------------- reading from files

// nm_isomme_load_fn over the file system: a file that does not exist is missing
static nm_status load_file(void *ctx, const char *path, char **buf, size_t *len, int *missing,
                           nm_error *err)
{
    (void)ctx;
    struct stat st;
    *buf = NULL;
    *len = 0;
    *missing = 0;
    if (stat(path, &st) != 0 && (errno == ENOENT || errno == ENOTDIR)) {
        *missing = 1;
        return NM_OK;
    }
    return nm_read_file(path, NM_MAX_FILE_BYTES, buf, len, err);
}

// read and parse a .chn file
static nm_status load_chn(const char *path, nm_isomme_chn *chn, nm_error *err)
{
    char *buf;
    size_t len;
    memset(chn, 0, sizeof *chn);
    nm_status st = nm_read_file(path, NM_MAX_FILE_BYTES, &buf, &len, err);
    if (st != NM_OK)
        return st;
    st = nm_isomme_parse_chn(buf, len, path, chn, err);
    free(buf);
    return st;
}

// every channel a .chn lists, from the files beside it
static nm_status read_chn_file(const char *path, nm_chset *set, nm_error *err)
{
    nm_isomme_chn chn;
    nm_status st = load_chn(path, &chn, err);
    if (st == NM_OK) {
        char dir[PATH_BUF], stem[256];
        path_dir(path, dir, sizeof dir);
        path_stem(path, stem, sizeof stem);
        st = nm_isomme_read_listed(&chn, path, dir, stem, load_file, NULL, set, err);
    }
    nm_isomme_chn_free(&chn);
    return st;
}

// the Channel folder of a test folder and the .chn in it (<stem>.chn preferred); a folder
// without a Channel folder but with one .chn is taken as the Channel folder
static nm_status read_channel_folder(const char *dir, const char *stem, nm_chset *set,
                                     nm_error *err)
{
    char chdir[PATH_BUF], chn[PATH_BUF];
    int r = find_entry(dir, "Channel", 1, "Channel", chdir, sizeof chdir);
    if (r == 1 && find_entry(dir, "chn", 0, stem, chn, sizeof chn) == 0)
        return read_chn_file(chn, set, err); // dir is the Channel folder itself
    if (r != 0)
        return nm_error_set(err, NM_ERR_INPUT, dir, 0, NULL,
                            r == 1 ? "no Channel folder; expected %s/Channel/%s.chn"
                                   : "several Channel folders; expected one, %s/Channel/%s.chn",
                            dir, stem);
    r = find_entry(chdir, "chn", 0, stem, chn, sizeof chn);
    if (r != 0)
        return nm_error_set(err, NM_ERR_INPUT, chdir, 0, NULL,
                            r == 1 ? "no .chn file; expected %s.chn"
                                   : "several .chn files and none is %s.chn; name the .chn to read",
                            stem);
    return read_chn_file(chn, set, err);
}

// a test from its .mme: the .mme is checked, the channels come from Channel/<stem>.chn
static nm_status read_from_mme(const char *path, nm_chset *set, nm_error *err)
{
    char *buf;
    size_t len;
    nm_status st = nm_read_file(path, NM_MAX_FILE_BYTES, &buf, &len, err);
    if (st != NM_OK)
        return st;
    nm_isomme_mme mme;
    st = nm_isomme_parse_mme(buf, len, path, &mme, err);
    free(buf);
    if (st != NM_OK)
        return st;
    char dir[PATH_BUF], stem[256];
    path_dir(path, dir, sizeof dir);
    path_stem(path, stem, sizeof stem);
    return read_channel_folder(dir, stem, set, err);
}

// a test folder: its .mme if it has one (a warning if not), then its Channel folder
static nm_status read_folder(const char *path, nm_chset *set, nm_error *err)
{
    char dir[PATH_BUF], base[256], mme[PATH_BUF];
    snprintf(dir, sizeof dir, "%s", path);
    size_t k = strlen(dir);
    while (k > 1 && dir[k - 1] == '/')
        dir[--k] = '\0';
    snprintf(base, sizeof base, "%s", path_file(dir));
    int r = find_entry(dir, "mme", 0, base, mme, sizeof mme);
    if (r == 2)
        return nm_error_set(err, NM_ERR_INPUT, dir, 0, NULL,
                            "several .mme files and none is %s.mme; name the .mme to read", base);
    if (r == 0)
        return read_from_mme(mme, set, err);
    nm_chset_warn(set, "%s: no .mme file; the test information (title, laboratory, date) is "
                  "unknown", dir);
    return read_channel_folder(dir, base, set, err);
}

// the .chn beside a channel file, its entry for the reference and that entry's file
static nm_status reference_path(const char *path, const nm_isomme_raw *raw, char *out, size_t n,
                                nm_error *err)
{
    char dir[PATH_BUF], stem[256], chn_path[PATH_BUF], file[300];
    path_dir(path, dir, sizeof dir);
    path_stem(path, stem, sizeof stem);
    if (find_entry(dir, "chn", 0, stem, chn_path, sizeof chn_path) != 0)
        return nm_error_set(err, NM_ERR_INPUT, path, raw->ref_line, NULL,
                            "the time comes from reference channel '%s' (explicit), but there is "
                            "no single .chn beside the file to find it in", raw->ref_name);
    nm_isomme_chn chn;
    nm_status st = load_chn(chn_path, &chn, err);
    const nm_isomme_chn_entry *e = NULL;
    for (size_t i = 0; st == NM_OK && i < chn.n && !e; i++)
        if ((chn.e[i].code[0] && strcasecmp(chn.e[i].code, raw->ref_name) == 0) ||
            (chn.e[i].name[0] && strcmp(chn.e[i].name, raw->ref_name) == 0))
            e = &chn.e[i];
    if (st == NM_OK && !e)
        st = nm_error_set(err, NM_ERR_INPUT, path, raw->ref_line, NULL,
                          "reference channel '%s' is not listed in %s", raw->ref_name, chn_path);
    if (st == NM_OK) {
        path_stem(chn_path, stem, sizeof stem);
        snprintf(file, sizeof file, "%s.%03u", stem, e->index);
        if (path_join(out, n, dir, file) != 0)
            st = nm_error_set(err, NM_ERR_INPUT, path, 0, NULL, "path too long");
    }
    nm_isomme_chn_free(&chn);
    return st;
}

// the explicit time base of a single channel file, from the reference listed in its .chn
static nm_status resolve_single(const char *path, nm_isomme_raw *raw, nm_error *err)
{
    char ref_path[PATH_BUF], *buf;
    size_t len;
    nm_status st = reference_path(path, raw, ref_path, sizeof ref_path, err);
    if (st == NM_OK)
        st = nm_read_file(ref_path, NM_MAX_FILE_BYTES, &buf, &len, err);
    if (st != NM_OK)
        return st;
    nm_isomme_raw pair[2];
    pair[0] = *raw; // shares raw's samples; only pair[1] is freed here
    st = nm_isomme_parse_raw(buf, len, ref_path, &pair[1], err);
    free(buf);
    if (st != NM_OK)
        return st;
    st = nm_isomme_resolve_times(pair, 2, err);
    raw->ch.t0 = pair[0].ch.t0;
    raw->ch.dt = pair[0].ch.dt;
    nm_isomme_raw_free(&pair[1]);
    return st;
}

// one channel file (.001 ...)
static nm_status read_single(const char *path, nm_chset *set, nm_error *err)
{
    char *buf;
    size_t len;
    nm_status st = nm_read_file(path, NM_MAX_FILE_BYTES, &buf, &len, err);
    if (st != NM_OK)
        return st;
    nm_isomme_raw raw;
    st = nm_isomme_parse_raw(buf, len, path, &raw, err);
    free(buf);
    if (st != NM_OK)
        return st;
    if (raw.explicit_time)
        st = resolve_single(path, &raw, err);
    if (st == NM_OK)
        st = nm_isomme_add_all(&raw, 1, set, err);
    nm_isomme_raw_free(&raw);
    return st;
}

// a test folder, .mme, .chn or channel file into set (emptied on failure)
nm_status nm_read_isomme(const char *path, nm_chset *set, nm_error *err)
{
    if (!path || !path[0] || !set)
        return nm_error_set(err, NM_ERR_USAGE, path, 0, NULL, "no ISO-MME path or no channel set");
    struct stat sb;
    char ext[16];
    nm_status st;
    nm_path_ext(path, ext, sizeof ext);
    if (stat(path, &sb) != 0)
        st = nm_error_set(err, NM_ERR_INPUT, path, 0, NULL, "cannot open: %s", strerror(errno));
    else if (S_ISDIR(sb.st_mode))
        st = read_folder(path, set, err);
    else if (strcmp(ext, "mme") == 0)
        st = read_from_mme(path, set, err);
    else if (strcmp(ext, "chn") == 0)
        st = read_chn_file(path, set, err);
    else if (is_channel_ext(ext))
        st = read_single(path, set, err);
    else
        st = nm_error_set(err, NM_ERR_INPUT, path, 0, NULL,
                          "not an ISO-MME path; expected a test folder, its .mme, its .chn or a "
                          "channel file .001 ...");
    if (st != NM_OK) {
        nm_chset_free(set);
        return st;
    }
    snprintf(set->format, sizeof set->format, "isomme");
    snprintf(set->source, sizeof set->source, "%s", path);
    nm_chset_assign_roles(set);
    return NM_OK;
}

// ---------------------------------------------------------------- writer: codes and units

/* the code locations (main location + fine locations 1-2) and dimensions of the roles; the
 * inverse of nm_role_from_code for the bodies and load cells of DESIGN.md "Channel roles" */
static const struct {
    const char *body, *loc;
} ROLE_LOCS[] = {
    {"head", "HEAD0000"}, {"t1", "SPIN0100"}, {"neckup", "NECKUP00"}, {"necklo", "NECKLO00"},
};
static const struct {
    const char *kind, *dim;
} ROLE_DIMS[] = {
    {"a", "AC"}, {"w", "AV"}, {"al", "AA"}, {"", "DS"}, {"r", "AN"}, {"f", "FO"}, {"m", "MO"},
};

// location and dimension of a role's code; 0 if the role has none
static int role_parts(const char *role, const char **loc, const char **dim, char *axis)
{
    const char *dot = strchr(role, '.');
    size_t ns = dot ? strlen(dot + 1) : 0;
    if (!dot || ns == 0 || ns > 3)
        return 0;
    *axis = (char)toupper((unsigned char)dot[ns]);
    *loc = *dim = NULL;
    for (size_t i = 0; i < sizeof ROLE_LOCS / sizeof ROLE_LOCS[0]; i++)
        if (strlen(ROLE_LOCS[i].body) == (size_t)(dot - role) &&
            strncmp(role, ROLE_LOCS[i].body, (size_t)(dot - role)) == 0)
            *loc = ROLE_LOCS[i].loc;
    for (size_t i = 0; i < sizeof ROLE_DIMS / sizeof ROLE_DIMS[0]; i++)
        if (strlen(ROLE_DIMS[i].kind) == ns - 1 && strncmp(dot + 1, ROLE_DIMS[i].kind, ns - 1) == 0)
            *dim = ROLE_DIMS[i].dim;
    return *loc && *dim;
}

/* A channel without a code gets one built from its role: test object 1, position 1, the
 * role's location and dimension, the set's dummy code (or "00" when unknown) as fine location
 * 3, the axis, and the filter letter of its CFC ('0' when unfiltered), e.g. head.ax of an
 * unknown dummy -> 11HEAD000000ACX0. The code is checked to map back to the same role. A
 * channel with neither code nor role is refused: ISO-MME has no place for it. */
nm_status nm_isomme_code_for(const nm_chset *set, const nm_channel *ch, char code[17],
                             nm_error *err)
{
    const char *id = ch->name[0] ? ch->name : "(unnamed)";
    if (ch->code[0]) {
        for (const char *p = ch->code; *p; p++)
            if ((unsigned char)*p <= 0x20 || (unsigned char)*p >= 0x7f || *p == '/')
                return nm_error_set(err, NM_ERR_INPUT, ch->src_file, 0, id,
                                    "code '%s' holds a blank, '/' or a non-ASCII byte", ch->code);
        snprintf(code, 17, "%s", ch->code);
        return NM_OK;
    }
    const char *loc, *dim;
    char axis;
    if (!ch->role[0])
        return nm_error_set(err, NM_ERR_INPUT, ch->src_file, 0, id,
                            "channel has neither an ISO 13499 code nor a role; ISO-MME needs a "
                            "channel code (give it a role with a mapping file)");
    if (!role_parts(ch->role, &loc, &dim, &axis))
        return nm_error_set(err, NM_ERR_INPUT, ch->src_file, 0, id,
                            "role '%s' has no ISO 13499 code", ch->role);
    int dummy_ok = set->dummy[0] && set->dummy[1] && !set->dummy[2] &&
                   (isdigit((unsigned char)set->dummy[0]) || isupper((unsigned char)set->dummy[0])) &&
                   (isdigit((unsigned char)set->dummy[1]) || isupper((unsigned char)set->dummy[1]));
    snprintf(code, 17, "11%s%s%s%c%c", loc, dummy_ok ? set->dummy : "00", dim, axis,
             nm_cfc_filter_class(ch->cfc));
    nm_iso_code iso;
    char back[NM_ROLE_LEN];
    back[0] = '\0';
    if (nm_iso_code_parse(code, &iso, NULL) == NM_OK)
        nm_role_from_code(&iso, back, sizeof back);
    if (strcmp(back, ch->role) != 0)
        return nm_error_set(err, NM_ERR_INTERNAL, ch->src_file, 0, id,
                            "code %s built for role %s maps back to '%s'", code, ch->role, back);
    return NM_OK;
}

// the ISO-MME spelling of an SI unit name, checked to read back as the same SI unit, scale 1
static nm_status unit_name(const nm_channel *ch, const char **out, nm_error *err)
{
    const char *u = ch->unit;
    if (strcmp(u, "m/s^2") == 0)
        u = "m/s**2";
    else if (strcmp(u, "rad/s^2") == 0)
        u = "rad/s**2";
    else if (strcmp(u, "N*m") == 0)
        u = "Nm";
    double scale = 0;
    const char *si = NULL;
    if (nm_unit_to_si(u, &scale, &si, NULL) != NM_OK || scale != 1.0 || strcmp(si, ch->unit) != 0)
        return nm_error_set(err, NM_ERR_INPUT, ch->src_file, 0, ch->name,
                            "unit '%s' is not an SI unit neckmon can write and read back",
                            ch->unit);
    *out = u;
    return NM_OK;
}

// a channel ISO-MME can hold and neckmon can read back: samples, a time base, finite values
static nm_status check_writable(const nm_channel *ch, nm_error *err)
{
    const char *id = ch->code[0] ? ch->code : ch->name;
    if (ch->n == 0 || !ch->y)
        return nm_error_set(err, NM_ERR_INPUT, ch->src_file, 0, id, "channel has no samples");
    if (!(ch->dt > 0) || !isfinite(ch->dt) || !isfinite(ch->t0))
        return nm_error_set(err, NM_ERR_INPUT, ch->src_file, 0, id,
                            "time base t0 %g s, dt %g s: expected finite t0 and dt > 0", ch->t0,
                            ch->dt);
    for (size_t i = 0; i < ch->n; i++)
        if (!isfinite(ch->y[i]))
            return nm_error_set(err, NM_ERR_INPUT, ch->src_file, 0, id,
                                "sample %zu is not finite; ISO-MME channels hold numbers", i + 1);
    return NM_OK;
}

// the codes and units of all channels, refusing duplicate codes
static nm_status plan_channels(const nm_chset *set, const char *dir, char (*codes)[17],
                               const char **units, nm_error *err)
{
    for (size_t i = 0; i < set->n; i++) {
        nm_status st = check_writable(&set->ch[i], err);
        if (st == NM_OK)
            st = nm_isomme_code_for(set, &set->ch[i], codes[i], err);
        if (st == NM_OK)
            st = unit_name(&set->ch[i], &units[i], err);
        if (st != NM_OK)
            return st;
        for (size_t j = 0; j < i; j++)
            if (strcasecmp(codes[j], codes[i]) == 0)
                return nm_error_set(err, NM_ERR_INPUT, dir, 0, set->ch[i].name,
                                    "channels %zu (%s) and %zu would both be written as %s", j + 1,
                                    set->ch[j].name, i + 1, codes[i]);
    }
    return NM_OK;
}

// ---------------------------------------------------------------- writer: files

// one "key (padded to 28) :value" line with a CR/LF line end
static void put_key(FILE *fp, const char *key, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void put_key(FILE *fp, const char *key, const char *fmt, ...)
{
    va_list ap;
    fprintf(fp, "%-28s:", key);
    va_start(ap, fmt);
    vfprintf(fp, fmt, ap);
    va_end(ap);
    fputs("\r\n", fp);
}

// s on one line (CR and LF become blanks), "NOVALUE" if empty
static const char *one_line(const char *s, char *buf, size_t n)
{
    snprintf(buf, n, "%s", s && s[0] ? s : "NOVALUE");
    for (char *p = buf; *p; p++)
        if (*p == '\r' || *p == '\n')
            *p = ' ';
    return buf;
}

// the header of a channel file (standards.md 2.5 keys in file order); numbers as %.16E, 17
// significant digits, which read back as the same double
static void put_channel_header(FILE *fp, const nm_channel *ch, const char *code, const char *unit)
{
    nm_iso_code iso;
    int valid = nm_iso_code_parse(code, &iso, NULL) == NM_OK;
    char name[256], cfc[16] = "NOVALUE", dir[2] = {valid ? iso.direction : '\0', '\0'};
    double lo, hi;
    size_t ilo, ihi;
    nm_channel_minmax(ch, &lo, &ilo, &hi, &ihi);
    if (ch->cfc > 0)
        snprintf(cfc, sizeof cfc, "%d", ch->cfc);
    static const char *const unset[] = {
        "Pre-filter type", "Cut off frequency", "Reference system", "Transducer type",
        "Transducer id", "Transducer natural frequency", "Transducer damping ratio",
        "Offset post test", "Channel amplitude class",
    };
    put_key(fp, "Channel code", "%s", code);
    put_key(fp, "Laboratory channel code", "NOVALUE");
    put_key(fp, "Customer channel code", "NOVALUE");
    put_key(fp, "Reference channel", "implicit");
    put_key(fp, "Reference channel name", "NOVALUE");
    put_key(fp, "Data source", "NOVALUE");
    put_key(fp, "Test object number", "NOVALUE");
    put_key(fp, "Name of the channel", "%s", one_line(ch->name[0] ? ch->name : code, name, sizeof name));
    put_key(fp, "Location", "NOVALUE");
    put_key(fp, "Direction", "%s", valid ? dir : "NOVALUE");
    put_key(fp, "Channel frequency class", "%s", cfc);
    for (size_t i = 0; i < sizeof unset / sizeof unset[0]; i++)
        put_key(fp, unset[i], "NOVALUE");
    put_key(fp, "Sampling interval", "%.16E", ch->dt);
    put_key(fp, "Unit", "%s", unit);
    put_key(fp, "Time of first sample", "%.16E", ch->t0);
    put_key(fp, "Number of samples", "%zu", ch->n);
    put_key(fp, "First global maximum value", "%.16E", hi);
    put_key(fp, "Time of maximum value", "%.16E", nm_channel_time(ch, ihi));
    put_key(fp, "First global minimum value", "%.16E", lo);
    put_key(fp, "Time of minimum value", "%.16E", nm_channel_time(ch, ilo));
    put_key(fp, "Dimension", "%s", valid ? iso.dimension : "NOVALUE");
    put_key(fp, "Bit resolution", "NOVALUE");
    put_key(fp, "Start offset interval", "NOVALUE");
    put_key(fp, "End offset interval", "NOVALUE");
    put_key(fp, "Data status", "ok");
    put_key(fp, "Comments", "written by neckmon %s; values in SI units", NM_VERSION);
}

// one channel file, atomically
static nm_status write_channel_file(const char *path, const nm_channel *ch, const char *code,
                                    const char *unit, nm_error *err)
{
    nm_atomic_file af;
    nm_status st = nm_atomic_open(&af, path, err);
    if (st != NM_OK)
        return st;
    put_channel_header(af.fp, ch, code, unit);
    for (size_t i = 0; i < ch->n; i++)
        fprintf(af.fp, "%.16E\r\n", ch->y[i]);
    return nm_atomic_commit(&af, err);
}

// the .chn listing every channel as "CODE / name"
static nm_status write_chn(const char *path, const nm_chset *set, char (*codes)[17],
                           nm_error *err)
{
    nm_atomic_file af;
    nm_status st = nm_atomic_open(&af, path, err);
    if (st != NM_OK)
        return st;
    put_key(af.fp, "Instrumentation standard", "NOVALUE");
    put_key(af.fp, "Number of channels", "%zu", set->n);
    for (size_t i = 0; i < set->n; i++) {
        char key[40], name[256];
        snprintf(key, sizeof key, "Name of channel %03u", (unsigned)(i + 1));
        one_line(set->ch[i].name, name, sizeof name);
        if (set->ch[i].name[0] && strcmp(set->ch[i].name, codes[i]) != 0)
            put_key(af.fp, key, "%s / %s", codes[i], name);
        else
            put_key(af.fp, key, "%s", codes[i]);
    }
    return nm_atomic_commit(&af, err);
}

// the .mme with the little neckmon knows of the test
static nm_status write_mme(const char *path, const nm_chset *set, const char *test, nm_error *err)
{
    nm_atomic_file af;
    char src[600];
    nm_status st = nm_atomic_open(&af, path, err);
    if (st != NM_OK)
        return st;
    put_key(af.fp, "Data format edition number", "1.6");
    put_key(af.fp, "Laboratory name", "NOVALUE");
    put_key(af.fp, "Laboratory test ref. number", "%s", test);
    put_key(af.fp, "Title", "%s", test);
    put_key(af.fp, "Date of the test", "NOVALUE");
    put_key(af.fp, "Number of test objects", "NOVALUE");
    put_key(af.fp, "Comments", "written by neckmon %s from %s", NM_VERSION,
            one_line(set->source, src, sizeof src));
    return nm_atomic_commit(&af, err);
}

// every channel file, then the .chn, then the .mme
static nm_status write_all(const nm_chset *set, const char *dir, const char *test,
                           char (*codes)[17], const char **units, nm_error *err)
{
    char chdir[PATH_BUF], path[PATH_BUF], file[300];
    if (path_join(chdir, sizeof chdir, dir, "Channel") != 0)
        return nm_error_set(err, NM_ERR_USAGE, dir, 0, NULL, "path too long");
    nm_status st = nm_mkdir_p(chdir, err);
    for (size_t i = 0; st == NM_OK && i < set->n; i++) {
        snprintf(file, sizeof file, "%s.%03u", test, (unsigned)(i + 1));
        if (path_join(path, sizeof path, chdir, file) != 0)
            return nm_error_set(err, NM_ERR_USAGE, dir, 0, NULL, "path too long");
        st = write_channel_file(path, &set->ch[i], codes[i], units[i], err);
    }
    if (st != NM_OK)
        return st;
    snprintf(file, sizeof file, "%s.chn", test);
    if (path_join(path, sizeof path, chdir, file) != 0)
        return nm_error_set(err, NM_ERR_USAGE, dir, 0, NULL, "path too long");
    if ((st = write_chn(path, set, codes, err)) != NM_OK)
        return st;
    snprintf(file, sizeof file, "%s.mme", test);
    if (path_join(path, sizeof path, dir, file) != 0)
        return nm_error_set(err, NM_ERR_USAGE, dir, 0, NULL, "path too long");
    return write_mme(path, set, test, err);
}

// <dir>/<test>.mme, <dir>/Channel/<test>.chn and .001 ... for every channel, each atomically
nm_status nm_write_isomme(const nm_chset *set, const char *dir, nm_error *err)
{
    if (!set || !dir || !dir[0])
        return nm_error_set(err, NM_ERR_USAGE, dir, 0, NULL, "no channel set or no folder");
    if (set->n == 0)
        return nm_error_set(err, NM_ERR_USAGE, dir, 0, NULL, "no channels to write");
    if (set->n > MAX_CHANNEL_INDEX)
        return nm_error_set(err, NM_ERR_USAGE, dir, 0, NULL, "%zu channels, more than %u",
                            set->n, MAX_CHANNEL_INDEX);
    char clean[PATH_BUF], test[256];
    snprintf(clean, sizeof clean, "%s", dir);
    size_t k = strlen(clean);
    while (k > 1 && clean[k - 1] == '/')
        clean[--k] = '\0';
    snprintf(test, sizeof test, "%s", path_file(clean));
    if (!test[0] || strcmp(test, ".") == 0 || strcmp(test, "..") == 0 || strcmp(test, "/") == 0)
        return nm_error_set(err, NM_ERR_USAGE, dir, 0, NULL,
                            "the folder's last component names the test; '%s' does not", dir);
    char (*codes)[17] = nm_calloc(set->n, sizeof *codes);
    const char **units = nm_calloc(set->n, sizeof *units);
    nm_status st = NM_OK;
    if (!codes || !units)
        st = nm_error_set(err, NM_ERR_NOMEM, dir, 0, NULL, "out of memory");
    if (st == NM_OK)
        st = plan_channels(set, dir, codes, units, err);
    if (st == NM_OK)
        st = write_all(set, clean, test, codes, units, err);
    free(codes);
    free(units);
    return st;
}
