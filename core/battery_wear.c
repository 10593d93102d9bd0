#include "battery_wear.h"

#include <math.h>
#include <stddef.h>

#define SECONDS_PER_YEAR (365.0 * 86400.0)

const char *const phev_calendar_model_names[] = {"thesis", "storage_soc", NULL};

int phev_wear_check(const phev_wear_params *w, phev_error *err) {
    if (phev_table_check(&w->cycle_life, 1.0, 1e9, "/battery/cycle_life", err)) return -1;
    if (!(w->cycle_life.x[0] > 0.0) || w->cycle_life.x[w->cycle_life.n - 1] > 1.0)
        return phev_fail(err, "/battery/cycle_life",
                         "DOD points must lie in (0, 1] (the curve is interpolated in log n over "
                         "log DOD; below the first point its throughput DOD*n is held)");
    if (!(w->eol_capacity > 0.0 && w->eol_capacity < 1.0))
        return phev_fail(err, "/battery/eol_capacity", "must be in (0, 1), got %g",
                         w->eol_capacity);
    if (!(w->activation_energy_j_mol >= 0.0 && w->activation_energy_j_mol <= 300e3))
        return phev_fail(err, "/battery/activation_energy_j_mol", "must be in [0, 300000]");
    if (!(w->temp_ref_c >= -40.0 && w->temp_ref_c <= 80.0))
        return phev_fail(err, "/battery/temp_ref_c", "must be in [-40, 80]");
    if (!(w->float_life_years >= 0.1 && w->float_life_years <= 100.0))
        return phev_fail(err, "/battery/float_life_years", "must be in [0.1, 100]");
    if (w->calendar_model != PHEV_CALENDAR_THESIS && w->calendar_model != PHEV_CALENDAR_STORAGE_SOC)
        return phev_fail(err, "/battery/calendar_model", "must be \"thesis\" or \"storage_soc\"");
    return phev_table_check(&w->storage_soc_stress, 0.0, 100.0, "/battery/storage_soc_stress", err);
}

double phev_wear_throughput_fec(const phev_wear_params *w, double dod) {
    const phev_table *t = &w->cycle_life;
    int last = t->n - 1;
    if (dod <= t->x[0]) return t->x[0] * t->y[0];
    if (dod >= t->x[last]) return t->x[last] * t->y[last];
    int i = 0;
    while (i + 1 < last && t->x[i + 1] <= dod) i++;
    double f = log(dod / t->x[i]) / log(t->x[i + 1] / t->x[i]);
    return dod * exp(log(t->y[i]) + f * log(t->y[i + 1] / t->y[i]));
}

double phev_wear_cycles(const phev_wear_params *w, double dod) {
    return phev_wear_throughput_fec(w, dod) / dod;
}

double phev_wear_kmax_fec(const phev_wear_params *w) {
    double best = 0.0;
    for (int i = 0; i < w->cycle_life.n; i++)
        best = fmax(best, w->cycle_life.x[i] * w->cycle_life.y[i]);
    return best;
}

double phev_wear_kmax_ah(const phev_wear_params *w, double c_nom_ah) {
    return c_nom_ah * phev_wear_kmax_fec(w);
}

double phev_wear_phi_dod(const phev_wear_params *w, double c_deg_ah, double kmax_ah, double soc) {
    double dod = fmin(fmax(1.0 - soc, 0.0), 1.0);
    double k = c_deg_ah * phev_wear_throughput_fec(w, dod);
    return 1.0 + (kmax_ah - fmin(k, kmax_ah)) / kmax_ah;
}

double phev_wear_calendar_rate(const phev_wear_params *w, double phi_dod, double soc,
                               double temp_c) {
    double t = temp_c + 273.15, t_ref = w->temp_ref_c + 273.15;
    double arrhenius = exp(-(w->activation_energy_j_mol / PHEV_R_GAS) * (1.0 / t - 1.0 / t_ref));
    double stress = phev_table_eval(&w->storage_soc_stress, soc);
    if (w->calendar_model == PHEV_CALENDAR_THESIS) stress *= phi_dod;
    return arrhenius * stress / (w->float_life_years * SECONDS_PER_YEAR);
}

double phev_wear_capacity_ah(const phev_wear_params *w, double c_nom_ah, double delta_b) {
    return c_nom_ah * (1.0 - delta_b * (1.0 - w->eol_capacity));
}
