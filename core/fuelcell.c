#include "fuelcell.h"

#include <math.h>

int phev_fuelcell_check(const phev_fuelcell *fc, phev_error *err) {
    const phev_range r[] = {
        {"/fuelcell/power_max_w", fc->power_max_w, 0, 2e6},
        {"/fuelcell/eol_voltage_loss", fc->eol_voltage_loss, 0.001, 0.9},
        {"/fuelcell/v_cell_nom", fc->v_cell_nom, 0.1, 1.5},
        {"/fuelcell/k_field", fc->k_field, 0, 100},
        {"/fuelcell/v_start_stop_uv", fc->v_start_stop_uv, 0, 1e4},
        {"/fuelcell/v_load_change_uv", fc->v_load_change_uv, 0, 1e4},
        {"/fuelcell/v_idle_uv_per_h", fc->v_idle_uv_per_h, 0, 1e4},
        {"/fuelcell/v_high_uv_per_h", fc->v_high_uv_per_h, 0, 1e4},
        {"/fuelcell/u_idle", fc->u_idle, 0, 1},
        {"/fuelcell/u_high", fc->u_high, 0, 1},
        {"/fuelcell/h2_tank_kg", fc->h2_tank_kg, 0, 1000},
    };
    if (phev_check_ranges(r, (int)(sizeof r / sizeof r[0]), err)) return -1;
    if (!(fc->u_idle <= fc->u_high))
        return phev_fail(err, "/fuelcell/u_idle", "must not exceed u_high");
    if (phev_table_check(&fc->efficiency, 0.0, 1.0, "/fuelcell/efficiency", err) ||
        phev_table_check(&fc->converter_efficiency, 0.05, 1.0, "/fuelcell/converter_efficiency",
                         err))
        return -1;
    for (int i = 0; i < fc->efficiency.n; i++)
        if (fc->efficiency.x[i] > 0.0 && fc->efficiency.y[i] <= 0.0)
            return phev_fail(err, "/fuelcell/efficiency",
                             "efficiency must be positive wherever u > 0 (point %d)", i);
    return 0;
}

double phev_fc_voltage_loss(const phev_fuelcell *fc, double delta_fc) {
    return fmin(fmax(delta_fc, 0.0), 1.0) * fc->eol_voltage_loss;
}

double phev_fc_bus_w(const phev_fuelcell *fc, double u) {
    return u * fc->power_max_w * phev_table_eval(&fc->converter_efficiency, u);
}

double phev_fc_h2_kg_s(const phev_fuelcell *fc, double u, double delta_fc) {
    if (u <= 0.0) return 0.0;
    double eta = phev_table_eval(&fc->efficiency, u) * (1.0 - phev_fc_voltage_loss(fc, delta_fc));
    return u * fc->power_max_w / eta / PHEV_HHV_H2_J_KG;
}

double phev_fc_command_for_bus_w(const phev_fuelcell *fc, double p_bus_w) {
    if (p_bus_w <= 0.0 || fc->power_max_w <= 0.0) return 0.0;
    if (p_bus_w >= phev_fc_bus_w(fc, 1.0)) return 1.0;
    double lo = 0.0, hi = 1.0; /* bus power rises with u; bisection copes with any eta_conv curve */
    for (int i = 0; i < 50; i++) {
        double mid = 0.5 * (lo + hi);
        if (phev_fc_bus_w(fc, mid) < p_bus_w)
            lo = mid;
        else
            hi = mid;
    }
    return hi; /* delivers at least p_bus_w (a shortfall of 1e-11 W would still count) */
}

double phev_fc_time_uv_per_s(const phev_fuelcell *fc, double u) {
    if (u <= 0.0) return 0.0;
    if (u < fc->u_idle) return fc->k_field * fc->v_idle_uv_per_h / 3600.0;
    if (u > fc->u_high) return fc->k_field * fc->v_high_uv_per_h / 3600.0;
    return 0.0;
}

double phev_fc_transition_uv(const phev_fuelcell *fc, double u_old, double u_new) {
    double uv = fc->v_load_change_uv * fabs(u_new - u_old);
    if (u_old <= 0.0 && u_new > 0.0) uv += fc->v_start_stop_uv;
    return fc->k_field * uv;
}

double phev_fc_delta_of_uv(const phev_fuelcell *fc, double uv) {
    return uv * 1e-6 / (fc->v_cell_nom * fc->eol_voltage_loss);
}
