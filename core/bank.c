#include "bank.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MS_TO_KMH 3.6
#define DAY_STREAM_TAG 0x6461792D7069636Bull /* keeps day picks apart from cycle streams */

void phev_bank_params_default(phev_bank_params *p) {
    memset(p, 0, sizeof *p);
    p->count = PHEV_BANK_DEFAULT_COUNT;
    p->target_km = PHEV_BANK_DEFAULT_TARGET_KM;
    p->seed = PHEV_BANK_DEFAULT_SEED;
    p->speed_bin_kmh = PHEV_MARKOV_SPEED_BIN_KMH;
    p->accel_bin_ms2 = PHEV_MARKOV_ACCEL_BIN_MS2;
    p->max_attempts = PHEV_BANK_DEFAULT_ATTEMPTS;
    p->tol = (phev_bank_tolerances){
        .mean_speed_rel = PHEV_BANK_TOL_MEAN_SPEED,
        .max_speed_rel = PHEV_BANK_TOL_MAX_SPEED,
        .rms_accel_rel = PHEV_BANK_TOL_RMS_ACCEL,
        .idle_fraction_abs = PHEV_BANK_TOL_IDLE_FRACTION,
        .pke_rel = PHEV_BANK_TOL_PKE,
        .freq_distance_max = PHEV_BANK_TOL_FREQ_DISTANCE,
    };
}

static int moving_steps(const phev_cycle *c) {
    int moving = 0;
    for (int k = 0; k + 1 < c->n; k++)
        moving += c->speed_ms[k] >= PHEV_MARKOV_STANDSTILL_MS ||
                  c->speed_ms[k + 1] >= PHEV_MARKOV_STANDSTILL_MS;
    return moving;
}

static int check_tolerance(double x, const char *field, phev_error *err) {
    if (!(isfinite(x) && x >= 0.0))
        return phev_fail(err, field, "a tolerance must be a finite number >= 0");
    return 0;
}

static int check_params(const phev_bank_params *p, phev_error *err) {
    const phev_cycle *c = &p->seed_cycle;
    if (!c->speed_ms || c->n < 2)
        return phev_fail(err, "/seed_cycle", "the seed cycle has no samples");
    int moving = moving_steps(c);
    if (moving < PHEV_BANK_MIN_SEED_MOVING_S)
        return phev_fail(err, "/seed_cycle",
                         "the seed cycle drives %d s; at least %d s are needed to estimate "
                         "transitions",
                         moving, PHEV_BANK_MIN_SEED_MOVING_S);
    if (p->count < 1 || p->count > PHEV_BANK_MAX_COUNT)
        return phev_fail(err, "/count", "a bank holds 1 to %d cycles, got %d", PHEV_BANK_MAX_COUNT,
                         p->count);
    if (!(isfinite(p->target_km) && p->target_km > 0.0 && p->target_km <= PHEV_BANK_MAX_TARGET_KM))
        return phev_fail(err, "/target_km", "the target distance must be in (0, %g] km, got %g",
                         PHEV_BANK_MAX_TARGET_KM, p->target_km);
    if (p->seed > PHEV_BANK_SEED_MAX)
        return phev_fail(err, "/seed", "the seed must be in [0, 2^53 - 1]");
    if (p->max_attempts < 1 || p->max_attempts > PHEV_BANK_MAX_ATTEMPTS)
        return phev_fail(err, "/max_attempts", "attempts per cycle must be in [1, %d], got %d",
                         PHEV_BANK_MAX_ATTEMPTS, p->max_attempts);
    const phev_bank_tolerances *t = &p->tol;
    if (check_tolerance(t->mean_speed_rel, "/tolerances/mean_speed_rel", err) ||
        check_tolerance(t->max_speed_rel, "/tolerances/max_speed_rel", err) ||
        check_tolerance(t->rms_accel_rel, "/tolerances/rms_accel_rel", err) ||
        check_tolerance(t->idle_fraction_abs, "/tolerances/idle_fraction_abs", err) ||
        check_tolerance(t->pke_rel, "/tolerances/pke_rel", err) ||
        check_tolerance(t->freq_distance_max, "/tolerances/freq_distance_max", err))
        return -1;
    return 0;
}

/* The speed nearest v whose km/h form converts back to it exactly through phev_cycle_from_kmh.
 * A bank stores its seed in km/h (JSON), so it works on such speeds to come back bit-identical
 * from a file. The iteration moves by an ulp or two and settles within a few rounds. */
static int exact_kmh(double v_ms, double *kmh) {
    for (int round = 0; round < 64; round++) {
        double k = v_ms * MS_TO_KMH;
        double back = k * (1.0 / 3.6);
        if (back == v_ms) {
            *kmh = k;
            return 0;
        }
        v_ms = back;
    }
    return -1;
}

/* The bank's own copy of the seed: km/h-exact speeds, no pauses (the trace alone is modelled). */
static int canonical_seed(const phev_cycle *src, phev_cycle *out, phev_error *err) {
    double *kmh = malloc((size_t)src->n * sizeof *kmh);
    if (!kmh) return phev_fail(err, "/seed_cycle", "out of memory");
    for (int k = 0; k < src->n; k++) {
        if (!(isfinite(src->speed_ms[k]) && src->speed_ms[k] >= 0.0) ||
            exact_kmh(src->speed_ms[k], &kmh[k])) {
            free(kmh);
            return phev_fail(err, "/seed_cycle", "speed at t = %d s is not a valid speed", k);
        }
    }
    int rc = phev_cycle_from_kmh(kmh, src->n, src->name, "/seed_cycle", out, err);
    free(kmh);
    return rc;
}

static double seed_distance_per_step(const phev_cycle *c) {
    return phev_cycle_distance_m(c) / (c->n - 1);
}

/* Everything generate and restore share: checked params, seed copy, chain, arrays, seed stats. */
static int bank_init(const phev_bank_params *p, phev_bank *b, phev_error *err) {
    memset(b, 0, sizeof *b);
    if (check_params(p, err)) return -1;
    b->params = *p;
    memset(&b->params.seed_cycle, 0, sizeof b->params.seed_cycle);
    if (canonical_seed(&p->seed_cycle, &b->params.seed_cycle, err)) return -1;
    const phev_cycle *seed = &b->params.seed_cycle;
    double reach_km = seed_distance_per_step(seed) * (PHEV_CYCLE_MAX_SAMPLES - 1) / 1000.0;
    if (p->target_km > reach_km) {
        phev_bank_free(b);
        return phev_fail(err, "/target_km",
                         "%g km is unreachable from '%s': at its average speed of %.1f km/h, "
                         "24 h of driving covers %.0f km",
                         p->target_km, seed->name, reach_km / 24.0, reach_km);
    }
    if (phev_markov_estimate(seed, p->speed_bin_kmh, p->accel_bin_ms2, &b->chain, err)) {
        phev_bank_free(b);
        return -1;
    }
    if (snprintf(b->name, sizeof b->name, "%s-%g", seed->name, p->target_km) < 0) b->name[0] = '\0';
    b->attempts = calloc((size_t)p->count, sizeof *b->attempts);
    b->stats = calloc((size_t)p->count, sizeof *b->stats);
    if (!b->attempts || !b->stats ||
        phev_bank_trace_stats(b, seed->speed_ms, seed->n, &b->seed_stats, err)) {
        phev_bank_free(b);
        return phev_fail(err, "/count", "out of memory for %d cycles", p->count);
    }
    return 0;
}

void phev_bank_free(phev_bank *b) {
    if (!b) return;
    phev_cycle_free(&b->params.seed_cycle);
    phev_markov_free(&b->chain);
    free(b->attempts);
    free(b->stats);
    memset(b, 0, sizeof *b);
}

/* Figures of a trace; `hist` is scratch for one count per chain state. */
static void stats_with(const phev_bank *b, const double *v, int n, int *hist,
                       phev_cycle_stats *out) {
    const int steps = n - 1;
    double distance = 0.0, sum_a2 = 0.0, pke = 0.0, vmax = 0.0;
    int moving = 0;
    for (int k = 0; k < n; k++) vmax = fmax(vmax, v[k]);
    for (int k = 0; k < steps; k++) {
        distance += 0.5 * (v[k] + v[k + 1]); /* as phev_cycle_distance_m, to the last bit */
        if (v[k] < PHEV_MARKOV_STANDSTILL_MS && v[k + 1] < PHEV_MARKOV_STANDSTILL_MS) continue;
        double a = v[k + 1] - v[k];
        double rise = v[k + 1] * v[k + 1] - v[k] * v[k];
        moving++;
        sum_a2 += a * a;
        if (rise > 0.0) pke += rise;
    }
    const phev_markov *m = &b->chain;
    const int seed_steps = b->params.seed_cycle.n - 1;
    int outside = phev_markov_histogram(m, v, n, hist);
    double tv = steps > 0 ? (double)outside / steps : 0.0;
    for (int s = 0; s < m->n_states; s++)
        tv += fabs((steps > 0 ? (double)hist[s] / steps : 0.0) - (double)m->visits[s] / seed_steps);
    *out = (phev_cycle_stats){
        .mean_speed_kmh = moving ? distance / moving * MS_TO_KMH : 0.0,
        .max_speed_kmh = vmax * MS_TO_KMH,
        .rms_accel_ms2 = moving ? sqrt(sum_a2 / moving) : 0.0,
        .idle_fraction = steps > 0 ? 1.0 - (double)moving / steps : 0.0,
        .pke_ms2 = distance > 0.0 ? pke / distance : 0.0,
        .freq_distance = 0.5 * tv,
        .distance_km = distance / 1000.0,
        .duration_s = steps,
    };
}

int phev_bank_trace_stats(const phev_bank *b, const double *speed_ms, int n, phev_cycle_stats *out,
                          phev_error *err) {
    if (n < 1) return phev_fail(err, "/cycle", "a trace needs samples");
    int *hist = malloc((size_t)(b->chain.n_states > 0 ? b->chain.n_states : 1) * sizeof *hist);
    if (!hist) return phev_fail(err, "/cycle", "out of memory");
    stats_with(b, speed_ms, n, hist, out);
    free(hist);
    return 0;
}

static int outside_rel(double x, double seed, double tol) {
    return !(fabs(x - seed) <= tol * seed);
}

/* NULL when the cycle passes, else the params field of the first failed test. */
static const char *rejection(const phev_bank *b, const double *v, int n,
                             const phev_cycle_stats *s) {
    const phev_cycle_stats *seed = &b->seed_stats;
    const phev_bank_tolerances *t = &b->params.tol;
    if (n < 2 || v[n - 1] != 0.0 ||
        !(fabs(s->distance_km - b->params.target_km) <= PHEV_BANK_DISTANCE_TOL_KM))
        return "/target_km";
    if (outside_rel(s->mean_speed_kmh, seed->mean_speed_kmh, t->mean_speed_rel))
        return "/tolerances/mean_speed_rel";
    if (outside_rel(s->max_speed_kmh, seed->max_speed_kmh, t->max_speed_rel))
        return "/tolerances/max_speed_rel";
    if (outside_rel(s->rms_accel_ms2, seed->rms_accel_ms2, t->rms_accel_rel))
        return "/tolerances/rms_accel_rel";
    if (!(fabs(s->idle_fraction - seed->idle_fraction) <= t->idle_fraction_abs))
        return "/tolerances/idle_fraction_abs";
    if (outside_rel(s->pke_ms2, seed->pke_ms2, t->pke_rel)) return "/tolerances/pke_rel";
    if (!(s->freq_distance <= t->freq_distance_max)) return "/tolerances/freq_distance_max";
    return NULL;
}

/* Walks cycle (index, attempt) into buf (PHEV_CYCLE_MAX_SAMPLES); the sample count or -1. */
static int walk(const phev_bank *b, int index, int attempt, double *buf) {
    phev_rng rng = phev_rng_stream(b->params.seed, (uint64_t)index, (uint64_t)attempt);
    return phev_markov_walk(&b->chain, &rng, b->params.target_km * 1000.0, buf,
                            PHEV_CYCLE_MAX_SAMPLES);
}

static void mean_stats(phev_bank *b) {
    const int count = b->params.count;
    phev_cycle_stats sum = {0};
    for (int i = 0; i < count; i++) {
        const phev_cycle_stats *s = &b->stats[i];
        sum.mean_speed_kmh += s->mean_speed_kmh;
        sum.max_speed_kmh += s->max_speed_kmh;
        sum.rms_accel_ms2 += s->rms_accel_ms2;
        sum.idle_fraction += s->idle_fraction;
        sum.pke_ms2 += s->pke_ms2;
        sum.freq_distance += s->freq_distance;
        sum.distance_km += s->distance_km;
        sum.duration_s += s->duration_s;
    }
    b->mean_stats = (phev_cycle_stats){
        .mean_speed_kmh = sum.mean_speed_kmh / count,
        .max_speed_kmh = sum.max_speed_kmh / count,
        .rms_accel_ms2 = sum.rms_accel_ms2 / count,
        .idle_fraction = sum.idle_fraction / count,
        .pke_ms2 = sum.pke_ms2 / count,
        .freq_distance = sum.freq_distance / count,
        .distance_km = sum.distance_km / count,
        .duration_s = sum.duration_s / count,
    };
}

typedef struct {
    double *buf;
    int *hist;
} scratch;

static int scratch_alloc(scratch *s, const phev_bank *b, phev_error *err) {
    s->buf = malloc((size_t)PHEV_CYCLE_MAX_SAMPLES * sizeof *s->buf);
    s->hist = malloc((size_t)b->chain.n_states * sizeof *s->hist);
    if (s->buf && s->hist) return 0;
    free(s->buf);
    free(s->hist);
    return phev_fail(err, "/count", "out of memory");
}

static void scratch_free(scratch *s) {
    free(s->buf);
    free(s->hist);
}

/* Finds the first attempt of `index` that passes; -1 with err naming the last failed test, or
 * PHEV_CANCELLED_FIELD when `cancel` asked to stop before an attempt. */
static int accept_cycle(phev_bank *b, int index, scratch *s, const phev_cancel *cancel,
                        phev_error *err) {
    const char *why = NULL;
    for (int attempt = 0; attempt < b->params.max_attempts; attempt++) {
        if (phev_cancel_requested(cancel))
            return phev_fail(err, PHEV_CANCELLED_FIELD, "stopped at cycle %d", index);
        int n = walk(b, index, attempt, s->buf);
        phev_cycle_stats st = {0};
        if (n > 0) stats_with(b, s->buf, n, s->hist, &st);
        why = n > 0 ? rejection(b, s->buf, n, &st) : "/target_km";
        if (!why) {
            b->attempts[index] = attempt;
            b->stats[index] = st;
            return 0;
        }
        b->rejections++;
    }
    return phev_fail(err, why,
                     "cycle %d: none of %d attempts passed validation against the seed cycle "
                     "'%s' (the last failed %s)",
                     index, b->params.max_attempts, b->params.seed_cycle.name, why);
}

int phev_bank_check(const phev_bank_params *p, phev_error *err) {
    phev_bank b;
    if (bank_init(p, &b, err)) return -1;
    phev_bank_free(&b);
    return 0;
}

int phev_bank_generate(const phev_bank_params *p, phev_bank *out, phev_error *err) {
    return phev_bank_generate_until(p, NULL, out, err);
}

/* The empty bank of p and the scratch its cycles are drawn in; on failure nothing is left. */
static int bank_begin(const phev_bank_params *p, phev_bank *out, scratch *s, phev_error *err) {
    if (bank_init(p, out, err)) return -1;
    if (scratch_alloc(s, out, err)) {
        phev_bank_free(out);
        return -1;
    }
    return 0;
}

/* Frees the scratch; on failure (rc != 0) the bank too, else its mean statistics. */
static int bank_end(phev_bank *out, scratch *s, int rc) {
    scratch_free(s);
    if (rc) {
        phev_bank_free(out);
        return -1;
    }
    mean_stats(out);
    return 0;
}

int phev_bank_generate_until(const phev_bank_params *p, const phev_cancel *cancel, phev_bank *out,
                             phev_error *err) {
    scratch s;
    if (bank_begin(p, out, &s, err)) return -1;
    int rc = 0;
    for (int i = 0; i < p->count && !rc; i++) rc = accept_cycle(out, i, &s, cancel, err);
    return bank_end(out, &s, rc);
}

int phev_bank_restore(const phev_bank_params *p, const int *attempts, int count, phev_bank *out,
                      phev_error *err) {
    if (count != p->count) {
        memset(out, 0, sizeof *out);
        return phev_fail(err, "/attempts", "%d attempts given for a bank of %d cycles", count,
                         p->count);
    }
    scratch s;
    if (bank_begin(p, out, &s, err)) return -1;
    int rc = 0;
    for (int i = 0; i < count && !rc; i++) {
        char field[32];
        snprintf(field, sizeof field, "/attempts/%d", i);
        if (attempts[i] < 0 || attempts[i] >= p->max_attempts) {
            rc = phev_fail(err, field, "attempt %d is outside [0, max_attempts)", attempts[i]);
            break;
        }
        int n = walk(out, i, attempts[i], s.buf);
        if (n < 0) {
            rc = phev_fail(err, field, "attempt %d of cycle %d does not reach the target",
                           attempts[i], i);
            break;
        }
        out->attempts[i] = attempts[i];
        out->rejections += attempts[i];
        stats_with(out, s.buf, n, s.hist, &out->stats[i]);
    }
    return bank_end(out, &s, rc);
}

int phev_bank_cycle(const phev_bank *b, int index, phev_cycle *out, phev_error *err) {
    memset(out, 0, sizeof *out);
    if (!b->attempts || index < 0 || index >= b->params.count)
        return phev_fail(err, "/index", "cycle index %d is outside the bank (0 .. %d)", index,
                         b->params.count - 1);
    double *buf = malloc((size_t)PHEV_CYCLE_MAX_SAMPLES * sizeof *buf);
    if (!buf) return phev_fail(err, "/index", "out of memory");
    int n = walk(b, index, b->attempts[index], buf);
    if (n < 2) {
        free(buf);
        return phev_fail(err, "/index", "cycle %d does not regenerate", index);
    }
    double *fit = realloc(buf, (size_t)n * sizeof *fit);
    out->speed_ms = fit ? fit : buf;
    out->n = n;
    if (snprintf(out->name, sizeof out->name, "%s#%d", b->name, index) < 0) out->name[0] = '\0';
    return 0;
}

int phev_bank_index_for_day(const phev_bank *b, int day) {
    if (day < 1 || !b->attempts || b->params.count < 1) return -1;
    uint64_t h = phev_rng_hash(b->params.seed, DAY_STREAM_TAG, (uint64_t)day);
    return (int)(h % (uint64_t)b->params.count);
}

static const char *const preset_names[] = {"hwfet-161", NULL};

const char *const *phev_bank_preset_names(void) {
    return preset_names;
}

int phev_bank_preset_params(const char *name, phev_bank_params *p, phev_error *err) {
    phev_bank_params_default(p);
    if (!name || strcmp(name, "hwfet-161"))
        return phev_fail(err, "/bank", "unknown bank preset '%s' (known: hwfet-161)",
                         name ? name : "");
    return phev_cycle_builtin("hwfet", &p->seed_cycle, err);
}

int phev_bank_preset(const char *name, phev_bank *out, phev_error *err) {
    memset(out, 0, sizeof *out);
    phev_bank_params p;
    if (phev_bank_preset_params(name, &p, err)) return -1;
    int rc = phev_bank_generate(&p, out, err);
    phev_cycle_free(&p.seed_cycle);
    return rc;
}
