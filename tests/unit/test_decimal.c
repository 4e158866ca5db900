/* nm_decimal_fast (src/core/decimal.c): where it takes a number, the value is strtod's to the
 * last bit; where it declines, the caller's strtod decides. Checked on the forms the channel
 * files use, on edge cases of the fast path's limits, and on a million random decimals, and the
 * fast path must take the short ones (else it saves nothing). */
#include "core/decimal.h"
#include "nm_test.h"

// s taken by the fast path with exactly strtod's double (bits, so -0 and 0 differ), or declined
static int agrees(const char *s, int *taken)
{
    double fast = 0, ref = strtod(s, NULL);
    *taken = nm_decimal_fast(s, strlen(s), &fast);
    return !*taken || memcmp(&fast, &ref, sizeof fast) == 0;
}

static void expect_taken(const char *s)
{
    int taken;
    if (!agrees(s, &taken))
        fail_msg("'%s': not strtod's value", s);
    if (!taken)
        fail_msg("'%s': declined", s);
}

static void expect_declined(const char *s)
{
    double x = 12345;
    if (nm_decimal_fast(s, strlen(s), &x))
        fail_msg("'%s': taken as %.17g", s, x);
    assert_true(x == 12345); // untouched
}

static void test_decimal_plain_forms(void **state)
{
    (void)state;
    const char *ok[] = {"0", "-0", "+0", "0.0", "-0.000", "1", "-1", "+7", "0.1", "-0.1", ".5",
                        "5.", "-.25", "123.456", "-9.81", "0.000123", "1e5", "1E5", "1e+5",
                        "1e-5", "-2.5e-3", "3.14159265358979", "9007199254740992",
                        "9007199254740991e-22", "1e22", "1e-22", "0e999999999", "-0e-999999",
                        "00000.5", "123456789012345e-3", "0.0000000000000000000001",
                        "2.225073858507201", "4.940656458412465", "0.3000000000000001",
                        /* past Clinger's limits: 17 digits, exponents 23-27, ties */
                        "2.2250738585072014", "4.9406564584124654", "0.30000000000000004",
                        "-2.4653918100000002E-02", "9.2975867984999994E+01", "9007199254740993",
                        "9007199254740995", "9999999999999999999", "1e23", "1e-23", "0.1e-22",
                        "1e27", "-1e-27", "7.4505805969238281e-11", "1234567890123456789e-3",
                        "9999999999999999999e27", "1.000000000000000001"};
    for (size_t i = 0; i < sizeof ok / sizeof *ok; i++)
        expect_taken(ok[i]);
    double x;
    assert_true(nm_decimal_fast("-0", 2, &x) && signbit(x) && x == 0);
    assert_true(nm_decimal_fast("12.5x", 4, &x) && x == 12.5); // only n characters are read
}

static void test_decimal_declines_what_it_cannot_do_exactly(void **state)
{
    (void)state;
    const char *no[] = {"", "+", "-", ".", "e5", "1e", "1e+", "--1", "1.2.3", " 1", "1 ", "0x10",
                        "inf", "nan", "1,5", "1e28", "1e-28", "12345678901234567890",
                        "1.7976931348623157e308", "4.9e-324", "0.1e-27", "1d5"};
    for (size_t i = 0; i < sizeof no / sizeof *no; i++)
        expect_declined(no[i]);
}

// a random decimal: sign, 1-20 digits with a point somewhere or none, maybe an exponent
static void random_decimal(char *s, unsigned *seed)
{
    int k = 0;
    int r = rand_r(seed);
    if (r % 3 == 0)
        s[k++] = '-';
    else if (r % 17 == 0)
        s[k++] = '+';
    int nd = 1 + rand_r(seed) % 20, point = rand_r(seed) % (nd + 2);
    for (int i = 0; i < nd; i++) {
        if (i == point)
            s[k++] = '.';
        s[k++] = (char)('0' + rand_r(seed) % 10);
    }
    if (rand_r(seed) % 4 == 0)
        k += sprintf(s + k, "e%d", rand_r(seed) % 71 - 35);
    s[k] = '\0';
}

static void test_decimal_random_agree_with_strtod(void **state)
{
    (void)state;
    unsigned seed = 20261224;
    char s[64];
    long taken_n = 0, n = 1000000;
    for (long i = 0; i < n; i++) {
        random_decimal(s, &seed);
        int taken;
        if (!agrees(s, &taken))
            fail_msg("'%s': not strtod's value", s);
        taken_n += taken;
    }
    // the channel files' numbers (a few digits, no exponent) must be taken, the others may be
    print_message("fast path took %ld of %ld random decimals\n", taken_n, n);
    assert_true(taken_n > n / 2);
    for (int i = 0; i < 200000; i++) { // what channel files hold: %.6f and %.16E of any double
        double v = (rand_r(&seed) / (double)RAND_MAX - 0.5) * 2e4;
        snprintf(s, sizeof s, "%.6f", v);
        expect_taken(s);
        uint64_t bits = (uint64_t)rand_r(&seed) << 40 ^ (uint64_t)rand_r(&seed) << 20 ^
                        (uint64_t)rand_r(&seed);
        bits = (bits & 0x800fffffffffffffu) | (uint64_t)(1023 - 26 + rand_r(&seed) % 52) << 52;
        memcpy(&v, &bits, sizeof v); // 1.5e-8 .. 6.7e7, every mantissa
        snprintf(s, sizeof s, "%.16E", v);
        expect_taken(s);
        snprintf(s, sizeof s, "%.18e", v); // 19 digits: ties and near-ties of the 17-digit form
        expect_taken(s);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_decimal_plain_forms),
        cmocka_unit_test(test_decimal_declines_what_it_cannot_do_exactly),
        cmocka_unit_test(test_decimal_random_agree_with_strtod),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
