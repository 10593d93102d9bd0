#include "strategy.h"

#include <math.h>
#include <string.h>

static const char *const names[] = {"unmanaged", "cdcs", "sr", "schedule", "ddp", "ddp_nodeg"};

static const phev_strategy_param reals[] = {
    {"soc_cs", offsetof(phev_strategy, soc_cs)},
    {"u_min_cs", offsetof(phev_strategy, u_min_cs)},
    {"cs_band", offsetof(phev_strategy, cs_band)},
    {"soc_on", offsetof(phev_strategy, soc_on)},
    {"soc_off", offsetof(phev_strategy, soc_off)},
    {"u_sr", offsetof(phev_strategy, u_sr)},
    {NULL, 0},
};

const phev_strategy_param *phev_strategy_params(void) {
    return reals;
}

phev_strategy phev_strategy_default(phev_strategy_kind kind) {
    phev_strategy s;
    memset(&s, 0, sizeof s);
    s.kind = kind;
    s.soc_cs = 0.25;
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

int phev_strategy_check(const phev_strategy *s, phev_error *err) {
    if (!(s->soc_cs >= 0.0 && s->soc_cs <= 1.0))
        return phev_fail(err, "/strategy_params/soc_cs", "must be in [0, 1]");
    if (!(s->u_min_cs >= 0.0 && s->u_min_cs <= 1.0))
        return phev_fail(err, "/strategy_params/u_min_cs", "must be in [0, 1]");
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

double phev_rule_command(const phev_strategy *s, phev_rule_state *st, double soc, double bus_w,
                         double soc_hard_min, const phev_fuelcell *fc) {
    switch (s->kind) {
    case PHEV_STRATEGY_CDCS:
        if (soc <= s->soc_cs)
            st->cs_mode = 1;
        else if (soc > s->soc_cs + s->cs_band)
            st->cs_mode = 0;
        if (!st->cs_mode) return 0.0;
        double u = phev_fc_command_for_bus_w(fc, bus_w);
        return u > s->u_min_cs ? u : s->u_min_cs;
    case PHEV_STRATEGY_SR:
        if (!st->sr_on && soc <= s->soc_on)
            st->sr_on = 1;
        else if (st->sr_on && soc >= s->soc_off)
            st->sr_on = 0;
        return st->sr_on ? s->u_sr : 0.0;
    case PHEV_STRATEGY_UNMANAGED:
        /* a small margin above the floor, so the fuel cell takes over before the pack fails */
        if (s->fallback_cs && soc <= soc_hard_min + 0.01)
            return phev_fc_command_for_bus_w(fc, bus_w);
        return 0.0;
    default:
        return 0.0;
    }
}
