/* Deterministic pseudo-random streams for the Markov drive-cycle banks (model.md section 12).
 *
 * xoshiro256** seeded through splitmix64. A stream is named by (seed, index, attempt) and derived
 * by hashing those three words, so any cycle of a bank can be regenerated on its own, in any
 * order, on any thread count. There is no global state: a stream is a plain value. */
#ifndef PHEV_RNG_H
#define PHEV_RNG_H

#include <stdint.h>

typedef struct {
    uint64_t s[4];
} phev_rng;

/* A well-mixed 64-bit hash of three words (splitmix64 finaliser chained over them). */
uint64_t phev_rng_hash(uint64_t seed, uint64_t a, uint64_t b);

/* The stream named by (seed, index, attempt). */
phev_rng phev_rng_stream(uint64_t seed, uint64_t index, uint64_t attempt);

static inline uint64_t phev_rng_rotl(uint64_t x, int k) {
    return (x << k) | (x >> (64 - k));
}

static inline uint64_t phev_rng_next(phev_rng *r) {
    uint64_t *s = r->s;
    const uint64_t result = phev_rng_rotl(s[1] * 5, 7) * 9;
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = phev_rng_rotl(s[3], 45);
    return result;
}

/* Uniform in [0, 1) with 53 random bits. */
static inline double phev_rng_uniform(phev_rng *r) {
    return (double)(phev_rng_next(r) >> 11) * 0x1.0p-53;
}

/* Uniform integer in [0, n) for 1 <= n < 2^31, by multiplying the top 32 bits by n (no division;
 * the bias, below n / 2^32, is immaterial for the weights drawn here). */
static inline int phev_rng_below(phev_rng *r, int n) {
    return (int)(((phev_rng_next(r) >> 32) * (uint64_t)n) >> 32);
}

#endif
