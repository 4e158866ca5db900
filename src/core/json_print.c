/* json_print (json.h): the text cJSON 1.7.15's cJSON_Print makes of a tree, byte for byte, in
 * one growing buffer and with a number formatter of its own.
 *
 * The rules, as cJSON 1.7.15 (cJSON.c: print_value, print_object, print_array,
 * print_string_ptr, print_number, compare_double) prints with formatting on:
 * - a value by its type's low byte (cJSON_IsReference and cJSON_StringIsConst are ignored):
 *   null, false, true, a number, a string, an array, an object, or a raw item's text as it is;
 *   any other type (cJSON_Invalid, two types at once), a raw item without text, or a NULL
 *   item fails the whole print;
 * - an object "{\n", each member on its own line after as many tabs as its depth (the
 *   outermost object's members at one), "\"key\":\t" and the value, ",\n" between members and
 *   "\n" after the last, then "}" after one tab fewer; an empty object is "{\n" and that "}";
 * - an array on one line, "[a, b, c]", "[]" when empty; an array counts as a level of depth
 *   for the objects inside it;
 * - a string or key in quotes with \" \\ \b \f \n \r \t escaped, every other byte below 0x20 as
 *   \u00xx (lowercase hex), every other byte (UTF-8 included) as it is; a NULL string or key
 *   is "";
 * - the item's own key is not printed;
 * - a number: NAN or an infinity as null; any other as "%1.15g" if sscanf's "%lg" reads that
 *   back to within compare_double (|a - b| <= max(|a|, |b|) DBL_EPSILON) of the value, else
 *   "%1.17g"; every byte equal to the locale's decimal point then made '.'. valueint plays no
 *   part (this version has no "%d" branch: -0.0 prints as "-0" whatever valueint holds).
 *
 * The one difference: cJSON refuses a text of more than about INT_MAX bytes (its buffer's
 * limit, checked a few bytes early by each of its reservations); json_print refuses one whose
 * length reaches INT_MAX.
 *
 * The numbers are where cJSON_Print spends its time (printf's "%g" twice or three times and a
 * sscanf for each). Here a whole number below 10^15 in magnitude is written from its digits
 * (whole_text), and any other finite number of a size from about 1.5e-11 to 1.4e17 has its
 * 17- and 15-digit roundings computed exactly in 128-bit integers, whether sscanf would read
 * the 15 back close enough for cJSON decided exactly in integers too, and the text printf
 * would write laid out from the digits (exact_text). Every other number, and every number but
 * the whole ones when the locale's decimal point is not "." or the rounding mode is not to
 * nearest (printf and strtod round by it), goes the way cJSON goes, through snprintf and
 * sscanf (printf_text). */
#include "core/json.h"

#include <assert.h>
#include <fenv.h>
#include <float.h>
#include <limits.h>
#include <locale.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/decimal.h"

__extension__ typedef unsigned __int128 u128;

#define BUF_FIRST 262144 /* the first allocation, bytes: report.json (some 190 KB) in one */
#define NUM_ROOM 32      /* the room reserved for a number's text */
#define NUM_MAX 25       /* the longest cJSON takes (its buffer of 26); "%1.17g" writes 24 */
#define E16 10000000000000000ull /* 10^16: a 17-digit rounding lies in [E16, 10 E16) */
#define E14 100000000000000ull   /* 10^14: a 15-digit rounding lies in [E14, 10 E14) */

/* ================================================================ the buffer */

/* the text so far (len bytes at s), where it goes wrong, and how numbers are written */
typedef struct {
    char *s;
    size_t len, cap;
    int failed;            /* out of memory, too long, or a tree cJSON refuses */
    char point;            /* the locale's decimal point, which cJSON makes '.' */
    int exact;             /* exact_text may be used: the point is "." and rounding to nearest */
    json_print_counts *counts; /* may be NULL */
} jbuf;

// room for n more bytes and a NUL after them at s + len; NULL (and failed) if it cannot grow
static char *room(jbuf *b, size_t n)
{
    if (b->failed)
        return NULL;
    if (b->len + n < b->cap)
        return b->s + b->len;
    if (n >= (size_t)INT_MAX - b->len) {
        b->failed = 1;
        return NULL;
    }
    size_t cap = b->cap;
    while (cap <= b->len + n)
        cap *= 2;
    char *s = realloc(b->s, cap);
    if (!s) {
        b->failed = 1;
        return NULL;
    }
    b->s = s;
    b->cap = cap;
    return s + b->len;
}

// n bytes of t
static void put_n(jbuf *b, const char *t, size_t n)
{
    char *o = room(b, n);
    if (!o)
        return;
    memcpy(o, t, n);
    b->len += n;
}

// n tabs
static void put_tabs(jbuf *b, size_t n)
{
    char *o = room(b, n);
    if (!o)
        return;
    memset(o, '\t', n);
    b->len += n;
}

/* ================================================================ strings */

/* the bytes cJSON escapes: the escape's length less one (5 for \u00xx, 1 for \n and the like) */
static const unsigned char ESC_EXTRA[256] = {
    5, 5, 5, 5, 5, 5, 5, 5, 1, 1, 1, 5, 1, 1, 5, 5, /* \b \t \n and \f \r: one letter */
    5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5,
    ['"'] = 1, ['\\'] = 1,
};

// the escape of byte c (one ESC_EXTRA counts) at o; the end
static char *escape(char *o, unsigned char c)
{
    static const char HEX[] = "0123456789abcdef";
    *o++ = '\\';
    switch (c) {
    case '"': *o++ = '"'; break;
    case '\\': *o++ = '\\'; break;
    case '\b': *o++ = 'b'; break;
    case '\f': *o++ = 'f'; break;
    case '\n': *o++ = 'n'; break;
    case '\r': *o++ = 'r'; break;
    case '\t': *o++ = 't'; break;
    default:
        memcpy(o, "u00", 3);
        o[3] = HEX[c >> 4];
        o[4] = HEX[c & 15];
        o += 5;
    }
    return o;
}

// s in quotes, escaped as print_string_ptr does; "" for NULL
static void put_string(jbuf *b, const char *s)
{
    if (!s) {
        put_n(b, "\"\"", 2);
        return;
    }
    const unsigned char *u = (const unsigned char *)s;
    size_t n = 0, extra = 0;
    for (; u[n]; n++)
        extra += ESC_EXTRA[u[n]];
    char *o = room(b, n + extra + 2);
    if (!o)
        return;
    *o++ = '"';
    if (!extra) {
        memcpy(o, s, n);
        o += n;
    } else {
        for (size_t i = 0; i < n; i++)
            if (ESC_EXTRA[u[i]])
                o = escape(o, u[i]);
            else
                *o++ = (char)u[i];
    }
    *o++ = '"';
    b->len = (size_t)(o - b->s);
}

/* ================================================================ numbers */

// cJSON's compare_double
static int compare_double(double a, double b)
{
    double max = fabs(a) > fabs(b) ? fabs(a) : fabs(b);
    return fabs(a - b) <= max * DBL_EPSILON;
}

// floor(b log10 2), for |b| up to some 1,600 (Ryu's constant 78913 / 2^18)
static int floor_log10_pow2(int b)
{
    int t = b * 78913;
    return t >= 0 ? t >> 18 : -((-t + (1 << 18) - 1) >> 18);
}

// (q + r / 2^s) / unit rounded to an integer, half to even, exactly (r < 2^s, s < 64,
// unit <= 1000)
static uint64_t round_div(uint64_t q, uint64_t r, int s, uint64_t unit)
{
    uint64_t n = q / unit, rem = q % unit;
    u128 twice = (((u128)rem << s) + r) << 1, whole = (u128)unit << s;
    return n + (twice > whole || (twice == whole && (n & 1)));
}

/* whether sscanf reads the 15-digit rounding of a = m 2^e2 back as a double that cJSON's
 * compare_double takes for a. The rounding is D = n u / 10^k, where a 10^k = m 5^k 2^sh
 * (sh = e2 + k); in units of a's spacing 2^e2 it is Y = D / 2^e2 = n u 2^s / f (s = -sh and
 * f = 5^k when sh < 0, else s = 0 and f = 5^k 2^sh). sscanf's "%lg" (glibc's strtod) rounds D
 * to the nearest double t, half to even. compare_double(t, a) asks |t - a| <= max(t, a)
 * 2^-52, exactly so (the difference and the product are exact): within a's binade, where
 * max(t, a) / 2^e2 lies in [2^52, 2^53), that is |t - a| <= 1 spacing, which t is when
 * |Y - m| < 3/2, or = 3/2 and m odd (the tie then goes to the even m +- 1). At a binade's
 * ends the spacing changes: for m = 2^52 and 2^52 + 1 the doubles below are half as far
 * apart and t = m - 1 wins down to Y = m - 5/4 (the tie included: m - 1 is the even one);
 * for m = 2^53 - 1 and 2^53 - 2 the double 2^53 is taken too (|t - a| <= 2^53 / 2^52), the
 * next one up, 2 further, is not: Y up to m + 2 and m + 3 (ties going to 2^53). In integers,
 * 4 Y f = 4 n u 2^s against (4 m + c) f, at most 124 bits */
static int keeps15(uint64_t n, uint64_t unit, uint64_t m, int k, int sh)
{
    int s = sh < 0 ? -sh : 0;
    u128 y4 = (u128)(n * unit) << (s + 2), f = (u128)nm_pow5[k] << (sh > 0 ? sh : 0);
    u128 lo = (u128)(4 * m - 6) * f, hi = (u128)(4 * m + 6) * f;
    int odd = (int)(m & 1);
    int above = m - (1ull << 52) <= 1 ? y4 >= (u128)(4 * m - 5) * f
                                      : y4 > lo || (y4 == lo && odd);
    int below = m == (1ull << 53) - 1   ? y4 <= (u128)(4 * m + 8) * f
                : m == (1ull << 53) - 2 ? y4 <= (u128)(4 * m + 12) * f
                                        : y4 < hi || (y4 == hi && odd);
    return above && below;
}

/* a value's roundings to 17 and to 15 significant digits, as printf's "%.16e" and "%.14e"
 * round (half to even): n17 (17 digits) 10^(x17 - 16) and n15 (15 digits) 10^(x15 - 14); and
 * whether cJSON keeps the 15 */
typedef struct {
    uint64_t n17, n15;
    int x17, x15;
    int keep15;
} roundings;

/* the roundings of a = m 2^e2 (m 53 bits, a normal double), found exactly. E = floor(log10 a)
 * is e0 = floor(b log10 2) or e0 + 1, b = floor(log2 a); with k = 16 - e0, a 10^k =
 * m 5^k 2^(e2 + k) lies in [10^16, 10^17) for the first and in [10^17, 10^18) for the second
 * (the digits then one place further). m 5^k (k <= 27: 5^k < 2^63) is a 116-bit integer, and
 * shifted right by s = -(e2 + k) bits (s < 63: 2^s < 2^53 5^27 / 10^16) it is q + r / 2^s, q
 * the integer part. 0 where a is outside the sizes taken (k from 0 to 27: about 1.5e-11 to
 * 1.4e17) */
static int exact_roundings(uint64_t bits, roundings *g)
{
    int be = (int)(bits >> 52 & 0x7ff); /* biased exponent: not 0 (zero, subnormal) here */
    uint64_t m = (bits & ((1ull << 52) - 1)) | 1ull << 52;
    int e0 = floor_log10_pow2(be - 1023), k = 16 - e0;
    if (be == 0 || k < 0 || k > 27)
        return 0;
    u128 x = (u128)m * nm_pow5[k];
    int sh = be - 1075 + k, s = sh < 0 ? -sh : 0;
    uint64_t q = sh >= 0 ? (uint64_t)(x << sh) : (uint64_t)(x >> s);
    uint64_t r = s ? (uint64_t)x & ((1ull << s) - 1) : 0;
    assert(s < 63 && q >= E16 && q < 100 * E16);
    int ten = q >= 10 * E16; /* E is e0 + 1 */
    uint64_t u17 = ten ? 10 : 1, u15 = 100 * u17;
    g->n17 = round_div(q, r, s, u17);
    g->n15 = round_div(q, r, s, u15);
    g->x17 = g->x15 = e0 + ten;
    g->keep15 = keeps15(g->n15, u15, m, k, sh);
    /* the 17 digits never round up to the next power of ten here: that would need a double
     * within 5e-18 (relative) below one, and the largest below each power in range is
     * farther (the test prints every one of them) */
    assert(g->n17 < 10 * E16);
    if (g->n15 == 10 * E14) { /* rounded up to the next power of ten */
        g->n15 = E14;
        g->x15++;
    }
    return 1;
}

// the text of n (p digits, p <= 17) 10^(x - p + 1) as "%1.<p>g" writes it, after a '-' if neg,
// at o; its length. %g: the style of %e when x < -4 or x >= p, else of %f; trailing zeros and
// a point with nothing after it dropped; %e's exponent signed and of two digits at least
static int g_text(char *o, uint64_t n, int x, int p, int neg)
{
    char dig[20];
    for (int i = p - 1; i >= 0; i--, n /= 10)
        dig[i] = (char)('0' + n % 10);
    int nd = p;
    while (nd > 1 && dig[nd - 1] == '0')
        nd--;
    char *start = o;
    if (neg)
        *o++ = '-';
    if (x < -4 || x >= p) {
        *o++ = dig[0];
        if (nd > 1) {
            *o++ = '.';
            memcpy(o, dig + 1, (size_t)nd - 1);
            o += nd - 1;
        }
        int ax = x < 0 ? -x : x;
        assert(ax < 100); /* exact_roundings' sizes */
        *o++ = 'e';
        *o++ = x < 0 ? '-' : '+';
        *o++ = (char)('0' + ax / 10);
        *o++ = (char)('0' + ax % 10);
    } else if (x >= 0) {
        int whole = x + 1; /* digits before the point */
        for (int i = 0; i < whole; i++)
            *o++ = i < nd ? dig[i] : '0';
        if (nd > whole) {
            *o++ = '.';
            memcpy(o, dig + whole, (size_t)(nd - whole));
            o += nd - whole;
        }
    } else {
        *o++ = '0';
        *o++ = '.';
        for (int i = 0; i < -x - 1; i++)
            *o++ = '0';
        memcpy(o, dig, (size_t)nd);
        o += nd;
    }
    return (int)(o - start);
}

/* d's text as cJSON writes it, at o, from its exact roundings; its length, or 0 where this
 * path does not decide it (d zero, subnormal, or outside exact_roundings' sizes). The text is
 * printf's (g_text lays out the digits printf rounds to), and which of the two cJSON keeps is
 * decided on the double sscanf reads */
static int exact_text(double d, char *o)
{
    uint64_t bits;
    memcpy(&bits, &d, sizeof bits);
    roundings g;
    if (!exact_roundings(bits, &g))
        return 0;
    int neg = (int)(bits >> 63);
    return g.keep15 ? g_text(o, g.n15, g.x15, 15, neg) : g_text(o, g.n17, g.x17, 17, neg);
}

// d's text (d finite) as cJSON's print_number writes it, through snprintf and sscanf
static int printf_text(double d, char *o)
{
    double test = 0.0;
    int n = snprintf(o, NUM_ROOM, "%1.15g", d);
    if (sscanf(o, "%lg", &test) != 1 || !compare_double(test, d))
        n = snprintf(o, NUM_ROOM, "%1.17g", d);
    return n;
}

// d, a whole number below 10^15 in magnitude, as "%1.15g" writes it, at o; its length. Of at
// most 15 digits, it is printed in %f's style (its exponent is below the precision) with
// nothing to round, every digit and no point, "-0" for -0.0; sscanf reads it back exactly
static int whole_text(double d, char *o)
{
    char dig[16];
    uint64_t u = (uint64_t)fabs(d);
    int nd = 0;
    do {
        dig[nd++] = (char)('0' + u % 10);
        u /= 10;
    } while (u);
    char *start = o;
    if (signbit(d))
        *o++ = '-';
    while (nd)
        *o++ = dig[--nd];
    return (int)(o - start);
}

// a number item as print_number writes it
static void put_number(jbuf *b, const cJSON *item)
{
    char *o = room(b, NUM_ROOM);
    if (!o)
        return;
    double d = item->valuedouble;
    json_print_counts *c = b->counts;
    int n = 0;
    if (isnan(d) || isinf(d)) {
        memcpy(o, "null", 4);
        n = 4;
    } else if (fabs(d) < 1e15 && d == (double)(int64_t)d) {
        n = whole_text(d, o);
        if (c)
            c->whole++;
    } else if (b->exact && (n = exact_text(d, o)) > 0) {
        if (c)
            c->exact++;
    } else {
        n = printf_text(d, o);
        if (c)
            c->printf_path++;
    }
    if (n < 0 || n > NUM_MAX) { /* cJSON's check, which no number fails */
        b->failed = 1;
        return;
    }
    if (b->point != '.')
        for (int i = 0; i < n; i++)
            if (o[i] == b->point)
                o[i] = '.';
    if (c)
        c->numbers++;
    b->len += (size_t)n;
}

/* ================================================================ values */

static void put_value(jbuf *b, const cJSON *item, size_t depth);

// an array, at depth (its elements at depth + 1)
static void put_array(jbuf *b, const cJSON *a, size_t depth)
{
    put_n(b, "[", 1);
    for (const cJSON *e = a->child; e && !b->failed; e = e->next) {
        put_value(b, e, depth + 1);
        if (e->next)
            put_n(b, ", ", 2);
    }
    put_n(b, "]", 1);
}

// an object, at depth (its members at depth + 1)
static void put_object(jbuf *b, const cJSON *obj, size_t depth)
{
    put_n(b, "{\n", 2);
    for (const cJSON *e = obj->child; e && !b->failed; e = e->next) {
        put_tabs(b, depth + 1);
        put_string(b, e->string);
        put_n(b, ":\t", 2);
        put_value(b, e, depth + 1);
        put_n(b, e->next ? ",\n" : "\n", e->next ? 2 : 1);
    }
    put_tabs(b, depth);
    put_n(b, "}", 1);
}

// item, at depth (the number of arrays and objects around it)
static void put_value(jbuf *b, const cJSON *item, size_t depth)
{
    if (!item) {
        b->failed = 1;
        return;
    }
    switch (item->type & 0xFF) {
    case cJSON_NULL: put_n(b, "null", 4); break;
    case cJSON_False: put_n(b, "false", 5); break;
    case cJSON_True: put_n(b, "true", 4); break;
    case cJSON_Number: put_number(b, item); break;
    case cJSON_String: put_string(b, item->valuestring); break;
    case cJSON_Array: put_array(b, item, depth); break;
    case cJSON_Object: put_object(b, item, depth); break;
    case cJSON_Raw:
        if (item->valuestring)
            put_n(b, item->valuestring, strlen(item->valuestring));
        else
            b->failed = 1;
        break;
    default: b->failed = 1;
    }
}

/* ================================================================ the print */

char *json_print_counted(const cJSON *item, json_print_counts *counts)
{
    /* malloc and realloc: what cJSON_malloc and cJSON_free use unless cJSON_InitHooks sets
     * others, which neckmon never does; the caller frees the text with cJSON_free (or free) */
    jbuf b = {.s = malloc(BUF_FIRST), .cap = BUF_FIRST, .counts = counts};
    if (!b.s)
        return NULL;
    const char *point = localeconv()->decimal_point;
    b.point = point[0];
    b.exact = strcmp(point, ".") == 0 && fegetround() == FE_TONEAREST;
    if (counts)
        *counts = (json_print_counts){0};
    put_value(&b, item, 0);
    if (b.failed) {
        free(b.s);
        return NULL;
    }
    b.s[b.len] = '\0';
    return b.s;
}

char *json_print(const cJSON *item)
{
    return json_print_counted(item, NULL);
}
