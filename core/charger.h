/* Plug-in grid charger (model.md section 7): constant current at the charger's maximum power
 * until the cell voltage reaches v_cell_cv, then constant voltage with a tapering current, until
 * SOC_full, the cut-off current, or the time available. Wall energy is the DC power over the
 * charger's efficiency at that load. Lead-acid's float stage after SOC_full is not simulated. */
#ifndef PHEV_CHARGER_H
#define PHEV_CHARGER_H

#include "battery.h"
#include "error.h"
#include "table.h"

typedef struct {
    double power_max_w;    /* wall-side (AC input) power limit */
    phev_table efficiency; /* eta_ch vs wall power / power_max_w */
    double v_cell_cv;      /* constant-voltage set point per cell */
    double cutoff_c_rate;  /* stop when |I| falls below this times C_nom (per hour) */
} phev_charger;

typedef struct {
    double wall_j;   /* energy drawn from the wall */
    double stored_j; /* energy into the battery terminals */
    double time_s;   /* seconds spent charging */
    double wear_cal; /* calendar wear while charging */
    double soc_end;
    int reached_full; /* 1 if SOC_full was reached */
} phev_charge_result;

/* Optional per-second record of a charge: soc[s] at the start of second s, and the cumulative
 * wall energy and calendar wear before it; the optimiser reads its terminal cost off it. */
typedef struct {
    int cap, n;
    double *soc, *wall_j, *wear_cal;
} phev_charge_trace;

int phev_charger_check(const phev_charger *c, const phev_battery *b, phev_error *err);

/* Charges from `soc` for at most max_s seconds. */
void phev_charge(const phev_charger *c, const phev_battery *b, const phev_pack_day *p, double soc,
                 double max_s, phev_charge_result *out, phev_charge_trace *trace);

#endif
