#include "markov.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define MS_TO_KMH 3.6
#define MAX_CELLS (1 << 22) /* guards the state grid against absurd bin widths */

static int speed_bin_raw(double v_ms, double bin_kmh) {
    return v_ms < PHEV_MARKOV_STANDSTILL_MS ? 0 : 1 + (int)floor(v_ms * MS_TO_KMH / bin_kmh);
}

static int accel_bin_raw(double a_ms2, double bin_ms2) {
    return (int)floor(a_ms2 / bin_ms2 + 0.5);
}

static int clamp_int(int x, int lo, int hi) {
    return x < lo ? lo : x > hi ? hi : x;
}

int phev_markov_speed_bin(const phev_markov *m, double v_ms) {
    return clamp_int(speed_bin_raw(v_ms, m->speed_bin_kmh), 0, m->n_speed_bins - 1);
}

int phev_markov_accel_bin(const phev_markov *m, double a_ms2) {
    return clamp_int(accel_bin_raw(a_ms2, m->accel_bin_ms2), m->accel_bin_lo, m->accel_bin_hi);
}

static int cell_of(const phev_markov *m, int speed_bin, int accel_bin) {
    return speed_bin * (m->accel_bin_hi - m->accel_bin_lo + 1) + (accel_bin - m->accel_bin_lo);
}

void phev_markov_free(phev_markov *m) {
    if (!m) return;
    free(m->cell_state);
    free(m->state_speed_bin);
    free(m->state_accel_bin);
    free(m->visits);
    free(m->speed_bin_first);
    free(m->nearest_speed_bin);
    free(m->obs_start);
    free(m->obs);
    free(m->row_start);
    free(m->col);
    free(m->count);
    free(m->prob);
    free(m->row_total);
    memset(m, 0, sizeof *m);
}

/* Checks the seed trace and fills the ranges the chain needs. */
static int scan_seed(const phev_cycle *seed, phev_markov *m, phev_error *err) {
    if (!seed || !seed->speed_ms || seed->n < 3)
        return phev_fail(err, "/seed_cycle", "the seed cycle needs at least 3 samples");
    const double *v = seed->speed_ms;
    double vmax = 0.0, amin = 0.0, amax = 0.0;
    int launches = 0;
    for (int k = 0; k < seed->n; k++) {
        if (!isfinite(v[k]) || v[k] < 0.0)
            return phev_fail(err, "/seed_cycle", "speed at t = %d s is not a finite speed >= 0", k);
        vmax = fmax(vmax, v[k]);
        if (k + 1 == seed->n) break;
        double a = v[k + 1] - v[k];
        amin = fmin(amin, a);
        amax = fmax(amax, a);
        if (v[k] < PHEV_MARKOV_STANDSTILL_MS && v[k + 1] >= PHEV_MARKOV_STANDSTILL_MS) launches++;
    }
    if (launches == 0)
        return phev_fail(err, "/seed_cycle",
                         "the seed cycle never moves off from standstill, so a walk that starts "
                         "at rest could not learn how to");
    if (!(amin < 0.0 && amax > 0.0))
        return phev_fail(err, "/seed_cycle", "the seed cycle must both accelerate and decelerate");
    m->speed_max_ms = vmax;
    m->speed_cap_ms = vmax * (1.0 + PHEV_MARKOV_SPEED_MARGIN);
    m->accel_min_ms2 = amin;
    m->accel_max_ms2 = amax;
    return 0;
}

/* The deceleration the walk brakes to rest with: the mean deceleration of the seed's stops (each
 * from the start of the braking run that ends at rest), or, for a seed that never stops, the mean
 * of its decelerations. Both are averages of observed decelerations, hence within range. */
static double typical_stop_decel(const phev_cycle *seed) {
    const double *v = seed->speed_ms;
    double stop_sum = 0.0, neg_sum = 0.0;
    int stops = 0, negs = 0, run_start = 0;
    for (int k = 0; k + 1 < seed->n; k++) {
        double a = v[k + 1] - v[k];
        if (a >= 0.0) {
            run_start = k + 1;
            continue;
        }
        neg_sum -= a;
        negs++;
        if (v[k] >= PHEV_MARKOV_STANDSTILL_MS && v[k + 1] < PHEV_MARKOV_STANDSTILL_MS) {
            stop_sum += (v[run_start] - v[k + 1]) / (k + 1 - run_start);
            stops++;
        }
    }
    return stops ? stop_sum / stops : neg_sum / negs;
}

static int alloc_ints(int **p, long n) {
    *p = malloc((size_t)(n > 0 ? n : 1) * sizeof **p);
    return *p ? 0 : -1;
}

/* Numbers the visited grid cells in cell order and records each state's bins, visits and
 * observed accelerations (in time order). */
static int build_states(const phev_cycle *seed, phev_markov *m, int *step_state) {
    const double *v = seed->speed_ms;
    const int steps = seed->n - 1;
    for (int c = 0; c < m->n_cells; c++) m->cell_state[c] = -1;
    for (int k = 0; k < steps; k++) {
        int c =
            cell_of(m, phev_markov_speed_bin(m, v[k]), phev_markov_accel_bin(m, v[k + 1] - v[k]));
        step_state[k] = c;
        m->cell_state[c] = 0;
    }
    const int n_ab = m->accel_bin_hi - m->accel_bin_lo + 1;
    m->n_states = 0;
    for (int c = 0; c < m->n_cells; c++)
        if (m->cell_state[c] >= 0) m->cell_state[c] = m->n_states++;
    const int ns = m->n_states;
    if (alloc_ints(&m->state_speed_bin, ns) || alloc_ints(&m->state_accel_bin, ns) ||
        alloc_ints(&m->visits, ns) || alloc_ints(&m->obs_start, ns + 1))
        return -1;
    m->obs = malloc((size_t)steps * sizeof *m->obs);
    if (!m->obs) return -1;
    for (int c = 0; c < m->n_cells; c++) {
        int s = m->cell_state[c];
        if (s < 0) continue;
        m->state_speed_bin[s] = c / n_ab;
        m->state_accel_bin[s] = c % n_ab + m->accel_bin_lo;
        m->visits[s] = 0;
    }
    for (int k = 0; k < steps; k++) {
        step_state[k] = m->cell_state[step_state[k]];
        m->visits[step_state[k]]++;
    }
    m->obs_start[0] = 0;
    for (int s = 0; s < ns; s++) m->obs_start[s + 1] = m->obs_start[s] + m->visits[s];
    int *fill;
    if (alloc_ints(&fill, ns)) return -1;
    memcpy(fill, m->obs_start, (size_t)ns * sizeof *fill);
    for (int k = 0; k < steps; k++) m->obs[fill[step_state[k]]++] = v[k + 1] - v[k];
    free(fill);
    return 0;
}

static int build_speed_index(phev_markov *m) {
    const int nb = m->n_speed_bins;
    if (alloc_ints(&m->speed_bin_first, nb + 1) || alloc_ints(&m->nearest_speed_bin, nb)) return -1;
    int s = 0;
    for (int b = 0; b <= nb; b++) {
        while (s < m->n_states && m->state_speed_bin[s] < b) s++;
        m->speed_bin_first[b] = s;
    }
    /* A vehicle at rest maps only to standstill states and a moving one only to moving ones. */
    m->nearest_speed_bin[0] = m->speed_bin_first[1] > m->speed_bin_first[0] ? 0 : -1;
    for (int b = 1; b < nb; b++) {
        int best = -1;
        for (int d = 0; d < nb && best < 0; d++) {
            int lower = b - d, upper = b + d;
            if (lower >= 1 && m->speed_bin_first[lower + 1] > m->speed_bin_first[lower])
                best = lower;
            else if (upper < nb && m->speed_bin_first[upper + 1] > m->speed_bin_first[upper])
                best = upper;
        }
        m->nearest_speed_bin[b] = best;
    }
    return 0;
}

/* Ordering key of a rescue candidate j for state i: same or lower speed first, then nearer in
 * speed, then nearer in acceleration; the state index breaks ties. */
static int64_t rescue_key(const phev_markov *m, int i, int j) {
    int dv = m->state_speed_bin[i] - m->state_speed_bin[j];
    int da = abs(m->state_accel_bin[i] - m->state_accel_bin[j]);
    int64_t higher = dv < 0 ? 1 : 0;
    return ((higher * 4096 + abs(dv)) * 65536 + da) * 16777216 + j;
}

static int rescue_state(const phev_markov *m, int i, const int *leaves) {
    int best = -1;
    int64_t best_key = INT64_MAX;
    for (int j = 0; j < m->n_states; j++) {
        if (j == i || !leaves[j]) continue;
        int64_t key = rescue_key(m, i, j);
        if (key < best_key) {
            best_key = key;
            best = j;
        }
    }
    return best;
}

static int compare_u64(const void *a, const void *b) {
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return (x > y) - (x < y);
}

/* Counts the seed's transitions, repairs empty and absorbing rows, and stores P in CSR form. */
static int build_transitions(phev_markov *m, const int *step_state, int steps, phev_error *err) {
    const int ns = m->n_states;
    const int n_pairs = steps - 1;
    uint64_t *pairs = malloc((size_t)(n_pairs + ns) * sizeof *pairs);
    int *leaves = calloc((size_t)ns, sizeof *leaves), *left = calloc((size_t)ns, sizeof *left);
    int rc = -1;
    if (!pairs || !leaves || !left) goto out_of_memory;
    for (int k = 0; k < n_pairs; k++) {
        int from = step_state[k], to = step_state[k + 1];
        pairs[k] = (uint64_t)from * (uint64_t)ns + (uint64_t)to;
        left[from] = 1;
        if (to != from) leaves[from] = 1;
    }
    int n = n_pairs;
    for (int s = 0; s < ns; s++) {
        if (leaves[s]) continue;
        int target = rescue_state(m, s, leaves);
        if (target < 0) {
            rc = phev_fail(err, "/seed_cycle", "the seed cycle never changes state");
            goto done;
        }
        if (left[s])
            m->repaired_absorbing++;
        else
            m->repaired_empty++;
        pairs[n++] = (uint64_t)s * (uint64_t)ns + (uint64_t)target;
    }
    qsort(pairs, (size_t)n, sizeof *pairs, compare_u64);
    int distinct = 0;
    for (int e = 0; e < n; e++) distinct += e == 0 || pairs[e] != pairs[e - 1];
    if (alloc_ints(&m->row_start, ns + 1) || alloc_ints(&m->col, distinct) ||
        alloc_ints(&m->count, distinct) || alloc_ints(&m->row_total, ns))
        goto out_of_memory;
    m->prob = malloc((size_t)distinct * sizeof *m->prob);
    if (!m->prob) goto out_of_memory;
    memset(m->row_start, 0, (size_t)(ns + 1) * sizeof *m->row_start);
    memset(m->row_total, 0, (size_t)ns * sizeof *m->row_total);
    int e_out = -1;
    for (int e = 0; e < n; e++) {
        int from = (int)(pairs[e] / (uint64_t)ns), to = (int)(pairs[e] % (uint64_t)ns);
        if (e == 0 || pairs[e] != pairs[e - 1]) {
            e_out++;
            m->col[e_out] = to;
            m->count[e_out] = 0;
            m->row_start[from + 1]++;
        }
        m->count[e_out]++;
        m->row_total[from]++;
    }
    for (int s = 0; s < ns; s++) m->row_start[s + 1] += m->row_start[s];
    m->n_entries = distinct;
    for (int s = 0; s < ns; s++)
        for (int e = m->row_start[s]; e < m->row_start[s + 1]; e++)
            m->prob[e] = (double)m->count[e] / (double)m->row_total[s];
    rc = 0;
    goto done;
out_of_memory:
    rc = phev_fail(err, "/seed_cycle", "out of memory");
done:
    free(pairs);
    free(leaves);
    free(left);
    return rc;
}

int phev_markov_estimate(const phev_cycle *seed, double speed_bin_kmh, double accel_bin_ms2,
                         phev_markov *out, phev_error *err) {
    memset(out, 0, sizeof *out);
    if (!(speed_bin_kmh >= PHEV_MARKOV_MIN_SPEED_BIN_KMH &&
          speed_bin_kmh <= PHEV_MARKOV_MAX_SPEED_BIN_KMH))
        return phev_fail(err, "/speed_bin_kmh", "speed bin width must be in [%g, %g] km/h",
                         PHEV_MARKOV_MIN_SPEED_BIN_KMH, PHEV_MARKOV_MAX_SPEED_BIN_KMH);
    if (!(accel_bin_ms2 >= PHEV_MARKOV_MIN_ACCEL_BIN_MS2 &&
          accel_bin_ms2 <= PHEV_MARKOV_MAX_ACCEL_BIN_MS2))
        return phev_fail(err, "/accel_bin_ms2", "acceleration bin width must be in [%g, %g] m/s^2",
                         PHEV_MARKOV_MIN_ACCEL_BIN_MS2, PHEV_MARKOV_MAX_ACCEL_BIN_MS2);
    out->speed_bin_kmh = speed_bin_kmh;
    out->accel_bin_ms2 = accel_bin_ms2;
    if (scan_seed(seed, out, err)) return -1;
    out->brake_decel_ms2 = typical_stop_decel(seed);
    out->n_speed_bins = speed_bin_raw(out->speed_cap_ms, speed_bin_kmh) + 1;
    out->accel_bin_lo = accel_bin_raw(out->accel_min_ms2, accel_bin_ms2);
    out->accel_bin_hi = accel_bin_raw(out->accel_max_ms2, accel_bin_ms2);
    long cells = (long)out->n_speed_bins * (out->accel_bin_hi - out->accel_bin_lo + 1);
    if (cells > MAX_CELLS)
        return phev_fail(err, "/accel_bin_ms2",
                         "bins too fine for this seed: %ld speed-acceleration cells (max %d)",
                         cells, MAX_CELLS);
    out->n_cells = (int)cells;
    int *step_state = NULL;
    int rc = -1;
    if (alloc_ints(&out->cell_state, cells) || alloc_ints(&step_state, seed->n - 1) ||
        build_states(seed, out, step_state) || build_speed_index(out)) {
        phev_fail(err, "/seed_cycle", "out of memory");
        goto done;
    }
    if (out->nearest_speed_bin[0] < 0 || out->nearest_speed_bin[1] < 0) {
        phev_fail(err, "/seed_cycle", "the seed cycle must both stand still and drive");
        goto done;
    }
    if (build_transitions(out, step_state, seed->n - 1, err)) goto done;
    rc = 0;
done:
    free(step_state);
    if (rc) phev_markov_free(out);
    return rc;
}

int phev_markov_histogram(const phev_markov *m, const double *speed_ms, int n, int *per_state) {
    memset(per_state, 0, (size_t)m->n_states * sizeof *per_state);
    int outside = 0;
    for (int k = 0; k + 1 < n; k++) {
        int c = cell_of(m, phev_markov_speed_bin(m, speed_ms[k]),
                        phev_markov_accel_bin(m, speed_ms[k + 1] - speed_ms[k]));
        int s = m->cell_state[c];
        if (s >= 0)
            per_state[s]++;
        else
            outside++;
    }
    return outside;
}

double phev_markov_brake_distance(const phev_markov *m, double v_ms) {
    /* Braking steps v, v - d, v - 2d, ... while above d, then one step to rest: full steps
     * cover steps * v - d * steps^2 / 2 and the last one half the remainder. */
    const double d = m->brake_decel_ms2;
    double steps = floor(v_ms / d);
    double rest = v_ms - steps * d;
    return steps * v_ms - 0.5 * d * steps * steps + 0.5 * rest;
}

/* Draws an index in [0, total) and returns the row entry in [lo, hi) it falls on, counts as
 * weights. */
static int pick_entry(const phev_markov *m, phev_rng *rng, int lo, int hi, int total) {
    int r = phev_rng_below(rng, total);
    for (int e = lo; e < hi - 1; e++) {
        r -= m->count[e];
        if (r < 0) return e;
    }
    return hi - 1;
}

/* The visited state of speed bin `speed_bin` (or the nearest visited one) whose acceleration bin
 * is nearest `accel_bin` (ties: the gentler, then the lower). */
static int nearest_state(const phev_markov *m, int speed_bin, int accel_bin) {
    int b = m->nearest_speed_bin[speed_bin];
    int best = m->speed_bin_first[b], best_d = INT32_MAX;
    for (int s = m->speed_bin_first[b]; s < m->speed_bin_first[b + 1]; s++) {
        int ab = m->state_accel_bin[s];
        int d = 2 * abs(ab - accel_bin) + (abs(ab) < abs(accel_bin) ? 0 : 1);
        if (d < best_d) {
            best_d = d;
            best = s;
        }
    }
    return best;
}

/* How far state t is from a vehicle at speed bin b, in speed bins; INT32_MAX when t cannot
 * describe it: a vehicle at rest is only ever in a standstill state, and a moving one only in a
 * standstill state when it can stop within the step (can_stop). */
static int speed_miss(const phev_markov *m, int t, int b, int can_stop) {
    int tb = m->state_speed_bin[t];
    if ((b == 0) != (tb == 0) && (b == 0 || !can_stop)) return INT32_MAX;
    return abs(tb - b);
}

static int next_state(const phev_markov *m, phev_rng *rng, int s, int speed_bin, int can_stop) {
    const int lo = m->row_start[s], hi = m->row_start[s + 1];
    int best = INT32_MAX, total = 0;
    for (int e = lo; e < hi; e++) {
        int miss = speed_miss(m, m->col[e], speed_bin, can_stop);
        if (miss < best) {
            best = miss;
            total = 0;
        }
        if (miss == best) total += m->count[e];
    }
    if (best <= PHEV_MARKOV_SPEED_SLACK_BINS) {
        int r = phev_rng_below(rng, total);
        for (int e = lo; e < hi; e++) {
            if (speed_miss(m, m->col[e], speed_bin, can_stop) != best) continue;
            r -= m->count[e];
            if (r < 0) return m->col[e];
        }
    }
    int drawn = m->col[pick_entry(m, rng, lo, hi, m->row_total[s])];
    return nearest_state(m, speed_bin, m->state_accel_bin[drawn]);
}

static int start_state(const phev_markov *m, phev_rng *rng) {
    const int lo = m->speed_bin_first[0], hi = m->speed_bin_first[1];
    int total = 0;
    for (int s = lo; s < hi; s++) total += m->visits[s];
    int r = phev_rng_below(rng, total);
    for (int s = lo; s < hi - 1; s++) {
        r -= m->visits[s];
        if (r < 0) return s;
    }
    return hi - 1;
}

static double draw_accel(const phev_markov *m, phev_rng *rng, int s) {
    const int lo = m->obs_start[s], n = m->obs_start[s + 1] - lo;
    return m->obs[lo + (n > 1 ? phev_rng_below(rng, n) : 0)];
}

int phev_markov_walk(const phev_markov *m, phev_rng *rng, double target_m, double *speed_ms,
                     int cap) {
    const double d = m->brake_decel_ms2;
    /* Room kept for braking from the cap speed, so that the walk never overruns `cap`. */
    const double room = ceil(m->speed_cap_ms / d) + 2.0;
    if (room >= cap) return -1; /* a seed braking so gently that no walk fits */
    const int brake_room = (int)room;
    int s = start_state(m, rng), n = 1;
    double v = 0.0, distance = 0.0;
    speed_ms[0] = 0.0;
    while (distance + phev_markov_brake_distance(m, v) < target_m) {
        if (n + brake_room > cap) return -1;
        /* Stopping within the step takes a deceleration of v, inside the seed's range only if
         * v <= -accel_min; the clamp at 0 always is (v + a < 0 means v < -a <= -accel_min). */
        const int can_stop = v <= -m->accel_min_ms2;
        double next = v + draw_accel(m, rng, s);
        if (next < 0.0 || (next < PHEV_MARKOV_STANDSTILL_MS && can_stop)) next = 0.0;
        if (next > m->speed_cap_ms) next = m->speed_cap_ms;
        s = next_state(m, rng, s, phev_markov_speed_bin(m, next), can_stop);
        if (m->state_speed_bin[s] == 0 && can_stop) next = 0.0; /* the chain stopped: so do we */
        distance += 0.5 * (v + next);
        speed_ms[n++] = next;
        v = next;
    }
    while (v > 0.0) {
        double next = v > d ? v - d : 0.0;
        speed_ms[n++] = next;
        v = next;
    }
    return n;
}
