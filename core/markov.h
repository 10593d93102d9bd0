/* Markov chain of drive-cycle states and the random walk that generates cycles from it
 * (model.md section 12).
 *
 * State of second k of the seed: (speed bin of v_k, acceleration bin of a_k = v_{k+1} - v_k).
 *   - Speed bin 0 is standstill (v below PHEV_MARKOV_STANDSTILL_MS); bin j >= 1 holds
 *     (j - 1) * B <= v_kmh < j * B, B = speed_bin_kmh (default 2 km/h). Standstill has a bin of
 *     its own so that idling and creeping are different states.
 *   - Acceleration bin i holds (i - 1/2) * A <= a < (i + 1/2) * A, A = accel_bin_ms2 (default
 *     0.25 m/s^2): bins are centred on zero, so idling and cruising share the zero bin.
 * Only states the seed visits exist; they are numbered in (speed bin, acceleration bin) order, so
 * the states of one speed bin are consecutive.
 *
 * P counts transitions between consecutive seconds of the seed and is stored in CSR form
 * (row_start / col / count / prob), rows normalised to sum to 1. Two kinds of row are repaired
 * with one extra count toward a rescue state (the nearest state at the same or a lower speed that
 * the seed leaves for another state: same speed bin first, then lower, then nearest acceleration
 * bin; only if there is none, the nearest at a higher speed):
 *   - empty rows (a state never left: the seed's last second), which then move to it surely;
 *   - absorbing rows (a state only ever followed by itself), which keep their self-transition
 *     weight c against 1, so the expected dwell stays about the seed's.
 *
 * The walk starts at standstill (a standstill state drawn by seed frequency) and repeats:
 *   1. acceleration a = one of the seed's own accelerations in the current state, drawn uniformly
 *      (so accelerations are always inside the seed's observed range, idling is exactly 0, and
 *      the within-bin distribution is the seed's rather than a flat one);
 *   2. v_next = v + a, clamped to [0, v_cap], v_cap = seed max * (1 + PHEV_MARKOV_SPEED_MARGIN);
 *   3. next state drawn from the current row of P restricted to the states nearest in speed bin
 *      to v_next's, when that is within PHEV_MARKOV_SPEED_SLACK_BINS (P conditioned on the
 *      integrated speed: the chain cannot drift away from the speed it describes, and the one-bin
 *      slack lets it follow a seed manoeuvre the vehicle joined slightly off-bin). A vehicle at
 *      rest only takes standstill states; a moving one takes a standstill state only if it can
 *      stop within the step (v <= -accel_min), and then it does stop (v_next = 0): this is how
 *      stops end exactly at rest instead of creeping. If the row has no acceptable state, a state
 *      is drawn from the whole row and its acceleration bin kept, moved to v_next's speed bin (the
 *      nearest visited moving bin if the seed never was in it; then the nearest visited
 *      acceleration bin there).
 * It stops when the distance plus the distance needed to brake reaches the target, then brakes to
 * rest at the seed's typical stopping deceleration (brake_decel_ms2, see markov.c). */
#ifndef PHEV_MARKOV_H
#define PHEV_MARKOV_H

#include "cycle.h"
#include "error.h"
#include "rng.h"

#define PHEV_MARKOV_SPEED_BIN_KMH 2.0
#define PHEV_MARKOV_ACCEL_BIN_MS2 0.25
#define PHEV_MARKOV_SPEED_MARGIN 0.05
#define PHEV_MARKOV_SPEED_SLACK_BINS 1
#define PHEV_MARKOV_STANDSTILL_MS (0.01 / 3.6) /* below 0.01 km/h the vehicle is at rest */
#define PHEV_MARKOV_MIN_SPEED_BIN_KMH 0.5
#define PHEV_MARKOV_MAX_SPEED_BIN_KMH 50.0
#define PHEV_MARKOV_MIN_ACCEL_BIN_MS2 0.02
#define PHEV_MARKOV_MAX_ACCEL_BIN_MS2 5.0

typedef struct {
    double speed_bin_kmh, accel_bin_ms2;
    int n_speed_bins;               /* speed bins 0 .. n_speed_bins - 1 cover [0, v_cap] */
    int accel_bin_lo, accel_bin_hi; /* acceleration bins of the seed's extreme accelerations */
    int n_cells;                    /* n_speed_bins * (accel_bin_hi - accel_bin_lo + 1) */
    int *cell_state;                /* per grid cell (speed-major): state index or -1 */

    int n_states;
    int *state_speed_bin, *state_accel_bin;
    int *visits;            /* seconds of the seed spent in each state */
    int *speed_bin_first;   /* states of speed bin b: speed_bin_first[b] .. [b + 1] - 1 */
    int *nearest_speed_bin; /* per speed bin, the nearest one the seed visits (ties: lower) */
    int *obs_start;         /* accelerations the seed had in state s: obs[obs_start[s] ..] */
    double *obs;

    int *row_start; /* P in CSR: row s is entries row_start[s] .. row_start[s + 1] - 1 */
    int *col;       /* ascending within a row */
    int *count;     /* transition counts, repairs included */
    double *prob;   /* count / row total */
    int *row_total;
    int n_entries;
    int repaired_empty, repaired_absorbing;

    double accel_min_ms2, accel_max_ms2; /* the seed's observed range */
    double speed_max_ms, speed_cap_ms;
    double brake_decel_ms2; /* > 0 */
} phev_markov;

/* Estimates the chain from `seed`. Errors name "/seed_cycle", "/speed_bin_kmh" or
 * "/accel_bin_ms2". */
int phev_markov_estimate(const phev_cycle *seed, double speed_bin_kmh, double accel_bin_ms2,
                         phev_markov *out, phev_error *err);
void phev_markov_free(phev_markov *m);

int phev_markov_speed_bin(const phev_markov *m, double v_ms);  /* clamped to the grid */
int phev_markov_accel_bin(const phev_markov *m, double a_ms2); /* clamped to the grid */
/* Counts the seconds of a speed trace per state into `per_state` (n_states) and returns how many
 * fell in cells the seed never visits. */
int phev_markov_histogram(const phev_markov *m, const double *speed_ms, int n, int *per_state);

/* Distance in m covered when braking from v at the chain's deceleration (the walk's scheme). */
double phev_markov_brake_distance(const phev_markov *m, double v_ms);

/* Writes a walk of at most `cap` samples to speed_ms. Returns the number of samples, or -1 when
 * the target was not reached within `cap` samples. Allocates nothing. */
int phev_markov_walk(const phev_markov *m, phev_rng *rng, double target_m, double *speed_ms,
                     int cap);

#endif
