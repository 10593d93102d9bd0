#include "battery_wear.h"

#include <math.h>

#define SECONDS_PER_YEAR (365.0 * 86400.0)

int phev_wear_check(const phev_wear_params *w, phev_error *err) {
    if (phev_table_check(&w->cycle_life, 1.0, 1e9, "/battery/cycle_life", err)) return -1;
    if (w->cycle_life.x[0] < 0.0 || w->cycle_life.x[w->cycle_life.n - 1] > 1.0)
        return phev_fail(err, "/battery/cycle_life", "DOD points must lie in [0, 1]");
    if (!(w->eol_capacity > 0.0 && w->eol_capacity < 1.0))
        return phev_fail(err, "/battery/eol_capacity", "must be in (0, 1), got %g",
                         w->eol_capacity);
    if (!(w->activation_energy_j_mol >= 0.0 && w->activation_energy_j_mol <= 300e3))
        return phev_fail(err, "/battery/activation_energy_j_mol", "must be in [0, 300000]");
    if (!(w->temp_ref_c >= -40.0 && w->temp_ref_c <= 80.0))
        return phev_fail(err, "/battery/temp_ref_c", "must be in [-40, 80]");
    if (!(w->float_life_years >= 0.1 && w->float_life_years <= 100.0))
        return phev_fail(err, "/battery/float_life_years", "must be in [0.1, 100]");
    return phev_table_check(&w->storage_soc_stress, 0.0, 100.0, "/battery/storage_soc_stress", err);
}

double phev_wear_kmax_ah(const phev_wear_params *w, double c_nom_ah) {
    double best = 0.0;
    for (int i = 1; i <= 10000; i++) {
        double dod = i / 10000.0;
        best = fmax(best, dod * phev_table_eval(&w->cycle_life, dod));
    }
    for (int i = 0; i < w->cycle_life.n; i++)
        if (w->cycle_life.x[i] > 0.0) best = fmax(best, w->cycle_life.x[i] * w->cycle_life.y[i]);
    return c_nom_ah * best;
}

double phev_wear_phi_dod(const phev_wear_params *w, double c_deg_ah, double kmax_ah, double soc) {
    double dod = fmin(fmax(1.0 - soc, 0.0), 1.0);
    double k = c_deg_ah * dod * phev_table_eval(&w->cycle_life, dod);
    return 1.0 + (kmax_ah - fmin(k, kmax_ah)) / kmax_ah;
}

double phev_wear_calendar_rate(const phev_wear_params *w, double phi_dod, double soc,
                               double temp_c) {
    double t = temp_c + 273.15, t_ref = w->temp_ref_c + 273.15;
    double arrhenius = exp(-(w->activation_energy_j_mol / PHEV_R_GAS) * (1.0 / t - 1.0 / t_ref));
    return arrhenius * phi_dod * phev_table_eval(&w->storage_soc_stress, soc) /
           (w->float_life_years * SECONDS_PER_YEAR);
}

double phev_wear_capacity_ah(const phev_wear_params *w, double c_nom_ah, double delta_b) {
    return c_nom_ah * (1.0 - delta_b * (1.0 - w->eol_capacity));
}
