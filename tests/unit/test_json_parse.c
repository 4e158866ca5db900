/* json_parse (src/core/json_parse.c) against cJSON_ParseWithLengthOpts(text, len, &end, 0)
 * itself: for every text, both succeed or both fail, at the same end or error position, with
 * the same tree: each node's type, its key's and string's allocations (their sizes and every
 * byte, so a NUL inside a string counts), valuedouble to the bit, valueint, children in order,
 * and cJSON's prev links.
 *
 * The texts: every JSON file bundled and under ../shared/reference; hand-made cases for each of
 * cJSON's rules (empty input, the byte order mark, whitespace and NUL bytes, literals and their
 * prefixes, numbers strtod reads in part or not at all, long digit runs, every escape, surrogate
 * pairs and lone halves, bad escapes, nesting at the limit, truncations); every prefix of a
 * small document with all of it and a stride of prefixes of the data files; and some 33,000
 * mutated copies of the model deck, the muscle file, the criteria tables and small documents.
 * Each hand-made case also states what cJSON gives, so a rule both would get wrong the same way
 * still fails. Then the counts: the deck's numbers all go the fast way, and under another
 * rounding mode none do; and an allocation that fails at any point leaks nothing. */
#include <cjson/cJSON.h>
#include <dirent.h>
#include <fenv.h>
#include <limits.h>
#include <sys/stat.h>

#include "core/json.h"
#include "neckmon/criteria.h"
#include "neckmon/injury.h"
#include "neckmon/model.h"
#include "nm_test.h"

#define MAX_FILE_BYTES (4u << 20) /* data files beyond this are skipped */

/* ================================================================ allocations */

/* every block from these hooks (cJSON's and json_parse's alike) has its size in a header and
 * its bytes filled with 0xA5, so two strings' blocks compare whole; the live blocks are
 * counted, and the allocation numbered fail_at (from 0) fails */
#define HEAD 16
static long live_blocks, allocations, fail_at = -1;

static void *hook_malloc(size_t n)
{
    if (allocations++ == fail_at)
        return NULL;
    unsigned char *b = malloc(n + HEAD);
    if (!b)
        return NULL;
    memcpy(b, &n, sizeof n);
    memset(b + HEAD, 0xA5, n);
    live_blocks++;
    return b + HEAD;
}

static void hook_free(void *q)
{
    if (!q)
        return;
    live_blocks--;
    free((unsigned char *)q - HEAD);
}

static size_t block_size(const void *q)
{
    size_t n;
    memcpy(&n, (const unsigned char *)q - HEAD, sizeof n);
    return n;
}

/* ================================================================ trees */

// a and b are both NULL, or blocks of the same size and bytes
static void assert_same_block(const char *a, const char *b, const char *what, const char *path)
{
    if (!a || !b) {
        if (a || b)
            fail_msg("%s at %s: cJSON %s, json_parse %s", what, path, a ? "set" : "NULL",
                     b ? "set" : "NULL");
        return;
    }
    size_t n = block_size(a);
    if (block_size(b) != n)
        fail_msg("%s at %s: blocks of %zu and %zu bytes (\"%s\")", what, path, n, block_size(b),
                 a);
    if (memcmp(a, b, n) != 0)
        fail_msg("%s at %s: \"%s\" and \"%s\"", what, path, a, b);
}

// the children of t linked as cJSON links them: the first's prev the last, each other's its
// predecessor, the last's next NULL
static void assert_cjson_links(const cJSON *t, const char *path)
{
    const cJSON *first = t->child, *last = first;
    if (!first)
        return;
    for (const cJSON *c = first->next; c; c = c->next) {
        if (c->prev != last)
            fail_msg("%s: a child's prev is not its predecessor", path);
        last = c;
    }
    if (first->prev != last)
        fail_msg("%s: the first child's prev is not the last child", path);
}

// a (cJSON's) and b (json_parse's) are the same tree; path names the node
static void assert_same_tree(const cJSON *a, const cJSON *b, char *path, size_t n)
{
    if (a->type != b->type)
        fail_msg("type at %s: cJSON %d, json_parse %d", path, a->type, b->type);
    if (memcmp(&a->valuedouble, &b->valuedouble, sizeof a->valuedouble) != 0)
        fail_msg("valuedouble at %s: cJSON %a, json_parse %a", path, a->valuedouble,
                 b->valuedouble);
    if (a->valueint != b->valueint)
        fail_msg("valueint at %s: cJSON %d, json_parse %d", path, a->valueint, b->valueint);
    assert_same_block(a->string, b->string, "key", path);
    assert_same_block(a->valuestring, b->valuestring, "string", path);
    assert_cjson_links(a, path);
    assert_cjson_links(b, path);
    size_t len = strlen(path);
    const cJSON *x = a->child, *y = b->child;
    for (int i = 0; x || y; i++, x = x->next, y = y->next) {
        if (!x || !y)
            fail_msg("%s: cJSON has %s children than json_parse", path, x ? "more" : "fewer");
        if (len + 24 < n)
            snprintf(path + len, n - len, "/%d", i);
        assert_same_tree(x, y, path, n);
        path[len] = '\0';
    }
    if ((a->prev == NULL) != (b->prev == NULL) || (a->next == NULL) != (b->next == NULL))
        fail_msg("%s: the links of the node itself differ", path);
}

/* ================================================================ one text */

/* the last text's outcome both ways agreed upon */
typedef struct {
    int ok;    /* parsed */
    long end;  /* the end or error position, from text; -1 when unset */
} outcome;

// text[0..len) parsed both ways: the same outcome and tree; what names the text in a failure
static outcome check_text_as(const char *text, size_t len, const char *what)
{
    static const char UNSET[1];
    const char *want_end = UNSET, *got_end = UNSET;
    cJSON *want = cJSON_ParseWithLengthOpts(text, len, &want_end, 0);
    const char *error_at = cJSON_GetErrorPtr();
    long before = live_blocks;
    cJSON *got = json_parse(text, len, &got_end);
    if (!want != !got)
        fail_msg("%s: cJSON %s, json_parse %s", what, want ? "parses" : "fails",
                 got ? "parses" : "fails");
    if (want_end != got_end)
        fail_msg("%s (%s): cJSON's end at %td, json_parse's at %td", what,
                 want ? "parsed" : "failed", want_end - text, got_end - text);
    if (!want && text && error_at != want_end)
        fail_msg("%s: cJSON's error pointer is not its end", what);
    if (want) {
        char path[256] = "";
        assert_same_tree(want, got, path, sizeof path);
    }
    cJSON_Delete(got);
    if (live_blocks != before)
        fail_msg("%s: json_parse's tree leaves %ld blocks behind", what, live_blocks - before);
    cJSON_Delete(want);
    outcome o = {want != NULL, want_end == UNSET ? -1 : (long)(want_end - text)};
    return o;
}

// a NUL-terminated text without its NUL
static outcome check_text(const char *text)
{
    return check_text_as(text, strlen(text), text);
}

#define WHOLE LONG_MAX /* a known case's end: the text's length */

/* a hand-made text (len 0: up to its NUL), and what cJSON gives for it: parsed or not, and the
 * end or error position */
typedef struct {
    const char *text;
    size_t len;
    int ok;
    long end;
} known;

// each case parsed both ways, as stated
static void check_known(const known *k, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        size_t len = k[i].len ? k[i].len : strlen(k[i].text);
        long end = k[i].end == WHOLE ? (long)len : k[i].end;
        outcome o = check_text_as(k[i].text, len, k[i].text);
        if (o.ok != k[i].ok || o.end != end)
            fail_msg("case %zu \"%s\": cJSON %s at %ld, the case says %s at %ld", i, k[i].text,
                     o.ok ? "parses" : "fails", o.end, k[i].ok ? "parses" : "fails", end);
    }
}

/* ================================================================ files */

// path's bytes in a new buffer (with a NUL after them), their number in *n; NULL if unreadable
static char *read_bytes(const char *path, size_t *n)
{
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return NULL;
    fseek(fp, 0, SEEK_END);
    long size = ftell(fp);
    rewind(fp);
    char *text = size >= 0 ? malloc((size_t)size + 1) : NULL;
    if (text && fread(text, 1, (size_t)size, fp) != (size_t)size) {
        free(text);
        text = NULL;
    }
    fclose(fp);
    if (text) {
        text[size] = '\0';
        *n = (size_t)size;
    }
    return text;
}

// path's bytes; fails the test if it cannot be read
static char *read_required(const char *path, size_t *n)
{
    char *text = read_bytes(path, n);
    if (!text)
        fail_msg("cannot read %s", path);
    return text;
}

// every .json file under dir (recursively, none over MAX_FILE_BYTES) parsed both ways; how many
static int check_folder(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return 0;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.')
            continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        struct stat st;
        if (stat(path, &st) != 0)
            continue;
        size_t len = strlen(e->d_name);
        if (S_ISDIR(st.st_mode)) {
            n += check_folder(path);
        } else if (len > 5 && strcmp(e->d_name + len - 5, ".json") == 0 &&
                   st.st_size <= (off_t)MAX_FILE_BYTES) {
            size_t size;
            char *text = read_required(path, &size);
            check_text_as(text, size, path);
            free(text);
            n++;
        }
    }
    closedir(d);
    return n;
}

static const char *const RUN_FILES[] = {"neckmodel/male50.json", "neckmodel/muscles_male50.json",
                                        "injury/nij.json", "injury/ligament_limits.json"};

static void test_data_files_parse_as_cjson_parses(void **state)
{
    (void)state;
    for (int i = 0; i < 4; i++) {
        size_t n;
        char *text = read_required(RUN_FILES[i], &n);
        assert_true(check_text_as(text, n, RUN_FILES[i]).ok);
        free(text);
    }
    char shared[512];
    int bundled = check_folder("neckmodel") + check_folder("injury") + check_folder("dummy_inputs");
    int reference = check_folder(nm_test_shared(shared, sizeof shared, "reference"));
    assert_true(bundled >= 6);
    assert_true(reference >= 5);
}

/* ================================================================ hand-made cases */

static void test_literals_whitespace_and_bom_as_cjson(void **state)
{
    (void)state;
    static const known K[] = {
        {"null", 0, 1, 4},
        {"nullx", 0, 1, 4},       /* trailing bytes are not looked at */
        {"null", 3, 0, 0},        /* "nul": the length cuts the literal */
        {"nul", 0, 0, 0},
        {"nUll", 0, 0, 0},
        {"true", 0, 1, 4},
        {"truefalse", 0, 1, 4},
        {"tru", 0, 0, 0},
        {"false", 0, 1, 5},
        {"fals", 0, 0, 0},
        {"falsey", 0, 1, 5},
        {"  \t\r\n null  ", 0, 1, 10},
        {" ", 0, 0, 0},
        {"  ", 0, 0, 1},          /* whitespace to the end: the last byte */
        {"\0\0null", 6, 1, 6},    /* NUL is whitespace */
        {"\x01\x1f\x20null", 0, 1, 7},
        {"\x7fnull", 0, 0, 0},
        {"\xEF\xBB\xBFnull", 0, 1, 7},
        {"\xEF\xBB\xBF" "1", 0, 0, 0}, /* a mark is skipped only with five bytes or more */
        {"\xEF\xBB\xBF" "12", 0, 1, 5},
        {"\xEF\xBB\xBF", 0, 0, 0},
        {"\xEF\xBB\xBF  ", 0, 0, 4},
        {"\xEF\xBB\xBF\xEF\xBB\xBF" "1", 0, 0, 3},
        {" \xEF\xBB\xBF" "12", 0, 0, 1},
        {"x", 0, 0, 0},
        {"]", 0, 0, 0},
        {"'a'", 0, 0, 0},
        {"+1", 0, 0, 0},
        {"[1] [2]", 0, 1, 3},
    };
    check_known(K, sizeof K / sizeof K[0]);
    /* an empty text and no text */
    const char *end = "unset";
    assert_null(cJSON_ParseWithLengthOpts("x", 0, &end, 0));
    check_text_as("x", 0, "len 0");
    assert_null(json_parse("x", 0, &end));
    assert_string_equal(end, "x");
    const char *keep = "unset";
    assert_null(json_parse(NULL, 5, &keep));
    assert_string_equal(keep, "unset");
    cJSON *j = json_parse("[1]", 3, NULL);
    assert_non_null(j);
    cJSON_Delete(j);
}

static void test_numbers_as_cjson(void **state)
{
    (void)state;
    static const known K[] = {
        {"0", 0, 1, 1},
        {"-0", 0, 1, 2},
        {"-", 0, 0, 0},
        {"--1", 0, 0, 0},
        {"-+1", 0, 0, 0},
        {"-e1", 0, 0, 0},
        {"1e400", 0, 1, 5},       /* infinity, valueint INT_MAX */
        {"-1e400", 0, 1, 6},
        {"1e-400", 0, 1, 6},
        {"1.5e", 0, 1, 3},        /* strtod takes "1.5" */
        {"1.5e+", 0, 1, 3},
        {"1.5E-x", 0, 1, 3},
        {"1.", 0, 1, 2},
        {"1.e5", 0, 1, 4},
        {"0x1F", 0, 1, 1},
        {"01", 0, 1, 2},
        {"007.5", 0, 1, 5},
        {"[.5]", 0, 0, 1},
        {"[-.5]", 0, 1, 5},
        {"[1.2.3]", 0, 0, 4},
        {"[1e5e5]", 0, 0, 4},
        {"[1-2]", 0, 0, 2},
        {"[1+2]", 0, 0, 2},
        {"[2147483647, 2147483648, -2147483648, -2147483649, 2147483646.9, -0.9]", 0, 1, WHOLE},
        {"[1e308, 1.7976931348623157e308, 1.7976931348623159e308, 4.9e-324, 2e-324]", 0, 1, WHOLE},
        {"[0.1, 0.2, 0.30000000000000004, 123456789012345678, 1234567890123456789]", 0, 1, WHOLE},
        {"[12345678901234567890, 9007199254740993, 1e22, 1e23, 1e27, 1e28, 1e-27, 1e-28]", 0,
         1, WHOLE},
        {"[1.0000000000000000000000000001, 0.000000000000000000000000000000001e32]", 0, 1, WHOLE},
        {"1", 1, 1, 1},
        {"12", 1, 1, 1},          /* the length cuts the number */
        {"[12", 0, 0, 2},
        {"[-", 0, 0, 1},
        {"{\"a\":-}", 0, 0, 5},
        {"[1,-,2]", 0, 0, 3},
    };
    check_known(K, sizeof K / sizeof K[0]);
    /* long runs of digits: strtod reads them all (the 63-byte limit of upstream 1.7.15 is
     * gone in Debian's), with a point, an exponent, or a stray byte inside */
    char t[1200];
    for (int n = 18; n <= 1100; n += n < 80 ? 1 : 97) {
        for (int form = 0; form < 5; form++) {
            int k = 0;
            t[k++] = '[';
            if (form == 1)
                t[k++] = '-';
            for (int i = 0; i < n; i++)
                t[k++] = (char)('1' + (i * 7 + form) % 9);
            if (form == 2)
                t[n / 2 + 1] = '.';
            if (form == 3)
                k += snprintf(t + k, sizeof t - (size_t)k, "e-%d", n);
            if (form == 4)
                t[n / 2 + 1] = '+'; /* strtod stops there */
            t[k++] = ']';
            t[k] = '\0';
            outcome o = check_text(t);
            assert_int_equal(o.ok, form != 4);
        }
    }
    /* random decimals both ways: 1 to 25 digits, a point anywhere, exponents -340 to 340 */
    uint64_t s = 11;
    char doc[64 * 512];
    for (int round = 0; round < 200; round++) {
        size_t k = 0;
        doc[k++] = '[';
        for (int i = 0; i < 400; i++) {
            int nd = (int)(nm_test_next_u64(&s) % 25) + 1;
            int point = (int)(nm_test_next_u64(&s) % (uint64_t)(nd + 1));
            if (i)
                doc[k++] = ',';
            if (nm_test_next_u64(&s) & 1)
                doc[k++] = '-';
            for (int d = 0; d < nd; d++) {
                if (d == point && d > 0)
                    doc[k++] = '.';
                doc[k++] = (char)('0' + nm_test_next_u64(&s) % 10);
            }
            uint64_t kind = nm_test_next_u64(&s) % 4;
            if (kind == 1)
                k += (size_t)snprintf(doc + k, 16, "e%d", (int)(nm_test_next_u64(&s) % 61) - 30);
            else if (kind == 2)
                k += (size_t)snprintf(doc + k, 16, "E%+d",
                                      (int)(nm_test_next_u64(&s) % 681) - 340);
        }
        doc[k++] = ']';
        assert_true(check_text_as(doc, k, "random decimals").ok);
    }
}

static void test_strings_as_cjson(void **state)
{
    (void)state;
    static const known K[] = {
        {"\"\"", 0, 1, 2},
        {"\"abc\"", 0, 1, 5},
        {"\"a\\b\\f\\n\\r\\t\\\"\\\\\\/z\"", 0, 1, 20},
        {"\"\\u0041\\u00e9\\u07FF\\u0800\\uFFFF\\u0000x\"", 0, 1, 39}, /* 1, 2, 3 bytes; NUL */
        {"\"\\ud83d\\ude00\"", 0, 1, 14},                               /* a pair: 4 bytes */
        {"\"\\uDBFF\\uDFFF\"", 0, 1, 14},
        {"\"\\ud800\"", 0, 0, 1},                                       /* lone high */
        {"\"\\ud800x\"", 0, 0, 1},
        {"\"\\ud800\\u0041\"", 0, 0, 1},                                /* high, not low */
        {"\"\\ud800\\ud800\"", 0, 0, 1},
        {"\"\\ud800\\uzzzz\"", 0, 0, 1},
        {"\"\\ud800\\n\\udc00\"", 0, 0, 1},
        {"\"\\udc00\"", 0, 0, 1},                                       /* lone low */
        {"\"ab\\udfff\\u0041\"", 0, 0, 3},
        {"\"\\u12\"", 0, 0, 1},                                         /* short */
        {"\"\\u123\"", 0, 0, 1},
        {"\"\\u00G1\"", 0, 1, 8},                                       /* not hex: a NUL */
        {"\"\\u12\\\"xy\"", 0, 1, 10},          /* \u takes six bytes whatever the scan paired */
        {"\"\\u000\\\\\"", 0, 1, 9},
        {"\"\\x\"", 0, 0, 1},
        {"\"ok\\a\"", 0, 0, 3},
        {"\"\\U0041\"", 0, 0, 1},
        {"\"\\'\"", 0, 0, 1},
        {"\"\\0\"", 0, 0, 1},
        {"\"abc", 0, 0, 1},                                             /* unterminated */
        {"\"a\\", 0, 0, 1},                                             /* a backslash last */
        {"\"a\\\"", 0, 0, 1},
        {"\"a\\\\\"", 0, 1, 5},
        {"\"", 0, 0, 0},
        {"\"\t\n\x01\x7f\xc3\xa9\xff\"", 0, 1, 9},                       /* bytes as they are */
        {"\"a\0b\"", 5, 1, 5},                                          /* NUL inside */
        {"\"a\0b", 4, 0, 1},
        {"[\"a\",\"b\\\"]", 0, 0, 6},
        {"{\"k\\n\\u00e9\":\"v\"}", 0, 1, WHOLE},
        {"{\"a\":1,", 0, 0, 6},                                         /* a key after ',' */
        {"{\"a\":1, ", 0, 0, 7},
        {"{\"a\":1,}", 0, 0, 7},
        {"{a:1}", 0, 0, 2},                                             /* a key not a string */
        {"{1:2}", 0, 0, 2},
        {"{\"a\" 1}", 0, 0, 5},
        {"{\"a\":}", 0, 0, 5},
        {"{\"a\":1 \"b\":2}", 0, 0, 7},
        {"{\"a\":1}", 0, 1, 7},
        {"{\"a\":1,\"a\":2}", 0, 1, 13},                               /* both members kept */
        {"{\"\\x\":1}", 0, 0, 2},
        {"{\"a", 0, 0, 2},
    };
    check_known(K, sizeof K / sizeof K[0]);
    /* every byte value raw and after a backslash, in a string and as a key */
    char t[64];
    for (int c = 0; c < 256; c++) {
        int k = 0;
        k += snprintf(t, sizeof t, "[\"x");
        t[k++] = (char)c;
        k += snprintf(t + k, sizeof t - (size_t)k, "y\", \"\\");
        t[k++] = (char)c;
        k += snprintf(t + k, sizeof t - (size_t)k, "\", {\"");
        t[k++] = (char)c;
        k += snprintf(t + k, sizeof t - (size_t)k, "\":\"\\");
        t[k++] = (char)c;
        k += snprintf(t + k, sizeof t - (size_t)k, "z\"}]");
        check_text_as(t, (size_t)k, "one byte");
    }
    /* every \u code unit's class, alone and as a pair's halves */
    static const unsigned UNITS[] = {0x0, 0x1, 0x7f, 0x80, 0x7ff, 0x800, 0xd7ff, 0xd800,
                                     0xdbff, 0xdc00, 0xdfff, 0xe000, 0xfffe, 0xffff};
    int n = (int)(sizeof UNITS / sizeof UNITS[0]);
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            snprintf(t, sizeof t, "[\"\\u%04x\\u%04X\", \"\\u%04X|\\u%04x\"]", UNITS[i],
                     UNITS[j], UNITS[i], UNITS[j]);
            check_text(t);
        }
}

// depth [ (or {"k": for an object level) around 0, closed or not
static outcome check_nesting(int depth, int objects, int closed)
{
    size_t cap = (size_t)depth * 6 + 16, k = 0;
    char *t = malloc(cap);
    assert_non_null(t);
    for (int i = 0; i < depth; i++) {
        int obj = objects == 2 ? i % 2 : objects;
        memcpy(t + k, obj ? "{\"k\":" : "[", obj ? 5 : 1);
        k += obj ? 5 : 1;
    }
    t[k++] = '0';
    for (int i = depth - 1; i >= 0 && closed; i--)
        t[k++] = (objects == 2 ? i % 2 : objects) ? '}' : ']';
    outcome o = check_text_as(t, k, "nesting");
    free(t);
    return o;
}

static void test_nesting_limit_as_cjson(void **state)
{
    (void)state;
    for (int objects = 0; objects < 3; objects++) {
        assert_true(check_nesting(999, objects, 1).ok);
        assert_true(check_nesting(1000, objects, 1).ok);
        outcome deep = check_nesting(1001, objects, 1);
        assert_false(deep.ok);
        /* at the 1001st bracket */
        long at = objects == 0 ? 1000 : objects == 1 ? 5000 : 500 * 5 + 500;
        assert_int_equal(deep.end, at);
        assert_false(check_nesting(1000, objects, 0).ok);
        assert_false(check_nesting(5000, objects, 1).ok);
    }
    check_text("[[[], [[]], {}, {\"a\": {}}], [ ], { }]");
}

/* ================================================================ truncations, mutations */

/* a small document with every kind of value, escapes, nesting and whitespace */
static const char SMALL_DOC[] =
    "\xEF\xBB\xBF {\"name\": \"male50\", \"n\": [0, -0, 1.5, -2.25e-3, 1E+3, 12345678901234567,"
    " 123456789012345678901, 1e400, true, false, null],\n\t\"s\": \"a\\\"b\\\\c\\/d\\b\\f\\n\\r"
    "\\t\\u00e9\\u20ac\\ud83d\\ude00\", \"deep\": {\"a\": [[], {}, [[1]], {\"b\": {\"c\": [\"x\","
    " \"\"]}}]}, \"e\": {}, \"k\\u0041\": -1}  \n";

static void test_every_truncation_as_cjson(void **state)
{
    (void)state;
    size_t n = sizeof SMALL_DOC - 1;
    int ok = 0;
    for (size_t len = 0; len <= n; len++)
        ok += check_text_as(SMALL_DOC, len, "a prefix of the small document").ok;
    assert_int_equal(ok, 4); /* from the closing brace on, whatever whitespace follows */
    for (int i = 0; i < 4; i++) {
        size_t size;
        char *text = read_required(RUN_FILES[i], &size);
        size_t stride = size / 1500 + 1;
        for (size_t len = 0; len <= size; len += len < 300 || size - len < 300 ? 1 : stride)
            check_text_as(text, len, RUN_FILES[i]);
        free(text);
    }
}

/* the bytes a mutation puts in: the grammar's and its neighbours */
static const char ALPHABET[] = "{}[],:\"\\ \t\n\r0123456789-+.eEnultrfasebxu/ \x01\x7f\x80\xef\xbb"
                               "\xbf\xff";
static const char *const SNIPPETS[] = {"\\u", "\\ud800", "\\udc00", "\\ud83d\\ude00", "1e400",
                                       "[", "{", "null", "\"", "\\", "-", "1.5e", "\xEF\xBB\xBF",
                                       "]]]", "{\"a\":", "0000000000000000000001"};

// src (n bytes) into dst with one to three random changes: a byte changed, a byte or snippet
// put in, bytes taken out, or the text cut; the new length
static size_t mutate(uint64_t *s, const char *src, size_t n, char *dst, size_t cap)
{
    memcpy(dst, src, n);
    int changes = 1 + (int)(nm_test_next_u64(s) % 3);
    for (int c = 0; c < changes && n > 0; c++) {
        size_t at = nm_test_next_u64(s) % n;
        uint64_t r = nm_test_next_u64(s);
        char byte = r & 1 ? ALPHABET[(r >> 8) % (sizeof ALPHABET - 1)] : (char)(r >> 8);
        switch ((r >> 32) % 6) {
        case 0:
        case 1: dst[at] = byte; break;
        case 2:
            if (n + 1 < cap) {
                memmove(dst + at + 1, dst + at, n - at);
                dst[at] = byte;
                n++;
            }
            break;
        case 3: {
            const char *sn = SNIPPETS[(r >> 8) % (sizeof SNIPPETS / sizeof SNIPPETS[0])];
            size_t k = strlen(sn);
            if (n + k < cap) {
                memmove(dst + at + k, dst + at, n - at);
                memcpy(dst + at, sn, k);
                n += k;
            }
            break;
        }
        case 4: {
            size_t k = 1 + (r >> 8) % 4;
            if (at + k > n)
                k = n - at;
            memmove(dst + at, dst + at + k, n - at - k);
            n -= k;
            break;
        }
        default: n = at;
        }
    }
    return n;
}

// count mutated copies of text parsed both ways; how many parsed
static int check_mutations(const char *text, size_t n, int count, uint64_t seed, const char *what)
{
    size_t cap = n + 256;
    char *buf = malloc(cap);
    assert_non_null(buf);
    uint64_t s = seed;
    int ok = 0;
    for (int i = 0; i < count; i++) {
        size_t len = mutate(&s, text, n, buf, cap);
        char name[128];
        snprintf(name, sizeof name, "mutation %d of %s", i, what);
        ok += check_text_as(buf, len, name).ok;
    }
    free(buf);
    return ok;
}

static void test_mutated_documents_as_cjson(void **state)
{
    (void)state;
    static const int COUNT[] = {1000, 2000, 6000, 3000}; /* deck, muscles, nij, limits */
    int total = 0, ok = 0;
    for (int i = 0; i < 4; i++) {
        size_t n;
        char *text = read_required(RUN_FILES[i], &n);
        ok += check_mutations(text, n, COUNT[i], 100 + (uint64_t)i, RUN_FILES[i]);
        total += COUNT[i];
        free(text);
    }
    static const char *const SMALL[] = {
        SMALL_DOC, "[1, 2.5, -3e2, \"x\"]", "{\"a\": {\"b\": [true, false, null]}}",
        "\"\\ud83d\\ude00\\u00e9\\n\"", "[[[[[[0]]]]]]", "{\"k\": \"v\", \"n\": -0.0}",
    };
    for (int i = 0; i < 6; i++) {
        ok += check_mutations(SMALL[i], strlen(SMALL[i]), 3500, 7 + (uint64_t)i, SMALL[i]);
        total += 3500;
    }
    assert_true(total >= 33000);
    /* both outcomes, often: a check that every copy fails (or parses) proves little */
    assert_true(ok > total / 10);
    assert_true(ok < total * 9 / 10);
}

/* ================================================================ the readers' errors */

// the deck's message for a text cJSON fails at error: the bytes from there to the line's end,
// at most 23, those outside printable ASCII as '?' (model.c, nm_model_parse)
static void deck_message(const char *text, size_t len, const char *error, char *msg, size_t n)
{
    char near[24];
    size_t k = 0;
    for (size_t i = (size_t)(error - text); i < len && k + 1 < sizeof near && text[i] != '\n'; i++)
        near[k++] = text[i] >= 32 && text[i] < 127 ? text[i] : '?';
    near[k] = '\0';
    snprintf(msg, n, "not valid JSON near '%s'", near);
}

// a bad copy of file given to its reader (0 the deck, 1 the criteria tables, 2 the ligament
// limits) gives the message and line cJSON's error pointer gave before json_parse; 0 (and
// nothing asked) when cJSON parses the text
static int check_reader_error(int reader, const char *text, size_t len)
{
    cJSON *j = cJSON_ParseWithLength(text, len);
    const char *error = cJSON_GetErrorPtr();
    if (j) {
        cJSON_Delete(j);
        return 0;
    }
    nm_error err;
    nm_error_clear(&err);
    char want[256];
    long line;
    if (reader == 0) {
        nm_model *m = NULL;
        assert_int_equal(nm_model_parse(text, len, "deck.json", &m, &err), NM_ERR_INPUT);
        size_t off = (size_t)(error - text);
        line = nm_text_line(text, off, error);
        deck_message(text, len, error, want, sizeof want);
    } else if (reader == 1) {
        nm_criteria_tables tab;
        assert_int_equal(nm_criteria_tables_parse(text, len, "nij.json", &tab, &err),
                         NM_ERR_INPUT);
        nm_criteria_tables_free(&tab);
        line = nm_text_line(text, len, error);
        snprintf(want, sizeof want,
                 "not valid JSON (expected the criteria tables, injury/nij.json)");
    } else {
        nm_injury_limits lim;
        assert_int_equal(nm_injury_limits_parse(text, len, "limits.json", &lim, &err),
                         NM_ERR_INPUT);
        nm_injury_limits_free(&lim);
        line = nm_text_line(text, len, error);
        snprintf(want, sizeof want, "not valid JSON (expected the ligament limits, "
                                    "injury/ligament_limits.json)");
    }
    assert_string_equal(err.msg, want);
    assert_int_equal(err.line, line);
    return 1;
}

static void test_readers_name_the_place_cjson_named(void **state)
{
    (void)state;
    static const char *const FILES[] = {"neckmodel/male50.json", "injury/nij.json",
                                        "injury/ligament_limits.json"};
    uint64_t s = 5;
    for (int r = 0; r < 3; r++) {
        size_t n;
        char *text = read_required(FILES[r], &n);
        char *buf = malloc(n + 256);
        assert_non_null(buf);
        int bad = 0;
        for (int i = 0; i < 300; i++)
            bad += check_reader_error(r, buf, mutate(&s, text, n, buf, n + 256));
        assert_true(bad > 50);
        assert_true(check_reader_error(r, text, 0));
        assert_true(check_reader_error(r, text, n / 2));
        free(buf);
        free(text);
    }
}

/* ================================================================ counts, memory */

// the number nodes of t
static size_t count_numbers(const cJSON *t)
{
    size_t n = cJSON_IsNumber(t);
    for (const cJSON *c = t->child; c; c = c->next)
        n += count_numbers(c);
    return n;
}

static void test_the_deck_numbers_take_the_fast_path(void **state)
{
    (void)state;
    for (int i = 0; i < 4; i++) {
        size_t n;
        char *text = read_required(RUN_FILES[i], &n);
        json_parse_counts c;
        cJSON *t = json_parse_counted(text, n, NULL, &c);
        assert_non_null(t);
        assert_int_equal(c.numbers, count_numbers(t));
        assert_true(c.numbers > 50);
        assert_int_equal(c.fast, c.numbers);
        assert_int_equal(c.strtod_path, 0);
        cJSON_Delete(t);
        free(text);
    }
    /* the forms nm_decimal_fast leaves to strtod; and the fast ones around them */
    const char *t = "[1e400, 1.000000000000000000001, 12345678901234567890, 1e28, 0.25e-27,"
                    " -1.5, 2.5e-26, 7]";
    json_parse_counts c;
    cJSON *j = json_parse_counted(t, strlen(t), NULL, &c);
    assert_non_null(j);
    assert_int_equal(c.numbers, 8);
    assert_int_equal(c.strtod_path, 5);
    assert_int_equal(c.fast, 3);
    cJSON_Delete(j);
    check_text(t);
}

// rounding upward: strtod rounds so too, and json_parse leaves every number to it
static void test_another_rounding_mode_reads_through_strtod(void **state)
{
    (void)state;
    const char *t = "[0.3, -0.3, 2.5e-3, 1e23, 123456.789, 42, 9007199254740993]";
    assert_int_equal(fesetround(FE_UPWARD), 0);
    json_parse_counts c;
    cJSON *j = json_parse_counted(t, strlen(t), NULL, &c);
    check_text(t);
    fesetround(FE_TONEAREST);
    assert_non_null(j);
    assert_int_equal(c.fast, 0);
    assert_int_equal(c.strtod_path, 7);
    assert_true(j->child->valuedouble > 0.3); /* upward; to nearest it is below 0.3 */
    cJSON_Delete(j);
}

static void test_a_failed_allocation_leaks_nothing(void **state)
{
    (void)state;
    size_t n = sizeof SMALL_DOC - 1;
    long before = live_blocks;
    allocations = 0;
    cJSON *whole = json_parse(SMALL_DOC, n, NULL);
    long needed = allocations;
    assert_non_null(whole);
    cJSON_Delete(whole);
    assert_true(needed > 30);
    for (long k = 0; k < needed; k++) {
        allocations = 0;
        fail_at = k;
        const char *end = NULL;
        cJSON *t = json_parse(SMALL_DOC, n, &end);
        fail_at = -1;
        if (t)
            fail_msg("allocation %ld failed and json_parse still gave a tree", k);
        assert_true(end >= SMALL_DOC && end < SMALL_DOC + n);
        assert_int_equal(live_blocks, before);
    }
}

int main(void)
{
    cJSON_Hooks hooks = {hook_malloc, hook_free};
    cJSON_InitHooks(&hooks);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_data_files_parse_as_cjson_parses),
        cmocka_unit_test(test_literals_whitespace_and_bom_as_cjson),
        cmocka_unit_test(test_numbers_as_cjson),
        cmocka_unit_test(test_strings_as_cjson),
        cmocka_unit_test(test_nesting_limit_as_cjson),
        cmocka_unit_test(test_every_truncation_as_cjson),
        cmocka_unit_test(test_mutated_documents_as_cjson),
        cmocka_unit_test(test_the_deck_numbers_take_the_fast_path),
        cmocka_unit_test(test_another_rounding_mode_reads_through_strtod),
        cmocka_unit_test(test_a_failed_allocation_leaks_nothing),
        cmocka_unit_test(test_readers_name_the_place_cjson_named),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
