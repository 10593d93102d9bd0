/* Plug-in grid charger (model.md section 7): constant current at the charger's maximum power
 * until the cell voltage reaches v_cell_cv, then constant voltage with a tapering current, until
 * SOC_full, the cut-off current, or the time available. Wall energy is the DC power over the
 * charger's efficiency at that load. Lead-acid's float stage after SOC_full is not simulated. */
#ifndef PHEV_CHARGER_H
#define PHEV_CHARGER_H

#include <math.h>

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

/* Wall power that delivers p_dc at the battery, given eta over the wall-side load. */
double phev_charger_wall_for_dc(const phev_charger *c, double p_dc);

/* The same charge one second at a time, so that a caller can step it beside other work (the
 * day's drive does, day.c): a charge's seconds are one chain of dependent operations that leaves
 * most of the processor idle. phev_charge is phev_charging_begin, phev_charging_step until it
 * returns 0, and phev_charging_end, defined here so that phev_charge's loop keeps the state in
 * registers. */
typedef struct {
    const phev_charger *c;
    const phev_battery *b;
    const phev_pack_day *p;
    phev_charge_trace *trace;
    double soc, max_s, cutoff_a, p_cc_w;
    double last_dc, last_wall; /* the CC phase asks the same wall power every second */
    phev_row_cache row;
    phev_charge_result acc;
    int done;
} phev_charging;

static inline void phev_charging_begin(phev_charging *g, const phev_charger *c,
                                       const phev_battery *b, const phev_pack_day *p, double soc,
                                       double max_s, phev_charge_trace *trace) {
    g->c = c;
    g->b = b;
    g->p = p;
    g->trace = trace;
    g->soc = soc;
    g->max_s = max_s;
    g->cutoff_a = c->cutoff_c_rate * phev_battery_capacity_ah(b);
    g->p_cc_w = c->power_max_w * phev_table_eval(&c->efficiency, 1.0);
    g->last_dc = NAN;
    g->last_wall = 0.0;
    g->row = (phev_row_cache)PHEV_ROW_CACHE_INIT;
    g->acc = (phev_charge_result){0.0, 0.0, 0.0, 0.0, 0.0, 0};
    g->done = 0;
    if (trace) trace->n = 0;
}

static inline void phev_charge_trace_add(phev_charge_trace *trace, double soc,
                                         const phev_charge_result *acc) {
    if (!trace || trace->n >= trace->cap) return;
    trace->soc[trace->n] = soc;
    trace->wall_j[trace->n] = acc->wall_j;
    trace->wear_cal[trace->n] = acc->wear_cal;
    trace->n++;
}

/* DC power into the pack this second on its table row: the CC power at the wall limit
 * (p_cc_w), lowered to hold the CV voltage, the battery's own charge limit, and nothing above
 * soc_hard_max. */
static inline double phev_charge_power_w(const phev_charger *c, const phev_battery *b,
                                         const phev_pack_day *p, const phev_lut_row *r, double f,
                                         double soc, double p_cc_w) {
    double p_min = soc >= p->soc_hard_max ? 0.0 : PHEV_LERP(r, p_chg_min, f);
    double p_dc = p_cc_w < -p_min ? p_cc_w : -p_min;
    double em = PHEV_LERP(r, em, f), res = PHEV_LERP(r, r_chg, f);
    double v_cv = c->v_cell_cv * b->n_series;
    double i_cv = (v_cv - em) / res; /* charge current that puts the terminal at v_cv */
    double p_cv = i_cv > 0.0 ? em * i_cv + res * i_cv * i_cv : 0.0;
    double held = p_dc < p_cv ? p_dc : p_cv;
    return held > 0.0 ? held : 0.0;
}

/* One second of the charge; 0 once it has ended (full, cut off, or out of time). */
static inline int phev_charging_step(phev_charging *g) {
    if (g->done) return 0;
    double soc = g->soc;
    if (!(soc < g->b->soc_full && g->acc.time_s < g->max_s)) {
        g->done = 1;
        return 0;
    }
    phev_charge_trace_add(g->trace, soc, &g->acc);
    double f;
    const phev_lut_row *r = phev_pack_row_cached(g->p, soc, &f, &g->row);
    /* The second at the CC power, computed beside the power limit (which it almost always is)
     * instead of after it: the chain from one second to the next is then one step. */
    double cyc = 0.0, current = 0.0, wear_cal = g->acc.wear_cal;
    double next = phev_pack_step_at(g->p, r, f, soc, -g->p_cc_w, &cyc, &wear_cal, &current);
    double p_dc = phev_charge_power_w(g->c, g->b, g->p, r, f, soc, g->p_cc_w);
    if (p_dc != g->p_cc_w) {
        wear_cal = g->acc.wear_cal;
        next = phev_pack_step_at(g->p, r, f, soc, -p_dc, &cyc, &wear_cal, &current);
    }
    g->acc.wear_cal = wear_cal;
    if (p_dc <= 0.0 || -current < g->cutoff_a) {
        g->done = 1;
        return 0;
    }
    if (!(p_dc == g->last_dc && signbit(p_dc) == signbit(g->last_dc))) {
        g->last_dc = p_dc;
        g->last_wall = phev_charger_wall_for_dc(g->c, p_dc);
    }
    g->acc.wall_j += g->last_wall;
    g->acc.stored_j += p_dc;
    g->acc.time_s += 1.0;
    g->soc = next;
    return 1;
}

static inline void phev_charging_end(phev_charging *g, phev_charge_result *out) {
    phev_charge_trace_add(g->trace, g->soc, &g->acc);
    g->acc.soc_end = g->soc;
    g->acc.reached_full = g->soc >= g->b->soc_full;
    *out = g->acc;
}

#endif
