/* Day results, profiles and run summaries as JSON, with the field names the CLI prints and the
 * API serves. Reals are written with 17 significant digits so they read back bit-exact; a
 * quantity that does not apply (dp_gap of a rule-based day) is null. */
#ifndef PHEV_DAY_JSON_H
#define PHEV_DAY_JSON_H

#include <jansson.h>

#include "day.h"
#include "lifetime.h"

#define PHEV_JSON_FLAGS (JSON_REAL_PRECISION(17) | JSON_COMPACT)

json_t *phev_day_to_json(const phev_day_result *d, const phev_profile *profile);
json_t *phev_summary_to_json(const phev_summary *s, const char *strategy);
/* A real, or null when not finite (JSON has no NaN). */
json_t *phev_json_number(double v);

#endif
