/* Drive cycles as JSON for the REST API (model.md sections 1 and 12).
 *
 * A cycle is stored, and frozen into a run's snapshot, in one of three forms:
 *   {"builtin": "udds"}                               a built-in cycle (cycle.h), by name
 *   {"name": "my trip", "speed_kmh": [0, 1.5, ...]}   a 1 Hz trace uploaded as JSON
 *   {"name": "my trip", "csv": "time_s,speed_kmh\n0,0\n..."}  a trace uploaded as CSV, kept
 *                                                     verbatim so that it reads back exactly as
 *                                                     `phevlife run --cycle FILE.csv` reads it
 * Names are 1 to PHEV_CYCLE_NAME_MAX - 1 bytes; speeds are km/h in [0, PHEV_CYCLE_MAX_KMH];
 * a trace has 2 to PHEV_CYCLE_MAX_SAMPLES samples. */
#ifndef PHEV_CYCLE_JSON_H
#define PHEV_CYCLE_JSON_H

#include <jansson.h>

#include "cycle.h"
#include "error.h"

/* Any of the three forms; errors are named under `ptr` ("" for an upload body, "/cycle" inside
 * a run), e.g. "/speed_kmh/17". */
int phev_cycle_from_json(const json_t *j, const char *ptr, phev_cycle *out, phev_error *err);

/* {"name", "samples", "driving_s", "parked_s", "n_pauses", "distance_km", "max_speed_kmh",
 * "mean_speed_kmh"}: what a listing shows. NULL when out of memory. */
json_t *phev_cycle_info_json(const phev_cycle *c);

/* The trace in km/h, one value per second, and the pauses as [{"at", "duration_s"}]. */
json_t *phev_cycle_speeds_json(const phev_cycle *c);
json_t *phev_cycle_pauses_json(const phev_cycle *c);

#endif
