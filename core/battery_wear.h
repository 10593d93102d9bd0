/* Battery degradation (model.md section 6): Ah-throughput cycling wear weighted by a
 * depth-of-discharge stress factor phi_dod, plus Arrhenius calendar wear every second of the day.
 * delta_b runs from 0 (new) to 1 (end of life, capacity down to eol_capacity).
 *
 * The cycle-life table n(DOD) is interpolated linearly in log n over log DOD between its points
 * (exact for any power law n = a DOD^-b), and outside them the lifetime throughput K = DOD n is
 * held at the nearest point's value (model.md 6.1). K is then monotone between points, so K_max
 * is the largest K of the points themselves. */
#ifndef PHEV_BATTERY_WEAR_H
#define PHEV_BATTERY_WEAR_H

#include "error.h"
#include "table.h"

#define PHEV_R_GAS 8.314

/* How the calendar term is stressed (model.md 6.2). */
typedef enum {
    PHEV_CALENDAR_THESIS,      /* eq. 20/21: phi_dod * phi_soc (default) */
    PHEV_CALENDAR_STORAGE_SOC, /* phi_soc alone: a storage-SOC stress table, no phi_dod */
} phev_calendar_model;

typedef struct {
    phev_table cycle_life;          /* cycles to end of life vs DOD (fraction in (0, 1]) */
    double eol_capacity;            /* EoL_b: capacity fraction left at end of life (0.80) */
    double activation_energy_j_mol; /* Ea */
    double temp_ref_c;              /* theta_ref */
    double float_life_years;        /* lambda_float */
    phev_table storage_soc_stress;  /* phi_soc vs SOC */
    int calendar_model;             /* phev_calendar_model */
} phev_wear_params;

/* "thesis", "storage_soc", NULL: the names of phev_calendar_model, in enum order. */
extern const char *const phev_calendar_model_names[];

int phev_wear_check(const phev_wear_params *w, phev_error *err);

/* Lifetime throughput K / C in full cycles at a depth of discharge (DOD n(DOD) of the
 * interpolant; the nearest point's value outside the table). */
double phev_wear_throughput_fec(const phev_wear_params *w, double dod);

/* Cycles to end of life at a depth of discharge in (0, 1]: the interpolant n(DOD). */
double phev_wear_cycles(const phev_wear_params *w, double dod);

/* K_max / C_nom in full cycles: the largest DOD n of the table's points. */
double phev_wear_kmax_fec(const phev_wear_params *w);

/* K_max = C_nom * phev_wear_kmax_fec, in Ah. */
double phev_wear_kmax_ah(const phev_wear_params *w, double c_nom_ah);

/* phi_dod = 1 + (K_max - min(K, K_max)) / K_max with K = C_deg * DOD * n(DOD). */
double phev_wear_phi_dod(const phev_wear_params *w, double c_deg_ah, double kmax_ah, double soc);

/* Calendar wear rate in 1/s at a SOC and temperature: Arrhenius times phi_soc(SOC), times
 * phi_dod under the thesis model. */
double phev_wear_calendar_rate(const phev_wear_params *w, double phi_dod, double soc,
                               double temp_c);

/* Capacity in Ah of a pack of nominal capacity c_nom_ah at degradation delta_b. */
double phev_wear_capacity_ah(const phev_wear_params *w, double c_nom_ah, double delta_b);

#endif
