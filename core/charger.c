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

double phev_charger_wall_for_dc(const phev_charger *c, double p_dc) {
    double p_wall = p_dc / phev_table_eval(&c->efficiency, p_dc / c->power_max_w);
    for (int i = 0; i < 4; i++)
        p_wall = p_dc / phev_table_eval(&c->efficiency, p_wall / c->power_max_w);
    return p_wall;
}

void phev_charge(const phev_charger *c, const phev_battery *b, const phev_pack_day *p, double soc,
                 double max_s, phev_charge_result *out, phev_charge_trace *trace) {
    phev_charging g; /* `out` may alias the trace: the result is kept here until the end */
    phev_charging_begin(&g, c, b, p, soc, max_s, trace);
    while (phev_charging_step(&g)) {
    }
    phev_charging_end(&g, out);
}
