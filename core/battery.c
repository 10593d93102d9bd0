#include "battery.h"

#include <stdatomic.h>
#include <string.h>

int phev_battery_check(const phev_battery *b, phev_error *err) {
    if (b->n_series < 1 || b->n_series > 2000)
        return phev_fail(err, "/battery/n_series", "must be 1 to 2000, got %d", b->n_series);
    if (b->n_parallel < 1 || b->n_parallel > 1000)
        return phev_fail(err, "/battery/n_parallel", "must be 1 to 1000, got %d", b->n_parallel);
    const phev_range r[] = {
        {"/battery/cell_capacity_ah", b->cell_capacity_ah, 0.1, 5000},
        {"/battery/v_cell_min", b->v_cell_min, 0.1, 10},
        {"/battery/v_cell_max", b->v_cell_max, 0.1, 10},
        {"/battery/i_cell_discharge_max_a", b->i_cell_discharge_max_a, 0.1, 1e5},
        {"/battery/i_cell_charge_max_a", b->i_cell_charge_max_a, 0.1, 1e5},
        {"/battery/soc_hard_min", b->soc_hard_min, 0, 1},
        {"/battery/soc_hard_max", b->soc_hard_max, 0, 1},
        {"/battery/soc_min", b->soc_min, 0, 1},
        {"/battery/soc_max", b->soc_max, 0, 1},
        {"/battery/soc_full", b->soc_full, 0.05, 1},
        {"/battery/soc_initial", b->soc_initial, 0, 1},
        {"/battery/temp_c", b->temp_c, -40, 80},
    };
    if (phev_check_ranges(r, (int)(sizeof r / sizeof r[0]), err)) return -1;
    if (!(b->v_cell_min < b->v_cell_max))
        return phev_fail(err, "/battery/v_cell_min", "must be below v_cell_max");
    if (!(b->soc_hard_min < b->soc_hard_max))
        return phev_fail(err, "/battery/soc_hard_min", "must be below soc_hard_max");
    if (!(b->soc_hard_min <= b->soc_min && b->soc_min < b->soc_max &&
          b->soc_max <= b->soc_hard_max))
        return phev_fail(err, "/battery/soc_min",
                         "need soc_hard_min <= soc_min < soc_max <= soc_hard_max");
    if (!(b->soc_full > b->soc_hard_min && b->soc_full <= b->soc_hard_max))
        return phev_fail(err, "/battery/soc_full", "must lie in (soc_hard_min, soc_hard_max]");
    if (b->soc_initial < b->soc_hard_min || b->soc_initial > b->soc_hard_max)
        return phev_fail(err, "/battery/soc_initial", "must lie within the hard SOC limits");
    if (phev_table_check(&b->ocv_v, 0.1, 10, "/battery/ocv_v", err) ||
        phev_table_check(&b->r_discharge_ohm, 1e-6, 10, "/battery/r_discharge_ohm", err) ||
        phev_table_check(&b->r_charge_ohm, 1e-6, 10, "/battery/r_charge_ohm", err) ||
        phev_table_check(&b->charge_acceptance, 0.01, 1, "/battery/charge_acceptance", err) ||
        phev_table_check(&b->rate_capacity, 0.01, 10, "/battery/rate_capacity", err))
        return -1;
    /* At the charger's target the cell must still accept charge below its voltage ceiling. */
    if (phev_table_eval(&b->ocv_v, b->soc_full) >= b->v_cell_max)
        return phev_fail(err, "/battery/v_cell_max",
                         "the open-circuit voltage at soc_full already reaches v_cell_max");
    return phev_wear_check(&b->wear, err);
}

double phev_battery_capacity_ah(const phev_battery *b) {
    return b->cell_capacity_ah * b->n_parallel;
}

double phev_battery_energy_kwh(const phev_battery *b) {
    /* nominal energy: capacity times the OCV averaged over SOC 0..1 */
    double v = 0.0;
    for (int i = 0; i < 100; i++) v += phev_table_eval(&b->ocv_v, (i + 0.5) / 100.0);
    return phev_battery_capacity_ah(b) * (v / 100.0) * b->n_series / 1000.0;
}

/* The columns that change with the pack's age. */
static void age_row(const phev_battery *b, double soc, double c_deg, double kmax,
                    phev_lut_row *row) {
    row->phi = phev_wear_phi_dod(&b->wear, c_deg, kmax, soc);
    row->cal = phev_wear_calendar_rate(&b->wear, row->phi, soc, b->temp_c);
}

static void fill_row(const phev_battery *b, double soc, double c_deg, double kmax,
                     phev_lut_row *row) {
    double ns = b->n_series, np = b->n_parallel;
    row->em = ns * phev_table_eval(&b->ocv_v, soc);
    row->r_dis = ns * phev_table_eval(&b->r_discharge_ohm, soc) / np;
    row->r_chg = ns * phev_table_eval(&b->r_charge_ohm, soc) / np;
    row->eps = phev_table_eval(&b->charge_acceptance, soc);
    double e = row->em;
    double i_dis = fmin(b->i_cell_discharge_max_a * np, (e - ns * b->v_cell_min) / row->r_dis);
    i_dis = fmin(i_dis, e / (2.0 * row->r_dis));
    row->p_dis_max = i_dis > 0.0 ? e * i_dis - row->r_dis * i_dis * i_dis : 0.0;
    double i_chg = fmax(-b->i_cell_charge_max_a * np, (e - ns * b->v_cell_max) / row->r_chg);
    row->p_chg_min = i_chg < 0.0 ? e * i_chg - row->r_chg * i_chg * i_chg : 0.0;
    age_row(b, soc, c_deg, kmax, row);
}

static void age_pack(const phev_battery *b, double delta_b, phev_pack_day *out, int whole) {
    double c_nom = phev_battery_capacity_ah(b);
    double c_deg = phev_wear_capacity_ah(&b->wear, c_nom, delta_b);
    double kmax = phev_wear_kmax_ah(&b->wear, c_nom);
    for (int i = 0; i <= PHEV_LUT_N; i++) {
        double soc = (double)i / PHEV_LUT_N;
        if (whole)
            fill_row(b, soc, c_deg, kmax, &out->lut[i]);
        else
            age_row(b, soc, c_deg, kmax, &out->lut[i]);
    }
    out->capacity_ah = c_deg;
    out->inv_capacity_as = 1.0 / (c_deg * 3600.0);
    out->inv_kmax_as = 1.0 / (kmax * 3600.0);
}

void phev_pack_day_age(const phev_battery *b, double delta_b, phev_pack_day *p) {
    age_pack(b, delta_b, p, 0);
}

void phev_pack_day_build(const phev_battery *b, double delta_b, phev_pack_day *out) {
    static atomic_ulong builds;
    age_pack(b, delta_b, out, 1);
    out->fixed_id = atomic_fetch_add(&builds, 1) + 1;
    out->soc_hard_min = b->soc_hard_min;
    out->soc_hard_max = b->soc_hard_max;
    const phev_table *rc = &b->rate_capacity;
    out->has_rate = 0;
    for (int i = 0; i < rc->n; i++)
        if (rc->y[i] != 1.0) out->has_rate = 1;
    double i_max = b->i_cell_discharge_max_a * b->n_parallel;
    out->rate_scale = PHEV_RATE_LUT_N / i_max;
    for (int k = 0; k <= PHEV_RATE_LUT_N; k++)
        out->inv_rate[k] = 1.0 / phev_table_eval(rc, (k / out->rate_scale) / b->n_parallel);
}

double phev_pack_calendar_rate(const phev_pack_day *p, double soc) {
    double f;
    const phev_lut_row *r = phev_pack_row(p, soc, &f);
    return PHEV_LERP(r, cal, f);
}
