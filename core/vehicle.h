/* A whole vehicle (model.md section 13): body and drivetrain, battery pack and its wear, fuel
 * cell, charger; the two presets; and the parameter schema that the JSON files and the REST API
 * share (every field a user may set, with its JSON path, kind and unit). */
#ifndef PHEV_VEHICLE_H
#define PHEV_VEHICLE_H

#include <stddef.h>

#include "battery.h"
#include "charger.h"
#include "drivetrain.h"
#include "error.h"
#include "fuelcell.h"

typedef struct {
    char name[64];
    phev_drivetrain drivetrain;
    phev_battery battery;
    phev_fuelcell fuelcell;
    phev_charger charger;
} phev_vehicle;

/* NULL-terminated: "sedan-lfp", "lsv-leadacid". */
const char *const *phev_vehicle_preset_names(void);
const char *phev_vehicle_preset_description(const char *name);
int phev_vehicle_preset(const char *name, phev_vehicle *out, phev_error *err);
/* The price set a preset's paper used ("default" or "paper1"). */
const char *phev_vehicle_preset_prices(const char *name);

/* Every range and consistency check of every component; names the offending field. */
int phev_vehicle_check(const phev_vehicle *v, phev_error *err);

typedef enum {
    PHEV_PARAM_NUMBER,
    PHEV_PARAM_INT,
    PHEV_PARAM_TABLE,
    PHEV_PARAM_MAP,
    PHEV_PARAM_ENUM, /* an int holding the index of one of `choices`; JSON: the name */
} phev_param_kind;

typedef struct {
    const char *group; /* "drivetrain", "battery", "fuelcell", "charger" */
    const char *name;  /* field name inside the group */
    phev_param_kind kind;
    size_t offset; /* from the start of phev_vehicle */
    const char *unit;
    const char *doc;
    const char *const *choices; /* PHEV_PARAM_ENUM: the names, NULL-terminated; else NULL */
} phev_param;

/* The vehicle schema, terminated by an entry whose name is NULL. */
const phev_param *phev_vehicle_params(void);

#endif
