/* neckmon model: a deck (neckmodel/<name>.json) read, checked and converted to an immutable nm_model.
 *
 * The deck states its units ("units") and its sources ("sources"); every body, joint, curve and
 * ligament names its source keys, which must resolve. Positions in the deck are world coordinates
 * of the neutral posture in SAE axes; body frames sit at each CoM parallel to the world, so a point
 * on a body is its world position minus the body's CoM. Every error names the file, the element
 * ("ligament 'C5-C6 CL L'") and the field. The schema is neckmodel/README.md. nm_curve_eval
 * (the PCHIP the validation uses to check a curve's value at zero) lives in curve.c. */
#include "neckmon/model.h"

#include <cjson/cJSON.h>
#include <fcntl.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/json.h"
#include "model/muscles.h"

/* SHA-256 of a buffer as 64 lower-case hex digits and a NUL; the deck checksum. Internal to the
 * library (not in model.h); the unit tests declare it to check it against known vectors, and
 * the portable form against it. */
void nm_model_sha256_hex(const void *data, size_t n, char hex[65]);
void nm_model_sha256_hex_portable(const void *data, size_t n, char hex[65]);

#define DECK_MAX_BYTES ((size_t)64 << 20)
#define LIG_MAX 1024
#define NEUTRAL_STRAIN_MAX 0.05     /* |l - l0| / l0 allowed without a declared pre-strain */
#define PRESTRAIN_TOL 1e-3          /* declared pre-strain against the geometry */
#define V_REF_DEFAULT 0.010         /* m/s: the 10 mm/s quasi-static rate of seed 002 */
#define PI 3.14159265358979323846

static const char *const BODY_NAMES[NM_NBODY] = {"T1", "C7", "C6", "C5", "C4",
                                                 "C3", "C2", "C1", "head"};
static const char *const JOINT_NAMES[NM_NJOINT] = {"C7-T1", "C6-C7", "C5-C6", "C4-C5",
                                                   "C3-C4", "C2-C3", "C1-C2", "C0-C1"};
static const char *const LIG_TYPE_NAMES[NM_LIG_NTYPES] = {
    "ALL", "PLL", "LF", "CL", "ISL", "LN", "AF", "AAOM", "PAOM", "AAAM", "PAAM", "TL",
    "ALAR", "APICAL", "TM"};
static const char *const CURVE_KEYS[6] = {"x", "y", "z", "rx", "ry", "rz"};

/* ================================================================ names */

int nm_model_body(const nm_model *m, const char *name)
{
    if (!m || !name)
        return -1;
    for (int i = 0; i < NM_NBODY; i++)
        if (strcmp(m->body[i].name, name) == 0)
            return i;
    return -1;
}

const char *nm_ligament_type_name(nm_ligament_type t)
{
    if ((int)t < 0 || t >= NM_LIG_NTYPES)
        return "?";
    return LIG_TYPE_NAMES[t];
}

int nm_ligament_type_from_name(const char *s)
{
    if (!s)
        return -1;
    for (int i = 0; i < NM_LIG_NTYPES; i++)
        if (strcmp(LIG_TYPE_NAMES[i], s) == 0)
            return i;
    return -1;
}

// chain index of a body name ("head" or "C0" for the skull), -1 if none
static int body_index(const char *name)
{
    if (strcmp(name, "C0") == 0)
        return NM_BODY_HEAD;
    for (int i = 0; i < NM_NBODY; i++)
        if (strcmp(BODY_NAMES[i], name) == 0)
            return i;
    return -1;
}

/* ================================================================ SHA-256 (FIPS 180-4) */

static const uint32_t SHA_K[64] = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4,
    0xab1c5ed5, 0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe,
    0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f,
    0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7,
    0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc,
    0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b,
    0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116,
    0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7,
    0xc67178f2};

static uint32_t rotr(uint32_t x, int n) { return (x >> n) | (x << (32 - n)); }

// one 64-byte block into the state, portably
static void sha256_block_c(uint32_t h[8], const unsigned char *p)
{
    uint32_t w[64];
    for (int i = 0; i < 16; i++)
        w[i] = (uint32_t)p[4 * i] << 24 | (uint32_t)p[4 * i + 1] << 16 |
               (uint32_t)p[4 * i + 2] << 8 | (uint32_t)p[4 * i + 3];
    for (int i = 16; i < 64; i++) {
        uint32_t s0 = rotr(w[i - 15], 7) ^ rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
        uint32_t s1 = rotr(w[i - 2], 17) ^ rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
        w[i] = w[i - 16] + s0 + w[i - 7] + s1;
    }
    uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], k = h[7];
    for (int i = 0; i < 64; i++) {
        uint32_t t1 = k + (rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25)) + ((e & f) ^ (~e & g)) +
                      SHA_K[i] + w[i];
        uint32_t t2 = (rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
        k = g;
        g = f;
        f = e;
        e = d + t1;
        d = c;
        c = b;
        b = a;
        a = t1 + t2;
    }
    h[0] += a, h[1] += b, h[2] += c, h[3] += d, h[4] += e, h[5] += f, h[6] += g, h[7] += k;
}

#if defined(__x86_64__) && defined(__GNUC__)
#include <cpuid.h>
#include <immintrin.h>
#define SHA256_NI 1

/* n blocks with the x86 SHA extensions (Intel's SHA-NI, also on AMD since Zen): the state is
 * kept as the two registers the instructions take, A B E F and C D G H, and the message
 * schedule made four words at a time (sha256msg1 the sigma0 half, sha256msg2 the sigma1
 * half). The same digest as sha256_block_c, some ten times faster: the deck and the muscle
 * file (250 kB) in 0.1 ms instead of 1.3 */
__attribute__((target("sha,sse4.1"))) static void sha256_blocks_ni(uint32_t h[8],
                                                                   const unsigned char *p,
                                                                   size_t n)
{
    const __m128i be = _mm_set_epi64x(0x0c0d0e0f08090a0bLL, 0x0405060700010203LL);
    __m128i dcba = _mm_loadu_si128((const __m128i *)&h[0]);
    __m128i hgfe = _mm_loadu_si128((const __m128i *)&h[4]);
    __m128i cdab = _mm_shuffle_epi32(dcba, 0xB1);
    __m128i efgh = _mm_shuffle_epi32(hgfe, 0x1B);
    __m128i abef = _mm_alignr_epi8(cdab, efgh, 8);
    __m128i cdgh = _mm_blend_epi16(efgh, cdab, 0xF0);
    for (; n > 0; n--, p += 64) {
        __m128i s0 = abef, s1 = cdgh, w[4];
        for (int g = 0; g < 16; g++) {
            if (g < 4) {
                w[g] = _mm_shuffle_epi8(_mm_loadu_si128((const __m128i *)(p + 16 * g)), be);
            } else { // W[t..t+3] from W[t-16..t-1]
                __m128i x = _mm_sha256msg1_epu32(w[g & 3], w[(g + 1) & 3]);
                x = _mm_add_epi32(x, _mm_alignr_epi8(w[(g + 3) & 3], w[(g + 2) & 3], 4));
                w[g & 3] = _mm_sha256msg2_epu32(x, w[(g + 3) & 3]);
            }
            __m128i k = _mm_add_epi32(w[g & 3], _mm_loadu_si128((const __m128i *)&SHA_K[4 * g]));
            s1 = _mm_sha256rnds2_epu32(s1, s0, k);
            s0 = _mm_sha256rnds2_epu32(s0, s1, _mm_shuffle_epi32(k, 0x0E));
        }
        abef = _mm_add_epi32(abef, s0);
        cdgh = _mm_add_epi32(cdgh, s1);
    }
    __m128i feba = _mm_shuffle_epi32(abef, 0x1B);
    __m128i dchg = _mm_shuffle_epi32(cdgh, 0xB1);
    _mm_storeu_si128((__m128i *)&h[0], _mm_blend_epi16(feba, dchg, 0xF0));
    _mm_storeu_si128((__m128i *)&h[4], _mm_alignr_epi8(dchg, feba, 8));
}

// the processor has the SHA extensions and SSE4.1 (CPUID leaf 7 EBX bit 29, leaf 1 ECX bit 19)
static int have_sha_ni(void)
{
    unsigned a, b, c, d;
    if (!__get_cpuid(1, &a, &b, &c, &d) || !(c & (1u << 19)))
        return 0;
    return __get_cpuid_count(7, 0, &a, &b, &c, &d) && (b & (1u << 29));
}
#endif

// n blocks into the state, with the SHA extensions where the processor has them (and not
// `portable`)
static void sha256_blocks(uint32_t h[8], const unsigned char *p, size_t n, int portable)
{
#ifdef SHA256_NI
    static int ni = -1;
    if (ni < 0)
        ni = have_sha_ni();
    if (ni && !portable) {
        sha256_blocks_ni(h, p, n);
        return;
    }
#else
    (void)portable;
#endif
    for (; n > 0; n--, p += 64)
        sha256_block_c(h, p);
}

#define SHA256_H0 {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, \
                   0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19}

// the last left (< 64) bytes p of an n-byte message into the state, padded, and the digest as hex
static void sha256_finish(uint32_t h[8], const unsigned char *p, size_t left, uint64_t n,
                          char hex[65], int portable)
{
    unsigned char tail[128] = {0};
    memcpy(tail, p, left);
    tail[left] = 0x80;
    size_t tlen = left < 56 ? 64 : 128;
    uint64_t bits = n * 8u;
    for (int i = 0; i < 8; i++)
        tail[tlen - 1 - (size_t)i] = (unsigned char)(bits >> (8 * i));
    sha256_blocks(h, tail, tlen / 64, portable);
    static const char digits[] = "0123456789abcdef";
    for (int i = 0; i < 32; i++) {
        unsigned v = (h[i / 4] >> (24 - 8 * (i % 4))) & 0xffu;
        hex[2 * i] = digits[v >> 4];
        hex[2 * i + 1] = digits[v & 15u];
    }
    hex[64] = '\0';
}

static void sha256_hex(const void *data, size_t n, char hex[65], int portable)
{
    uint32_t h[8] = SHA256_H0;
    const unsigned char *p = data;
    sha256_blocks(h, p, n / 64, portable);
    sha256_finish(h, p + n / 64 * 64, n % 64, n, hex, portable);
}

int nm_model_sha256_file(const char *path, char hex[65])
{
    int fd = open(path, O_RDONLY);
    if (fd < 0)
        return 0;
    uint32_t h[8] = SHA256_H0;
    unsigned char buf[16384]; /* a few pages, read through in turn: no copy of the file in memory */
    size_t have = 0;
    uint64_t n = 0;
    ssize_t k;
    while ((k = read(fd, buf + have, sizeof buf - have)) > 0) {
        have += (size_t)k;
        n += (uint64_t)k;
        size_t whole = have / 64 * 64;
        sha256_blocks(h, buf, whole / 64, 0);
        memmove(buf, buf + whole, have - whole);
        have -= whole;
    }
    close(fd);
    if (k < 0)
        return 0;
    sha256_finish(h, buf, have, n, hex, 0);
    return 1;
}

void nm_model_sha256_hex(const void *data, size_t n, char hex[65])
{
    sha256_hex(data, n, hex, 0);
}

void nm_model_sha256_hex_portable(const void *data, size_t n, char hex[65])
{
    sha256_hex(data, n, hex, 1);
}

/* ================================================================ reading the deck: context */

typedef struct {
    const char *file;
    nm_error *err;
    const cJSON *sources;
    /* factors from the deck's units to SI, and the unit names for messages */
    double length, area, modulus, mass, inertia, angle, force, moment, strain;
    double damp_trans, damp_rot, damp_lig;
    const char *u_length, *u_area, *u_modulus, *u_mass, *u_inertia, *u_strain;
} deck;

// an input error naming the element (where) and what was wrong
static nm_status bad(const deck *d, const char *where, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static nm_status bad(const deck *d, const char *where, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    nm_status st = nm_error_setv(d->err, NM_ERR_INPUT, d->file, 0, where, fmt, ap);
    va_end(ap);
    return st;
}

// what a JSON value is, for messages
static const char *kind(const cJSON *it)
{
    if (!it)
        return "missing";
    if (cJSON_IsNumber(it))
        return "a number";
    if (cJSON_IsString(it))
        return "a string";
    if (cJSON_IsBool(it))
        return "true/false";
    if (cJSON_IsNull(it))
        return "null";
    if (cJSON_IsArray(it))
        return "an array";
    if (cJSON_IsObject(it))
        return "an object";
    return "invalid";
}

static const cJSON *item(const cJSON *o, const char *key)
{
    return cJSON_GetObjectItemCaseSensitive(o, key);
}

// a required number field, finite, times scale
static nm_status get_num(const deck *d, const cJSON *o, const char *key, const char *where,
                         double scale, double *out)
{
    const cJSON *it = item(o, key);
    if (!it)
        return bad(d, where, "missing field '%s' (a number)", key);
    if (!cJSON_IsNumber(it))
        return bad(d, where, "field '%s' is %s, expected a number", key, kind(it));
    if (!isfinite(it->valuedouble))
        return bad(d, where, "field '%s' is not a finite number", key);
    *out = it->valuedouble * scale;
    return NM_OK;
}

// an optional number field: *present = 0 when absent
static nm_status get_num_opt(const deck *d, const cJSON *o, const char *key, const char *where,
                             double scale, double *out, int *present)
{
    *present = item(o, key) != NULL;
    return *present ? get_num(d, o, key, where, scale, out) : NM_OK;
}

// a required string field that fits in n bytes
static nm_status get_str(const deck *d, const cJSON *o, const char *key, const char *where,
                         char *out, size_t n)
{
    const cJSON *it = item(o, key);
    if (!it)
        return bad(d, where, "missing field '%s' (a string)", key);
    if (!cJSON_IsString(it) || !it->valuestring)
        return bad(d, where, "field '%s' is %s, expected a string", key, kind(it));
    if (strlen(it->valuestring) >= n)
        return bad(d, where, "field '%s' is longer than %zu characters", key, n - 1);
    memcpy(out, it->valuestring, strlen(it->valuestring) + 1);
    return NM_OK;
}

// a 3-vector of finite numbers times scale; the value may be an array or {"value": array}
static nm_status get_vec3(const deck *d, const cJSON *o, const char *key, const char *where,
                          double scale, double out[3])
{
    const cJSON *it = item(o, key);
    if (it && cJSON_IsObject(it))
        it = item(it, "value");
    if (!it)
        return bad(d, where, "missing field '%s' (three numbers)", key);
    if (!cJSON_IsArray(it) || cJSON_GetArraySize(it) != 3)
        return bad(d, where, "field '%s' is %s, expected an array of three numbers", key,
                   cJSON_IsArray(it) ? "an array of the wrong length" : kind(it));
    int i = 0;
    for (const cJSON *v = it->child; v; v = v->next, i++) {
        if (!cJSON_IsNumber(v))
            return bad(d, where, "field '%s' component %d is %s, expected a number", key, i + 1,
                       kind(v));
        if (!isfinite(v->valuedouble))
            return bad(d, where, "field '%s' component %d is not a finite number", key, i + 1);
        out[i] = v->valuedouble * scale;
    }
    return NM_OK;
}

// "source" names keys of "sources"; "estimated": true needs a "reason"
static nm_status check_provenance(const deck *d, const cJSON *o, const char *where)
{
    const cJSON *src = item(o, "source");
    if (!src)
        return bad(d, where, "missing field 'source' (keys of 'sources')");
    if (!cJSON_IsString(src) || !src->valuestring)
        return bad(d, where, "field 'source' is %s, expected a string of source keys", kind(src));
    const char *p = src->valuestring;
    int nkeys = 0;
    while (*p) {
        while (*p == ' ' || *p == ',')
            p++;
        const char *start = p;
        while (*p && *p != ',')
            p++;
        const char *end = p;
        while (end > start && end[-1] == ' ')
            end--;
        if (end == start)
            continue;
        char key[128];
        size_t k = (size_t)(end - start);
        if (k >= sizeof key)
            return bad(d, where, "field 'source' has a key longer than %zu characters",
                       sizeof key - 1);
        memcpy(key, start, k);
        key[k] = '\0';
        const cJSON *s = item(d->sources, key);
        if (!s)
            return bad(d, where, "field 'source': key '%s' is not in 'sources'", key);
        nkeys++;
    }
    if (nkeys == 0)
        return bad(d, where, "field 'source' names no source key");
    const cJSON *est = item(o, "estimated");
    if (est) {
        if (!cJSON_IsBool(est))
            return bad(d, where, "field 'estimated' is %s, expected true or false", kind(est));
        const cJSON *why = item(o, "reason");
        if (cJSON_IsTrue(est) &&
            (!cJSON_IsString(why) || !why->valuestring || !why->valuestring[0]))
            return bad(d, where, "field 'estimated' is true but field 'reason' is missing or empty");
    }
    return NM_OK;
}

/* ================================================================ units */

typedef struct {
    const char *name;
    double scale;
} unit_def;

typedef struct {
    const char *quantity;
    int required;
    const unit_def *defs;
} unit_kind;

static const unit_def U_LENGTH[] = {{"mm", 1e-3}, {"cm", 1e-2}, {"m", 1.0}, {NULL, 0}};
static const unit_def U_AREA[] = {{"mm^2", 1e-6}, {"cm^2", 1e-4}, {"m^2", 1.0}, {NULL, 0}};
static const unit_def U_MODULUS[] = {{"MPa", 1e6}, {"kPa", 1e3}, {"GPa", 1e9}, {"Pa", 1.0},
                                     {NULL, 0}};
static const unit_def U_MASS[] = {{"kg", 1.0}, {"g", 1e-3}, {NULL, 0}};
static const unit_def U_INERTIA[] = {{"kg*cm^2", 1e-4}, {"kg*mm^2", 1e-6}, {"kg*m^2", 1.0},
                                     {"g*cm^2", 1e-7}, {NULL, 0}};
static const unit_def U_ANGLE[] = {{"deg", PI / 180.0}, {"rad", 1.0}, {NULL, 0}};
static const unit_def U_FORCE[] = {{"N", 1.0}, {"kN", 1e3}, {NULL, 0}};
static const unit_def U_MOMENT[] = {{"N*m", 1.0}, {"N*mm", 1e-3}, {NULL, 0}};
static const unit_def U_STRAIN[] = {{"%", 0.01}, {"1", 1.0}, {NULL, 0}};
static const unit_def U_DAMP_T[] = {{"N*s/m", 1.0}, {"N*s/mm", 1e3}, {NULL, 0}};
static const unit_def U_DAMP_R[] = {{"N*m*s/rad", 1.0}, {NULL, 0}};
static const unit_def U_GRAVITY[] = {{"m/s^2", 1.0}, {NULL, 0}};

static const unit_kind UNIT_KINDS[] = {
    {"length", 1, U_LENGTH},      {"area", 1, U_AREA},       {"modulus", 1, U_MODULUS},
    {"mass", 1, U_MASS},          {"inertia", 1, U_INERTIA}, {"angle", 1, U_ANGLE},
    {"force", 1, U_FORCE},        {"moment", 1, U_MOMENT},   {"strain", 1, U_STRAIN},
    {"damping_translational", 0, U_DAMP_T}, {"damping_rotational", 0, U_DAMP_R},
    {"damping_ligament", 0, U_DAMP_T},      {"gravity", 0, U_GRAVITY},
};
#define N_UNIT_KINDS (sizeof UNIT_KINDS / sizeof UNIT_KINDS[0])

// the "units" object: a known unit for every quantity
static nm_status parse_units(deck *d, const cJSON *units)
{
    if (!units)
        return bad(d, "deck", "missing field 'units'");
    if (!cJSON_IsObject(units))
        return bad(d, "deck", "field 'units' is %s, expected an object", kind(units));
    for (const cJSON *u = units->child; u; u = u->next) {
        size_t k = 0;
        while (k < N_UNIT_KINDS && strcmp(UNIT_KINDS[k].quantity, u->string) != 0)
            k++;
        if (k == N_UNIT_KINDS)
            return bad(d, "units", "unknown quantity '%s'", u->string);
    }
    double scale[N_UNIT_KINDS];
    const char *names[N_UNIT_KINDS];
    for (size_t k = 0; k < N_UNIT_KINDS; k++) {
        const unit_kind *uk = &UNIT_KINDS[k];
        const cJSON *u = item(units, uk->quantity);
        scale[k] = uk->defs[0].scale;
        names[k] = uk->defs[0].name;
        if (!u) {
            if (uk->required)
                return bad(d, "units", "missing field '%s'", uk->quantity);
            scale[k] = 1.0; /* optional quantities default to SI, the first listed unit */
            for (const unit_def *def = uk->defs; def->name; def++)
                if (def->scale == 1.0)
                    names[k] = def->name;
            continue;
        }
        if (!cJSON_IsString(u) || !u->valuestring)
            return bad(d, "units", "field '%s' is %s, expected a unit name", uk->quantity, kind(u));
        const unit_def *def = uk->defs;
        while (def->name && strcmp(def->name, u->valuestring) != 0)
            def++;
        if (!def->name)
            return bad(d, "units", "field '%s' is '%s', not a unit this loader knows",
                       uk->quantity, u->valuestring);
        scale[k] = def->scale;
        names[k] = def->name;
    }
    d->length = scale[0], d->u_length = names[0];
    d->area = scale[1], d->u_area = names[1];
    d->modulus = scale[2], d->u_modulus = names[2];
    d->mass = scale[3], d->u_mass = names[3];
    d->inertia = scale[4], d->u_inertia = names[4];
    d->angle = scale[5];
    d->force = scale[6];
    d->moment = scale[7];
    d->strain = scale[8], d->u_strain = names[8];
    d->damp_trans = scale[9];
    d->damp_rot = scale[10];
    d->damp_lig = scale[11];
    return NM_OK;
}

/* ================================================================ bodies */

// one body: mass, principal inertia, neutral CoM; stored at its chain index
static nm_status parse_body(deck *d, const cJSON *o, int idx, nm_model *m, int seen[NM_NBODY])
{
    char where[64], name[16];
    snprintf(where, sizeof where, "bodies[%d]", idx);
    if (!cJSON_IsObject(o))
        return bad(d, where, "is %s, expected an object", kind(o));
    nm_status st = get_str(d, o, "name", where, name, sizeof name);
    if (st)
        return st;
    int b = body_index(name);
    if (b < 0 || strcmp(name, "C0") == 0)
        return bad(d, where, "field 'name': unknown body '%s' (expected T1, C7 ... C1, head)",
                   name);
    snprintf(where, sizeof where, "body '%s'", name);
    if (seen[b])
        return bad(d, where, "field 'name': body '%s' appears twice", name);
    seen[b] = 1;
    nm_body *body = &m->body[b];
    snprintf(body->name, sizeof body->name, "%s", BODY_NAMES[b]);
    if ((st = get_num(d, o, "mass", where, d->mass, &body->mass)))
        return st;
    if (!(body->mass > 0.0))
        return bad(d, where, "field 'mass' is %g %s, expected a positive mass",
                   body->mass / d->mass, d->u_mass);
    if ((st = get_vec3(d, o, "inertia", where, d->inertia, body->inertia)))
        return st;
    for (int k = 0; k < 3; k++)
        if (!(body->inertia[k] > 0.0))
            return bad(d, where, "field 'inertia' component %d is %g %s, expected a positive "
                       "principal moment", k + 1, body->inertia[k] / d->inertia, d->u_inertia);
    if ((st = get_vec3(d, o, "com", where, d->length, body->com0)))
        return st;
    const cJSON *pr = item(o, "prescribed");
    if (pr && !cJSON_IsBool(pr))
        return bad(d, where, "field 'prescribed' is %s, expected true or false", kind(pr));
    body->prescribed = pr ? cJSON_IsTrue(pr) : 0;
    if (b == NM_BODY_T1) {
        if (pr && !body->prescribed)
            return bad(d, where, "field 'prescribed' is false; T1 is the driven base and must be "
                       "prescribed");
        body->prescribed = 1;
    }
    return check_provenance(d, o, where);
}

static nm_status parse_bodies(deck *d, const cJSON *arr, nm_model *m)
{
    if (!arr)
        return bad(d, "deck", "missing field 'bodies'");
    if (!cJSON_IsArray(arr))
        return bad(d, "deck", "field 'bodies' is %s, expected an array", kind(arr));
    int seen[NM_NBODY] = {0};
    int i = 0;
    for (const cJSON *o = arr->child; o; o = o->next, i++) {
        nm_status st = parse_body(d, o, i, m, seen);
        if (st)
            return st;
    }
    for (int b = 0; b < NM_NBODY; b++)
        if (!seen[b])
            return bad(d, "bodies", "body '%s' is missing", BODY_NAMES[b]);
    return NM_OK;
}

/* ================================================================ joints */

// one tabulated curve: x strictly increasing, y non-decreasing, through (0, 0)
static nm_status parse_curve(const deck *d, const cJSON *o, const char *where, const char *key,
                             double xs, double ys, nm_curve *c)
{
    char cw[128];
    snprintf(cw, sizeof cw, "%s curve '%s'", where, key);
    if (!o)
        return bad(d, where, "missing curve '%s' in field 'curves'", key);
    if (!cJSON_IsObject(o))
        return bad(d, cw, "is %s, expected an object with 'x' and 'y'", kind(o));
    const cJSON *x = item(o, "x"), *y = item(o, "y");
    if (!cJSON_IsArray(x))
        return bad(d, cw, "field 'x' is %s, expected an array of numbers", kind(x));
    if (!cJSON_IsArray(y))
        return bad(d, cw, "field 'y' is %s, expected an array of numbers", kind(y));
    int n = cJSON_GetArraySize(x);
    if (cJSON_GetArraySize(y) != n)
        return bad(d, cw, "fields 'x' and 'y' have %d and %d points", n, cJSON_GetArraySize(y));
    if (n < 2)
        return bad(d, cw, "field 'x' has %d point(s), expected at least 2 points", n);
    if (n > NM_CURVE_MAX)
        return bad(d, cw, "field 'x' has %d points, at most %d points allowed", n, NM_CURVE_MAX);
    c->n = n;
    const cJSON *vx = x->child, *vy = y->child;
    for (int i = 0; i < n; i++, vx = vx->next, vy = vy->next) {
        if (!cJSON_IsNumber(vx) || !isfinite(vx->valuedouble))
            return bad(d, cw, "field 'x' point %d is %s, expected a finite number", i + 1,
                       cJSON_IsNumber(vx) ? "not finite" : kind(vx));
        if (!cJSON_IsNumber(vy) || !isfinite(vy->valuedouble))
            return bad(d, cw, "field 'y' point %d is %s, expected a finite number", i + 1,
                       cJSON_IsNumber(vy) ? "not finite" : kind(vy));
        c->x[i] = vx->valuedouble * xs;
        c->y[i] = vy->valuedouble * ys;
        if (i > 0 && !(c->x[i] > c->x[i - 1]))
            return bad(d, cw, "field 'x' is not strictly increasing at point %d (%g after %g)",
                       i + 1, vx->valuedouble, c->x[i - 1] / xs);
        if (i > 0 && c->y[i] < c->y[i - 1])
            return bad(d, cw, "field 'y' decreases at point %d (%g after %g); a restoring load "
                       "must increase monotonically with the deflection", i + 1, vy->valuedouble,
                       c->y[i - 1] / ys);
        if (i > 0 && !isfinite((c->y[i] - c->y[i - 1]) / (c->x[i] - c->x[i - 1])))
            return bad(d, cw, "fields 'x' and 'y' give an infinite slope between points %d and %d",
                       i, i + 1);
    }
    if (c->x[0] > 0.0 || c->x[n - 1] < 0.0)
        return bad(d, cw, "field 'x' spans [%g, %g], which does not contain zero deflection",
                   c->x[0] / xs, c->x[n - 1] / xs);
    nm_curve_prepare(c);
    double ymax = 0.0;
    for (int i = 0; i < n; i++)
        ymax = fmax(ymax, fabs(c->y[i]));
    double y0 = nm_curve_eval(c, 0.0, NULL);
    if (fabs(y0) > 1e-9 + 1e-6 * ymax)
        return bad(d, cw, "field 'y' gives %g at zero deflection; the curve must pass through "
                   "(0, 0)", y0 / ys);
    return check_provenance(d, o, cw);
}

// joint damping: three translational and three rotational coefficients, >= 0
static nm_status parse_damping(const deck *d, const cJSON *o, const char *where, nm_joint *j)
{
    char dw[96];
    snprintf(dw, sizeof dw, "%s damping", where);
    if (!o)
        return bad(d, where, "missing field 'damping'");
    if (!cJSON_IsObject(o))
        return bad(d, where, "field 'damping' is %s, expected an object", kind(o));
    nm_status st;
    if ((st = get_vec3(d, o, "translational", dw, d->damp_trans, j->damping)) ||
        (st = get_vec3(d, o, "rotational", dw, d->damp_rot, j->damping + 3)))
        return st;
    for (int k = 0; k < 6; k++)
        if (j->damping[k] < 0.0)
            return bad(d, dw, "field '%s' component %d is negative", k < 3 ? "translational" :
                       "rotational", k % 3 + 1);
    return check_provenance(d, o, dw);
}

// one joint between chain neighbours; stored at its chain index
static nm_status parse_joint(deck *d, const cJSON *o, int idx, nm_model *m, int seen[NM_NJOINT])
{
    char where[64], name[16], lower[16], upper[16];
    snprintf(where, sizeof where, "joints[%d]", idx);
    if (!cJSON_IsObject(o))
        return bad(d, where, "is %s, expected an object", kind(o));
    nm_status st = get_str(d, o, "name", where, name, sizeof name);
    if (st)
        return st;
    int k = 0;
    while (k < NM_NJOINT && strcmp(JOINT_NAMES[k], name) != 0)
        k++;
    if (k == NM_NJOINT)
        return bad(d, where, "field 'name': unknown joint '%s' (expected C7-T1, C6-C7 ... C0-C1)",
                   name);
    snprintf(where, sizeof where, "joint '%s'", name);
    if (seen[k])
        return bad(d, where, "field 'name': joint '%s' appears twice", name);
    seen[k] = 1;
    if ((st = get_str(d, o, "lower", where, lower, sizeof lower)) ||
        (st = get_str(d, o, "upper", where, upper, sizeof upper)))
        return st;
    if (body_index(lower) < 0)
        return bad(d, where, "field 'lower': unknown body '%s'", lower);
    if (body_index(upper) < 0)
        return bad(d, where, "field 'upper': unknown body '%s'", upper);
    if (body_index(lower) != k)
        return bad(d, where, "field 'lower' is '%s', expected '%s'", lower, BODY_NAMES[k]);
    if (body_index(upper) != k + 1)
        return bad(d, where, "field 'upper' is '%s', expected '%s'", upper, BODY_NAMES[k + 1]);
    nm_joint *j = &m->joint[k];
    snprintf(j->name, sizeof j->name, "%s", JOINT_NAMES[k]);
    j->lower = k;
    j->upper = k + 1;
    double c[3], tilt_deg;
    if ((st = get_vec3(d, o, "centre", where, d->length, c)) ||
        (st = get_num(d, o, "tilt_deg", where, 1.0, &tilt_deg)))
        return st;
    if (fabs(tilt_deg) > 90.0)
        return bad(d, where, "field 'tilt_deg' is %g, expected a pitch within +/-90 deg", tilt_deg);
    j->tilt = tilt_deg * PI / 180.0;
    for (int i = 0; i < 3; i++) {
        j->centre_lower[i] = c[i] - m->body[j->lower].com0[i];
        j->centre_upper[i] = c[i] - m->body[j->upper].com0[i];
    }
    const cJSON *curves = item(o, "curves");
    if (!curves)
        return bad(d, where, "missing field 'curves'");
    if (!cJSON_IsObject(curves))
        return bad(d, where, "field 'curves' is %s, expected an object", kind(curves));
    for (int a = 0; a < 6; a++) {
        double xs = a < 3 ? d->length : d->angle, ys = a < 3 ? d->force : d->moment;
        if ((st = parse_curve(d, item(curves, CURVE_KEYS[a]), where, CURVE_KEYS[a], xs, ys,
                              &j->curve[a])))
            return st;
    }
    if ((st = parse_damping(d, item(o, "damping"), where, j)))
        return st;
    return check_provenance(d, o, where);
}

static nm_status parse_joints(deck *d, const cJSON *arr, nm_model *m)
{
    if (!arr)
        return bad(d, "deck", "missing field 'joints'");
    if (!cJSON_IsArray(arr))
        return bad(d, "deck", "field 'joints' is %s, expected an array", kind(arr));
    int seen[NM_NJOINT] = {0};
    int i = 0;
    for (const cJSON *o = arr->child; o; o = o->next, i++) {
        nm_status st = parse_joint(d, o, i, m, seen);
        if (st)
            return st;
    }
    for (int k = 0; k < NM_NJOINT; k++)
        if (!seen[k])
            return bad(d, "joints", "joint '%s' is missing", JOINT_NAMES[k]);
    return NM_OK;
}

/* ================================================================ ligaments */

// "C5-C6" -> the lower (C6) and upper (C5) chain indices; -1 if not a level
static int parse_level(const char *s, int *lower, int *upper)
{
    char a[8], b[8];
    const char *dash = strchr(s, '-');
    if (!dash || dash == s || (size_t)(dash - s) >= sizeof a || strlen(dash + 1) >= sizeof b)
        return -1;
    memcpy(a, s, (size_t)(dash - s));
    a[dash - s] = '\0';
    snprintf(b, sizeof b, "%s", dash + 1);
    if (strcmp(a, "head") == 0 || strcmp(b, "head") == 0)
        return -1;
    *upper = body_index(a);
    *lower = body_index(b);
    if (*upper < 0 || *lower < 0 || *upper <= *lower)
        return -1;
    return 0;
}

// the strain-law numbers of one ligament, checked
static nm_status parse_lig_law(const deck *d, const cJSON *o, const char *where, nm_ligament *l)
{
    nm_status st;
    if ((st = get_num(d, o, "l0", where, d->length, &l->l0)) ||
        (st = get_num(d, o, "area", where, d->area, &l->area)) ||
        (st = get_num(d, o, "e_toe", where, d->strain, &l->e_toe)) ||
        (st = get_num(d, o, "E_toe", where, d->modulus, &l->E_toe)) ||
        (st = get_num(d, o, "E_lin", where, d->modulus, &l->E_lin)) ||
        (st = get_num(d, o, "m_rate", where, 1.0, &l->m_rate)) ||
        (st = get_num(d, o, "damping", where, d->damp_lig, &l->damping)) ||
        (st = get_num(d, o, "e_trauma", where, d->strain, &l->e_trauma)) ||
        (st = get_num(d, o, "e_fail", where, d->strain, &l->e_fail)))
        return st;
    if (!(l->l0 > 0.0))
        return bad(d, where, "field 'l0' is %g %s, expected a positive rest length",
                   l->l0 / d->length, d->u_length);
    if (!(l->area > 0.0))
        return bad(d, where, "field 'area' is %g %s, expected a positive area", l->area / d->area,
                   d->u_area);
    if (!(l->E_toe > 0.0))
        return bad(d, where, "field 'E_toe' is %g %s, expected a positive modulus",
                   l->E_toe / d->modulus, d->u_modulus);
    if (!(l->E_lin > 0.0))
        return bad(d, where, "field 'E_lin' is %g %s, expected a positive modulus",
                   l->E_lin / d->modulus, d->u_modulus);
    if (!(l->e_toe > 0.0 && l->e_toe < 1.0))
        return bad(d, where, "field 'e_toe' is %g %s, expected a strain between 0 and %g %s",
                   l->e_toe / d->strain, d->u_strain, 1.0 / d->strain, d->u_strain);
    if (l->m_rate < 0.0)
        return bad(d, where, "field 'm_rate' is %g, expected a rate scaling >= 0", l->m_rate);
    if (l->damping < 0.0)
        return bad(d, where, "field 'damping' is negative");
    if (!(l->e_trauma > l->e_toe))
        return bad(d, where, "field 'e_trauma' is %g %s, expected more than e_toe %g %s",
                   l->e_trauma / d->strain, d->u_strain, l->e_toe / d->strain, d->u_strain);
    if (!(l->e_fail > l->e_trauma))
        return bad(d, where, "field 'e_fail' is %g %s, expected more than e_trauma %g %s",
                   l->e_fail / d->strain, d->u_strain, l->e_trauma / d->strain, d->u_strain);
    int have;
    l->v_ref = V_REF_DEFAULT;
    if ((st = get_num_opt(d, o, "v_ref", where, d->length, &l->v_ref, &have)))
        return st;
    if (have && !(l->v_ref > 0.0))
        return bad(d, where, "field 'v_ref' is %g %s/s, expected a positive speed",
                   l->v_ref / d->length, d->u_length);
    return NM_OK;
}

// the bodies of a ligament: they must be the two bodies its level spans
static nm_status parse_lig_bodies(const deck *d, const cJSON *o, const char *where,
                                  nm_ligament *l)
{
    char lower[16], upper[16];
    nm_status st;
    if ((st = get_str(d, o, "level", where, l->level, sizeof l->level)) ||
        (st = get_str(d, o, "lower", where, lower, sizeof lower)) ||
        (st = get_str(d, o, "upper", where, upper, sizeof upper)))
        return st;
    int lv_lo, lv_up;
    if (parse_level(l->level, &lv_lo, &lv_up) != 0)
        return bad(d, where, "field 'level' is '%s', expected an upper and a lower vertebra such "
                   "as 'C5-C6' or 'C0-C2'", l->level);
    l->body_a = body_index(lower);
    l->body_b = body_index(upper);
    if (l->body_a < 0)
        return bad(d, where, "field 'lower': unknown body '%s'", lower);
    if (l->body_b < 0)
        return bad(d, where, "field 'upper': unknown body '%s'", upper);
    if (l->body_a != lv_lo)
        return bad(d, where, "field 'lower' is '%s', but level %s attaches below to %s", lower,
                   l->level, BODY_NAMES[lv_lo]);
    if (l->body_b != lv_up)
        return bad(d, where, "field 'upper' is '%s', but level %s attaches above to %s", upper,
                   l->level, BODY_NAMES[lv_up]);
    return NM_OK;
}

// attachment points (world -> body frames) and the neutral strain against l0
static nm_status parse_lig_geometry(const deck *d, const cJSON *o, const char *where,
                                    const nm_model *m, nm_ligament *l)
{
    double a[3], b[3];
    nm_status st;
    if ((st = get_vec3(d, o, "a", where, d->length, a)) ||
        (st = get_vec3(d, o, "b", where, d->length, b)))
        return st;
    double len2 = 0.0;
    for (int i = 0; i < 3; i++) {
        l->pa[i] = a[i] - m->body[l->body_a].com0[i];
        l->pb[i] = b[i] - m->body[l->body_b].com0[i];
        len2 += (b[i] - a[i]) * (b[i] - a[i]);
    }
    double len = sqrt(len2);
    if (!(len > 1e-9))
        return bad(d, where, "fields 'a' and 'b' are the same point");
    double strain = (len - l->l0) / l->l0;
    double declared = 0.0;
    int have;
    if ((st = get_num_opt(d, o, "prestrain", where, d->strain, &declared, &have)))
        return st;
    if (have && fabs(declared - strain) > PRESTRAIN_TOL)
        return bad(d, where, "field 'prestrain' is %g %s but the attachment points give %g %s "
                   "(neutral length %g %s, l0 %g %s)", declared / d->strain, d->u_strain,
                   strain / d->strain, d->u_strain, len / d->length, d->u_length,
                   l->l0 / d->length, d->u_length);
    if (!have && fabs(strain) > NEUTRAL_STRAIN_MAX)
        return bad(d, where, "neutral length %g %s is %.1f %% from field 'l0' %g %s (limit %g %%); "
                   "move the attachment points or declare field 'prestrain'", len / d->length,
                   d->u_length, 100.0 * strain, l->l0 / d->length, d->u_length,
                   100.0 * NEUTRAL_STRAIN_MAX);
    l->prestrain = strain;
    return NM_OK;
}

// one ligament element
static nm_status parse_ligament(const deck *d, const cJSON *o, int idx, const nm_model *m,
                                nm_ligament *l)
{
    char where[64], type[16], side[4];
    snprintf(where, sizeof where, "ligaments[%d]", idx);
    if (!cJSON_IsObject(o))
        return bad(d, where, "is %s, expected an object", kind(o));
    nm_status st = get_str(d, o, "name", where, l->name, sizeof l->name);
    if (st)
        return st;
    snprintf(where, sizeof where, "ligament '%s'", l->name);
    for (int i = 0; i < idx; i++)
        if (strcmp(m->lig[i].name, l->name) == 0)
            return bad(d, where, "field 'name': ligament '%s' appears twice", l->name);
    if ((st = get_str(d, o, "type", where, type, sizeof type)))
        return st;
    int t = nm_ligament_type_from_name(type);
    if (t < 0)
        return bad(d, where, "field 'type': unknown ligament type '%s'", type);
    l->type = (nm_ligament_type)t;
    if ((st = get_str(d, o, "side", where, side, sizeof side)))
        return st;
    if (strcmp(side, "L") != 0 && strcmp(side, "R") != 0 && strcmp(side, "M") != 0)
        return bad(d, where, "field 'side' is '%s', expected L, R or M", side);
    l->side = side[0];
    if ((st = parse_lig_bodies(d, o, where, l)) || (st = parse_lig_law(d, o, where, l)) ||
        (st = parse_lig_geometry(d, o, where, m, l)))
        return st;
    return check_provenance(d, o, where);
}

static nm_status parse_ligaments(deck *d, const cJSON *arr, nm_model *m)
{
    if (!arr)
        return bad(d, "deck", "missing field 'ligaments'");
    if (!cJSON_IsArray(arr))
        return bad(d, "deck", "field 'ligaments' is %s, expected an array", kind(arr));
    int n = cJSON_GetArraySize(arr);
    if (n > LIG_MAX)
        return bad(d, "deck", "field 'ligaments' has %d elements, at most %d allowed", n, LIG_MAX);
    m->lig = nm_calloc((size_t)(n > 0 ? n : 1), sizeof *m->lig);
    if (!m->lig)
        return nm_error_set(d->err, NM_ERR_NOMEM, d->file, 0, "ligaments", "out of memory");
    int i = 0;
    for (const cJSON *o = arr->child; o; o = o->next, i++) {
        nm_status st = parse_ligament(d, o, i, m, &m->lig[i]);
        if (st)
            return st;
        m->nlig = i + 1;
    }
    return NM_OK;
}

/* ================================================================ the deck */

// the "sources" table: key -> citation string
static nm_status parse_sources(deck *d, const cJSON *src)
{
    if (!src)
        return bad(d, "deck", "missing field 'sources'");
    if (!cJSON_IsObject(src))
        return bad(d, "deck", "field 'sources' is %s, expected an object", kind(src));
    for (const cJSON *s = src->child; s; s = s->next)
        if (!cJSON_IsString(s) || !s->valuestring || !s->valuestring[0])
            return bad(d, "sources", "field '%s' is %s, expected a citation string", s->string,
                       cJSON_IsString(s) ? "empty" : kind(s));
    d->sources = src;
    return NM_OK;
}

// a point or vector given as an array or as {"value": array, "source": keys}
static nm_status parse_top_vec3(deck *d, const cJSON *root, const char *key, double scale,
                                double out[3])
{
    nm_status st = get_vec3(d, root, key, "deck", scale, out);
    if (st)
        return st;
    const cJSON *o = item(root, key);
    return cJSON_IsObject(o) ? check_provenance(d, o, key) : NM_OK;
}

// everything after JSON parsing but the muscle file: the deck object to the model
static nm_status build_model(deck *d, const cJSON *root, nm_model *m)
{
    nm_status st;
    if (!cJSON_IsObject(root))
        return bad(d, "deck", "the top level is %s, expected an object", kind(root));
    if ((st = get_str(d, root, "name", "deck", m->name, sizeof m->name)) ||
        (st = parse_units(d, item(root, "units"))) ||
        (st = parse_sources(d, item(root, "sources"))) ||
        (st = parse_bodies(d, item(root, "bodies"), m)) ||
        (st = parse_joints(d, item(root, "joints"), m)) ||
        (st = parse_ligaments(d, item(root, "ligaments"), m)))
        return st;
    double oc[3];
    if ((st = parse_top_vec3(d, root, "condyles", d->length, oc)) ||
        (st = parse_top_vec3(d, root, "gravity", 1.0, m->gravity)))
        return st;
    for (int i = 0; i < 3; i++)
        m->condyle_head[i] = oc[i] - m->body[NM_BODY_HEAD].com0[i];
    return NM_OK;
}

nm_status nm_model_parse(const char *json, size_t len, const char *name, nm_model **model,
                         nm_error *err)
{
    if (model)
        *model = NULL;
    if (!json || !model)
        return nm_error_set(err, NM_ERR_USAGE, name, 0, NULL, "no deck text or no model pointer");
    const char *file = name ? name : "";
    deck d = {.file = file, .err = err};
    const char *end = NULL;
    cJSON *root = json_parse(json, len, &end); /* cJSON_ParseWithLengthOpts's tree, faster */
    if (!root) {
        size_t off = end && end >= json && end <= json + len ? (size_t)(end - json) : 0;
        char near[24];
        size_t k = 0;
        for (size_t i = off; i < len && k + 1 < sizeof near && json[i] != '\n'; i++)
            near[k++] = (json[i] >= 32 && json[i] < 127) ? json[i] : '?';
        near[k] = '\0';
        return nm_error_set(err, NM_ERR_INPUT, file, nm_text_line(json, off, json + off), "deck",
                            "not valid JSON near '%s'", near);
    }
    nm_model *m = nm_calloc(1, sizeof *m);
    if (!m) {
        cJSON_Delete(root);
        return nm_error_set(err, NM_ERR_NOMEM, file, 0, NULL, "out of memory");
    }
    snprintf(m->path, sizeof m->path, "%s", file);
    nm_status st = build_model(&d, root, m);
    /* the muscle file last, read once the deck's tree is freed: its own tree then reuses that
       memory instead of faulting in fresh pages */
    cJSON *muscles = st ? NULL : cJSON_DetachItemFromObjectCaseSensitive(root, "muscles");
    cJSON_Delete(root);
    if (!st)
        st = nm_model_muscles(m, muscles, file, err); /* src/model/muscles.c */
    cJSON_Delete(muscles);
    if (st) {
        nm_model_free(m);
        return st;
    }
    nm_model_sha256_hex(json, len, m->sha256);
    *model = m;
    return NM_OK;
}

nm_status nm_model_load(const char *path, nm_model **model, nm_error *err)
{
    if (model)
        *model = NULL;
    if (!path || !model)
        return nm_error_set(err, NM_ERR_USAGE, path, 0, NULL, "no deck path or no model pointer");
    char *text = NULL;
    size_t len = 0;
    nm_status st = nm_read_file(path, DECK_MAX_BYTES, &text, &len, err);
    if (st)
        return st;
    st = nm_model_parse(text, len, path, model, err);
    free(text);
    return st;
}

void nm_model_free(nm_model *model)
{
    if (!model)
        return;
    free(model->lig);
    free(model->mus);
    free(model);
}
