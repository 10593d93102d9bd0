#include "charger.h"

#include <math.h>
#include <string.h>

int phev_charger_check(const phev_charger *c, const phev_battery *b, phev_error *err) {
    if (!(c->power_max_w >= 100.0 && c->power_max_w <= 1e6))
        return phev_fail(err, "/charger/power_max_w", "%g is outside [100, 1e6]", c->power_max_w);
    if (!(c->cutoff_c_rate >= 0.0 && c->cutoff_c_rate <= 1.0))
        return phev_fail(err, "/charger/cutoff_c_rate", "must be in [0, 1]");
    if (!(c->v_cell_cv > 0.0 && c->v_cell_cv <= b->v_cell_max))
        return phev_fail(err, "/charger/v_cell_cv", "must be in (0, battery v_cell_max]");
    if (phev_table_eval(&b->ocv_v, b->soc_full) >= c->v_cell_cv)
        return phev_fail(err, "/charger/v_cell_cv",
                         "the open-circuit voltage at soc_full already reaches v_cell_cv");
    return phev_table_check(&c->efficiency, 0.05, 1.0, "/charger/efficiency", err);
}

/* Wall power that delivers p_dc at the battery, given eta over the wall-side load. */
static double wall_for_dc(const phev_charger *c, double p_dc) {
    double p_wall = p_dc / phev_table_eval(&c->efficiency, p_dc / c->power_max_w);
    for (int i = 0; i < 4; i++)
        p_wall = p_dc / phev_table_eval(&c->efficiency, p_wall / c->power_max_w);
    return p_wall;
}

/* DC power into the pack this second: the CC power at the wall limit, lowered to hold the CV
 * voltage, the battery's own charge limit, and nothing above soc_hard_max. */
static double charge_power_w(const phev_charger *c, const phev_battery *b, const phev_pack_day *p,
                             double soc) {
    double p_dc = c->power_max_w * phev_table_eval(&c->efficiency, 1.0);
    double p_max, p_min;
    phev_pack_limits(p, soc, &p_max, &p_min);
    p_dc = fmin(p_dc, -p_min);
    double f;
    const phev_lut_row *r = phev_pack_row(p, soc, &f);
    double em = PHEV_LERP(r, em, f), res = PHEV_LERP(r, r_chg, f);
    double v_cv = c->v_cell_cv * b->n_series;
    double i_cv = (v_cv - em) / res; /* charge current that puts the terminal at v_cv */
    double p_cv = i_cv > 0.0 ? em * i_cv + res * i_cv * i_cv : 0.0;
    return fmax(fmin(p_dc, p_cv), 0.0);
}

void phev_charge(const phev_charger *c, const phev_battery *b, const phev_pack_day *p, double soc,
                 double max_s, phev_charge_result *out, phev_charge_trace *trace) {
    memset(out, 0, sizeof *out);
    double cutoff_a = c->cutoff_c_rate * phev_battery_capacity_ah(b);
    if (trace) trace->n = 0;
    while (soc < b->soc_full && out->time_s < max_s) {
        if (trace && trace->n < trace->cap) {
            trace->soc[trace->n] = soc;
            trace->wall_j[trace->n] = out->wall_j;
            trace->wear_cal[trace->n] = out->wear_cal;
            trace->n++;
        }
        double p_dc = charge_power_w(c, b, p, soc);
        double cyc = 0.0, current = 0.0;
        double next = phev_pack_step(p, soc, -p_dc, &cyc, &out->wear_cal, &current);
        if (p_dc <= 0.0 || -current < cutoff_a) break;
        out->wall_j += wall_for_dc(c, p_dc);
        out->stored_j += p_dc;
        out->time_s += 1.0;
        soc = next;
    }
    if (trace && trace->n < trace->cap) {
        trace->soc[trace->n] = soc;
        trace->wall_j[trace->n] = out->wall_j;
        trace->wear_cal[trace->n] = out->wear_cal;
        trace->n++;
    }
    out->soc_end = soc;
    out->reached_full = soc >= b->soc_full;
}
