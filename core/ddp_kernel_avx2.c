/* The AVX2 path of ddp_kernel.h: 4 states per instruction. Each lane's row is interpolated in
 * place (value + f * difference, four fields at once) and the four results transposed. */
#include "ddp_kernel.h"

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>

#define KERNEL_ATTR __attribute__((target("avx2")))
#define KERNEL_NAME phev_kernel_avx2
#define VW 4
#define VD __m256d
#define VM __m256d
#define VI __m128i
#define M_NONE _mm256_setzero_pd()
#define M_OR(a, b) _mm256_or_pd((a), (b))
#define M_ANY(m) (_mm256_movemask_pd(m) != 0)
#define M_ALL(m) (_mm256_movemask_pd(m) == 0xf)
#define V_SET1(x) _mm256_set1_pd(x)
#define V_LOAD(p) _mm256_load_pd(p)
#define V_STORE(p, v) _mm256_store_pd((p), (v))
#define V_ADD(a, b) _mm256_add_pd((a), (b))
#define V_SUB(a, b) _mm256_sub_pd((a), (b))
#define V_MUL(a, b) _mm256_mul_pd((a), (b))
#define V_DIV(a, b) _mm256_div_pd((a), (b))
#define V_SQRT(a) _mm256_sqrt_pd(a)
#define V_MIN(a, b) _mm256_min_pd((a), (b)) /* a < b ? a : b */
#define V_MAX(a, b) _mm256_max_pd((a), (b)) /* a > b ? a : b */
#define V_LT(a, b) _mm256_cmp_pd((a), (b), _CMP_LT_OQ)
#define V_LE(a, b) _mm256_cmp_pd((a), (b), _CMP_LE_OQ)
#define V_GT(a, b) _mm256_cmp_pd((a), (b), _CMP_GT_OQ)
#define V_GE(a, b) _mm256_cmp_pd((a), (b), _CMP_GE_OQ)
#define V_BLEND(m, a, b) _mm256_blendv_pd((a), (b), (m)) /* m ? b : a */
#define V_MASK_ADD(src, m, a, b) _mm256_blendv_pd((src), _mm256_add_pd((a), (b)), (m))
#define V_TRUNC(t) _mm256_cvttpd_epi32(t)
#define V_FROM_INT(i) _mm256_cvtepi32_pd(i)

#include "ddp_kernel_x86.h"

/* smallest and largest of the 4 row indices */
KERNEL_ATTR static inline int row_min(__m128i i) {
    i = _mm_min_epi32(i, _mm_shuffle_epi32(i, 0x4e));
    return _mm_cvtsi128_si32(_mm_min_epi32(i, _mm_shuffle_epi32(i, 0xb1)));
}

KERNEL_ATTR static inline int row_max(__m128i i) {
    i = _mm_max_epi32(i, _mm_shuffle_epi32(i, 0x4e));
    return _mm_cvtsi128_si32(_mm_max_epi32(i, _mm_shuffle_epi32(i, 0xb1)));
}
#define ROW_MIN(i) row_min(i)
#define ROW_MAX(i) row_max(i)

KERNEL_ATTR static inline void offsets(VI index, int shift, long long *off) {
    __m256i o = _mm256_sll_epi64(_mm256_cvtepi32_epi64(index), _mm_cvtsi32_si128(shift));
    _mm256_storeu_si256((__m256i *)off, o);
}
#define OFFSETS(index, shift, off) offsets((index), (shift), (off))

KERNEL_ATTR static inline void row_offsets(VI index, VM dis, long long charge_rows,
                                           long long *off) {
    __m256i o = _mm256_slli_epi64(_mm256_cvtepi32_epi64(index), 6);
    __m256i move = _mm256_andnot_si256(_mm256_castpd_si256(dis), _mm256_set1_epi64x(charge_rows));
    _mm256_storeu_si256((__m256i *)off, _mm256_add_epi64(o, move));
}
#define ROW_OFFSETS(index, dis, charge_rows, off) row_offsets((index), (dis), (charge_rows), (off))

/* Columns of the 4 x 4 block whose rows are r[0..3]. */
KERNEL_ATTR static inline void transpose4(const __m256d *r, __m256d *c) {
    __m256d a = _mm256_unpacklo_pd(r[0], r[1]), b = _mm256_unpackhi_pd(r[0], r[1]);
    __m256d e = _mm256_unpacklo_pd(r[2], r[3]), d = _mm256_unpackhi_pd(r[2], r[3]);
    c[0] = _mm256_permute2f128_pd(a, e, 0x20);
    c[1] = _mm256_permute2f128_pd(b, d, 0x20);
    c[2] = _mm256_permute2f128_pd(a, e, 0x31);
    c[3] = _mm256_permute2f128_pd(b, d, 0x31);
}

KERNEL_ATTR static inline void lerp_row(const char *base, const long long *off, VD f, VD *em,
                                        VD *res, VD *x, VD *cal) {
    _Alignas(32) double fs[4];
    __m256d r[4], c[4];
    _mm256_store_pd(fs, f);
    for (int q = 0; q < 4; q++) {
        const double *row = (const double *)(base + off[q]);
        r[q] = V_ADD(_mm256_loadu_pd(row),
                     V_MUL(_mm256_broadcast_sd(&fs[q]), _mm256_loadu_pd(row + 4)));
    }
    transpose4(r, c);
    *em = c[PHEV_KROW_EM];
    *res = c[PHEV_KROW_R];
    *x = c[PHEV_KROW_X];
    *cal = c[PHEV_KROW_CAL];
}
#define LERP_ROW(base, off, f, em, res, x, cal)                                                    \
    lerp_row((base), (off), (f), (em), (res), (x), (cal))

KERNEL_ATTR static inline void lerp_limits(const char *base, const long long *off, VD f,
                                           VD *dis_max, VD *chg_min) {
    __m256d r[4], c[4];
    for (int q = 0; q < 4; q++) r[q] = _mm256_loadu_pd((const double *)(base + off[q]));
    transpose4(r, c);
    *dis_max = V_ADD(c[0], V_MUL(f, c[2]));
    *chg_min = V_ADD(c[1], V_MUL(f, c[3]));
}
#define LERP_LIMITS(base, off, f, dis_max, chg_min)                                                \
    lerp_limits((base), (off), (f), (dis_max), (chg_min))

KERNEL_ATTR static inline void lerp_rate(const phev_kernel_tables *t, VI k, VD g, VD *out) {
    long long off[4];
    const char *base = (const char *)t->rate;
    offsets(k, 4, off);
    __m256d lo = pairs(base, off[0], off[2]), hi = pairs(base, off[1], off[3]);
    *out = V_ADD(_mm256_unpacklo_pd(lo, hi), V_MUL(g, _mm256_unpackhi_pd(lo, hi)));
}
#define LERP_RATE(t, k, g, out) lerp_rate((t), (k), (g), (out))

#include "ddp_kernel_simd.h"

#else
typedef int phev_no_avx2; /* the path is compiled for x86-64 only (ddp_kernel.c) */
#endif
