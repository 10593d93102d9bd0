/* PEM fuel-cell system (model.md section 3): command u in [0, 1] -> bus power and hydrogen, and
 * the Pei et al. (2008) voltage-degradation count (start-stop, load change, idling, high load). */
#ifndef PHEV_FUELCELL_H
#define PHEV_FUELCELL_H

#include "error.h"
#include "table.h"

#define PHEV_HHV_H2_J_KG 141.9e6

typedef struct {
    double power_max_w;              /* P_fc_max, net system output */
    phev_table efficiency;           /* eta_fc vs u, system level, HHV basis */
    phev_table converter_efficiency; /* eta_conv vs u, DC/DC to the bus */
    double eol_voltage_loss;         /* 1 - EoL_fc: voltage loss at end of life (0.10) */
    double v_cell_nom;               /* V */
    double k_field;                  /* field-vs-lab acceleration factor */
    double v_start_stop_uv;          /* per off -> on transition */
    double v_load_change_uv;         /* per full 0 -> 1 swing of the command */
    double v_idle_uv_per_h;          /* hours with 0 < u < u_idle */
    double v_high_uv_per_h;          /* hours with u > u_high */
    double u_idle, u_high;
    double h2_tank_kg; /* hydrogen on board at the start of each day (refuelled daily) */
} phev_fuelcell;

int phev_fuelcell_check(const phev_fuelcell *fc, phev_error *err);

/* L_v = delta_fc * (1 - EoL_fc): relative cell-voltage loss, lowering efficiency. */
double phev_fc_voltage_loss(const phev_fuelcell *fc, double delta_fc);
double phev_fc_bus_w(const phev_fuelcell *fc, double u); /* P_fc * eta_conv(u) */
/* Hydrogen mass flow in kg/s: P_fc / (eta_fc(u) (1 - L_v)) / HHV. */
double phev_fc_h2_kg_s(const phev_fuelcell *fc, double u, double delta_fc);
/* The command whose bus power is p_bus_w (to 1e-15 of P_fc_max, never below it), clipped to
 * [0, 1] (cdcs load following, power assist). */
double phev_fc_command_for_bus_w(const phev_fuelcell *fc, double p_bus_w);
/* Degradation per second of operation at command u, in microvolts (idle / high terms, k_fc
 * included); 0 when off or in the neutral band. */
double phev_fc_time_uv_per_s(const phev_fuelcell *fc, double u);
/* Degradation of a change of command from u_old to u_new, in microvolts (k_fc included). */
double phev_fc_transition_uv(const phev_fuelcell *fc, double u_old, double u_new);
/* delta_fc increment for a voltage loss in microvolts. */
double phev_fc_delta_of_uv(const phev_fuelcell *fc, double uv);

#endif
