/* Battery pack electrical model (model.md sections 4 and 5): quasi-static internal resistance
 * circuit, charge acceptance, rate-dependent capacity, hard limits.
 *
 * The optimiser evaluates one second of this model hundreds of millions of times a lifetime, so
 * everything that depends only on SOC and on the day's frozen degradation is tabulated once per
 * day in a phev_pack_day (uniform SOC lookup table, linear interpolation), and the per-second
 * step is an inline function that allocates nothing. No RC branch is used anywhere: forward
 * simulation and optimiser share exactly this model. */
#ifndef PHEV_BATTERY_H
#define PHEV_BATTERY_H

#include <math.h>

#include "battery_wear.h"
#include "error.h"
#include "table.h"

typedef struct {
    int n_series, n_parallel;
    double cell_capacity_ah;       /* C_nom per cell at the reference rate and temperature */
    phev_table ocv_v;              /* cell open-circuit voltage vs SOC */
    phev_table r_discharge_ohm;    /* cell resistance vs SOC, discharging */
    phev_table r_charge_ohm;       /* cell resistance vs SOC, charging */
    phev_table charge_acceptance;  /* eps_b vs SOC */
    phev_table rate_capacity;      /* f_C vs cell discharge current in A (Peukert-type) */
    double v_cell_min, v_cell_max; /* cell voltage window under load */
    double i_cell_discharge_max_a, i_cell_charge_max_a;
    double soc_hard_min, soc_hard_max; /* hard SOC limits */
    double soc_min, soc_max;           /* optimiser's soft window */
    double soc_full;                   /* the charger stops here */
    double soc_initial;                /* SOC of a new pack on day 1 */
    double temp_c;                     /* constant pack temperature */
    phev_wear_params wear;
} phev_battery;

int phev_battery_check(const phev_battery *b, phev_error *err);
double phev_battery_capacity_ah(const phev_battery *b); /* pack C_nom */
double phev_battery_energy_kwh(const phev_battery *b);  /* nominal: C_nom * mean OCV * n_series */

#define PHEV_LUT_N 1000 /* SOC intervals of the per-day table (0.001 SOC) */
#define PHEV_RATE_LUT_N 256

typedef struct {
    double em;    /* pack OCV, V */
    double r_dis; /* pack resistance, ohm */
    double r_chg;
    double eps;       /* charge acceptance */
    double p_dis_max; /* largest deliverable power, W (voltage, current and E^2/4R limits) */
    double p_chg_min; /* most negative acceptable power, W (voltage and current limits) */
    double phi;       /* phi_dod at this SOC with the day's capacity */
    double cal;       /* calendar wear per second at this SOC */
} phev_lut_row;

typedef struct {
    phev_lut_row lut[PHEV_LUT_N + 1];
    double inv_capacity_as; /* 1 / (C_deg in A s) at the reference rate */
    double inv_kmax_as;     /* 1 / (K_max in A s) */
    double capacity_ah;     /* C_deg */
    double soc_hard_min, soc_hard_max;
    int has_rate;                         /* rate_capacity is not flat */
    double rate_scale;                    /* LUT index per A of pack current */
    double inv_rate[PHEV_RATE_LUT_N + 1]; /* 1 / f_C at pack current i / rate_scale */
    /* Which build the columns that do not age (em, resistances, eps, limits, rates) are from:
     * a number no other phev_pack_day_build gives, kept by phev_pack_day_age, so that tables
     * derived from a pack can be aged instead of rebuilt (ddp.c) */
    unsigned long fixed_id;
} phev_pack_day;

/* Tabulates the pack for a day with degradation delta_b (frozen within the day). */
void phev_pack_day_build(const phev_battery *b, double delta_b, phev_pack_day *out);

/* A pack built by phev_pack_day_build for the same battery, re-tabulated for degradation
 * delta_b: only the capacity, phi_dod and the calendar wear depend on it, so a lifetime's days
 * compute the rest once. The same bits as phev_pack_day_build(b, delta_b, p). */
void phev_pack_day_age(const phev_battery *b, double delta_b, phev_pack_day *p);

static inline const phev_lut_row *phev_pack_row(const phev_pack_day *p, double soc, double *f) {
    double t = soc * PHEV_LUT_N;
    if (t <= 0.0) t = 0.0;
    if (t >= PHEV_LUT_N) t = PHEV_LUT_N - 1e-9;
    int i = (int)t;
    *f = t - i;
    return &p->lut[i];
}

/* phev_pack_row for a chain of seconds whose SOC moves slowly (a charge crosses a row every
 * ~15 s): while t stays on the last row, f = t - i uses the row's index kept as a double, so the
 * next second need not wait for the integer conversions (the same row and f, bit for bit). */
typedef struct {
    int i;
    double lo; /* i as a double; below 0 before the first row */
} phev_row_cache;

#define PHEV_ROW_CACHE_INIT                                                                        \
    { 0, -2.0 }

static inline const phev_lut_row *phev_pack_row_cached(const phev_pack_day *p, double soc,
                                                       double *f, phev_row_cache *c) {
    double t = soc * PHEV_LUT_N;
    if (t <= 0.0) t = 0.0;
    if (t >= PHEV_LUT_N) t = PHEV_LUT_N - 1e-9;
    if (!(t >= c->lo && t < c->lo + 1.0)) {
        c->i = (int)t;
        c->lo = c->i;
    }
    *f = t - c->lo;
    return &p->lut[c->i];
}

#define PHEV_LERP(r, field, f) ((r)[0].field + (f) * ((r)[1].field - (r)[0].field))

/* The power limits at a SOC: *p_max >= 0 deliverable, *p_min <= 0 acceptable. */
static inline void phev_pack_limits(const phev_pack_day *p, double soc, double *p_max,
                                    double *p_min) {
    double f;
    const phev_lut_row *r = phev_pack_row(p, soc, &f);
    *p_max = soc <= p->soc_hard_min ? 0.0 : PHEV_LERP(r, p_dis_max, f);
    *p_min = soc >= p->soc_hard_max ? 0.0 : PHEV_LERP(r, p_chg_min, f);
}

/* One second at battery power p_w (positive = discharge) on an already located table row: the
 * optimiser checks its limits on the same row, so the table is read once a second. The
 * discriminant's 4 R P is formed as R (4 P): scaling by 4 is exact, so both orders round the
 * same product once (bit-identical), and 4 P needs no table value, which shortens the chain
 * from one second to the next. */
static inline double phev_pack_step_at(const phev_pack_day *p, const phev_lut_row *r, double f,
                                       double soc, double p_w, double *wear_cyc, double *wear_cal,
                                       double *current_a) {
    double em = PHEV_LERP(r, em, f);
    double dq;
    *wear_cal += PHEV_LERP(r, cal, f);
    if (p_w >= 0.0) {
        double res = PHEV_LERP(r, r_dis, f);
        double disc = em * em - res * (4.0 * p_w);
        double i = 2.0 * p_w / (em + sqrt(disc > 0.0 ? disc : 0.0));
        dq = i;
        if (p->has_rate) {
            double t = i * p->rate_scale;
            if (t >= PHEV_RATE_LUT_N) t = PHEV_RATE_LUT_N - 1e-9;
            int k = (int)t;
            double g = t - k;
            dq = i * (p->inv_rate[k] + g * (p->inv_rate[k + 1] - p->inv_rate[k]));
        }
        *wear_cyc += i * PHEV_LERP(r, phi, f) * p->inv_kmax_as;
        *current_a = i;
    } else {
        double res = PHEV_LERP(r, r_chg, f);
        double i = 2.0 * p_w / (em + sqrt(em * em - res * (4.0 * p_w)));
        dq = PHEV_LERP(r, eps, f) * i;
        *current_a = i;
    }
    return soc - dq * p->inv_capacity_as;
}

/* One second at battery power p_w, which the caller keeps within phev_pack_limits. Returns the
 * SOC after the second; adds the second's cycling wear to *wear_cyc and calendar wear to
 * *wear_cal, and stores the current in *current_a. */
static inline double phev_pack_step(const phev_pack_day *p, double soc, double p_w,
                                    double *wear_cyc, double *wear_cal, double *current_a) {
    double f;
    const phev_lut_row *r = phev_pack_row(p, soc, &f);
    return phev_pack_step_at(p, r, f, soc, p_w, wear_cyc, wear_cal, current_a);
}

/* Calendar wear per second at a SOC (interpolated from the day's table). */
double phev_pack_calendar_rate(const phev_pack_day *p, double soc);

#endif
