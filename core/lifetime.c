#include "lifetime.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

struct phev_run {
    phev_run_spec spec;
    phev_run_carry carry;
    int ended;
    phev_dp *dp;
    phev_pack_day *pack;
    int pack_built; /* pack holds the battery's columns that do not age */
    phev_cycle bank_cycle;
    phev_demand demand;            /* owned: a bank day's, or the fixed cycle's when not given */
    const phev_demand *day_demand; /* the demand days are driven with */
    int demand_is_fixed;
    int max_steps;
};

static double now_ms(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

static int is_dp(phev_strategy_kind k) {
    return k == PHEV_STRATEGY_DDP || k == PHEV_STRATEGY_DDP_NODEG;
}

static int check_spec(const phev_run_spec *s, phev_error *err) {
    if (!s->cycle == !s->bank)
        return phev_fail(err, "/cycle", "a run needs exactly one of a cycle or a bank");
    if (s->max_days < 0 || s->max_days > PHEV_MAX_DAYS)
        return phev_fail(err, "/max_days", "must be 0 (until end of life) to %d, got %d",
                         PHEV_MAX_DAYS, s->max_days);
    if (!(s->replace_at == 0.0 || (s->replace_at > 0.0 && s->replace_at <= 1.0)))
        return phev_fail(err, "/replace_at", "must be in (0, 1] (0 = never), got %g",
                         s->replace_at);
    if (phev_vehicle_check(s->vehicle, err) || phev_prices_check(s->prices, err) ||
        phev_strategy_check(&s->strategy, err))
        return -1;
    if (s->cycle && s->strategy.kind == PHEV_STRATEGY_SCHEDULE) {
        int steps = s->cycle->n - 1, d = s->strategy.decision_s;
        int need = (steps + d - 1) / d;
        if (s->strategy.n_schedule != need)
            return phev_fail(err, "/schedule",
                             "the drive has %d decision intervals of %d s; %d commands given", need,
                             d, s->strategy.n_schedule);
    }
    return 0;
}

int phev_run_create(const phev_run_spec *spec, phev_run **out, phev_error *err) {
    *out = NULL;
    if (check_spec(spec, err)) return -1;
    phev_run *r = calloc(1, sizeof *r);
    if (!r) return phev_fail(err, "/", "out of memory");
    r->spec = *spec;
    r->carry.state.soc = spec->vehicle->battery.soc_initial;
    r->pack = malloc(sizeof *r->pack);
    if (!r->pack) {
        phev_run_destroy(r);
        return phev_fail(err, "/", "out of memory");
    }
    r->max_steps = spec->cycle ? spec->cycle->n - 1 : PHEV_CYCLE_MAX_SAMPLES - 1;
    if (spec->cycle) {
        if (!spec->demand &&
            phev_demand_build(&spec->vehicle->drivetrain, spec->cycle, &r->demand, err)) {
            phev_run_destroy(r);
            return -1;
        }
        r->day_demand = spec->demand ? spec->demand : &r->demand;
        r->demand_is_fixed = 1;
    }
    if (is_dp(spec->strategy.kind)) {
        phev_dp_params p = spec->dp;
        p.decision_s = spec->strategy.decision_s;
        if (spec->bank) p.reuse_tol = 0.0; /* every bank day drives another cycle */
        if (phev_dp_create(&p, r->max_steps, &r->dp, err)) {
            phev_run_destroy(r);
            return -1;
        }
    }
    *out = r;
    return 0;
}

void phev_run_destroy(phev_run *r) {
    if (!r) return;
    phev_dp_destroy(r->dp);
    phev_demand_free(&r->demand);
    phev_cycle_free(&r->bank_cycle);
    free(r->pack);
    free(r);
}

void phev_run_restore(phev_run *r, const phev_run_carry *c) {
    r->carry = *c;
    r->ended = 0;
}

phev_run_carry phev_run_get_carry(const phev_run *r) {
    return r->carry;
}

int phev_run_max_steps(const phev_run *r) {
    return r->max_steps;
}

const phev_dp *phev_run_solver(const phev_run *r) {
    return r->dp;
}

/* The cycle and bus demand of day `day`. */
static int day_cycle(phev_run *r, int day, const phev_cycle **cycle, phev_error *err) {
    if (r->demand_is_fixed) {
        *cycle = r->spec.cycle;
        return 0;
    }
    phev_cycle_free(&r->bank_cycle);
    phev_demand_free(&r->demand);
    int index = phev_bank_index_for_day(r->spec.bank, day);
    if (phev_bank_cycle(r->spec.bank, index, &r->bank_cycle, err) ||
        phev_demand_build(&r->spec.vehicle->drivetrain, &r->bank_cycle, &r->demand, err))
        return -1;
    r->day_demand = &r->demand;
    *cycle = &r->bank_cycle;
    return 0;
}

static const char *const end_reasons[] = {"battery", "fuelcell", "max_days"};

const char *phev_run_end_reason(const phev_run_spec *spec, const phev_day_result *d,
                                int day_count) {
    if (d->delta_b >= 1.0 && spec->replace_at == 0.0) return end_reasons[0];
    if (d->delta_fc >= 1.0) return end_reasons[1];
    int cap = spec->max_days > 0 ? spec->max_days : PHEV_MAX_DAYS;
    if (day_count >= cap) return end_reasons[2];
    return NULL;
}

const char *phev_run_end_reason_named(const char *name) {
    for (int i = 0; i < 3; i++)
        if (!strcmp(name, end_reasons[i])) return end_reasons[i];
    return NULL;
}

/* Preemptive replacement: the remaining life of the old pack is forfeited. */
static void maybe_replace(phev_run *r, const phev_day_env *env, phev_day_result *out) {
    if (r->spec.replace_at == 0.0 || out->delta_b < r->spec.replace_at) return;
    out->replacement_cost = env->battery_cost * (1.0 - (out->delta_b < 1.0 ? out->delta_b : 1.0));
    out->cost_total += out->replacement_cost;
    out->replaced = 1;
    r->carry.state.delta_b = 0.0;
    r->carry.replacements++;
}

int phev_run_next(phev_run *r, phev_day_result *out, phev_profile *profile, phev_error *err) {
    memset(out, 0, sizeof *out);
    if (r->ended) return 1;
    int day = r->carry.day + 1;
    const phev_cycle *cycle;
    if (day_cycle(r, day, &cycle, err)) return -1;
    phev_day_env env;
    if (phev_day_env_init(&env, r->spec.vehicle, r->spec.prices, cycle, r->day_demand, err))
        return -1;
    double t0 = now_ms();
    if (r->pack_built) /* what does not age was tabulated on the run's first day */
        phev_pack_day_age(&r->spec.vehicle->battery, r->carry.state.delta_b, r->pack);
    else
        phev_pack_day_build(&r->spec.vehicle->battery, r->carry.state.delta_b, r->pack);
    r->pack_built = 1;
    phev_objective obj = r->spec.objective;
    if (is_dp(r->spec.strategy.kind)) {
        obj.battery_wear = r->spec.strategy.kind == PHEV_STRATEGY_DDP;
        if (phev_dp_day(r->dp, &env, r->pack, &r->carry.state, &obj, out, profile, err)) return -1;
    } else {
        phev_day_run(&env, r->pack, &r->carry.state, &r->spec.strategy, &obj, out, profile);
        out->dp_gap = NAN; /* no grid estimate to compare with */
    }
    out->compute_ms = now_ms() - t0;
    out->day = day;
    r->carry.day = day;
    r->carry.state = phev_day_next(&r->carry.state, out);
    maybe_replace(r, &env, out);
    if (phev_run_end_reason(&r->spec, out, day)) {
        r->ended = 1;
        return 1;
    }
    return 0;
}

void phev_summary_add(phev_summary *s, const phev_day_result *d) {
    s->days = d->day;
    s->distance_km += d->distance_km;
    s->h2_kg += d->h2_kg;
    s->grid_kwh += d->grid_kwh;
    s->cost_h2 += d->cost_h2;
    s->cost_battery += d->cost_battery;
    s->cost_grid += d->cost_grid;
    s->cost_fc += d->cost_fc;
    s->cost_replacement += d->replacement_cost;
    s->cost_total += d->cost_total;
    s->fc_hours += d->fc_hours;
    s->fc_starts += d->fc_starts;
    s->infeasible_s += d->infeasible_s;
    s->infeasible_days += d->infeasible_s > 0;
    s->replacements += d->replaced;
    s->delta_b = d->delta_b;
    s->delta_fc = d->delta_fc;
    s->compute_ms += d->compute_ms;
}

/* The next day, its profile filled when wanted, and always on the last day. */
static int next_day(phev_run *r, phev_profile *profile, const phev_run_hooks *h, phev_day_result *d,
                    int *filled, phev_error *err) {
    phev_run_carry before = r->carry;
    int want = profile && (!h->wants_profile || h->wants_profile(h->ctx, before.day + 1));
    int rc = phev_run_next(r, d, want ? profile : NULL, err);
    *filled = want;
    if (rc == 1 && profile && !want && d->day > 0) {
        phev_day_result again;
        phev_run_restore(r, &before);
        if (phev_run_next(r, &again, profile, err) < 0) return -1;
        *filled = 1;
    }
    return rc;
}

int phev_run_continue(phev_run *run, phev_profile *profile, const phev_run_hooks *hooks,
                      phev_summary *sum, phev_error *err) {
    static const phev_run_hooks none = {NULL, NULL, NULL};
    const phev_run_hooks *h = hooks ? hooks : &none;
    for (;;) {
        if (phev_cancel_requested(run->spec.cancel))
            return phev_fail(err, PHEV_CANCELLED_FIELD, "stopped after day %d", sum->days);
        phev_day_result d;
        int filled, rc = next_day(run, profile, h, &d, &filled, err);
        if (rc < 0) return -1;
        phev_summary_add(sum, &d);
        if (rc == 1) sum->eol_reason = phev_run_end_reason(&run->spec, &d, d.day);
        int stop = h->on_day ? h->on_day(h->ctx, &d, filled ? profile : NULL) : 0;
        if (stop) return stop;
        if (rc == 1) return 0;
    }
}

int phev_run_first_day(const phev_run_spec *spec, phev_day_result *day, phev_profile *profile,
                       phev_error *err) {
    phev_run *run;
    if (phev_run_create(spec, &run, err)) return -1;
    int rc = 0;
    if (profile && phev_profile_alloc(profile, phev_run_max_steps(run), spec->strategy.decision_s))
        rc = phev_fail(err, "/profile", "out of memory for the day's profile");
    if (!rc && phev_run_next(run, day, profile, err) < 0) rc = -1;
    phev_run_destroy(run);
    if (rc && profile) phev_profile_free(profile);
    return rc;
}

typedef struct {
    phev_day_fn on_day;
    void *ctx;
} to_end_ctx;

static int to_end_day(void *ctx, const phev_day_result *d, const phev_profile *p) {
    const to_end_ctx *c = ctx;
    if (c->on_day) c->on_day(c->ctx, d, p);
    return 0;
}

int phev_run_to_end(const phev_run_spec *spec, int want_profile, phev_day_fn on_day, void *ctx,
                    phev_summary *sum, phev_error *err) {
    phev_run *run;
    memset(sum, 0, sizeof *sum);
    if (phev_run_create(spec, &run, err)) return -1;
    phev_profile prof, *pp = NULL;
    if (want_profile) {
        if (phev_profile_alloc(&prof, phev_run_max_steps(run), spec->strategy.decision_s)) {
            phev_run_destroy(run);
            phev_fail(err, "/profile", "out of memory");
            return -2;
        }
        pp = &prof;
    }
    to_end_ctx c = {on_day, ctx};
    phev_run_hooks hooks = {NULL, to_end_day, &c};
    int rc = phev_run_continue(run, pp, &hooks, sum, err);
    if (pp) phev_profile_free(pp);
    phev_run_destroy(run);
    return rc < 0 ? -2 : 0;
}
