/* Markov drive-cycle banks as JSON (model.md section 12): the bank's definition (parameters,
 * the seed cycle embedded in km/h, the accepted attempt of every index) and its statistics.
 *
 * A bank file is self-contained: phev_bank_from_json rebuilds the bank from the definition alone
 * (phev_bank_restore) and, when the file carries statistics, checks them against the regenerated
 * cycles bit for bit, so a file written by a different generator is refused rather than
 * silently giving other cycles. Reals are written with 17 significant digits (they read back
 * exactly); the bank's seed speeds are km/h-exact (bank.c), so the seed comes back bit-identical.
 *
 * Layout (keys in this order; "stats" and "name" may be omitted on input, as may "speed_bin_kmh",
 * "accel_bin_ms2", "max_attempts" and any tolerance, which then take their defaults):
 *   {"format": "phevlife-bank-1", "name": "hwfet-161", "seed_name": "hwfet",
 *    "seed_speed_kmh": [0, 0, ...], "count": 1000, "target_km": 161.0, "seed": 1,
 *    "speed_bin_kmh": 2.0, "accel_bin_ms2": 0.25, "max_attempts": 50,
 *    "tolerances": {"mean_speed_rel": 0.15, "max_speed_rel": 0.15, "rms_accel_rel": 0.25,
 *                   "idle_fraction_abs": 0.05, "pke_rel": 0.25, "freq_distance_max": 0.3},
 *    "attempts": [0, 2, ...],
 *    "stats": {"rejections": 23, "seed": {<figures>}, "mean": {<figures>},
 *              "cycles": {"<figure>": [one per index], ...}}}
 * with <figures> = mean_speed_kmh, max_speed_kmh, rms_accel_ms2, idle_fraction, pke_ms2,
 * freq_distance, distance_km, duration_s (see bank.h). Errors name the JSON pointer of the field
 * at fault, e.g. "/attempts/17" or "/tolerances/pke_rel". */
#ifndef PHEV_BANK_JSON_H
#define PHEV_BANK_JSON_H

#include <jansson.h>
#include <stdio.h>

#include "bank.h"
#include "error.h"
#include "json_write.h" /* PHEV_JSON_FLAGS, as bank files are written */

#define PHEV_BANK_JSON_FORMAT "phevlife-bank-1"

/* NULL only when out of memory. */
json_t *phev_bank_to_json(const phev_bank *b);
/* One trace's figures, as in a bank file's statistics (a figure that is not finite is null). */
json_t *phev_cycle_stats_to_json(const phev_cycle_stats *s);
int phev_bank_from_json(const json_t *j, phev_bank *out, phev_error *err);

int phev_bank_save_json(const phev_bank *b, const char *path, phev_error *err);
int phev_bank_load_json(const char *path, phev_bank *out, phev_error *err);

/* One cycle as CSV text: "time_s,speed_kmh\n0,0\n1,3.2186880000000001\n..." (km/h with 17
 * significant digits; read back by phev_cycle_from_csv). */
int phev_cycle_write_csv(const phev_cycle *c, FILE *f, phev_error *err);

#endif
