#include "reproduce.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bank.h"
#include "compare.h"
#include "sweep.h"
#include "wear_curves.h"

const char *const phev_repro_names[] = {"paper1", "paper2", "paper3", "sensitivities", NULL};

/* Horizons and grids of the quick mode. */
#define QUICK_DAYS_COMMUTE 60
#define QUICK_DAYS_BANK 20
#define STUDY_GRID_DECISION_S 400 /* the replacement study and the sensitivities, full mode too */
#define STUDY_GRID_SOC 51
#define STUDY_GRID_U 6

/* ------------------------------------------------------------------------------------------ */
/* The thesis's figures (seed/000_6471309e8e27c2fb.txt, line numbers in brackets)              */

/* paper 1, Table 2 and the text (l. 1003-1056, 1081-1091): projected battery lives of one day */
#define T1_LIFE_DDP 715.0
#define T1_LIFE_SR 589.0
#define T1_LIFE_CDCS 589.0
#define T1_LIFE_UNMANAGED 527.0
#define T1_DAY_COST_RATIO 0.98 /* optimal's daily total over unmanaged's */
/* paper 1, Table 3 (l. 1109-1114): battery pack : H2 price ratio band */
#define T1_RATIO_LO 295.0
#define T1_RATIO_HI 545.0
/* paper 2, text (l. 2380-2433) and Table 6 (l. 2459-2467) */
static const double T2_LIFE[4] = {2297, 1874, 1602, 1365}; /* ddp, sr, cdcs, unmanaged */
static const double T2_TABLE6[4][PHEV_COMPARE_COSTS] = {
    {5140, 6915, 170, 2927, 15152},
    {4244, 6915, 761, 1058, 12978},
    {805, 6915, 1918, 955, 10593},
    {0, 6915, 2151, 0, 9066},
};
/* Table 7 (l. 2476-2484): each at its end of life over the optimal on that day, total */
static const double T2_TABLE7[4] = {1.0, 1.06, 1.02, 1.01};
/* Table 5 (l. 2403-2405): the optimal day 3 % below cdcs, 6 % below sr */
#define T2_DAY_OVER_CDCS 0.97
#define T2_DAY_OVER_SR 0.94
#define T2_SOC_FLOOR 0.60 /* "holds it consistently above 60 %" (l. 2383) */
#define T2_SOC_LATE 0.90  /* "recharging back up near 90 % during its late phase" (l. 2384) */
/* paper 3, text (l. 3581-3597, 3697-3703) and Table 3 */
static const double T3_LIFE[3] = {2000, 1824, 1667}; /* ddp, sr, cdcs */
#define T3_H2_TOTAL_KG 2194.0
#define T3_H2_LATE_DROP (-0.49) /* "decreases by as much as 49 %" in the final quarter */
#define T3_FC_WEAR_LATE (-0.19)
#define T3_BATTERY_WEAR_LATE 0.33
#define T3_GRID_LATE 15.0 /* "leaps by more than 15 times" */
/* paper 3, Fig. 10 and 11 (l. 3815-3830): 2 % cheaper at a 53 % replacement before the forfeit
 * is charged; never cheaper once it is */
#define T3_REPLACE_GAIN 0.98
#define T3_REPLACE_AT 0.53

static const char *const STRATEGY_LABEL[4] = {"optimal (ddp)", "SR", "CDCS", "unmanaged"};

/* ------------------------------------------------------------------------------------------ */
/* Rows and tables                                                                            */

static void vfmt(char *buf, size_t n, const char *fmt, va_list ap) {
    vsnprintf(buf, n, fmt, ap);
}

static phev_repro_row *add_row(phev_repro_table *t, const char *figure, const char *unit,
                               double thesis, double ours, int decimals) {
    if (t->n_rows == PHEV_REPRO_MAX_ROWS) return &t->rows[PHEV_REPRO_MAX_ROWS - 1];
    phev_repro_row *r = &t->rows[t->n_rows++];
    memset(r, 0, sizeof *r);
    snprintf(r->figure, sizeof r->figure, "%s", figure);
    snprintf(r->unit, sizeof r->unit, "%s", unit);
    r->thesis = thesis;
    r->ours = ours;
    r->decimals = decimals;
    return r;
}

static void reason(phev_repro_row *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void reason(phev_repro_row *r, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vfmt(r->reason, sizeof r->reason, fmt, ap);
    va_end(ap);
}

static int is_close(const phev_repro_row *r) {
    return !isnan(r->thesis) && r->thesis != 0.0 && fabs(r->ours / r->thesis - 1.0) <= 0.05;
}

/* A reason for a figure that may agree: within 5 % it says so, else it gives `why`. */
static void reason_unless_close(phev_repro_row *r, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
static void reason_unless_close(phev_repro_row *r, const char *fmt, ...) {
    if (is_close(r)) {
        snprintf(r->reason, sizeof r->reason, "agrees within 5 %%");
        return;
    }
    va_list ap;
    va_start(ap, fmt);
    vfmt(r->reason, sizeof r->reason, fmt, ap);
    va_end(ap);
}

static void setup(phev_repro_table *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void setup(phev_repro_table *t, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vfmt(t->setup, sizeof t->setup, fmt, ap);
    va_end(ap);
}

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec / 1e9;
}

/* ------------------------------------------------------------------------------------------ */
/* A case: vehicle, prices, cycle or bank, grid and horizon                                   */

typedef struct {
    phev_vehicle vehicle;
    phev_prices prices;
    phev_cycle cycle;
    int has_cycle;
    phev_bank bank;
    int has_bank;
    phev_dp_params dp;
    int max_days; /* 0: to the end of life */
    int quick;
    const phev_cancel *cancel; /* asked before every day of every run */
} study;

static int study_init(study *s, const char *vehicle, const char *cycle, const char *bank,
                      const phev_repro_options *o, phev_error *err) {
    memset(s, 0, sizeof *s);
    if (phev_vehicle_preset(vehicle, &s->vehicle, err)) return -1;
    s->prices = !strcmp(phev_vehicle_preset_prices(vehicle), "paper1") ? phev_prices_paper1()
                                                                       : phev_prices_default();
    if (cycle) {
        if (phev_cycle_builtin(cycle, &s->cycle, err)) return -1;
        s->has_cycle = 1;
    } else {
        if (phev_bank_preset(bank, &s->bank, err)) return -1;
        s->has_bank = 1;
    }
    s->dp = phev_dp_params_default();
    s->dp.threads = o->threads > 0 ? o->threads : 1;
    s->quick = o->quick;
    s->cancel = o->cancel;
    if (o->quick) {
        s->dp.decision_s = STUDY_GRID_DECISION_S;
        s->dp.soc_points = STUDY_GRID_SOC;
        s->dp.u_points = STUDY_GRID_U;
        s->max_days = cycle ? QUICK_DAYS_COMMUTE : QUICK_DAYS_BANK;
    }
    return 0;
}

static void study_free(study *s) {
    if (s->has_cycle) phev_cycle_free(&s->cycle);
    if (s->has_bank) phev_bank_free(&s->bank);
}

/* A case and its table's title; on failure nothing is left to free. */
static int study_open(study *s, phev_repro_table *t, const char *title, const char *vehicle,
                      const char *cycle, const char *bank, const phev_repro_options *o,
                      phev_error *err) {
    snprintf(t->title, sizeof t->title, "%s", title);
    if (!study_init(s, vehicle, cycle, bank, o, err)) return 0;
    study_free(s);
    return -1;
}

/* The study grid of the replacement study and the sensitivities (in full mode too). */
static void study_coarse(study *s) {
    s->dp.decision_s = STUDY_GRID_DECISION_S;
    s->dp.soc_points = STUDY_GRID_SOC;
    s->dp.u_points = STUDY_GRID_U;
}

static phev_run_spec study_spec(const study *s, phev_strategy_kind kind, const char *setting) {
    phev_run_spec r;
    memset(&r, 0, sizeof r);
    r.vehicle = &s->vehicle;
    r.prices = &s->prices;
    r.cycle = s->has_cycle ? &s->cycle : NULL;
    r.bank = s->has_bank ? &s->bank : NULL;
    r.strategy = phev_strategy_default(kind);
    if (setting) phev_strategy_apply_setting(setting, &r.strategy, NULL);
    r.strategy.decision_s = s->dp.decision_s;
    r.strategy.fallback_cs = kind == PHEV_STRATEGY_UNMANAGED; /* every strategy drives the trace */
    r.objective = phev_objective_default();
    r.dp = s->dp;
    r.max_days = s->max_days;
    r.cancel = s->cancel;
    return r;
}

/* The battery life a run measured, or in a horizon cut short the life projected linearly from
 * the wear so far. */
static double life_days(const phev_summary *s) {
    if (s->eol_reason && strcmp(s->eol_reason, "max_days")) return s->days;
    double wear = fmax(s->delta_b, s->delta_fc);
    return wear > 0.0 ? s->days / wear : NAN;
}

static const char *life_label(const study *s) {
    return s->quick ? " (projected from the quick horizon)" : "";
}

/* ------------------------------------------------------------------------------------------ */
/* What a lifetime's days tell: kept per day for the baseline run                             */

typedef struct {
    float h2, wear, wear_cal, fc, grid, soc_min, soc_end;
} day_record;

typedef struct {
    day_record *days;
    int n, cap;
    phev_day_result first[PHEV_COMPARE_MAX_SPECS];
    long starts[PHEV_COMPARE_MAX_SPECS];
    int failed;
} day_log;

static void log_day(void *ctx, int run, const phev_day_result *d) {
    day_log *l = ctx;
    if (d->day == 1) l->first[run] = *d;
    l->starts[run] += d->fc_starts;
    if (run != 0) return;
    if (l->n == l->cap) {
        int cap = l->cap ? 2 * l->cap : 4096;
        day_record *p = realloc(l->days, (size_t)cap * sizeof *p);
        if (!p) {
            l->failed = 1;
            return;
        }
        l->days = p;
        l->cap = cap;
    }
    day_record *r = &l->days[l->n++];
    r->h2 = (float)d->h2_kg;
    r->wear = (float)d->d_delta_b;
    r->wear_cal = (float)d->d_delta_b_cal;
    r->fc = (float)d->d_delta_fc;
    r->grid = (float)d->grid_kwh;
    r->soc_min = (float)d->soc_min;
    r->soc_end = (float)d->soc_end_drive;
}

typedef enum { F_H2, F_WEAR, F_CAL, F_FC, F_GRID, F_SOC_MIN, F_SOC_END } day_field;

static double field_of(const day_record *r, day_field f) {
    switch (f) {
    case F_H2:
        return r->h2;
    case F_WEAR:
        return r->wear;
    case F_CAL:
        return r->wear_cal;
    case F_FC:
        return r->fc;
    case F_GRID:
        return r->grid;
    case F_SOC_MIN:
        return r->soc_min;
    case F_SOC_END:
        return r->soc_end;
    }
    return NAN;
}

/* Mean of a field over days [from, to). */
static double mean_of(const day_log *l, day_field f, int from, int to) {
    double s = 0.0;
    for (int i = from; i < to; i++) s += field_of(&l->days[i], f);
    return to > from ? s / (to - from) : NAN;
}

static int compare_logged(const phev_run_spec *specs, int n, day_log *log, phev_compare_row *rows,
                          phev_error *err) {
    memset(log, 0, sizeof *log);
    int rc = phev_compare_runs(specs, n, log_day, log, rows, err);
    if (!rc && log->failed) rc = phev_fail(err, "/", "out of memory for the days");
    return rc ? -1 : 0;
}

/* ------------------------------------------------------------------------------------------ */
/* The pack's wear figures                                                                    */

typedef struct {
    double kmax_fec, phi_storage;
} wear_figures;

static wear_figures wear_of(const phev_vehicle *v) {
    const phev_battery *b = &v->battery;
    double c = phev_battery_capacity_ah(b), kmax = phev_wear_kmax_ah(&b->wear, c);
    wear_figures w = {phev_wear_kmax_fec(&b->wear),
                      phev_wear_phi_dod(&b->wear, c, kmax, b->soc_full)};
    return w;
}

static void wear_rows(phev_repro_table *t, const study *s, const char *curve, double cal_share,
                      const char *who) {
    wear_figures w = wear_of(&s->vehicle);
    phev_repro_row *r =
        add_row(t, "cycle life K_max (full equivalent cycles)", "FEC", NAN, w.kmax_fec, 0);
    reason(r, "the thesis's curve is lost (Fig. 2 / Fig. 5 carry no legible values); ours is %s",
           curve);
    r = add_row(t, "phi_dod at the storage SOC 0.95, new pack", "", 1.0, w.phi_storage, 2);
    reason_unless_close(r, "the curve's throughput at 5 %% depth is below its maximum");
    if (r->reason[0] == 'a')
        snprintf(r->reason, sizeof r->reason,
                 "agrees: the thesis reads float life as storage at full charge, phi ~ 1 there "
                 "(l. 569-574, 2009-2011)");
    r = add_row(t, "calendar share of the battery wear", "%", NAN, 100.0 * cal_share, 0);
    reason(r, "%s; the thesis gives no split", who);
}

/* ------------------------------------------------------------------------------------------ */
/* Paper 1: lsv-leadacid on udds-lsv, one optimised day                                       */

static int one_day(const study *s, phev_strategy_kind kind, const phev_prices *pr,
                   phev_day_result *d, phev_error *err) {
    phev_run_spec spec = study_spec(s, kind, NULL);
    if (pr) spec.prices = pr;
    spec.max_days = 1;
    spec.strategy.fallback_cs = 0; /* paper 1's unmanaged is ddp_nodeg */
    return phev_run_first_day(&spec, d, NULL, err);
}

/* The pack:H2 price ratio r = a_b E_pack / a_H2 of a price set. */
static double pack_ratio(const study *s, const phev_prices *pr) {
    return pr->battery_per_kwh * phev_battery_energy_kwh(&s->vehicle.battery) / pr->h2_per_kg;
}

static int paper1_bounds(const study *s, phev_ratio_bounds b[2], phev_error *err) {
    phev_run_spec base = study_spec(s, PHEV_STRATEGY_DDP, NULL);
    base.max_days = 1;
    for (int g = 0; g < 2; g++)
        if (phev_ratio_bounds_find(&base, g ? 0.12 : 0.10, 50, 5000, s->quick ? 6 : 16,
                                   s->quick ? 0.05 : 1e-3, &b[g], err))
            return -1;
    return 0;
}

static void paper1_days(phev_repro_table *t, const study *s, const phev_day_result d[4],
                        const phev_ratio_bounds *b) {
    static const char *const labels[4] = {"optimal (ddp)", "SRBEM (sr)", "CDSEM (cdcs)",
                                          "unmanaged (ddp_nodeg, paper 1's baseline)"};
    static const double thesis[4] = {T1_LIFE_DDP, T1_LIFE_SR, T1_LIFE_CDCS, T1_LIFE_UNMANAGED};
    double ratio = pack_ratio(s, &s->prices);
    for (int i = 0; i < 4; i++) {
        char fig[128];
        snprintf(fig, sizeof fig, "%s: projected battery life, 1 / day-1 wear", labels[i]);
        phev_repro_row *r = add_row(t, fig, "d", thesis[i], 1.0 / d[i].d_delta_b, 0);
        r->headline = 1;
        if (i == 0)
            reason_unless_close(r,
                                "at these prices the pack:H2 ratio is %.0f:1, above our band's "
                                "top (%.0f:1): ddp keeps the pack at SOC %.2f-%.2f on the stack, "
                                "where the SAM curve's throughput is near its maximum",
                                ratio, b->ratio_no_discharge, d[0].soc_min, d[0].soc_end_drive);
        else
            reason_unless_close(r,
                                "SAM lead-acid cycle life (the thesis's Fig. 5 is lost): SOC "
                                "down to %.2f, mean phi_dod %.2f; calendar %.0f %% of the day",
                                d[i].soc_min, d[i].phi_dod_mean,
                                100.0 * d[i].d_delta_b_cal / d[i].d_delta_b);
    }
    phev_repro_row *r = add_row(t, "optimal / unmanaged: daily total cost", "", T1_DAY_COST_RATIO,
                                d[0].cost_total / d[3].cost_total, 2);
    reason_unless_close(r,
                        "the thesis's paper-1 component prices are not legible (Fig. 18); at "
                        "ours (ratio %.0f:1) the wear ddp_nodeg ignores is dear: %.2f of its "
                        "%.2f CAD",
                        ratio, d[3].cost_battery, d[3].cost_total);
    r = add_row(t, "optimal / unmanaged: projected life", "", T1_LIFE_DDP / T1_LIFE_UNMANAGED,
                d[3].d_delta_b / d[0].d_delta_b, 2);
    reason_unless_close(r, "follows from the SOC each keeps (rows above): %.2f against %.2f",
                        d[0].soc_min, d[3].soc_min);
    double most = fmax(fmax(d[1].h2_kg, d[2].h2_kg), d[3].h2_kg);
    r = add_row(t, "optimal's H2 over the most any other strategy uses", "", NAN,
                most > 0 ? d[0].h2_kg / most : NAN, 2);
    reason(r, "the thesis: the optimal uses the most hydrogen, spread over the cycle (l. "
              "1043-1047); above 1 here means the same");
    wear_rows(t, s, "SAM lead-acid (reference-data.md 1a-i), throughput held below 30 % DOD",
              d[0].d_delta_b_cal / d[0].d_delta_b, "the optimal's day 1");
}

static void paper1_bound_rows(phev_repro_table *t, const phev_ratio_bounds b[2]) {
    for (int g = 0; g < 2; g++) {
        char fig[128];
        snprintf(fig, sizeof fig, "grid %.2f: pack:H2 ratio where wear management starts",
                 b[g].grid_per_kwh);
        phev_repro_row *r = add_row(t, fig, ":1", g ? NAN : T1_RATIO_LO, b[g].ratio_first_fc, 0);
        reason_unless_close(r, "where a kWh of wear avoided costs what the hydrogen does: it rests "
                               "on the SAM cycle life and the ADVISOR fuel-cell curve, not on the "
                               "thesis's lost curves");
        snprintf(fig, sizeof fig, "grid %.2f: pack:H2 ratio where the battery stops discharging",
                 b[g].grid_per_kwh);
        r = add_row(t, fig, ":1", g ? NAN : T1_RATIO_HI, b[g].ratio_no_discharge, 0);
        reason_unless_close(r, "the same curves; the top of the band also depends on the stack's "
                               "size (~3 kW, not stated in the thesis)");
    }
}

/* The optimal day in the middle of our band (grid 0.10), at both grid prices. */
static int paper1_grid_change(phev_repro_table *t, const study *s, const phev_ratio_bounds *b,
                              phev_error *err) {
    double ratio = sqrt(b->ratio_first_fc * b->ratio_no_discharge);
    phev_prices pr[2] = {s->prices, s->prices};
    phev_day_result d[2];
    for (int g = 0; g < 2; g++) {
        pr[g].grid_per_kwh = g ? 0.12 : 0.10;
        pr[g].battery_per_kwh =
            ratio * pr[g].h2_per_kg / phev_battery_energy_kwh(&s->vehicle.battery);
        if (one_day(s, PHEV_STRATEGY_DDP, &pr[g], &d[g], err)) return -1;
    }
    const char *what[3] = {"fuel-cell hours", "H2 (kg)", "SOC at the end of the drive"};
    for (int k = 0; k < 3; k++)
        for (int g = 0; g < 2; g++) {
            char fig[128];
            snprintf(fig, sizeof fig, "optimal day at pack:H2 %.0f:1, grid %.2f: %s", ratio,
                     pr[g].grid_per_kwh, what[k]);
            double v = k == 0 ? d[g].fc_hours : k == 1 ? d[g].h2_kg : d[g].soc_end_drive;
            phev_repro_row *r = add_row(t, fig, "", NAN, v, k == 0 ? 2 : 3);
            reason(r,
                   "the thesis shows the shift only in a figure (\"can shift strongly\"); the "
                   "cell is the middle of our band at grid 0.10, H2 %.2f /kg",
                   pr[g].h2_per_kg);
        }
    return 0;
}

static int paper1(phev_repro_table *t, const phev_repro_options *o, phev_error *err) {
    study s;
    if (study_open(&s, t, "Paper 1: lsv-leadacid on udds-lsv (one optimised day)", "lsv-leadacid",
                   "udds-lsv", NULL, o, err))
        return -1;
    setup(t,
          "lsv-leadacid, udds-lsv (97 km in 8 h), paper-1 prices (H2 %.2f /kg, battery %.0f "
          "/kWh, grid %.2f /kWh, fuel cell %.0f /kW: pack:H2 %.0f:1); day 1 from a new pack, "
          "projected life = 1 / the day's wear as paper 1; sr and cdcs at their defaults (paper "
          "1's 25 %% / 75 %% thresholds); paper 1's unmanaged is ddp with the wear left out "
          "(ddp_nodeg, l. 1007-1011); DP grid %d s, %d SOC points, %d levels; ratio bounds by "
          "scan and bisection over 50:1-5000:1.",
          s.prices.h2_per_kg, s.prices.battery_per_kwh, s.prices.grid_per_kwh, s.prices.fc_per_kw,
          pack_ratio(&s, &s.prices), s.dp.decision_s, s.dp.soc_points, s.dp.u_points);
    static const phev_strategy_kind kinds[4] = {PHEV_STRATEGY_DDP, PHEV_STRATEGY_SR,
                                                PHEV_STRATEGY_CDCS, PHEV_STRATEGY_DDP_NODEG};
    phev_day_result d[4];
    phev_ratio_bounds b[2];
    int rc = paper1_bounds(&s, b, err);
    for (int i = 0; i < 4 && !rc; i++) rc = one_day(&s, kinds[i], NULL, &d[i], err);
    if (!rc) {
        paper1_days(t, &s, d, &b[0]);
        paper1_bound_rows(t, b);
        rc = paper1_grid_change(t, &s, &b[0], err);
    }
    study_free(&s);
    return rc ? -1 : 0;
}

/* ------------------------------------------------------------------------------------------ */
/* Paper 2: sedan-lfp on the commute, whole lifetimes                                         */

static const char *const P2_SETTINGS[4] = {NULL, "sr-paper2", NULL, NULL};
static const phev_strategy_kind P2_KINDS[4] = {PHEV_STRATEGY_DDP, PHEV_STRATEGY_SR,
                                               PHEV_STRATEGY_CDCS, PHEV_STRATEGY_UNMANAGED};

static void paper2_lives(phev_repro_table *t, const study *s, const phev_compare_row *rows,
                         double cal_share) {
    for (int i = 0; i < 4; i++) {
        char fig[128];
        snprintf(fig, sizeof fig, "%s: battery life%s", STRATEGY_LABEL[i], life_label(s));
        phev_repro_row *r = add_row(t, fig, "d", T2_LIFE[i], life_days(&rows[i].summary), 0);
        r->headline = 1;
        if (is_close(r))
            reason(r,
                   "agrees within 5 %% but by another path: calendar wear at the thesis's 8-year "
                   "float life is %.0f %% of the optimal's, and it drains the pack where the "
                   "thesis's held it high (rows below)",
                   100.0 * cal_share);
        else
            reason(r,
                   "the sourced LFP cycle life (Naumann 2020, K_max %.0f full cycles) leaves "
                   "cycling ~%.0f %% of the wear, so every life sits just under the 2922-d "
                   "calendar ceiling (8-year float life); no power-law curve reaches the "
                   "thesis's spread with its calendar model (the inverse question)",
                   wear_of(&s->vehicle).kmax_fec, 100.0 * (1.0 - cal_share));
    }
}

static void paper2_costs(phev_repro_table *t, const study *s, const phev_compare_row *rows) {
    static const char *const comp[PHEV_COMPARE_COSTS] = {"H2", "battery wear", "grid",
                                                         "fuel-cell wear", "total"};
    double days = rows[0].summary.days;
    for (int k = 0; k < PHEV_COMPARE_COSTS; k++) {
        char fig[128];
        snprintf(fig, sizeof fig, "optimal: lifetime cost, %s%s", comp[k],
                 s->quick ? " (quick horizon)" : "");
        phev_repro_row *r = add_row(t, fig, "CAD", T2_TABLE6[0][k], rows[0].total[k], 0);
        if (k == 0)
            reason_unless_close(r,
                                "the thesis's optimal held the pack high on the stack (0.78 "
                                "kg/day); ours buys %.2f kg/day and refills from the grid",
                                rows[0].summary.h2_kg / days);
        else if (k == 1)
            reason_unless_close(r, "a whole pack's worth by definition (its energy differs)");
        else if (k == 2)
            reason_unless_close(r,
                                "ours refills %.1f kWh/day at the wall; the thesis's optimal "
                                "ended its drive near full (0.67 kWh/day)",
                                rows[0].summary.grid_kwh / days);
        else if (k == 3)
            reason_unless_close(r, "about one start a day at 1.16 CAD, plus load changes");
        else
            reason_unless_close(r, "the sum of the rows above");
        if (k == 1 && is_close(r))
            snprintf(r->reason, sizeof r->reason,
                     "agrees: a whole pack's worth by definition (13.8 kWh at 500 /kWh)");
    }
    for (int i = 1; i < 4; i++) {
        char fig[128];
        snprintf(fig, sizeof fig, "%s: lifetime total cost", STRATEGY_LABEL[i]);
        phev_repro_row *r = add_row(t, fig, "CAD", T2_TABLE6[i][4], rows[i].total[4], 0);
        reason_unless_close(r,
                            "over %d days against the thesis's %.0f (the lives above), each "
                            "with a fuel-cell start a day",
                            rows[i].summary.days, T2_LIFE[i]);
    }
    for (int i = 1; i < 4; i++) {
        char fig[128];
        snprintf(fig, sizeof fig, "%s: lifetime total / optimal's (table 6)", STRATEGY_LABEL[i]);
        phev_repro_row *r =
            add_row(t, fig, "", T2_TABLE6[i][4] / T2_TABLE6[0][4], rows[i].relative_total[4], 2);
        double shortest = life_days(&rows[1].summary);
        for (int k = 2; k < 4; k++) shortest = fmin(shortest, life_days(&rows[k].summary));
        reason_unless_close(r,
                            "our lives lie within %.0f %% of the optimal's (the thesis's within "
                            "41 %%), so the totals are close too",
                            100.0 * (1.0 - shortest / life_days(&rows[0].summary)));
    }
    for (int i = 1; i < 4; i++) {
        char fig[128];
        snprintf(fig, sizeof fig, "%s: total at its end of life / optimal's that day (table 7)",
                 STRATEGY_LABEL[i]);
        phev_repro_row *r = add_row(t, fig, "", T2_TABLE7[i],
                                    rows[i].has_same_day ? rows[i].relative_same_day[4] : NAN, 2);
        if (!rows[i].has_same_day)
            reason(r, "the optimal ended first: no same day to compare");
        else
            reason_unless_close(r,
                                "each rule pays a fuel-cell start a day (1.16 CAD) and more "
                                "battery wear; %s",
                                i == 1
                                    ? "SR's full-power recharge also burns H2 where the stack is "
                                      "least efficient"
                                    : "the thesis's rules paid 0.56-0.60 CAD/day of stack wear");
    }
}

static void paper2_days(phev_repro_table *t, const day_log *l, const phev_compare_row *rows) {
    phev_repro_row *r = add_row(t, "optimal / CDCS: day-1 cost (table 5)", "", T2_DAY_OVER_CDCS,
                                l->first[0].cost_total / l->first[2].cost_total, 2);
    reason_unless_close(r,
                        "cdcs pays its start of the day (%.2f CAD of stack wear on day 1, the "
                        "optimal %.2f)",
                        l->first[2].cost_fc, l->first[0].cost_fc);
    r = add_row(t, "optimal / SR: day-1 cost (table 5)", "", T2_DAY_OVER_SR,
                l->first[0].cost_total / l->first[1].cost_total, 2);
    reason_unless_close(r,
                        "sr at full power (paper 2) burns %.2f kg of H2 on day 1 at the stack's "
                        "least efficient point (ADVISOR curve), the optimal %.2f",
                        l->first[1].h2_kg, l->first[0].h2_kg);
    int n = l->n;
    r = add_row(t, "optimal: lowest SOC of the drive, lifetime mean", "", T2_SOC_FLOOR,
                mean_of(l, F_SOC_MIN, 0, n), 2);
    reason_unless_close(r,
                        "Naumann 2020's throughput falls only from %.0f to %.0f full cycles "
                        "between 20 %% and 80 %% depth (phi_dod 1.45 at 80 %%): holding the "
                        "pack high on H2 does not pay; the thesis's lost curve must fall steeper",
                        phev_naumann2020_fec_to_eol(0.2, 1.0),
                        phev_naumann2020_fec_to_eol(0.8, 1.0));
    r = add_row(t, "optimal: SOC at the end of the drive, lifetime mean", "", T2_SOC_LATE,
                mean_of(l, F_SOC_END, 0, n), 2);
    reason_unless_close(r, "the thesis's optimal refilled on the stack late in the drive; ours "
                           "leaves it to the grid: ~0.13 CAD per kWh stored (0.11 /kWh, charger "
                           "~85 %%) against ~0.15 from H2 at the stack's best efficiency, plus "
                           "its wear");
    double days = rows[0].summary.days;
    r = add_row(t, "optimal: H2 per day", "kg", T2_TABLE6[0][0] / 2.88 / T2_LIFE[0],
                rows[0].summary.h2_kg / days, 2);
    reason_unless_close(r, "follows from the SOC kept (rows above)");
    r = add_row(t, "optimal: grid energy per day", "kWh", T2_TABLE6[0][2] / 0.11 / T2_LIFE[0],
                rows[0].summary.grid_kwh / days, 2);
    reason_unless_close(r, "follows from the SOC at the end of the drive (rows above)");
    for (int k = 0; k < 3; k++) { /* optimal, SR, CDCS */
        char fig[128];
        snprintf(fig, sizeof fig, "%s: fuel-cell wear per day", STRATEGY_LABEL[k]);
        r = add_row(t, fig, "CAD/d", T2_TABLE6[k][3] / T2_LIFE[k],
                    rows[k].total[3] / rows[k].summary.days, 2);
        reason_unless_close(r,
                            "%.2f starts a day at 1.16 CAD each (13.79 uV x k = 1.72, the "
                            "thesis's Table 2) and %.1f h on; the thesis's figures imply fewer "
                            "priced starts (sensitivities)",
                            (double)l->starts[k] / rows[k].summary.days,
                            rows[k].summary.fc_hours / rows[k].summary.days);
    }
}

static int paper2(phev_repro_table *t, const phev_repro_options *o, phev_error *err) {
    study s;
    if (study_open(&s, t, "Paper 2: sedan-lfp on the commute, whole lifetimes", "sedan-lfp",
                   "commute", NULL, o, err))
        return -1;
    setup(t,
          "sedan-lfp with its defaults (Naumann 2020 LFP cycle life, eq. 20/21 calendar wear, "
          "8-year float life), the commute (US06, UDDS, NYCC out, 8 h parked, back: 53.6 km), "
          "default prices; ddp; sr with paper 2's setting (sr-paper2: u = 1 from SOC 0.25 to "
          "0.75); cdcs as vehicles run it (idle floor u 0.1, 30 s filtered demand); unmanaged "
          "with the charge-sustaining fallback so that it drives the whole trace; DP grid %d "
          "s, %d SOC points, %d levels%s.",
          s.dp.decision_s, s.dp.soc_points, s.dp.u_points,
          s.quick ? "; quick: 60 days, lives projected" : "; each to its end of life");
    phev_run_spec specs[4];
    for (int i = 0; i < 4; i++) specs[i] = study_spec(&s, P2_KINDS[i], P2_SETTINGS[i]);
    phev_compare_row rows[4];
    day_log l;
    int rc = compare_logged(specs, 4, &l, rows, err);
    if (!rc) {
        double cal = 0.0, all = 0.0;
        for (int i = 0; i < l.n; i++) cal += l.days[i].wear_cal, all += l.days[i].wear;
        paper2_lives(t, &s, rows, cal / all);
        paper2_costs(t, &s, rows);
        paper2_days(t, &l, rows);
        wear_rows(t, &s, "Naumann et al. 2020 at 1C (reference-data.md 1b-ii)", cal / all,
                  "the optimal's lifetime");
    }
    free(l.days);
    study_free(&s);
    return rc;
}

/* ------------------------------------------------------------------------------------------ */
/* Paper 3: sedan-lfp on the hwfet-161 bank                                                   */

static const char *const P3_SETTINGS[3] = {NULL, "sr-paper3", NULL};
static const phev_strategy_kind P3_KINDS[3] = {PHEV_STRATEGY_DDP, PHEV_STRATEGY_SR,
                                               PHEV_STRATEGY_CDCS};

/* The largest fall of the 30-day mean of H2 in the last quarter below the mean before it. */
static double late_h2_drop(const day_log *l, int from) {
    double before = mean_of(l, F_H2, 0, from), low = INFINITY;
    int w = 30 < l->n - from ? 30 : l->n - from;
    for (int i = from; i + w <= l->n; i++) low = fmin(low, mean_of(l, F_H2, i, i + w));
    return isfinite(low) && before > 0 ? low / before - 1.0 : NAN;
}

static void paper3_late(phev_repro_table *t, const day_log *l) {
    int from = l->n - l->n / 4; /* the final quarter, ~450 days of the thesis's 2000 */
    phev_repro_row *r = add_row(t,
                                "optimal: largest fall of the 30-day mean H2 in the last "
                                "quarter of life",
                                "", T3_H2_LATE_DROP, late_h2_drop(l, from), 2);
    reason_unless_close(r, "the same direction, weaker: with the mild depth dependence of the "
                           "sourced LFP curve wear management pays little at any age, so there "
                           "is little of it to stop late in life");
    static const day_field f[4] = {F_H2, F_FC, F_WEAR, F_GRID};
    static const char *const names[4] = {"H2", "fuel-cell wear", "battery wear", "grid energy"};
    static const double thesis[4] = {NAN, T3_FC_WEAR_LATE, T3_BATTERY_WEAR_LATE, T3_GRID_LATE};
    for (int k = 0; k < 4; k++) {
        double before = mean_of(l, f[k], 0, from), late = mean_of(l, f[k], from, l->n);
        char fig[128];
        snprintf(fig, sizeof fig, "optimal: %s per day, last quarter %s", names[k],
                 k == 3 ? "/ before" : "over before - 1");
        double v = before > 0 ? late / before - (k == 3 ? 0.0 : 1.0) : NAN;
        r = add_row(t, fig, "", thesis[k], v, 2);
        static const char *const why[4] = {
            "the late-life shift is weaker (above)", NULL, /* the starts, below */
            "the degraded capacity enters K (model.md 6.1), so a worn pack wears faster at the "
            "same depth; the thesis's optimal also stopped protecting it",
            "our optimal refills from the grid every day from the start, so there is no late "
            "leap"};
        if (why[k])
            reason_unless_close(r, "%s", why[k]);
        else
            reason_unless_close(
                r, "%.2f starts a day over the life: the stack's wear is mostly its starts",
                l->n ? (double)l->starts[0] / l->n : NAN);
    }
}

static int paper3_replacement(phev_repro_table *t, const study *s, phev_error *err) {
    study coarse = *s;
    study_coarse(&coarse);
    phev_run_spec base = study_spec(&coarse, PHEV_STRATEGY_DDP, NULL);
    static const double full[6] = {0.5, 0.6, 0.7, 0.8, 0.9, 1.0}, quick[3] = {0.005, 0.01, 1.0};
    const double *thr = s->quick ? quick : full;
    int n = s->quick ? 3 : 6, horizon = s->quick ? 2 * QUICK_DAYS_BANK : 0;
    base.max_days = 0;
    phev_replace_row rows[6];
    if (phev_replace_study(&base, thr, n, horizon, rows, err)) return -1;
    int best_with = n - 1, best_without = n - 1;
    for (int i = 0; i < n; i++) {
        if (rows[i].total_with_forfeit < rows[best_with].total_with_forfeit) best_with = i;
        if (rows[i].total_without_forfeit < rows[best_without].total_without_forfeit)
            best_without = i;
    }
    for (int i = 0; i < n; i++) {
        char fig[128];
        snprintf(fig, sizeof fig,
                 "replacement at delta_b %.3g: total, forfeit charged / not (%d d)", thr[i],
                 rows[i].days);
        phev_repro_row *q = add_row(t, fig, "CAD", NAN, rows[i].total_with_forfeit, 0);
        reason(q, "without the forfeited pack life: %.0f CAD; %d replacement%s",
               rows[i].total_without_forfeit, rows[i].replacements,
               rows[i].replacements == 1 ? "" : "s");
    }
    phev_repro_row *r = add_row(t, "replacement: cheapest threshold, forfeited life charged", "",
                                1.0, thr[best_with], 2);
    reason_unless_close(r, "replacing early pays once the forfeit is charged");
    if (r->reason[0] == 'a')
        snprintf(r->reason, sizeof r->reason,
                 "agrees: preemptive replacement never pays once the forfeited life is charged");
    r = add_row(t, "replacement: cheapest threshold, forfeit not charged", "", T3_REPLACE_AT,
                thr[best_without], 2);
    if (best_without == 0)
        reason(r,
               "thresholds %.3g-%.3g on the study grid: as in the thesis (53 %%), the earliest "
               "replacement looks cheapest while the forfeited life is not charged",
               thr[0], thr[n - 1]);
    else
        reason(r, "thresholds %.3g-%.3g on the study grid", thr[0], thr[n - 1]);
    r = add_row(t, "replacement: its total without forfeit / never replacing early", "",
                T3_REPLACE_GAIN,
                rows[best_without].total_without_forfeit / rows[n - 1].total_without_forfeit, 3);
    reason_unless_close(r, "a new pack wears as slowly as an old one here, so early packs buy "
                           "little");
    return 0;
}

static int paper3(phev_repro_table *t, const phev_repro_options *o, phev_error *err) {
    study s;
    if (study_open(&s, t, "Paper 3: sedan-lfp on the hwfet-161 bank", "sedan-lfp", NULL,
                   "hwfet-161", o, err))
        return -1;
    setup(t,
          "sedan-lfp with its defaults on the Markov bank hwfet-161 (1000 cycles of 161 km "
          "from HWFET, day d drives the bank's cycle for d), default prices; ddp, sr with "
          "paper 3's setting (sr-paper3: u = 0.30 from SOC 0.25 to 0.75), cdcs as vehicles run "
          "it; DP grid %d s, %d SOC points, %d levels%s; the replacement study (ddp, horizon "
          "twice the life) on the study grid %d s, %d, %d.",
          s.dp.decision_s, s.dp.soc_points, s.dp.u_points,
          s.quick ? "; quick: 20 days, lives projected" : "; each to its end of life",
          STUDY_GRID_DECISION_S, STUDY_GRID_SOC, STUDY_GRID_U);
    phev_run_spec specs[3];
    for (int i = 0; i < 3; i++) specs[i] = study_spec(&s, P3_KINDS[i], P3_SETTINGS[i]);
    phev_compare_row rows[3];
    day_log l;
    int rc = compare_logged(specs, 3, &l, rows, err);
    if (!rc) {
        double cal = 0.0, all = 0.0;
        for (int i = 0; i < l.n; i++) cal += l.days[i].wear_cal, all += l.days[i].wear;
        static const char *const labels[3] = {"optimal (ddp)", "SR (u 0.30)", "CDCS"};
        for (int i = 0; i < 3; i++) {
            char fig[128];
            snprintf(fig, sizeof fig, "%s: battery life%s", labels[i], life_label(&s));
            phev_repro_row *r = add_row(t, fig, "d", T3_LIFE[i], life_days(&rows[i].summary), 0);
            r->headline = 1;
            reason_unless_close(r,
                                "calendar wear is %.0f %% of the optimal's and caps any life at "
                                "2922 d; 161 km a day cycles the pack fully, which the sourced "
                                "LFP curve charges at a throughput of %.0f of its %.0f full "
                                "cycles, far milder than the thesis's lives imply",
                                100.0 * cal / all, phev_naumann2020_fec_to_eol(1.0, 1.0),
                                wear_of(&s.vehicle).kmax_fec);
        }
        phev_repro_row *r =
            add_row(t, "optimal: H2 over its life", "kg", T3_H2_TOTAL_KG, rows[0].summary.h2_kg, 0);
        reason_unless_close(r,
                            "over %d days against 2000; %.2f kg a day against %.2f: on 161 km "
                            "the pack covers ~60 km and the stack the rest, whatever the "
                            "strategy, through our assumed drivetrain and stack curves (model.md "
                            "13, the thesis gives none)",
                            rows[0].summary.days, rows[0].summary.h2_kg / rows[0].summary.days,
                            T3_H2_TOTAL_KG / T3_LIFE[0]);
        paper3_late(t, &l);
        rc = paper3_replacement(t, &s, err);
    }
    free(l.days);
    study_free(&s);
    return rc;
}

/* ------------------------------------------------------------------------------------------ */
/* Sensitivities                                                                              */

typedef struct {
    double life, cost_per_day, soc_end, fc_per_day, starts_per_day;
} outcome;

typedef struct {
    double sum;
    int n;
} soc_mean;

static void add_soc_end(void *ctx, const phev_day_result *d, const phev_profile *p) {
    (void)p;
    soc_mean *m = ctx;
    m->sum += d->soc_end_drive;
    m->n++;
}

static int outcome_of(const phev_run_spec *spec, outcome *out, phev_error *err) {
    phev_summary sum;
    soc_mean m = {0.0, 0};
    if (phev_run_to_end(spec, 0, add_soc_end, &m, &sum, err)) return -1;
    out->life = life_days(&sum);
    out->cost_per_day = sum.cost_total / sum.days;
    out->fc_per_day = sum.cost_fc / sum.days;
    out->starts_per_day = (double)sum.fc_starts / sum.days;
    out->soc_end = m.n ? m.sum / m.n : NAN;
    return 0;
}

static int sens_calendar(phev_repro_table *t, study *s, const char *where, double thesis_life,
                         phev_error *err) {
    for (int m = 0; m < 2; m++) {
        phev_vehicle v = s->vehicle;
        if (m) {
            v.battery.wear.calendar_model = PHEV_CALENDAR_STORAGE_SOC;
            phev_wear_curve("storage_soc_stress", "naumann2018-lfp", "/battery/storage_soc_stress",
                            &v.battery.wear.storage_soc_stress, NULL);
        }
        phev_run_spec spec = study_spec(s, PHEV_STRATEGY_DDP, NULL);
        spec.vehicle = &v;
        outcome o;
        if (outcome_of(&spec, &o, err)) return -1;
        const char *model = m ? "storage_soc (Naumann 2018, no phi_dod)" : "thesis eq. 20/21";
        char fig[128];
        snprintf(fig, sizeof fig, "%s, ddp, calendar %s: life", where, model);
        phev_repro_row *r = add_row(t, fig, "d", thesis_life, o.life, 0);
        reason(r, "%s",
               m ? "LFP storage data: emptier ages slower, so draining costs no calendar "
                   "life"
                 : "the default");
        snprintf(fig, sizeof fig, "%s, ddp, calendar %s: SOC at the end of the drive", where,
                 model);
        r = add_row(t, fig, "", NAN, o.soc_end, 2);
        reason(r, "lifetime mean");
        snprintf(fig, sizeof fig, "%s, ddp, calendar %s: cost per day", where, model);
        r = add_row(t, fig, "CAD/d", NAN, o.cost_per_day, 2);
        reason(r, "lifetime mean");
    }
    return 0;
}

static int sens_fc_starts(phev_repro_table *t, study *s, phev_error *err) {
    static const phev_strategy_kind kinds[3] = {PHEV_STRATEGY_DDP, PHEV_STRATEGY_SR,
                                                PHEV_STRATEGY_CDCS};
    static const char *const settings[3] = {NULL, "sr-paper2", NULL};
    static const double thesis_fc[3] = {2927.0 / 2297, 1058.0 / 1874, 955.0 / 1602};
    for (int p = 0; p < 2; p++) {
        phev_vehicle v = s->vehicle;
        if (p) v.fuelcell.v_start_stop_uv = 0.0;
        for (int i = 0; i < 3; i++) {
            phev_run_spec spec = study_spec(s, kinds[i], settings[i]);
            spec.vehicle = &v;
            outcome o;
            if (outcome_of(&spec, &o, err)) return -1;
            char fig[128];
            snprintf(fig, sizeof fig, "commute, %s, starts %s: fuel-cell wear per day",
                     STRATEGY_LABEL[i], p ? "not priced" : "at 13.79 uV x 1.72");
            phev_repro_row *r = add_row(t, fig, "CAD/d", thesis_fc[i], o.fc_per_day, 2);
            reason(r, "%.2f starts a day, life %.0f d", o.starts_per_day, o.life);
        }
    }
    return 0;
}

/* The lives of paper 2's (commute) or paper 3's (bank) strategies with another cycle-life curve. */
static int sens_curves(phev_repro_table *t, study *s, const char *curve, int paper,
                       phev_error *err) {
    phev_vehicle v = s->vehicle;
    if (phev_wear_curve("cycle_life", curve, "/battery/cycle_life", &v.battery.wear.cycle_life,
                        err))
        return -1;
    wear_figures w = wear_of(&v);
    int fitted = !strcmp(curve, "fit-thesis-paper2");
    for (int i = 0; i < (paper == 2 ? 4 : 3); i++) {
        phev_run_spec spec = paper == 2 ? study_spec(s, P2_KINDS[i], P2_SETTINGS[i])
                                        : study_spec(s, P3_KINDS[i], P3_SETTINGS[i]);
        spec.vehicle = &v;
        outcome o;
        if (outcome_of(&spec, &o, err)) return -1;
        char fig[128];
        snprintf(fig, sizeof fig, "%s, cycle life %s, %s: life",
                 paper == 2 ? "commute" : "hwfet-161", curve, STRATEGY_LABEL[i]);
        phev_repro_row *r = add_row(t, fig, "d", paper == 2 ? T2_LIFE[i] : T3_LIFE[i], o.life, 0);
        reason(r, "%sK_max %.0f full cycles, phi_dod %.2f at SOC 0.95",
               !fitted      ? ""
               : paper == 2 ? "in sample (fitted to these lives); "
                            : "out of sample; ",
               w.kmax_fec, w.phi_storage);
    }
    return 0;
}

static int sensitivities(phev_repro_table *t, const phev_repro_options *o, phev_error *err) {
    study c, b;
    int rc = study_init(&c, "sedan-lfp", "commute", NULL, o, err) ||
             study_init(&b, "sedan-lfp", NULL, "hwfet-161", o, err);
    if (!rc) {
        study_coarse(&c);
        study_coarse(&b);
        snprintf(t->title, sizeof t->title,
                 "Sensitivities: calendar model, fuel-cell starts, cycle-life curves");
        setup(t,
              "sedan-lfp, default prices, every strategy as in papers 2 and 3, on the study grid "
              "%d s, %d SOC points, %d levels%s. The thesis column repeats the figure of the "
              "matching case for reference. The calendar model storage_soc uses the "
              "naumann2018-lfp storage-SOC table; starts not priced sets "
              "fuelcell.v_start_stop_uv to 0; fit-thesis-paper2 is the curve fitted to the "
              "thesis's paper-2 lives (tools/fit_cycle_life.py). None of these is a default.",
              STUDY_GRID_DECISION_S, STUDY_GRID_SOC, STUDY_GRID_U,
              o->quick ? "; quick horizons, lives projected" : "; each to its end of life");
        rc = sens_calendar(t, &c, "commute", T2_LIFE[0], err) ||
             sens_calendar(t, &b, "hwfet-161", T3_LIFE[0], err) || sens_fc_starts(t, &c, err) ||
             sens_curves(t, &c, "sam-lfp", 2, err) || sens_curves(t, &c, "wang2011-a123", 2, err) ||
             sens_curves(t, &c, "fit-thesis-paper2", 2, err) ||
             sens_curves(t, &b, "fit-thesis-paper2", 3, err);
    }
    study_free(&c);
    study_free(&b);
    return rc ? -1 : 0;
}

/* ------------------------------------------------------------------------------------------ */

int phev_reproduce(const char *name, const phev_repro_options *o, phev_repro_table *out,
                   phev_error *err) {
    memset(out, 0, sizeof *out);
    snprintf(out->name, sizeof out->name, "%s", name);
    double t0 = now_s();
    int rc;
    if (!strcmp(name, "paper1"))
        rc = paper1(out, o, err);
    else if (!strcmp(name, "paper2"))
        rc = paper2(out, o, err);
    else if (!strcmp(name, "paper3"))
        rc = paper3(out, o, err);
    else if (!strcmp(name, "sensitivities"))
        rc = sensitivities(out, o, err);
    else
        return phev_fail(err, "/paper",
                         "unknown case '%s' (paper1, paper2, paper3, "
                         "sensitivities, all)",
                         name);
    out->wall_s = now_s() - t0;
    return rc;
}
