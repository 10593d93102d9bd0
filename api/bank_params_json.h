/* The parameters of a bank to generate, as the REST API takes them (the options of
 * `phevlife bank`): {"count", "target_km", "seed", "speed_bin_kmh", "accel_bin_ms2",
 * "max_attempts", "tolerances": {...}}, each optional over phev_bank_params_default(). The seed
 * cycle and the name are the caller's (they name stored resources). Errors carry the JSON
 * pointer of the member ("/tolerances/pke_rel"). */
#ifndef PHEV_BANK_PARAMS_JSON_H
#define PHEV_BANK_PARAMS_JSON_H

#include <jansson.h>

#include "bank.h"
#include "error.h"

/* Reads over *p the members above that `obj` has; members in `extra_keys` (NULL-terminated, may
 * be NULL) are the caller's, any other member is an error. */
int phev_bank_params_from_json(const json_t *obj, const char *const *extra_keys,
                               phev_bank_params *p, phev_error *err);
/* Every member above (not the seed cycle). NULL when out of memory. */
json_t *phev_bank_params_to_json(const phev_bank_params *p);

#endif
