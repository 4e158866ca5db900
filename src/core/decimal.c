/* decimal numbers read exactly without strtod (decimal.h). The channel files hold numbers of up
 * to 17 digits (ISO-MME writers print %.16E): glibc's strtod spends some 1,100 instructions on
 * each. Here: with m <= 2^53 and |e| <= 22 both m and 10^|e| are exact doubles and one IEEE
 * multiplication or division rounds their product or quotient correctly (Clinger's fast path);
 * otherwise integer arithmetic, exact to the last bit, and one rounding at the end. */
#include "core/decimal.h"

#include <stdint.h>
#include <string.h>

/* the powers of ten a double holds exactly (5^22 < 2^53) */
static const double POW10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                 1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

#define MAX_DIGITS 19 /* significant digits a uint64_t holds whatever they are */
#define MAX_EXP 100000 /* an exponent is read up to this; any larger one is refused anyway */

const uint64_t nm_pow5[NM_POW5_MAX + 1] = {
    1ull, 5ull, 25ull, 125ull,
    625ull, 3125ull, 15625ull, 78125ull,
    390625ull, 1953125ull, 9765625ull, 48828125ull,
    244140625ull, 1220703125ull, 6103515625ull, 30517578125ull,
    152587890625ull, 762939453125ull, 3814697265625ull, 19073486328125ull,
    95367431640625ull, 476837158203125ull, 2384185791015625ull, 11920928955078125ull,
    59604644775390625ull, 298023223876953125ull, 1490116119384765625ull,
    7450580596923828125ull,
};

__extension__ typedef unsigned __int128 u128;

static int bit_length(uint64_t v)
{
    return 64 - __builtin_clzll(v);
}

/* 2^e for a normal double's exponent (|e| < 1023; here |e| < 200), exactly */
static double pow2(int e)
{
    uint64_t bits = (uint64_t)(e + 1023) << 52;
    double p;
    memcpy(&p, &bits, sizeof p);
    return p;
}

/* q 2^scale to the nearest double, ties to even, where q has its top bit at bit 63 and the
 * value's exact remainder below q's last bit is more than zero when sticky (so a tie is a tie
 * only when not sticky) */
static double round_scaled(uint64_t q, int sticky, int scale)
{
    uint64_t q53 = q >> 11, low = q & 0x7ff;
    if (low > 0x400 || (low == 0x400 && (sticky || (q53 & 1))))
        q53++; /* 2^53 at most: still exact as a double */
    return (double)q53 * pow2(scale + 11);
}

/* m / 10^k correctly rounded, 0 < m < 2^64, k <= NM_POW5_MAX: the integer quotient of m 2^s
 * by 5^k taken to 64 bits, its remainder deciding a tie; every step exact */
static double quotient(uint64_t m, int k)
{
    uint64_t d = nm_pow5[k];
    int s = 63 - bit_length(m) + bit_length(d); /* the quotient has 63 or 64 bits */
    u128 n = (u128)m << s, q = n / d;
    if (q < ((u128)1 << 63)) {
        s++;
        n <<= 1;
        q = n / d;
    }
    return round_scaled((uint64_t)q, n - q * d != 0, -s - k);
}

/* m 10^k correctly rounded, 0 < m < 2^64, 0 <= k <= NM_POW5_MAX: the exact product m 5^k (at
 * most 127 bits) taken to its top 64 bits, the bits below deciding a tie */
static double product(uint64_t m, int k)
{
    u128 p = (u128)m * nm_pow5[k];
    uint64_t hi = (uint64_t)(p >> 64);
    int len = hi ? 64 + bit_length(hi) : bit_length((uint64_t)p), drop = len - 64;
    if (drop <= 0) /* p < 2^64: its top bit to bit 63 */
        return round_scaled((uint64_t)p << -drop, 0, drop + k);
    u128 below = p & (((u128)1 << drop) - 1);
    return round_scaled((uint64_t)(p >> drop), below != 0, drop + k);
}

static int is_digit(char c)
{
    return c >= '0' && c <= '9';
}

int nm_decimal_fast(const char *s, size_t n, double *x)
{
    size_t i = 0;
    int neg = 0;
    if (i < n && (s[i] == '+' || s[i] == '-'))
        neg = s[i++] == '-';
    uint64_t m = 0;
    int sig = 0, digits = 0;
    long e = 0; /* the value is m 10^e */
    for (; i < n && is_digit(s[i]); i++, digits++) {
        if (m == 0 && s[i] == '0')
            continue; /* a leading zero */
        if (++sig > MAX_DIGITS)
            return 0;
        m = 10 * m + (uint64_t)(s[i] - '0');
    }
    if (i < n && s[i] == '.')
        for (i++; i < n && is_digit(s[i]); i++, digits++) {
            e--;
            if (m == 0 && s[i] == '0')
                continue;
            if (++sig > MAX_DIGITS)
                return 0;
            m = 10 * m + (uint64_t)(s[i] - '0');
        }
    if (digits == 0)
        return 0;
    if (i < n && (s[i] == 'e' || s[i] == 'E')) {
        i++;
        int eneg = 0;
        if (i < n && (s[i] == '+' || s[i] == '-'))
            eneg = s[i++] == '-';
        if (i == n || !is_digit(s[i]))
            return 0;
        long ex = 0;
        for (; i < n && is_digit(s[i]); i++)
            if (ex < MAX_EXP)
                ex = 10 * ex + (s[i] - '0');
        e += eneg ? -ex : ex;
    }
    if (i != n)
        return 0;
    double v;
    if (m == 0)
        v = 0.0; /* whatever the exponent, as strtod */
    else if (m <= (UINT64_C(1) << 53) && e >= -22 && e <= 22)
        v = e < 0 ? (double)m / POW10[-e] : (double)m * POW10[e]; /* exact operands, one rounding */
    else if (e >= -NM_POW5_MAX && e <= NM_POW5_MAX)
        v = e < 0 ? quotient(m, (int)-e) : product(m, (int)e);
    else
        return 0;
    *x = neg ? -v : v;
    return 1;
}
