/* The AVX-512 (F and DQ) path of ddp_kernel.h: 8 states per instruction. Table rows are read with
 * one 64-byte load per lane and transposed in registers (hardware gathers are several times slower
 * on the processors measured, README Performance). */
#include "ddp_kernel.h"

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>

#define KERNEL_ATTR __attribute__((target("avx512f,avx512dq")))
#define KERNEL_NAME phev_kernel_avx512
#define VW 8
#define VD __m512d
#define VM __mmask8
#define VI __m512i
#define M_NONE ((__mmask8)0)
#define M_OR(a, b) ((__mmask8)((a) | (b)))
#define M_ANY(m) ((m) != 0)
#define M_ALL(m) ((m) == 0xff)
#define V_SET1(x) _mm512_set1_pd(x)
#define V_LOAD(p) _mm512_load_pd(p)
#define V_STORE(p, v) _mm512_store_pd((p), (v))
#define V_ADD(a, b) _mm512_add_pd((a), (b))
#define V_SUB(a, b) _mm512_sub_pd((a), (b))
#define V_MUL(a, b) _mm512_mul_pd((a), (b))
#define V_DIV(a, b) _mm512_div_pd((a), (b))
#define V_SQRT(a) _mm512_sqrt_pd(a)
#define V_MIN(a, b) _mm512_min_pd((a), (b)) /* a < b ? a : b */
#define V_MAX(a, b) _mm512_max_pd((a), (b)) /* a > b ? a : b */
#define V_LT(a, b) _mm512_cmp_pd_mask((a), (b), _CMP_LT_OQ)
#define V_LE(a, b) _mm512_cmp_pd_mask((a), (b), _CMP_LE_OQ)
#define V_GT(a, b) _mm512_cmp_pd_mask((a), (b), _CMP_GT_OQ)
#define V_GE(a, b) _mm512_cmp_pd_mask((a), (b), _CMP_GE_OQ)
#define V_BLEND(m, a, b) _mm512_mask_blend_pd((m), (a), (b)) /* m ? b : a */
#define V_MASK_ADD(src, m, a, b) _mm512_mask_add_pd((src), (m), (a), (b))
#define V_TRUNC(t) _mm512_cvttpd_epi64(t)
#define V_FROM_INT(i) _mm512_cvtepi64_pd(i)
/* min(t, N - 1e-9) truncates to the row of t held in [0, N - 1e-9] wherever t >= 0 (below N the
 * two truncate alike), a negative t to a row <= 0, held at 0 as an integer: two short operations
 * instead of the compare and the blend on the way to the table. */
#define ROW_INDEX(unheld, held)                                                                    \
    _mm512_max_epi64(_mm512_cvttpd_epi64(V_MIN((unheld), V_SET1(PHEV_LUT_N - 1e-9))),              \
                     _mm512_setzero_si512())

#include "ddp_kernel_x86.h"
#define ROW_MIN(i) ((int)_mm512_reduce_min_epi64(i))
#define ROW_MAX(i) ((int)_mm512_reduce_max_epi64(i))

/* The lanes' byte offsets go through memory: 8 scalar loads are cheaper than extracting them
 * on the shuffle unit, which the row transposition needs. */
KERNEL_ATTR static inline void spill(__m512i o, long long *off) {
    _mm512_storeu_si512(off, o);
    __asm__("" : "+m"(*(long long(*)[8])off)); /* keep the compiler from extracting them */
}

/* Byte offsets index << shift of the 8 lanes. */
KERNEL_ATTR static inline void offsets(VI index, int shift, long long *off) {
    spill(_mm512_slli_epi64(index, (unsigned)shift), off);
}
#define OFFSETS(index, shift, off) offsets((index), (shift), (off))

/* Row offsets, the charging lanes moved to the charging table. */
KERNEL_ATTR static inline void row_offsets(VI index, VM dis, long long charge_rows,
                                           long long *off) {
    __m512i o = _mm512_slli_epi64(index, 6);
    spill(_mm512_mask_add_epi64(o, (__mmask8)~dis, o, _mm512_set1_epi64(charge_rows)), off);
}
#define ROW_OFFSETS(index, dis, charge_rows, off) row_offsets((index), (dis), (charge_rows), (off))

/* The transposition of 4-double groups g0..g3, each [lane q | lane q + 4]: column j of every
 * lane in c_j. */
#define TRANSPOSE4(g0, g1, g2, g3, c0, c1, c2, c3)                                                 \
    do {                                                                                           \
        const __m512i lo_ = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0);                            \
        const __m512i hi_ = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);                          \
        __m512d t0_ = _mm512_unpacklo_pd(g0, g1), t1_ = _mm512_unpackhi_pd(g0, g1);                \
        __m512d t2_ = _mm512_unpacklo_pd(g2, g3), t3_ = _mm512_unpackhi_pd(g2, g3);                \
        c0 = _mm512_permutex2var_pd(t0_, lo_, t2_);                                                \
        c1 = _mm512_permutex2var_pd(t1_, lo_, t3_);                                                \
        c2 = _mm512_permutex2var_pd(t0_, hi_, t2_);                                                \
        c3 = _mm512_permutex2var_pd(t1_, hi_, t3_);                                                \
    } while (0)

#define AT(base, off, q) ((const double *)((base) + (off)[q]))

/* Lanes q and q + 4's four fields interpolated in place, value + f * difference, fq holding
 * [f_q x 4 | f_q+4 x 4]. */
KERNEL_ATTR static inline __m512d lerp_pair(const char *base, const long long *off, int q,
                                            __m512d fq) {
    const double *a = AT(base, off, q), *b = AT(base, off, q + 4);
    __m512d value =
        _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_loadu_pd(a)), _mm256_loadu_pd(b), 1);
    __m512d diff = _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_loadu_pd(a + 4)),
                                      _mm256_loadu_pd(b + 4), 1);
    return _mm512_add_pd(value, _mm512_mul_pd(fq, diff));
}

/* value + f * difference of the four fields of each lane's row (f's lanes broadcast in
 * registers: through memory, their loads would wait for the store) */
KERNEL_ATTR static inline void lerp_row(const char *base, const long long *off, VD f, VD *em,
                                        VD *res, VD *x, VD *cal) {
    TRANSPOSE4(lerp_pair(base, off, 0, _mm512_permutex_pd(f, 0x00)),
               lerp_pair(base, off, 1, _mm512_permutex_pd(f, 0x55)),
               lerp_pair(base, off, 2, _mm512_permutex_pd(f, 0xaa)),
               lerp_pair(base, off, 3, _mm512_permutex_pd(f, 0xff)), *em, *res, *x, *cal);
}
#define LERP_ROW(base, off, f, em, res, x, cal)                                                    \
    lerp_row((base), (off), (f), (em), (res), (x), (cal))

/* [a[0..3] | b[0..3]] */
KERNEL_ATTR static inline __m512d halves(const double *a, const double *b) {
    return _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_loadu_pd(a)), _mm256_loadu_pd(b), 1);
}

KERNEL_ATTR static inline void lerp_limits(const char *base, const long long *off, VD f,
                                           VD *dis_max, VD *chg_min) {
    __m512d v0, v1, d0, d1;
    TRANSPOSE4(halves(AT(base, off, 0), AT(base, off, 4)),
               halves(AT(base, off, 1), AT(base, off, 5)),
               halves(AT(base, off, 2), AT(base, off, 6)),
               halves(AT(base, off, 3), AT(base, off, 7)), v0, v1, d0, d1);
    *dis_max = V_ADD(v0, V_MUL(f, d0));
    *chg_min = V_ADD(v1, V_MUL(f, d1));
}
#define LERP_LIMITS(base, off, f, dis_max, chg_min)                                                \
    lerp_limits((base), (off), (f), (dis_max), (chg_min))

/* value + g * difference of each lane's rate entry. Usually (one power, close currents) every
 * lane's entry lies within 8 of lane 0's: then two in-register permutes of the 16 entries around
 * it; otherwise one pair per lane. */
KERNEL_ATTR static inline void lerp_rate(const phev_kernel_tables *t, VI k, VD g, VD *out) {
    long long k0 = _mm_cvtsi128_si64(_mm512_castsi512_si128(k));
    __m512i at = _mm512_sub_epi64(k, _mm512_set1_epi64(k0 - 8)); /* 0..15 when within 8 */
    if (!_mm512_cmpge_epu64_mask(at, _mm512_set1_epi64(16))) {
        const double *v = t->rate_v + k0, *d = t->rate_d + k0; /* entries k0 - 8 .. k0 + 7 */
        __m512d value = _mm512_permutex2var_pd(_mm512_loadu_pd(v), at, _mm512_loadu_pd(v + 8));
        __m512d diff = _mm512_permutex2var_pd(_mm512_loadu_pd(d), at, _mm512_loadu_pd(d + 8));
        *out = V_ADD(value, V_MUL(g, diff));
        return;
    }
    long long off[8];
    const char *base = (const char *)t->rate;
    offsets(k, 4, off);
    const __m512i even = _mm512_set_epi64(14, 12, 10, 8, 6, 4, 2, 0);
    const __m512i odd = _mm512_set_epi64(15, 13, 11, 9, 7, 5, 3, 1);
    __m512d z0 = _mm512_insertf64x4(_mm512_castpd256_pd512(pairs(base, off[0], off[1])),
                                    pairs(base, off[2], off[3]), 1);
    __m512d z1 = _mm512_insertf64x4(_mm512_castpd256_pd512(pairs(base, off[4], off[5])),
                                    pairs(base, off[6], off[7]), 1);
    __m512d value = _mm512_permutex2var_pd(z0, even, z1),
            diff = _mm512_permutex2var_pd(z0, odd, z1);
    *out = V_ADD(value, V_MUL(g, diff));
}
#define LERP_RATE(t, k, g, out) lerp_rate((t), (k), (g), (out))

#include "ddp_kernel_simd.h"

#else
typedef int phev_no_avx512; /* the path is compiled for x86-64 only (ddp_kernel.c) */
#endif
