/* json_print (src/core/json_print.c) against cJSON_Print itself, byte for byte.
 *
 * Hand-made trees cover each rule of cJSON 1.7.15's formatted print (objects and arrays empty
 * and nested, raw items, NULL keys and strings, every byte a string can hold, references and
 * constant keys, integers at and beyond int's range, -0.0, NAN and the infinities, a valueint
 * that disagrees with valuedouble) and the trees cJSON refuses. Then some 430,000 doubles (each
 * with both signs) in classes where a formatter goes wrong: random bit patterns, random
 * decimals of 1 to 17 digits between 1e-30 and 1e30, the neighbours of every power of ten and
 * of the exact path's edges, every double at the ends of a binade in the exact path's range,
 * decimals that round up to a power of ten, tenths and their sums, exact ties at 15 and at 17
 * digits, integers beyond int, subnormals, and values like a simulation's. Then the bundled
 * data files and a tree shaped like report.json. The counts say the exact number path did
 * the work: every decimal of 1 to 17 digits in its range and every value of the report-like
 * tree; under another rounding mode printf does it. */
#include <cjson/cJSON.h>
#include <dirent.h>
#include <fenv.h>
#include <float.h>
#include <limits.h>

#include "core/json.h"
#include "nm_test.h"

#define BATCH 1000 /* numbers printed in one array */

__extension__ typedef unsigned __int128 u128;

// a whole number in [lo, hi)
static int64_t next_in(uint64_t *s, int64_t lo, int64_t hi)
{
    return lo + (int64_t)(nm_test_next_u64(s) % (uint64_t)(hi - lo));
}

// json_print's text of item is cJSON_Print's; both NULL counts as the same
static void assert_prints_as_cjson(const cJSON *item)
{
    char *want = cJSON_Print(item), *got = json_print(item);
    if (!want || !got) {
        if (want || got)
            fail_msg("cJSON_Print gives %s, json_print %s", want ? "a text" : "NULL",
                     got ? "a text" : "NULL");
    } else if (strcmp(got, want) != 0) {
        size_t i = 0;
        while (got[i] == want[i])
            i++;
        fail_msg("texts differ at byte %zu: cJSON \"%.40s\", json_print \"%.40s\"", i, want + i,
                 got + i);
    }
    cJSON_free(want);
    cJSON_free(got);
}

/* ================================================================ numbers */

/* numbers gathered into arrays of BATCH and printed both ways; on a difference the one number
 * is named */
typedef struct {
    cJSON *arr;
    int n;
    size_t total;
} batch;

// the numbers so far, printed both ways; the batch emptied
static void batch_check(batch *b)
{
    if (!b->arr)
        return;
    char *want = cJSON_Print(b->arr), *got = json_print(b->arr);
    assert_non_null(want);
    assert_non_null(got);
    if (strcmp(got, want) != 0) {
        for (const cJSON *e = b->arr->child; e; e = e->next) {
            char *w = cJSON_Print(e), *g = json_print(e);
            if (strcmp(w, g) != 0)
                fail_msg("%a (%.17g, valueint %d): cJSON %s, json_print %s", e->valuedouble,
                         e->valuedouble, e->valueint, w, g);
            cJSON_free(w);
            cJSON_free(g);
        }
        fail_msg("a batch differs, no single number does");
    }
    cJSON_free(want);
    cJSON_free(got);
    cJSON_Delete(b->arr);
    b->arr = NULL;
    b->n = 0;
}

// d, and -d, into the batch
static void batch_add(batch *b, double d)
{
    for (int sign = 0; sign < 2; sign++) {
        if (!b->arr)
            b->arr = cJSON_CreateArray();
        cJSON_AddItemToArray(b->arr, cJSON_CreateNumber(sign ? -d : d));
        b->total++;
        if (++b->n == BATCH)
            batch_check(b);
    }
}

// the decimal "<digits>e<exp>" as strtod reads it
static double decimal(uint64_t digits, int exp)
{
    char s[48];
    snprintf(s, sizeof s, "%llue%d", (unsigned long long)digits, exp);
    return strtod(s, NULL);
}

// a whole number of nd digits, not ending in 0
static uint64_t digits_of(uint64_t *s, int nd)
{
    uint64_t lo = 1;
    for (int i = 1; i < nd; i++)
        lo *= 10;
    uint64_t v = lo + nm_test_next_u64(s) % (9 * lo);
    return v % 10 ? v : v + 1;
}

static void add_random_bits(batch *b, uint64_t *s, int n)
{
    for (int i = 0; i < n; i++) {
        uint64_t u = nm_test_next_u64(s);
        double d;
        memcpy(&d, &u, sizeof d);
        batch_add(b, d);
    }
}

static void add_random_decimals(batch *b, uint64_t *s, int n)
{
    for (int i = 0; i < n; i++) {
        int nd = (int)next_in(s, 1, 18), exp = (int)next_in(s, -30, 31);
        batch_add(b, decimal(digits_of(s, nd), exp - nd + 1));
    }
}

// the 40 doubles either side of 10^p for every p from -30 to 30 (the largest below each power
// among them: the only ones whose 17 digits could round up to it), and of the exact path's
// edges
static void add_edges(batch *b)
{
    static const double EDGE[] = {1.4551915228366852e-11, 1.4551915228366851e-11, 0x1p-36,
                                  0x1p-37, 0x1p54, 0x1p55, 0x1p53, 1.8014398509481984e16,
                                  DBL_MIN, DBL_MAX, DBL_TRUE_MIN, (double)INT_MAX,
                                  (double)INT_MIN};
    for (int p = -30; p <= 30; p++) {
        double d = decimal(1, p), lo = d, hi = d;
        batch_add(b, d);
        for (int i = 0; i < 40; i++) {
            batch_add(b, lo = nextafter(lo, 0));
            batch_add(b, hi = nextafter(hi, INFINITY));
        }
    }
    for (size_t k = 0; k < sizeof EDGE / sizeof EDGE[0]; k++) {
        double lo = EDGE[k], hi = EDGE[k];
        batch_add(b, lo);
        for (int i = 0; i < 40; i++) {
            batch_add(b, lo = nextafter(lo, 0));
            batch_add(b, hi = nextafter(hi, INFINITY));
        }
    }
}

// the mantissas at the ends of every binade from 2^-40 to 2^60, where the doubles' spacing
// changes: 2^52 + j and 2^53 - 1 - j, j < 8. Every double to which keeps15's rules for a
// binade's ends apply is among them
static void add_binade_ends(batch *b)
{
    for (int e = -40; e <= 60; e++)
        for (uint64_t j = 0; j < 8; j++) {
            batch_add(b, ldexp((double)((1ull << 52) + j), e - 52));
            batch_add(b, ldexp((double)((1ull << 53) - 1 - j), e - 52));
        }
}

// 9.99...9X 10^p with 15 to 19 nines: what rounds up to a power of ten at 15 or 17 digits
static void add_round_ups(batch *b)
{
    for (int p = -30; p <= 30; p++)
        for (int nines = 14; nines <= 19; nines++)
            for (uint64_t last = 0; last <= 9; last++) {
                uint64_t m = 0;
                for (int i = 0; i < nines && i < 18; i++)
                    m = 10 * m + 9;
                batch_add(b, decimal(10 * m + last, p - nines));
            }
}

// k/10^j, and the sums of two tenths, hundredths ...: the 0.1 + 0.2 family
static void add_tenths(batch *b, uint64_t *s, int n)
{
    for (int i = 0; i < n; i++) {
        int j = (int)next_in(s, 1, 21);
        double x = decimal((uint64_t)next_in(s, 1, 1000), -j);
        double y = decimal((uint64_t)next_in(s, 1, 1000), -j);
        batch_add(b, x);
        batch_add(b, x + y);
        batch_add(b, x * 3);
    }
}

/* values whose exact decimal expansion has 16 or 18 significant digits, the last a 5: odd m
 * over 2^j (m 5^j / 10^j) with m 5^j of that many digits; "%1.15g" or "%1.17g" then rounds a
 * tie. And m + 0.5, m + 0.25, m + 0.125 with m of 15, 16 and 15 digits */
static void add_ties(batch *b, uint64_t *s, int n)
{
    for (int i = 0; i < n; i++) {
        int j = (int)next_in(s, 1, 28), sig = i & 1 ? 18 : 16;
        u128 p5 = 1, lo = 1, hi;
        for (int k = 0; k < j; k++)
            p5 *= 5;
        for (int k = 1; k < sig; k++)
            lo *= 10;
        hi = lo * 10;
        lo = (lo + p5 - 1) / p5;
        hi = (hi - 1) / p5;
        if (hi > (1ull << 53))
            hi = 1ull << 53;
        if (lo >= hi)
            continue;
        uint64_t m = (uint64_t)lo + nm_test_next_u64(s) % (uint64_t)(hi - lo);
        batch_add(b, ldexp((double)(m | 1), -j));
    }
    for (int i = 0; i < n; i++) {
        batch_add(b, (double)digits_of(s, 15) + 0.5);
        batch_add(b, (double)digits_of(s, 16) + 0.25);
        batch_add(b, (double)digits_of(s, 15) + 0.125);
        batch_add(b, (double)(digits_of(s, 16) / 10 * 10 + 5)); /* a tie at 15 digits */
    }
}

// whole numbers beyond int: to 2^63, and about 2^53
static void add_big_integers(batch *b, uint64_t *s, int n)
{
    for (int i = 0; i < n; i++) {
        int bits = (int)next_in(s, 31, 64);
        uint64_t u = (nm_test_next_u64(s) >> (64 - bits)) | 1ull << (bits - 1);
        batch_add(b, (double)u);
        batch_add(b, (double)((1ull << 53) + (uint64_t)next_in(s, -1000, 1000)));
    }
}

static void add_subnormals(batch *b, uint64_t *s, int n)
{
    for (int i = 0; i < n; i++) {
        uint64_t u = nm_test_next_u64(s) >> 12; /* exponent bits 0 */
        double d;
        memcpy(&d, &u, sizeof d);
        batch_add(b, d);
    }
}

// what a simulation writes: sums, products and sines at full precision
static void add_simulation_like(batch *b, uint64_t *s, int n)
{
    for (int i = 0; i < n; i++) {
        double x = (double)(nm_test_next_u64(s) >> 11) * 0x1p-53;
        batch_add(b, 300.0 * sin(20.0 * x) + 0.125);
        batch_add(b, 0.001 * (double)i + 1e-7 * x);
        batch_add(b, exp(-30.0 * x));
    }
}

static void test_doubles_print_as_cjson_prints(void **state)
{
    (void)state;
    uint64_t s = 20240607;
    batch b = {0};
    add_random_bits(&b, &s, 30000);
    add_random_decimals(&b, &s, 40000);
    add_edges(&b);
    add_binade_ends(&b);
    add_round_ups(&b);
    add_tenths(&b, &s, 10000);
    add_ties(&b, &s, 10000);
    add_big_integers(&b, &s, 10000);
    add_subnormals(&b, &s, 5000);
    add_simulation_like(&b, &s, 10000);
    batch_check(&b);
    assert_true(b.total >= 400000);
}

/* ================================================================ hand-made trees */

// a number item with valuedouble d and valueint i, as no constructor makes it
static cJSON *odd_number(double d, int i)
{
    cJSON *n = cJSON_CreateNumber(d);
    n->valueint = i;
    return n;
}

static void test_scalars_and_integers_print_as_cjson_prints(void **state)
{
    (void)state;
    static const double NUM[] = {0.0, -0.0, 1.0, -1.0, 0.5, INT_MAX, INT_MIN, INT_MAX + 1.0,
                                 INT_MIN - 1.0, 2147483647.5, -2147483648.5, 1e300, -1e-300,
                                 NAN, -NAN, INFINITY, -INFINITY, 0.1, 1.0 / 3, 123456789.0,
                                 4.1656103011433743e-09, 0.00049637500000000029, 1e15, 1e16,
                                 1e17, 123456789012345678.0, DBL_MAX, DBL_MIN, DBL_TRUE_MIN};
    for (size_t i = 0; i < sizeof NUM / sizeof NUM[0]; i++) {
        cJSON *n = cJSON_CreateNumber(NUM[i]);
        assert_prints_as_cjson(n);
        cJSON_Delete(n);
    }
    /* valueint as the item holds it, not as valuedouble says */
    cJSON *a = cJSON_CreateArray();
    cJSON_AddItemToArray(a, odd_number(7.0, 3));
    cJSON_AddItemToArray(a, odd_number(3.0, 3));
    cJSON_AddItemToArray(a, odd_number(2.5, 2));
    cJSON_AddItemToArray(a, odd_number(-0.0, 1));
    cJSON_AddItemToArray(a, odd_number(0.0, -1));
    cJSON_AddItemToArray(a, odd_number(-5.0, -5));
    cJSON_AddItemToArray(a, odd_number(1e10, INT_MAX));
    cJSON_AddItemToArray(a, odd_number(NAN, 4));
    assert_prints_as_cjson(a);
    char *t = json_print(a);
    assert_string_equal(t, "[7, 3, 2.5, -0, 0, -5, 10000000000, null]");
    cJSON_free(t);
    cJSON_Delete(a);
    cJSON *lit[] = {cJSON_CreateNull(), cJSON_CreateTrue(), cJSON_CreateFalse(),
                    cJSON_CreateBool(1), cJSON_CreateString(""), cJSON_CreateRaw("{\"x\":1}"),
                    cJSON_CreateRaw(""), cJSON_CreateObject(), cJSON_CreateArray()};
    for (size_t i = 0; i < sizeof lit / sizeof lit[0]; i++) {
        assert_prints_as_cjson(lit[i]);
        cJSON_Delete(lit[i]);
    }
}

// a tree with every kind of item, objects and arrays within each other, empty ones among them
static cJSON *mixed_tree(void)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddObjectToObject(root, "empty object");
    cJSON_AddArrayToObject(root, "empty array");
    cJSON *a = cJSON_AddArrayToObject(root, "array");
    cJSON_AddItemToArray(a, cJSON_CreateNumber(1.5));
    cJSON_AddItemToArray(a, cJSON_CreateObject());
    cJSON_AddItemToArray(a, cJSON_CreateArray());
    cJSON *o = cJSON_CreateObject();
    cJSON_AddItemToArray(a, o);
    cJSON_AddNullToObject(o, "n");
    cJSON_AddTrueToObject(o, "t");
    cJSON_AddFalseToObject(o, "f");
    cJSON *inner = cJSON_AddArrayToObject(o, "in");
    cJSON_AddItemToArray(inner, cJSON_CreateObject());
    cJSON_AddItemToArray(cJSON_AddArrayToObject(cJSON_GetArrayItem(inner, 0), "deeper"),
                         cJSON_CreateString("x"));
    cJSON_AddRawToObject(root, "raw", "[1,2,  3]");
    cJSON_AddStringToObject(root, "", "an empty key");
    cJSON *nokey = cJSON_CreateString("a member without a key");
    cJSON_AddItemToObject(root, "k", nokey);
    cJSON_free(nokey->string);
    nokey->string = NULL;
    cJSON *nostr = cJSON_AddStringToObject(root, "NULL string", "x");
    cJSON_free(nostr->valuestring);
    nostr->valuestring = NULL;
    cJSON_AddItemToObjectCS(root, "constant key", cJSON_CreateNumber(-2));
    cJSON_AddItemToObject(root, "a reference", cJSON_CreateStringReference("referred"));
    cJSON_AddItemReferenceToObject(root, "an object reference", o);
    cJSON_AddItemToArray(a, cJSON_CreateArrayReference(inner->child));
    cJSON_AddStringToObject(root, "utf-8", "\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80 \x7f\xff\x80");
    return root;
}

static void test_trees_print_as_cjson_prints(void **state)
{
    (void)state;
    cJSON *root = mixed_tree();
    assert_prints_as_cjson(root);
    /* a member alone: its key not printed */
    assert_prints_as_cjson(cJSON_GetObjectItem(root, "array"));
    char *t = json_print(cJSON_GetObjectItem(root, "empty object"));
    assert_string_equal(t, "{\n}");
    cJSON_free(t);
    cJSON_Delete(root);
    /* 300 levels, objects and arrays by turns */
    cJSON *top = cJSON_CreateObject(), *at = top;
    for (int i = 0; i < 300; i++) {
        cJSON *next = i % 2 ? cJSON_CreateObject() : cJSON_CreateArray();
        if (cJSON_IsArray(at))
            cJSON_AddItemToArray(at, next);
        else
            cJSON_AddItemToObject(at, "level", next);
        cJSON_AddItemToArray(cJSON_IsArray(next) ? next : cJSON_AddArrayToObject(next, "v"),
                             cJSON_CreateNumber(i + 0.25));
        at = next;
    }
    assert_prints_as_cjson(top);
    cJSON_Delete(top);
}

// every byte from 1 to 255 in a string and in a key, and each escape alone
static void test_strings_and_keys_escape_as_cjson_escapes(void **state)
{
    (void)state;
    char all[256];
    for (int c = 1; c < 256; c++)
        all[c - 1] = (char)c;
    all[255] = '\0';
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, all, all);
    for (int c = 1; c < 256; c++) {
        char s[4] = {'a', (char)c, 'z', '\0'};
        cJSON_AddStringToObject(o, s, s + 1);
    }
    assert_prints_as_cjson(o);
    cJSON_Delete(o);
    cJSON *s = cJSON_CreateString("\"\\\b\f\n\r\t\x01\x1f/");
    char *t = json_print(s);
    assert_string_equal(t, "\"\\\"\\\\\\b\\f\\n\\r\\t\\u0001\\u001f/\"");
    cJSON_free(t);
    cJSON_Delete(s);
}

// the trees cJSON_Print refuses: json_print gives NULL for each
static void test_refused_trees_give_null(void **state)
{
    (void)state;
    assert_null(cJSON_Print(NULL));
    assert_null(json_print(NULL));
    cJSON *bad[4];
    bad[0] = cJSON_CreateArray();
    cJSON *raw = cJSON_CreateRaw("1");
    cJSON_free(raw->valuestring);
    raw->valuestring = NULL;
    cJSON_AddItemToArray(bad[0], cJSON_CreateNumber(1));
    cJSON_AddItemToArray(bad[0], raw);
    bad[1] = cJSON_CreateObject();
    cJSON_AddNumberToObject(bad[1], "n", 1)->type = cJSON_Invalid;
    bad[2] = cJSON_CreateNumber(2);
    bad[2]->type = cJSON_Number | cJSON_String;
    bad[3] = cJSON_CreateObject();
    cJSON *flag_only = cJSON_CreateNull();
    flag_only->type = cJSON_IsReference; /* a flag alone: type byte 0 */
    cJSON_AddItemToObject(cJSON_AddObjectToObject(bad[3], "deep"), "x", flag_only);
    for (int i = 0; i < 4; i++) {
        assert_null(cJSON_Print(bad[i]));
        assert_null(json_print(bad[i]));
        cJSON_Delete(bad[i]);
    }
}

/* ================================================================ real trees */

// path's JSON, parsed; fails the test if it cannot be read
static cJSON *parse_file(const char *path)
{
    FILE *fp = fopen(path, "rb");
    if (!fp)
        fail_msg("cannot open %s", path);
    fseek(fp, 0, SEEK_END);
    long n = ftell(fp);
    rewind(fp);
    char *text = malloc((size_t)n + 1);
    assert_non_null(text);
    assert_int_equal(fread(text, 1, (size_t)n, fp), (size_t)n);
    text[n] = '\0';
    fclose(fp);
    cJSON *j = cJSON_Parse(text);
    free(text);
    if (!j)
        fail_msg("%s does not parse", path);
    return j;
}

// every .json file of dir printed both ways; how many
static int check_folder(const char *dir)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        size_t len = strlen(e->d_name);
        if (len < 5 || strcmp(e->d_name + len - 5, ".json") != 0)
            continue;
        char path[512];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        cJSON *j = parse_file(path);
        assert_prints_as_cjson(j);
        cJSON_Delete(j);
        n++;
    }
    closedir(d);
    return n;
}

static void test_data_files_print_as_cjson_prints(void **state)
{
    (void)state;
    const char *named[] = {"neckmodel/male50.json", "injury/ligament_limits.json"};
    for (int i = 0; i < 2; i++) {
        cJSON *j = parse_file(named[i]);
        json_print_counts c;
        char *t = json_print_counted(j, &c);
        assert_non_null(t);
        assert_true(c.numbers > 50);
        cJSON_free(t);
        assert_prints_as_cjson(j);
        cJSON_Delete(j);
    }
    assert_true(check_folder("neckmodel") + check_folder("injury") >= 3);
}

/* a tree shaped like report.json: objects of named results, arrays of channels and ligaments,
 * full-precision numbers from a simulation, short settings, integers, nulls */
static cJSON *report_like_tree(void)
{
    cJSON *r = cJSON_CreateObject();
    cJSON_AddStringToObject(r, "schema", "neckmon-report-1");
    cJSON *solver = cJSON_AddObjectToObject(r, "solver");
    cJSON_AddNumberToObject(solver, "rtol", 1e-4);
    cJSON_AddNumberToObject(solver, "steps", 1394);
    cJSON_AddNumberToObject(solver, "quat_drift", 4.1656103011433743e-09);
    cJSON *ligs = cJSON_AddArrayToObject(r, "ligaments");
    for (int i = 0; i < 200; i++) {
        cJSON *l = cJSON_CreateObject();
        cJSON_AddItemToArray(ligs, l);
        char name[32];
        snprintf(name, sizeof name, "C%d-C%d ALL %d", i % 7, i % 7 + 1, i);
        cJSON_AddStringToObject(l, "name", name);
        cJSON_AddNumberToObject(l, "peak_strain", 0.01 * sin(0.37 * i) * sin(0.37 * i));
        cJSON_AddNumberToObject(l, "t_peak_s", 0.0005 * (i % 600));
        cJSON_AddNumberToObject(l, "limit", 0.2 + 0.005 * (i % 9));
        cJSON_AddNumberToObject(l, "ratio", exp(-0.01 * i) / 3);
        if (i % 5 == 0)
            cJSON_AddNullToObject(l, "t_failure_s");
        cJSON *h = cJSON_AddArrayToObject(l, "history");
        for (int k = 0; k < 10; k++)
            cJSON_AddItemToArray(h, cJSON_CreateNumber(cos(0.1 * k + i) * 1e-3 * (k + 1)));
    }
    return r;
}

static void test_report_like_tree_prints_as_cjson_prints(void **state)
{
    (void)state;
    cJSON *r = report_like_tree();
    assert_prints_as_cjson(r);
    json_print_counts c;
    char *t = json_print_counted(r, &c);
    assert_non_null(t);
    cJSON_free(t);
    /* the whole numbers (steps, the zeros) from their digits; every other number of this tree
     * is in the exact path's range */
    assert_true(c.whole >= 2);
    assert_int_equal(c.printf_path, 0);
    assert_int_equal(c.exact + c.whole, c.numbers);
    cJSON_Delete(r);
}

// decimals of 1 to 17 digits from 1e-10 to 1e17: every one from its digits or exact roundings
static void test_numbers_in_range_take_the_exact_path(void **state)
{
    (void)state;
    uint64_t s = 7;
    cJSON *a = cJSON_CreateArray();
    int n = 20000, whole = 0;
    for (int i = 0; i < n; i++) {
        int nd = (int)next_in(&s, 1, 18), exp = (int)next_in(&s, -10, 17);
        double d = decimal(digits_of(&s, nd), exp - nd + 1);
        whole += fabs(d) < 1e15 && d == trunc(d);
        cJSON_AddItemToArray(a, cJSON_CreateNumber(i % 2 ? d : -d));
    }
    json_print_counts c;
    char *t = json_print_counted(a, &c);
    assert_non_null(t);
    cJSON_free(t);
    assert_int_equal(c.numbers, n);
    assert_int_equal(c.whole, whole);
    assert_int_equal(c.exact, n - whole);
    assert_int_equal(c.printf_path, 0);
    assert_true(c.exact > (size_t)n / 2);
    assert_prints_as_cjson(a);
    cJSON_Delete(a);
    /* beyond the range: snprintf */
    a = cJSON_CreateArray();
    cJSON_AddItemToArray(a, cJSON_CreateNumber(1e-20));
    cJSON_AddItemToArray(a, cJSON_CreateNumber(3e20));
    cJSON_AddItemToArray(a, cJSON_CreateNumber(DBL_TRUE_MIN));
    t = json_print_counted(a, &c);
    cJSON_free(t);
    assert_int_equal(c.printf_path, 3);
    cJSON_Delete(a);
}

// rounding upward: printf rounds so too, and json_print leaves every number but the whole ones
// to it
static void test_another_rounding_mode_goes_through_printf(void **state)
{
    (void)state;
    cJSON *a = cJSON_CreateArray();
    static const double NUM[] = {0.1, 2.0 / 3, -2.0 / 3, 1e-5 / 3, 123456.789, 42, -0.0};
    for (size_t i = 0; i < sizeof NUM / sizeof NUM[0]; i++)
        cJSON_AddItemToArray(a, cJSON_CreateNumber(NUM[i]));
    assert_int_equal(fesetround(FE_UPWARD), 0);
    json_print_counts c;
    char *t = json_print_counted(a, &c);
    char *want = cJSON_Print(a);
    fesetround(FE_TONEAREST);
    assert_string_equal(t, want);
    assert_int_equal(c.printf_path, 5);
    assert_int_equal(c.whole, 2);
    assert_non_null(strstr(t, "[0.10000000000000001, ")); /* to nearest: 0.1 */
    assert_non_null(strstr(t, "-0.66666666666666662")); /* to nearest: ...663 */
    cJSON_free(t);
    cJSON_free(want);
    cJSON_Delete(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_scalars_and_integers_print_as_cjson_prints),
        cmocka_unit_test(test_trees_print_as_cjson_prints),
        cmocka_unit_test(test_strings_and_keys_escape_as_cjson_escapes),
        cmocka_unit_test(test_refused_trees_give_null),
        cmocka_unit_test(test_doubles_print_as_cjson_prints),
        cmocka_unit_test(test_data_files_print_as_cjson_prints),
        cmocka_unit_test(test_report_like_tree_prints_as_cjson_prints),
        cmocka_unit_test(test_numbers_in_range_take_the_exact_path),
        cmocka_unit_test(test_another_rounding_mode_goes_through_printf),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
