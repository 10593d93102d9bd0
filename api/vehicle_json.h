/* The JSON codec between the engine's phev_vehicle / phev_prices and the JSON schema that the CLI
 * files and the REST API share (docs/json-formats.md). Every error fills a phev_error whose field
 * is the JSON pointer of the offending value ("/battery/n_series"), so that a form can mark it. */
#ifndef PHEV_VEHICLE_JSON_H
#define PHEV_VEHICLE_JSON_H

#include <jansson.h>

#include "error.h"
#include "json_write.h" /* phev_json_dump, for the files these codecs write */
#include "prices.h"
#include "vehicle.h"

/* {"name", "drivetrain", "battery", "fuelcell", "charger"} with every parameter of
 * phev_vehicle_params(). NULL if out of memory or if a number is not finite (JSON has no NaN). */
json_t *phev_vehicle_to_json(const phev_vehicle *v);

/* A complete vehicle, or a partial one with "base": "<preset>" whose given fields override the
 * preset's. Rejects unknown, missing (without "base") and mistyped fields, then runs
 * phev_vehicle_check(). *out is written only on success. */
int phev_vehicle_from_json(const json_t *j, phev_vehicle *out, phev_error *err);

/* {"h2_per_kg", "battery_per_kwh", "grid_per_kwh", "fc_per_kw", "currency"}. */
json_t *phev_prices_to_json(const phev_prices *p);

/* Any subset of the fields above, starting from phev_prices_default(), or from the preset named
 * by "base" ("default" or "paper1"); then phev_prices_check(). *out is written only on success. */
int phev_prices_from_json(const json_t *j, phev_prices *out, phev_error *err);

/* The CLI form "h2=3.5,battery=400,grid=0.12,fc=55,currency=EUR" (any subset; the long field
 * names are accepted too), applied on top of *out as given; then phev_prices_check(). *out is
 * written only on success. */
int phev_prices_from_spec(const char *spec, phev_prices *out, phev_error *err);

/* A vehicle preset name, or a JSON file when the string ends in ".json" or contains a '/'. */
int phev_vehicle_load(const char *name_or_path, phev_vehicle *out, phev_error *err);

/* "default" or "paper1", a JSON file (ends in ".json" or contains a '/'), or a key=value spec
 * (phev_prices_from_spec, so a spec overrides *out as given: initialise it first). */
int phev_prices_load(const char *name_or_path_or_spec, phev_prices *out, phev_error *err);

/* The parameter schema for documentation: an array of {"path", "group", "name", "kind", "unit",
 * "doc"} with kind "number", "integer", "table" or "map" (and "max_points" for the last two). */
json_t *phev_vehicle_schema_json(void);

#endif
