/* Prices and the money of a day (model.md section 8). Default CAD as in the thesis. */
#ifndef PHEV_PRICES_H
#define PHEV_PRICES_H

#include "error.h"

typedef struct {
    double h2_per_kg;       /* a_H2 */
    double battery_per_kwh; /* a_b, per kWh of nominal pack energy */
    double grid_per_kwh;    /* a_g, per kWh at the wall */
    double fc_per_kw;       /* a_fc, per kW of rated fuel-cell power */
    char currency[8];
} phev_prices;

/* Paper 2-3 table: H2 2.88 /kg, battery 500 /kWh, grid 0.11 /kWh, fuel cell 55 /kW (CAD). */
phev_prices phev_prices_default(void);
/* Paper 1 (lead-acid truck): same table, grid 0.10 /kWh (its sweep ran 0.10-0.12). */
phev_prices phev_prices_paper1(void);
int phev_prices_check(const phev_prices *p, phev_error *err);

#endif
