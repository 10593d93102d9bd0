#include "strategy.h"

#include <math.h>
#include <string.h>

static const char *const names[] = {"unmanaged", "cdcs", "sr", "schedule", "ddp", "ddp_nodeg"};

#define REAL(field, lo, hi, doc)                                                                   \
    { #field, offsetof(phev_strategy, field), 0, lo, hi, doc }

static const phev_strategy_param params[] = {
    REAL(soc_cs, 0, 1, "cdcs: SOC at which charge sustaining starts (0.25)"),
    REAL(u_min_cs, 0, 1, "cdcs: idle floor of the stack while sustaining (0.1; 0: it stops)"),
    REAL(cs_tau_s, 0, 3600,
         "cdcs: time constant of the low-pass filter on the demand the stack follows (30 s; 0: "
         "the raw demand)"),
    REAL(cs_band, 0, 1,
         "cdcs: sustaining also ends above soc_cs + cs_band (1: never, the stack runs until the "
         "vehicle parks; 0: model.md's stateless rule)"),
    REAL(soc_on, 0, 1, "sr: SOC at which the stack starts (0.25)"),
    REAL(soc_off, 0, 2, "sr: SOC at which it stops (0.75; >= 1: never)"),
    REAL(u_sr, 0, 1, "sr: constant command while on (0.30, paper 3; paper 2: 1)"),
    {"fallback_cs", offsetof(phev_strategy, fallback_cs), 1, 0, 1,
     "unmanaged: 1 lets the fuel cell sustain the soft SOC floor soc_min (as cdcs sustains "
     "soc_cs) so that the trace is driven"},
    {NULL, 0, 0, 0, 0, NULL},
};

const phev_strategy_param *phev_strategy_params(void) {
    return params;
}

static const phev_strategy_setting_info settings[] = {
    {"sr-paper2", "thesis paper 2 (l. 2338-2343): the stack at full power, u_sr = 1, from SOC 0.25 "
                  "to 0.75"},
    {"sr-paper3", "thesis paper 3 (l. 3519-3526): u_sr = 0.30 from SOC 0.25 to 0.75 (the default)"},
    {"cdcs-literal",
     "model.md 9 as written: the stack follows the raw demand clipped at 0 while SOC <= soc_cs "
     "(u_min_cs = 0, cs_tau_s = 0, cs_band = 0): it stops and restarts at every brake"},
    {NULL, NULL},
};

const phev_strategy_setting_info *phev_strategy_settings(void) {
    return settings;
}

int phev_strategy_apply_setting(const char *name, phev_strategy *s, phev_error *err) {
    int paper2 = !strcmp(name, "sr-paper2");
    if (paper2 || !strcmp(name, "sr-paper3")) {
        s->u_sr = paper2 ? 1.0 : 0.30;
        s->soc_on = 0.25;
        s->soc_off = 0.75;
    } else if (!strcmp(name, "cdcs-literal")) {
        s->u_min_cs = 0.0;
        s->cs_tau_s = 0.0;
        s->cs_band = 0.0;
    } else {
        return phev_fail(err, "/strategy_params/setting",
                         "unknown setting '%s' (sr-paper2, sr-paper3, cdcs-literal)", name);
    }
    return 0;
}

phev_strategy phev_strategy_default(phev_strategy_kind kind) {
    phev_strategy s;
    memset(&s, 0, sizeof s);
    s.kind = kind;
    s.soc_cs = 0.25;
    s.u_min_cs = 0.1;
    s.cs_tau_s = 30.0;
    s.cs_band = 1.0;
    s.soc_on = 0.25;
    s.soc_off = 0.75;
    s.u_sr = 0.30;
    s.decision_s = 200;
    return s;
}

int phev_strategy_parse(const char *name, phev_strategy_kind *out, phev_error *err) {
    for (int i = 0; i < (int)(sizeof names / sizeof names[0]); i++)
        if (!strcmp(name, names[i])) {
            *out = (phev_strategy_kind)i;
            return 0;
        }
    return phev_fail(err, "/strategy",
                     "unknown strategy '%s' (unmanaged, cdcs, sr, schedule, ddp, ddp_nodeg)", name);
}

const char *phev_strategy_name(phev_strategy_kind kind) {
    return names[kind];
}

static const char *const objective_names[] = {"linear", "quadratic"};
static const char *const horizon_names[] = {"day", "lifetime"};

/* The index of `name` in names[0..n-1], or -1 with "must be A or B" at `field`. */
static int lookup(const char *const *names_, int n, const char *name, const char *field,
                  phev_error *err) {
    for (int i = 0; i < n; i++)
        if (!strcmp(name, names_[i])) return i;
    return phev_fail(err, field, "must be %s or %s", names_[0], names_[1]);
}

int phev_objective_parse(const char *name, phev_objective_kind *out, phev_error *err) {
    int i = lookup(objective_names, 2, name, "/objective", err);
    if (i < 0) return -1;
    *out = (phev_objective_kind)i;
    return 0;
}

const char *phev_objective_name(phev_objective_kind kind) {
    return objective_names[kind];
}

int phev_horizon_parse(const char *name, phev_horizon *out, phev_error *err) {
    int i = lookup(horizon_names, 2, name, "/horizon", err);
    if (i < 0) return -1;
    *out = (phev_horizon)i;
    return 0;
}

const char *phev_horizon_name(phev_horizon h) {
    return horizon_names[h];
}

int phev_strategy_check(const phev_strategy *s, phev_error *err) {
    if (!(s->soc_cs >= 0.0 && s->soc_cs <= 1.0))
        return phev_fail(err, "/strategy_params/soc_cs", "must be in [0, 1]");
    if (!(s->u_min_cs >= 0.0 && s->u_min_cs <= 1.0))
        return phev_fail(err, "/strategy_params/u_min_cs", "must be in [0, 1]");
    if (!(s->cs_tau_s >= 0.0 && s->cs_tau_s <= 3600.0))
        return phev_fail(err, "/strategy_params/cs_tau_s", "must be 0 to 3600 s");
    if (!(s->cs_band >= 0.0 && s->cs_band <= 1.0))
        return phev_fail(err, "/strategy_params/cs_band", "must be in [0, 1]");
    if (!(s->soc_on >= 0.0 && s->soc_on <= 1.0))
        return phev_fail(err, "/strategy_params/soc_on", "must be in [0, 1]");
    if (!(s->soc_off > s->soc_on && s->soc_off <= 2.0))
        return phev_fail(err, "/strategy_params/soc_off", "must exceed soc_on (1 = never stop)");
    if (!(s->u_sr > 0.0 && s->u_sr <= 1.0))
        return phev_fail(err, "/strategy_params/u_sr", "must be in (0, 1]");
    if (s->decision_s < 1 || s->decision_s > 86400)
        return phev_fail(err, "/dp/decision_s", "must be 1 to 86400 s, got %d", s->decision_s);
    if (s->kind == PHEV_STRATEGY_SCHEDULE) {
        if (s->n_schedule < 1 || !s->schedule)
            return phev_fail(err, "/schedule", "the schedule strategy needs --schedule u1,u2,...");
        for (int i = 0; i < s->n_schedule; i++)
            if (!(s->schedule[i] >= 0.0 && s->schedule[i] <= 1.0))
                return phev_fail(err, "/schedule", "command %d is %g; must be in [0, 1]", i + 1,
                                 s->schedule[i]);
    }
    return 0;
}

/* Charge sustaining at soc_hold, as cdcs runs it: entered at SOC <= soc_hold, the stack follows
 * the filtered demand above its idle floor until the vehicle parks (or SOC leaves the band). */
static double sustain(const phev_strategy *s, phev_rule_state *st, const phev_rule_input *in,
                      double soc_hold, const phev_fuelcell *fc) {
    if (in->soc <= soc_hold)
        st->cs_mode = 1;
    else if (in->soc > soc_hold + s->cs_band)
        st->cs_mode = 0;
    if (!st->cs_mode) return 0.0;
    double u = phev_fc_command_for_bus_w(fc, st->bus_filtered_w);
    return u > s->u_min_cs ? u : s->u_min_cs;
}

static double rule(const phev_strategy *s, phev_rule_state *st, const phev_rule_input *in,
                   const phev_fuelcell *fc) {
    switch (s->kind) {
    case PHEV_STRATEGY_CDCS:
        return sustain(s, st, in, s->soc_cs, fc);
    case PHEV_STRATEGY_SR:
        if (!st->sr_on && in->soc <= s->soc_on)
            st->sr_on = 1;
        else if (st->sr_on && in->soc >= s->soc_off)
            st->sr_on = 0;
        return st->sr_on ? s->u_sr : 0.0;
    case PHEV_STRATEGY_UNMANAGED:
        return s->fallback_cs ? sustain(s, st, in, in->soc_floor, fc) : 0.0;
    default:
        return 0.0;
    }
}

double phev_rule_command(const phev_strategy *s, phev_rule_state *st, const phev_rule_input *in,
                         const phev_fuelcell *fc) {
    /* first-order low-pass, exact for a demand held over each 1 s step */
    double a = s->cs_tau_s > 0.0 ? 1.0 - exp(-1.0 / s->cs_tau_s) : 1.0;
    st->bus_filtered_w += a * (in->bus_w - st->bus_filtered_w);
    double u = rule(s, st, in, fc);
    if (s->kind == PHEV_STRATEGY_UNMANAGED && !s->fallback_cs) return u; /* no fuel cell at all */
    /* power assist: the stack covers at once what the pack cannot deliver */
    double u_short = phev_fc_command_for_bus_w(fc, in->bus_w - in->p_batt_max_w);
    return u > u_short ? u : u_short;
}

void phev_rule_park(phev_rule_state *st) {
    st->cs_mode = 0;
    st->bus_filtered_w = 0.0;
}
