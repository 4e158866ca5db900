/* neckmon core, internal: reading decimal numbers exactly and fast. */
#ifndef NM_CORE_DECIMAL_H
#define NM_CORE_DECIMAL_H

#include <stddef.h>
#include <stdint.h>

/* s[0..n) as a plain decimal [+-]digits[.digits][(e|E)[+-]digits], nothing before or after:
 * 1 with *x the double strtod gives for it (the correctly rounded value, ties to even), when it
 * has at most 19 significant digits (an integer m < 2^64) and its value is m 10^e with
 * |e| <= 27; 0 otherwise (another form, more digits, a larger exponent), and the caller asks
 * strtod. Round to nearest, the C default, is assumed. */
int nm_decimal_fast(const char *s, size_t n, double *x);

/* 5^k for k = 0 .. NM_POW5_MAX, the powers of five below 2^63 (10^k = 5^k 2^k: the exact
 * decimal arithmetic of nm_decimal_fast and json_print.c) */
#define NM_POW5_MAX 27
extern const uint64_t nm_pow5[NM_POW5_MAX + 1];

#endif
