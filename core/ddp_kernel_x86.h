/* Helpers both x86 vector paths use, compiled for each path's target (KERNEL_ATTR). */
#ifndef KERNEL_ATTR
#error "define KERNEL_ATTR before including ddp_kernel_x86.h"
#endif

/* [the two doubles at base + a | the two at base + b] */
KERNEL_ATTR static inline __m256d pairs(const char *base, long long a, long long b) {
    return _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd((const double *)(base + a))),
                                _mm_loadu_pd((const double *)(base + b)), 1);
}
