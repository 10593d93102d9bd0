/* Named battery wear curves with their sources (reference-data.md sections 1 and 4): the
 * cycle-life tables a vehicle's `cycle_life` and the storage-SOC stress tables its
 * `storage_soc_stress` may select by name instead of listing points. Every table is built from
 * the published model or data it names, so the numbers can be traced to their source. */
#ifndef PHEV_WEAR_CURVES_H
#define PHEV_WEAR_CURVES_H

#include "error.h"
#include "table.h"

typedef struct {
    const char *name;
    const char *field;  /* the battery field it fills: "cycle_life" or "storage_soc_stress" */
    const char *source; /* publication and how the table was derived from it */
    void (*build)(phev_table *out);
} phev_wear_curve_info;

/* Every named curve, terminated by an entry whose name is NULL. */
const phev_wear_curve_info *phev_wear_curves(void);

/* The table of curve `name` for `field`; fails naming `pointer` with the known names. */
int phev_wear_curve(const char *field, const char *name, const char *pointer, phev_table *out,
                    phev_error *err);

/* Naumann, Spingler, Jossen (2020) cycle-aging model of the Sony/Murata US26650 LFP/graphite
 * cell: full equivalent cycles to a 20 % capacity loss at a cycle depth and C-rate. */
double phev_naumann2020_fec_to_eol(double dod, double c_rate);

/* Naumann, Schimpe, Keil, Hesse, Jossen (2018) calendar-aging SOC factor k_SOC of the same cell. */
double phev_naumann2018_k_soc(double soc);

#endif
