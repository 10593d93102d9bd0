#include "rng.h"

#define GOLDEN_GAMMA 0x9E3779B97F4A7C15ull

/* splitmix64's output function: a bijection that spreads every input bit over the word. */
static uint64_t mix64(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

uint64_t phev_rng_hash(uint64_t seed, uint64_t a, uint64_t b) {
    /* Each word goes through its own mix before being folded in, so that (seed, a, b) and
     * permutations of it give unrelated hashes. */
    uint64_t h = mix64(seed + GOLDEN_GAMMA);
    h = mix64(h ^ mix64(a + 2 * GOLDEN_GAMMA));
    h = mix64(h ^ mix64(b + 3 * GOLDEN_GAMMA));
    return h;
}

phev_rng phev_rng_stream(uint64_t seed, uint64_t index, uint64_t attempt) {
    /* splitmix64 from the hash fills the xoshiro state, as its authors recommend; splitmix64
     * never yields four zero words, the one state xoshiro cannot leave. */
    uint64_t x = phev_rng_hash(seed, index, attempt);
    phev_rng r;
    for (int i = 0; i < 4; i++) {
        x += GOLDEN_GAMMA;
        r.s[i] = mix64(x);
    }
    return r;
}
