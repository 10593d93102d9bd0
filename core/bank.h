/* Markov drive-cycle banks (model.md section 12): N cycles generated from one seed cycle by the
 * walk of markov.h, each validated against the seed and reproducible from (bank seed, index).
 *
 * Cycle i is the walk on rng stream (seed, i, attempt) for the first attempt (0-based) whose
 * cycle passes validation; the bank keeps that attempt number per index, so it regenerates any
 * cycle directly and need not store samples. Determinism: the engine uses only +, -, *, / and
 * sqrt on doubles and the integer streams of rng.h, so identical inputs give bit-identical cycles
 * on any IEEE-754 machine, independent of time and thread count.
 *
 * Statistics of a trace (phev_cycle_stats), over its n - 1 one-second steps, a step "moving"
 * when either end is above standstill (PHEV_MARKOV_STANDSTILL_MS):
 *   mean_speed_kmh  distance / moving time (mean speed while driving)
 *   max_speed_kmh   highest sample
 *   rms_accel_ms2   root mean square of v_{k+1} - v_k over moving steps
 *   idle_fraction   share of steps that are not moving
 *   pke_ms2         positive kinetic energy per distance: the sum of the positive increments
 *                   v_{k+1}^2 - v_k^2 over the distance (the drive-cycle literature's PKE, no
 *                   factor 1/2), m/s^2; x 1000 gives (m/s)^2 per km
 *   freq_distance   total-variation distance (1/2 sum |p - q|, in [0, 1]) between the trace's and
 *                   the seed's frequency tables over the chain's (speed bin, acceleration bin)
 *                   cells, one count per step
 *
 * A generated cycle is accepted when its distance is within PHEV_BANK_DISTANCE_TOL_KM of the
 * target, it ends at rest, and every figure is within the tolerances (defaults below, relative to
 * the seed's figure unless marked absolute). */
#ifndef PHEV_BANK_H
#define PHEV_BANK_H

#include <stdint.h>

#include "cancel.h"
#include "cycle.h"
#include "error.h"
#include "markov.h"

#define PHEV_BANK_MAX_COUNT 10000
#define PHEV_BANK_MAX_TARGET_KM 1000.0
#define PHEV_BANK_MIN_SEED_MOVING_S 60
#define PHEV_BANK_DISTANCE_TOL_KM 0.5
#define PHEV_BANK_SEED_MAX 9007199254740991ull /* 2^53 - 1: exact as a JSON number */
#define PHEV_BANK_MAX_ATTEMPTS 1000
#define PHEV_BANK_NAME_MAX PHEV_CYCLE_NAME_MAX

/* Defaults of phev_bank_params_default(). */
#define PHEV_BANK_DEFAULT_COUNT 1000
#define PHEV_BANK_DEFAULT_TARGET_KM 161.0
#define PHEV_BANK_DEFAULT_SEED 1
#define PHEV_BANK_DEFAULT_ATTEMPTS 50
#define PHEV_BANK_TOL_MEAN_SPEED 0.15
#define PHEV_BANK_TOL_MAX_SPEED 0.15
#define PHEV_BANK_TOL_RMS_ACCEL 0.25
#define PHEV_BANK_TOL_IDLE_FRACTION 0.05 /* absolute */
#define PHEV_BANK_TOL_PKE 0.25
#define PHEV_BANK_TOL_FREQ_DISTANCE 0.30 /* absolute ceiling */

typedef struct {
    double mean_speed_kmh;
    double max_speed_kmh;
    double rms_accel_ms2;
    double idle_fraction;
    double pke_ms2;
    double freq_distance;
    double distance_km;
    double duration_s; /* n - 1 */
} phev_cycle_stats;

typedef struct {
    double mean_speed_rel;    /* |x / seed - 1| <= this */
    double max_speed_rel;     /* |x / seed - 1| <= this */
    double rms_accel_rel;     /* |x / seed - 1| <= this */
    double idle_fraction_abs; /* |x - seed| <= this */
    double pke_rel;           /* |x / seed - 1| <= this */
    double freq_distance_max; /* x <= this */
} phev_bank_tolerances;

typedef struct {
    phev_cycle seed_cycle; /* borrowed: the bank keeps its own copy (pauses dropped) */
    int count;             /* 1 .. PHEV_BANK_MAX_COUNT */
    double target_km;      /* (0, PHEV_BANK_MAX_TARGET_KM] */
    uint64_t seed;         /* 0 .. PHEV_BANK_SEED_MAX */
    double speed_bin_kmh;
    double accel_bin_ms2;
    int max_attempts; /* per index, 1 .. PHEV_BANK_MAX_ATTEMPTS */
    phev_bank_tolerances tol;
} phev_bank_params;

typedef struct {
    char name[PHEV_BANK_NAME_MAX]; /* "<seed name>-<target km>", e.g. "hwfet-161" */
    phev_bank_params params;       /* params.seed_cycle is owned by the bank */
    phev_markov chain;
    int *attempts;           /* per index, the accepted attempt (0-based) */
    phev_cycle_stats *stats; /* per index */
    phev_cycle_stats seed_stats;
    phev_cycle_stats mean_stats; /* mean over the bank of each figure */
    long rejections;             /* attempts rejected while generating (sum of attempts) */
} phev_bank;

/* Defaults (above) with no seed cycle. */
void phev_bank_params_default(phev_bank_params *p);

/* Generates and validates every cycle (hwfet-161: ~0.3 s at -O2). `out` must not hold `p`; on
 * error `out` is left empty (safe to free). Errors name "/seed_cycle", "/count", "/target_km"
 * (also when the walk cannot reach it in 24 h), "/seed", "/speed_bin_kmh", "/accel_bin_ms2",
 * "/max_attempts", or "/tolerances/<name>" when an index exhausts its attempts on that test. */
int phev_bank_generate(const phev_bank_params *p, phev_bank *out, phev_error *err);
/* The same, asking `cancel` before every attempt at a cycle (a cycle takes ~0.3 ms for
 * hwfet-161); when it asks to stop, fails with PHEV_CANCELLED_FIELD and `out` is left empty. */
int phev_bank_generate_until(const phev_bank_params *p, const phev_cancel *cancel, phev_bank *out,
                             phev_error *err);
/* Every check generate makes before walking (the parameters, the seed cycle, the chain it gives,
 * whether the target is reachable in 24 h), in bounded time (no cycle is walked): what can be
 * refused at once. The attempts' validation can only be known by generating. */
int phev_bank_check(const phev_bank_params *p, phev_error *err);
/* A bank from its definition: params plus the accepted attempt of each index (as stored by a
 * previous generate). The attempts are trusted, not re-validated; statistics are recomputed
 * (one walk per index, as long as a generate without rejections). */
int phev_bank_restore(const phev_bank_params *p, const int *attempts, int count, phev_bank *out,
                      phev_error *err);
/* Regenerates cycle `index` (0-based), named "<bank name>#<index>", no pauses; free it with
 * phev_cycle_free. Reads the bank only, so threads may share one bank. ~0.3 ms for hwfet-161. */
int phev_bank_cycle(const phev_bank *b, int index, phev_cycle *out, phev_error *err);
/* The cycle index of day `day` (1-based): a hash of (bank seed, day) modulo count; -1 for day < 1
 * or an empty bank. */
int phev_bank_index_for_day(const phev_bank *b, int day);
void phev_bank_free(phev_bank *b);

/* Presets, NULL-terminated: "hwfet-161" (HWFET seed, 1000 cycles, 161 km, seed 1, defaults). */
const char *const *phev_bank_preset_names(void);
int phev_bank_preset(const char *name, phev_bank *out, phev_error *err);
/* A preset's parameters, without generating it (its seed cycle is the caller's to free). */
int phev_bank_preset_params(const char *name, phev_bank_params *p, phev_error *err);

/* Figures of any 1 Hz trace, its freq_distance measured against the bank's seed. */
int phev_bank_trace_stats(const phev_bank *b, const double *speed_ms, int n, phev_cycle_stats *out,
                          phev_error *err);

#endif
