/* json_parse (json.h): the tree cJSON 1.7.15's cJSON_ParseWithLengthOpts(text, len, &end, 0)
 * makes of a text, node for node, with the same end or error position, in one pass.
 *
 * The rules, as the cJSON this project links reads a text of len bytes (Debian's 1.7.15-1+deb12u4;
 * cJSON.c: cJSON_ParseWithLengthOpts, skip_utf8_bom, buffer_skip_whitespace, parse_value,
 * parse_number, parse_string, utf16_literal_to_utf8, parse_hex4, parse_array, parse_object).
 * "at" below is cJSON's offset into the text:
 * - len 0 fails at 0. A UTF-8 byte order mark (EF BB BF) is skipped only when len is 5 or more
 *   (its check asks for a fifth byte). Whitespace is any byte up to 32, NUL and every control
 *   character included; a skip that runs into the end of the text steps back to the last byte.
 * - a value: "null", "false" or "true" when those bytes follow whole ("nullx" is null, and the
 *   end is at the x); a string at '"'; a number at '-' or a digit; an array at '['; an object at
 *   '{'; anything else fails where it stands. true's valueint is 1.
 * - a number: the run of bytes from 0-9 + - e E . (up to the end of the text: Debian's fix of
 *   CVE-2023-26819 copies the whole run, where upstream 1.7.15 stopped at 63 bytes) with each
 *   '.' made the locale's decimal point, read by strtod; as many bytes are taken as strtod
 *   took, and none ("-", "-e1") fails at the number's start. valueint is valuedouble saturated:
 *   INT_MAX from INT_MAX up, INT_MIN from INT_MIN down, else (int).
 * - a string: the closing quote is found by a scan that takes a backslash and the byte after it
 *   as a pair (a backslash as the last byte, or no closing quote, fails at the byte after the
 *   opening quote). The bytes between are then copied as they are (control characters and NUL
 *   too), escapes decoded: \b \f \n \r \t, \" \\ \/ as the byte itself, \u with four hex digits
 *   as UTF-8 (four digits that are not all hex read as 0, a NUL byte), a high surrogate
 *   D800-DBFF only with a \u low surrogate DC00-DFFF after it (as one code point), a lone low
 *   one, a high one without its low, or a \u with fewer than 6 (12 for a pair) bytes before the
 *   closing quote failing, like any other escape, at its backslash. The decoding steps over a
 *   \u's six bytes whatever the scan paired in them. The allocation is cJSON's size: the bytes
 *   from the opening quote to the closing one, less one per pair the scan took, plus one.
 * - an array: '[', values separated by ',' with whitespace around, ']'; an object the same with
 *   members "key" : value between '{' and '}'; a key that is not a string fails one byte past
 *   where it should start. Arrays and objects nest at most 1000 deep (CJSON_NESTING_LIMIT):
 *   the 1001st fails at its '['. A missing ',' or closing bracket fails where the next byte
 *   after whitespace is, a text that ends right after '[' or '{' at that bracket.
 * - the nodes: child, next and prev as cJSON links them (the first child's prev the last
 *   child, each other's its predecessor, the last one's next NULL), an object member's key in
 *   string, a string's bytes in valuestring; each node and string from cJSON_malloc, so that
 *   cJSON_Delete frees the tree.
 * - the end: just past the value on success (trailing bytes are not looked at); on failure at,
 *   or len - 1 where at has run past the end. cJSON_GetErrorPtr is not set.
 *
 * The one difference: out of memory, both fail, but where the error is said to be may differ
 * (cJSON also allocates a copy of each number; here a copy is needed only for strtod, on the
 * stack up to 63 bytes).
 *
 * Where cJSON spends its time on the model deck (189 KB: 3,641 numbers, some 4,200 strings and
 * keys): for each number a copy in a block of its own (allocated and freed) and strtod; each
 * string scanned twice byte by byte; whitespace byte by byte with a bounds check on each. Here
 * a number nm_decimal_fast reads (all of the deck's) is read from the text, a string's closing
 * quote is looked for sixteen bytes at a time and a string without escapes copied with
 * memcpy, and whitespace is skipped in a tight loop. */
#include "core/json.h"

#include <fenv.h>
#include <limits.h>
#include <locale.h>
#include <stdlib.h>
#include <string.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "core/decimal.h"

#define NESTING_LIMIT 1000 /* cJSON.h's CJSON_NESTING_LIMIT */
#define NUM_STACK 64       /* a number's copy up to this, with its NUL, on the stack */

/* the text, where cJSON's offset is, and how numbers are read */
typedef struct {
    const unsigned char *s;
    size_t len;
    size_t at;    /* cJSON's offset: where the next byte is read, or where it failed */
    size_t depth; /* arrays and objects open around at */
    char point;   /* the locale's decimal point, which a number's '.' becomes for strtod */
    int fast;     /* nm_decimal_fast may read numbers: the point is "." and rounding to nearest */
    json_parse_counts *counts;
} parser;

/* the bytes that parse_number copies for strtod */
static const unsigned char NUMBER_BYTE[256] = {
    ['0'] = 1, ['1'] = 1, ['2'] = 1, ['3'] = 1, ['4'] = 1, ['5'] = 1, ['6'] = 1, ['7'] = 1,
    ['8'] = 1, ['9'] = 1, ['+'] = 1, ['-'] = 1, ['e'] = 1, ['E'] = 1, ['.'] = 1,
};

/* a hex digit's value plus one; 0 for any other byte */
static const unsigned char HEX1[256] = {
    ['0'] = 1, ['1'] = 2, ['2'] = 3, ['3'] = 4, ['4'] = 5, ['5'] = 6, ['6'] = 7, ['7'] = 8,
    ['8'] = 9, ['9'] = 10, ['A'] = 11, ['B'] = 12, ['C'] = 13, ['D'] = 14, ['E'] = 15,
    ['F'] = 16, ['a'] = 11, ['b'] = 12, ['c'] = 13, ['d'] = 14, ['e'] = 15, ['f'] = 16,
};

// buffer_skip_whitespace from at: the first byte above 32, or the last byte of the text when
// the whitespace runs to its end; at itself when it is at the end already
static size_t skip_ws(const parser *p, size_t at)
{
    const unsigned char *s = p->s;
    size_t len = p->len;
    if (at >= len)
        return at;
    while (at < len && s[at] <= 32)
        at++;
    return at == len ? len - 1 : at;
}

// a node of cJSON's, zeroed, from cJSON_malloc; NULL out of memory
static cJSON *new_node(void)
{
    cJSON *n = cJSON_malloc(sizeof *n);
    if (n)
        memset(n, 0, sizeof *n);
    return n;
}

/* ================================================================ numbers */

// strtod's reading of the number bytes c[0..n) as parse_number gives them to it, '.' made the
// locale's point: the bytes it took (0: none, or out of memory), the value in *x
static size_t number_strtod(const parser *p, const unsigned char *c, size_t n, double *x)
{
    char stack[NUM_STACK];
    char *buf = n < NUM_STACK ? stack : malloc(n + 1);
    if (!buf)
        return 0;
    for (size_t i = 0; i < n; i++)
        buf[i] = c[i] == '.' ? p->point : (char)c[i];
    buf[n] = '\0';
    char *stop = buf;
    *x = strtod(buf, &stop);
    size_t used = (size_t)(stop - buf);
    if (buf != stack)
        free(buf);
    return used;
}

// the number at p->at into item
static int parse_number(parser *p, cJSON *item)
{
    const unsigned char *c = p->s + p->at;
    size_t left = p->len - p->at, n = 0;
    while (n < left && NUMBER_BYTE[c[n]])
        n++;
    double x;
    size_t used;
    /* nm_decimal_fast takes the run only when the whole of it is [-]digits[.digits][(e|E)
     * [+-]digits] with a digit somewhere before any exponent, and then gives strtod's value
     * (rounding to nearest). Such a run is itself a subject sequence of strtod's decimal form,
     * and no longer one exists within the run, so strtod would take all of it too */
    if (p->fast && nm_decimal_fast((const char *)c, n, &x)) {
        used = n;
        if (p->counts)
            p->counts->fast++;
    } else {
        used = number_strtod(p, c, n, &x);
        if (!used)
            return 0;
        if (p->counts)
            p->counts->strtod_path++;
    }
    if (p->counts)
        p->counts->numbers++;
    item->type = cJSON_Number;
    item->valuedouble = x;
    item->valueint = x >= INT_MAX ? INT_MAX : x <= (double)INT_MIN ? INT_MIN : (int)x;
    p->at += used;
    return 1;
}

/* ================================================================ strings */

// parse_hex4: the four hex digits at h, 0 if any is not one
static unsigned hex4(const unsigned char *h)
{
    unsigned a = HEX1[h[0]], b = HEX1[h[1]], c = HEX1[h[2]], d = HEX1[h[3]];
    if (!a || !b || !c || !d)
        return 0;
    return (a - 1) << 12 | (b - 1) << 8 | (c - 1) << 4 | (d - 1);
}

// the \u escape at i (before the closing quote at e) as UTF-8 at *o, *o moved past it: the
// escape's bytes, 6 or 12 for a surrogate pair; 0 where cJSON refuses it
static size_t utf16_escape(const unsigned char *i, const unsigned char *e, unsigned char **o)
{
    if (e - i < 6)
        return 0;
    unsigned long cp = hex4(i + 2);
    size_t n = 6;
    if (cp >= 0xDC00 && cp <= 0xDFFF)
        return 0; /* a low surrogate first */
    if (cp >= 0xD800 && cp <= 0xDBFF) {
        const unsigned char *low = i + 6;
        if (e - low < 6 || low[0] != '\\' || low[1] != 'u')
            return 0;
        unsigned long lo = hex4(low + 2);
        if (lo < 0xDC00 || lo > 0xDFFF)
            return 0;
        cp = 0x10000 + ((cp & 0x3FF) << 10 | (lo & 0x3FF)); /* at most 0x10FFFF */
        n = 12;
    }
    unsigned char *u = *o;
    if (cp < 0x80) {
        *u++ = (unsigned char)cp;
    } else if (cp < 0x800) {
        *u++ = (unsigned char)(0xC0 | cp >> 6);
        *u++ = (unsigned char)(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
        *u++ = (unsigned char)(0xE0 | cp >> 12);
        *u++ = (unsigned char)(0x80 | (cp >> 6 & 0x3F));
        *u++ = (unsigned char)(0x80 | (cp & 0x3F));
    } else {
        *u++ = (unsigned char)(0xF0 | cp >> 18);
        *u++ = (unsigned char)(0x80 | (cp >> 12 & 0x3F));
        *u++ = (unsigned char)(0x80 | (cp >> 6 & 0x3F));
        *u++ = (unsigned char)(0x80 | (cp & 0x3F));
    }
    *o = u;
    return n;
}

// the first '"' or '\\' in [q, end), or end: sixteen bytes at a time where SSE2 is there
static const unsigned char *find_quote_or_backslash(const unsigned char *q,
                                                    const unsigned char *end)
{
#ifdef __SSE2__
    const __m128i quote = _mm_set1_epi8('"'), backslash = _mm_set1_epi8('\\');
    for (; end - q >= 16; q += 16) {
        __m128i v = _mm_loadu_si128((const __m128i *)q);
        int hit = _mm_movemask_epi8(
            _mm_or_si128(_mm_cmpeq_epi8(v, quote), _mm_cmpeq_epi8(v, backslash)));
        if (hit)
            return q + __builtin_ctz((unsigned)hit);
    }
#endif
    while (q < end && *q != '"' && *q != '\\')
        q++;
    return q;
}

// the bytes body..e (e the closing quote) with their escapes decoded into out, NUL-terminated;
// NULL, or the backslash of the escape cJSON refuses
static const unsigned char *unescape(const unsigned char *body, const unsigned char *e,
                                     unsigned char *out)
{
    const unsigned char *i = body;
    unsigned char *o = out;
    while (i < e) {
        if (*i != '\\') {
            *o++ = *i++;
            continue;
        }
        size_t n = 2;
        switch (i[1]) { /* i + 1 <= e: at most the closing quote */
        case 'b': *o++ = '\b'; break;
        case 'f': *o++ = '\f'; break;
        case 'n': *o++ = '\n'; break;
        case 'r': *o++ = '\r'; break;
        case 't': *o++ = '\t'; break;
        case '"':
        case '\\':
        case '/': *o++ = i[1]; break;
        case 'u':
            if (!(n = utf16_escape(i, e, &o)))
                return i;
            break;
        default: return i;
        }
        i += n;
    }
    *o = '\0';
    return NULL;
}

// the string whose opening quote should be at p->at, in a new allocation, p->at past its
// closing quote; NULL with p->at where cJSON leaves its offset on failure
static char *parse_string(parser *p)
{
    const unsigned char *s = p->s, *end = s + p->len;
    if (p->at >= p->len || s[p->at] != '"') { /* a key that is not a string */
        p->at++;
        return NULL;
    }
    const unsigned char *quote = s + p->at, *body = quote + 1;
    const unsigned char *e = find_quote_or_backslash(body, end);
    size_t pairs = 0;
    while (e < end && *e == '\\') { /* cJSON's scan: a backslash takes the byte after it */
        if (end - e < 2) {
            e = end; /* a backslash last */
            break;
        }
        pairs++;
        e = find_quote_or_backslash(e + 2, end);
    }
    if (e == end) { /* no closing quote */
        p->at = (size_t)(body - s);
        return NULL;
    }
    unsigned char *out = cJSON_malloc((size_t)(e - quote) - pairs + 1);
    if (!out) {
        p->at = (size_t)(body - s);
        return NULL;
    }
    if (!pairs) {
        memcpy(out, body, (size_t)(e - body));
        out[e - body] = '\0';
    } else {
        const unsigned char *bad = unescape(body, e, out);
        if (bad) {
            cJSON_free(out);
            p->at = (size_t)(bad - s);
            return NULL;
        }
    }
    p->at = (size_t)(e - s) + 1;
    return (char *)out;
}

/* ================================================================ values */

static int parse_value(parser *p, cJSON *item);

// the value after p->at (a '[' or ','), whitespace skipped, into a new node linked after
// *last (or made *head); p->at past it
static int parse_element(parser *p, cJSON **head, cJSON **last, int keyed)
{
    cJSON *n = new_node();
    if (!n)
        return 0;
    if (*last) {
        (*last)->next = n;
        n->prev = *last;
    } else {
        *head = n;
    }
    *last = n;
    p->at = skip_ws(p, p->at + 1);
    if (keyed) {
        if (!(n->string = parse_string(p)))
            return 0;
        p->at = skip_ws(p, p->at);
        if (p->at >= p->len || p->s[p->at] != ':')
            return 0;
        p->at = skip_ws(p, p->at + 1);
    }
    if (!parse_value(p, n))
        return 0;
    p->at = skip_ws(p, p->at);
    return 1;
}

// the array (close ']') or object (close '}') whose bracket is at p->at into item
static int parse_list(parser *p, cJSON *item, unsigned char close)
{
    if (p->depth >= NESTING_LIMIT)
        return 0;
    p->depth++;
    cJSON *head = NULL, *last = NULL;
    size_t at = skip_ws(p, p->at + 1);
    if (at < p->len && p->s[at] == close) {
        p->at = at;
    } else if (at >= p->len) { /* the text ends after the bracket */
        return 0;
    } else {
        p->at = at - 1; /* cJSON steps back before the first element */
        do {
            if (!parse_element(p, &head, &last, close == '}')) {
                cJSON_Delete(head);
                return 0;
            }
        } while (p->at < p->len && p->s[p->at] == ',');
        if (p->at >= p->len || p->s[p->at] != close) {
            cJSON_Delete(head);
            return 0;
        }
        head->prev = last;
    }
    p->depth--;
    item->type = close == '}' ? cJSON_Object : cJSON_Array;
    item->child = head;
    p->at++;
    return 1;
}

// the literal word (null, false or true) of type at p->at into item, when all of its bytes
// are there (true's valueint is 1)
static int parse_literal(parser *p, cJSON *item, const char *word, int type)
{
    size_t n = strlen(word);
    if (p->len - p->at < n || memcmp(p->s + p->at, word, n) != 0)
        return 0;
    item->type = type;
    item->valueint = type == cJSON_True;
    p->at += n;
    return 1;
}

// parse_value: the value at p->at into item, p->at past it
static int parse_value(parser *p, cJSON *item)
{
    if (p->at >= p->len)
        return 0;
    const unsigned char *c = p->s + p->at;
    switch (*c) {
    case 'n': return parse_literal(p, item, "null", cJSON_NULL);
    case 'f': return parse_literal(p, item, "false", cJSON_False);
    case 't': return parse_literal(p, item, "true", cJSON_True);
    case '"':
        if (!(item->valuestring = parse_string(p)))
            return 0;
        item->type = cJSON_String;
        return 1;
    case '-':
    case '0': case '1': case '2': case '3': case '4':
    case '5': case '6': case '7': case '8': case '9':
        return parse_number(p, item);
    case '[': return parse_list(p, item, ']');
    case '{': return parse_list(p, item, '}');
    default: return 0;
    }
}

/* ================================================================ the parse */

cJSON *json_parse_counted(const char *text, size_t len, const char **end,
                          json_parse_counts *counts)
{
    if (counts)
        *counts = (json_parse_counts){0};
    if (!text)
        return NULL; /* cJSON leaves *end as it was */
    const char *point = localeconv()->decimal_point;
    parser p = {.s = (const unsigned char *)text, .len = len, .point = point[0],
                .fast = strcmp(point, ".") == 0 && fegetround() == FE_TONEAREST,
                .counts = counts};
    cJSON *root = len ? new_node() : NULL;
    if (root) {
        if (len >= 5 && memcmp(text, "\xEF\xBB\xBF", 3) == 0)
            p.at = 3;
        p.at = skip_ws(&p, p.at);
        if (parse_value(&p, root)) {
            if (end)
                *end = text + p.at;
            return root;
        }
        cJSON_Delete(root);
    }
    if (end)
        *end = text + (p.at < len ? p.at : len ? len - 1 : 0);
    return NULL;
}

cJSON *json_parse(const char *text, size_t len, const char **end)
{
    return json_parse_counted(text, len, end, NULL);
}
