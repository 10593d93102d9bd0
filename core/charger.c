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

/* fmin and fmax for numbers (no NaN reaches them here), inlined */
static inline double min_of(double a, double b) {
    return a < b ? a : b;
}

static inline double max_of(double a, double b) {
    return a > b ? a : b;
}

/* DC power into the pack this second on its table row: the CC power at the wall limit
 * (p_cc_w), lowered to hold the CV voltage, the battery's own charge limit, and nothing above
 * soc_hard_max. */
static double charge_power_w(const phev_charger *c, const phev_battery *b, const phev_pack_day *p,
                             const phev_lut_row *r, double f, double soc, double p_cc_w) {
    double p_min = soc >= p->soc_hard_max ? 0.0 : PHEV_LERP(r, p_chg_min, f);
    double p_dc = min_of(p_cc_w, -p_min);
    double em = PHEV_LERP(r, em, f), res = PHEV_LERP(r, r_chg, f);
    double v_cv = c->v_cell_cv * b->n_series;
    double i_cv = (v_cv - em) / res; /* charge current that puts the terminal at v_cv */
    double p_cv = i_cv > 0.0 ? em * i_cv + res * i_cv * i_cv : 0.0;
    return max_of(min_of(p_dc, p_cv), 0.0);
}

static void trace_add(phev_charge_trace *trace, double soc, const phev_charge_result *out) {
    if (!trace || trace->n >= trace->cap) return;
    trace->soc[trace->n] = soc;
    trace->wall_j[trace->n] = out->wall_j;
    trace->wear_cal[trace->n] = out->wear_cal;
    trace->n++;
}

void phev_charge(const phev_charger *c, const phev_battery *b, const phev_pack_day *p, double soc,
                 double max_s, phev_charge_result *out, phev_charge_trace *trace) {
    phev_charge_result acc; /* kept in registers: `out` may alias the trace */
    memset(&acc, 0, sizeof acc);
    double cutoff_a = c->cutoff_c_rate * phev_battery_capacity_ah(b);
    double p_cc_w = c->power_max_w * phev_table_eval(&c->efficiency, 1.0);
    double last_dc = NAN, last_wall = 0.0; /* the CC phase asks the same wall power every second */
    phev_row_cache row = PHEV_ROW_CACHE_INIT;
    if (trace) trace->n = 0;
    while (soc < b->soc_full && acc.time_s < max_s) {
        trace_add(trace, soc, &acc);
        double f;
        const phev_lut_row *r = phev_pack_row_cached(p, soc, &f, &row);
        /* The second at the CC power, computed beside the power limit (which it almost always
         * is) instead of after it: the chain from one second to the next is then one step. */
        double cyc = 0.0, current = 0.0, wear_cal = acc.wear_cal;
        double next = phev_pack_step_at(p, r, f, soc, -p_cc_w, &cyc, &wear_cal, &current);
        double p_dc = charge_power_w(c, b, p, r, f, soc, p_cc_w);
        if (p_dc != p_cc_w) {
            wear_cal = acc.wear_cal;
            next = phev_pack_step_at(p, r, f, soc, -p_dc, &cyc, &wear_cal, &current);
        }
        acc.wear_cal = wear_cal;
        if (p_dc <= 0.0 || -current < cutoff_a) break;
        if (!(p_dc == last_dc && signbit(p_dc) == signbit(last_dc))) {
            last_dc = p_dc;
            last_wall = wall_for_dc(c, p_dc);
        }
        acc.wall_j += last_wall;
        acc.stored_j += p_dc;
        acc.time_s += 1.0;
        soc = next;
    }
    trace_add(trace, soc, &acc);
    acc.soc_end = soc;
    acc.reached_full = soc >= b->soc_full;
    *out = acc;
}
