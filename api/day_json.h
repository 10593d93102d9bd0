/* Day results, profiles and run summaries as JSON, with the field names the CLI prints and the
 * API serves, written and read from the one field table of core/fields.h. Reals are written with
 * 17 significant digits so they read back bit-exact; a quantity that does not apply (dp_gap of a
 * rule-based day) is null. */
#ifndef PHEV_DAY_JSON_H
#define PHEV_DAY_JSON_H

#include <jansson.h>

#include "compare.h"
#include "day.h"
#include "json_write.h"
#include "lifetime.h"

json_t *phev_day_to_json(const phev_day_result *d, const phev_profile *profile);
json_t *phev_summary_to_json(const phev_summary *s, const char *strategy);

/* The numbers of a day or summary object back (as stored by the service): every numeric field of
 * the table, null read as NaN and a missing member as 0; eol_reason as the engine's own name
 * (NULL if none or unknown); a day's cycle name copied. The profile and strategy are not read. */
void phev_day_from_json(const json_t *j, phev_day_result *out);
void phev_summary_from_json(const json_t *j, phev_summary *out);

/* {"h2", "battery", "grid", "fc", "total"}: one ratio per cost of the comparison (thesis tables
 * 6 and 7), null where the baseline's cost is 0. */
json_t *phev_compare_ratios_to_json(const double r[PHEV_COMPARE_COSTS]);

#endif
