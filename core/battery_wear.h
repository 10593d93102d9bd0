/* Battery degradation (model.md section 6): Ah-throughput cycling wear weighted by a
 * depth-of-discharge stress factor phi_dod, plus Arrhenius calendar wear every second of the day.
 * delta_b runs from 0 (new) to 1 (end of life, capacity down to eol_capacity). */
#ifndef PHEV_BATTERY_WEAR_H
#define PHEV_BATTERY_WEAR_H

#include "error.h"
#include "table.h"

#define PHEV_R_GAS 8.314

typedef struct {
    phev_table cycle_life;          /* cycles to end of life vs DOD (fraction) */
    double eol_capacity;            /* EoL_b: capacity fraction left at end of life (0.80) */
    double activation_energy_j_mol; /* Ea */
    double temp_ref_c;              /* theta_ref */
    double float_life_years;        /* lambda_float */
    phev_table storage_soc_stress;  /* phi_soc vs SOC (1 everywhere by default) */
} phev_wear_params;

int phev_wear_check(const phev_wear_params *w, phev_error *err);

/* K_max = max over DOD in (0, 1] of C_nom * DOD * n_cycles(DOD), in Ah (searched on a fine grid
 * and at the table's own points, since the maximum of a piecewise-linear n times DOD can fall
 * between them). */
double phev_wear_kmax_ah(const phev_wear_params *w, double c_nom_ah);

/* phi_dod = 1 + (K_max - min(K, K_max)) / K_max with K = C_deg * DOD * n_cycles(DOD). */
double phev_wear_phi_dod(const phev_wear_params *w, double c_deg_ah, double kmax_ah, double soc);

/* Calendar wear rate in 1/s at a SOC and temperature, phi_dod included. */
double phev_wear_calendar_rate(const phev_wear_params *w, double phi_dod, double soc,
                               double temp_c);

/* Capacity in Ah of a pack of nominal capacity c_nom_ah at degradation delta_b. */
double phev_wear_capacity_ah(const phev_wear_params *w, double c_nom_ah, double delta_b);

#endif
