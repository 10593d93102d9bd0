#include "day.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define J_PER_KWH 3.6e6

phev_objective phev_objective_default(void) {
    phev_objective o = {PHEV_OBJECTIVE_LINEAR, 1, 0.002, 0.05};
    return o;
}

int phev_profile_alloc(phev_profile *p, int n_steps, int step_s) {
    memset(p, 0, sizeof *p);
    p->step_s = step_s < 1 ? 1 : step_s;
    p->cap = n_steps / p->step_s + 2;
    p->t_s = calloc((size_t)p->cap, sizeof *p->t_s);
    p->u = calloc((size_t)p->cap, sizeof *p->u);
    p->soc = calloc((size_t)p->cap, sizeof *p->soc);
    p->p_batt_w = calloc((size_t)p->cap, sizeof *p->p_batt_w);
    p->p_fc_w = calloc((size_t)p->cap, sizeof *p->p_fc_w);
    if (!p->t_s || !p->u || !p->soc || !p->p_batt_w || !p->p_fc_w) {
        phev_profile_free(p);
        return -1;
    }
    return 0;
}

void phev_profile_free(phev_profile *p) {
    if (!p) return;
    free(p->t_s);
    free(p->u);
    free(p->soc);
    free(p->p_batt_w);
    free(p->p_fc_w);
    memset(p, 0, sizeof *p);
}

int phev_day_env_init(phev_day_env *env, const phev_vehicle *v, const phev_prices *prices,
                      const phev_cycle *c, const phev_demand *d, phev_error *err) {
    memset(env, 0, sizeof *env);
    env->vehicle = v;
    env->prices = prices;
    env->cycle = c;
    env->demand = d;
    env->pack_kwh = phev_battery_energy_kwh(&v->battery);
    env->battery_cost = prices->battery_per_kwh * env->pack_kwh;
    env->fc_cost = prices->fc_per_kw * v->fuelcell.power_max_w / 1000.0;
    env->pause_s = phev_cycle_pause_s(c);
    env->rest_s = PHEV_DAY_S - phev_cycle_duration_s(c);
    if (env->rest_s < 0.0)
        return phev_fail(err, "/cycle", "driving (%d s) and pauses (%.0f s) exceed the 24 h day",
                         c->n - 1, env->pause_s);
    return 0;
}

/* Sums of one decision interval, squared into the quadratic objective at its end. */
typedef struct {
    double h2_kg, wear_b, fc_uv;
} interval_sums;

typedef struct {
    double wear_cyc, wear_cal, fc_uv, h2_kg, penalty, phi_sum, quad;
    double fc_on_s;
    interval_sums iv;
} drive_sums;

static double interval_square(const phev_day_env *env, const phev_objective *obj,
                              const interval_sums *iv) {
    const phev_fuelcell *fc = &env->vehicle->fuelcell;
    double c_h2 = env->prices->h2_per_kg * iv->h2_kg;
    double c_b = obj->battery_wear ? env->battery_cost * iv->wear_b : 0.0;
    double c_fc = env->fc_cost * phev_fc_delta_of_uv(fc, iv->fc_uv);
    return c_h2 * c_h2 + c_b * c_b + c_fc * c_fc;
}

/* The fuel cell's hydrogen flow and bus power at the last command asked for: a schedule holds
 * its command for a whole decision interval, so most seconds ask again for the same one (the
 * same bits: -0 and +0 give differently signed powers). */
typedef struct {
    double u_h2, h2, u_bus, bus;
    double uv_from, uv_to, uv; /* the stack's wear in a second from command uv_from to uv_to */
} fc_memo;

static int same_bits(double a, double b) {
    return memcmp(&a, &b, sizeof a) == 0;
}

static double memo_h2(fc_memo *m, const phev_fuelcell *fc, double u, double delta_fc) {
    if (!same_bits(u, m->u_h2)) {
        m->u_h2 = u;
        m->h2 = phev_fc_h2_kg_s(fc, u, delta_fc);
    }
    return m->h2;
}

static double memo_bus(fc_memo *m, const phev_fuelcell *fc, double u) {
    if (!same_bits(u, m->u_bus)) {
        m->u_bus = u;
        m->bus = phev_fc_bus_w(fc, u);
    }
    return m->bus;
}

/* A function call a second would make the compiler keep every value of the loop in memory
 * (every vector register is the callee's to overwrite). */
static double memo_uv(fc_memo *m, const phev_fuelcell *fc, double u_prev, double u) {
    if (!same_bits(u_prev, m->uv_from) || !same_bits(u, m->uv_to)) {
        m->uv_from = u_prev;
        m->uv_to = u;
        m->uv = phev_fc_transition_uv(fc, u_prev, u) + phev_fc_time_uv_per_s(fc, u);
    }
    return m->uv;
}

static double command_at(const phev_strategy *s, phev_rule_state *rs, int k, double soc,
                         double bus_w, const phev_vehicle *v, const phev_pack_day *pack) {
    if (s->kind == PHEV_STRATEGY_SCHEDULE || s->kind == PHEV_STRATEGY_DDP ||
        s->kind == PHEV_STRATEGY_DDP_NODEG) {
        int i = k / s->decision_s;
        if (i >= s->n_schedule) i = s->n_schedule - 1;
        return i >= 0 ? s->schedule[i] : 0.0;
    }
    phev_rule_input in = {soc, bus_w, 0.0, v->battery.soc_min};
    double p_min;
    phev_pack_limits(pack, soc, &in.p_batt_max_w, &p_min);
    return phev_rule_command(s, rs, &in, &v->fuelcell);
}

static void profile_add(phev_profile *p, int k, double u, double soc_after, double p_batt,
                        double p_fc, int last) {
    if (!p || p->n >= p->cap) return;
    int i = p->n;
    p->u[i] += u;
    p->p_batt_w[i] += p_batt;
    p->p_fc_w[i] += p_fc;
    int in_interval = k % p->step_s + 1;
    if (in_interval == p->step_s || last) {
        p->t_s[i] = (double)(k + 1 - in_interval);
        p->u[i] /= in_interval;
        p->p_batt_w[i] /= in_interval;
        p->p_fc_w[i] /= in_interval;
        p->soc[i] = soc_after;
        p->n++;
    }
}

/* Keeps the battery power of one second within the pack's limits: traction it cannot deliver is
 * counted as a shortfall; charge it cannot take goes first to the friction brakes, then the fuel
 * cell is held back (returns the command actually used). */
static double enforce_limits(const phev_day_env *env, const phev_pack_day *pack, int k, double soc,
                             const phev_lut_row *r, double f, double u, double *p_batt,
                             double *p_fc_bus, phev_day_result *out) {
    const phev_fuelcell *fc = &env->vehicle->fuelcell;
    /* phev_pack_limits on the second's row */
    double p_max = soc <= pack->soc_hard_min ? 0.0 : PHEV_LERP(r, p_dis_max, f);
    double p_min = soc >= pack->soc_hard_max ? 0.0 : PHEV_LERP(r, p_chg_min, f);
    if (*p_batt > p_max) {
        out->shortfall_kwh += (*p_batt - p_max) / J_PER_KWH;
        out->infeasible_s++;
        if (soc <= pack->soc_hard_min) out->soc_floor_hit = 1;
        *p_batt = p_max;
    } else if (*p_batt < p_min) {
        *p_batt += fmin(env->demand->regen_w[k], p_min - *p_batt);
        if (*p_batt < p_min) {
            double bus_without_fc = *p_batt + *p_fc_bus;
            u = phev_fc_command_for_bus_w(fc, *p_fc_bus - (p_min - *p_batt));
            *p_fc_bus = phev_fc_bus_w(fc, u);
            *p_batt = fmax(bus_without_fc - *p_fc_bus, p_min);
            out->curtailed_s++;
        }
    }
    return u;
}

/* The SOC after second k: `next`, the second's own step, or, where the predicted path holds
 * the same bits, the path's value. Taken from memory, it lets the processor (which predicts the
 * branch and checks it once `next` is known) begin the next second without waiting for this
 * one's square root and division. */
static inline double settle(double next, const double *path, int k) {
    if (!path) return next;
    double predicted = path[k + 1];
    uint64_t a, b;
    memcpy(&a, &next, sizeof a);
    memcpy(&b, &predicted, sizeof b);
    if (__builtin_expect(a != b, 0)) return next;
    return predicted;
}

static void drive(const phev_day_env *env, const phev_pack_day *pack, const phev_carry *carry,
                  const phev_strategy *s, const phev_objective *obj, phev_day_result *out,
                  phev_profile *prof, drive_sums *sum, const double *path, phev_charging *beside) {
    const phev_vehicle *v = env->vehicle;
    const phev_fuelcell *fc = &v->fuelcell;
    const phev_battery *b = &v->battery;
    const phev_cycle *c = env->cycle;
    const phev_demand *d = env->demand;
    double soc = carry->soc, u_prev = 0.0;
    phev_rule_state rs = {0};
    fc_memo memo = {NAN, 0.0, NAN, 0.0, NAN, NAN, 0.0};
    phev_row_cache row_cache = PHEV_ROW_CACHE_INIT;
    int next_pause = 0;
    out->soc_min = soc;
    for (int k = 0; k < d->n_steps; k++) {
        for (; next_pause < c->n_pauses && c->pauses[next_pause].at <= k; next_pause++) {
            double w = phev_pack_calendar_rate(pack, soc) * c->pauses[next_pause].duration_s;
            sum->wear_cal += w;
            sum->iv.wear_b += w;
            u_prev = 0.0; /* parked: the stack is off */
            phev_rule_park(&rs);
        }
        double bus = d->bus_w[k];
        double u = command_at(s, &rs, k, soc, bus, v, pack);
        if (sum->h2_kg + memo_h2(&memo, fc, u, carry->delta_fc) > fc->h2_tank_kg) {
            u = 0.0;
            out->curtailed_s++;
        }
        double p_fc_bus = memo_bus(&memo, fc, u);
        double p_batt = bus - p_fc_bus;
        double f; /* the second's table row, for its limits, phi_dod and step */
        const phev_lut_row *row = phev_pack_row_cached(pack, soc, &f, &row_cache);
        u = enforce_limits(env, pack, k, soc, row, f, u, &p_batt, &p_fc_bus, out);
        double h2 = memo_h2(&memo, fc, u, carry->delta_fc);
        double uv = memo_uv(&memo, fc, u_prev, u);
        if (u_prev <= 0.0 && u > 0.0) out->fc_starts++;
        if (u > 0.0) sum->fc_on_s += 1.0;
        sum->phi_sum += PHEV_LERP(row, phi, f);
        sum->penalty += phev_soft_penalty(obj, b->soc_min, b->soc_max, soc);
        double cyc0 = sum->wear_cyc, cal0 = sum->wear_cal, current;
        double next =
            phev_pack_step_at(pack, row, f, soc, p_batt, &sum->wear_cyc, &sum->wear_cal, &current);
        sum->h2_kg += h2;
        sum->fc_uv += uv;
        sum->iv.h2_kg += h2;
        sum->iv.fc_uv += uv;
        sum->iv.wear_b += (sum->wear_cyc - cyc0) + (sum->wear_cal - cal0);
        if (p_batt > 0.0)
            out->battery_out_kwh += p_batt / J_PER_KWH;
        else
            out->battery_in_kwh += -p_batt / J_PER_KWH;
        out->fc_bus_kwh += p_fc_bus / J_PER_KWH;
        soc = settle(next, path, k);
        if (beside) phev_charging_step(beside);
        out->soc_min = soc < out->soc_min ? soc : out->soc_min; /* fmin, without a call */
        u_prev = u;
        int last = k == d->n_steps - 1;
        profile_add(prof, k, u, soc, p_batt, p_fc_bus, last);
        if ((k + 1) % s->decision_s == 0 || last) {
            sum->quad += interval_square(env, obj, &sum->iv);
            memset(&sum->iv, 0, sizeof sum->iv);
        }
    }
    out->soc_end_drive = soc;
}

void phev_day_run(const phev_day_env *env, const phev_pack_day *pack, const phev_carry *carry,
                  const phev_strategy *s, const phev_objective *obj, phev_day_result *out,
                  phev_profile *profile) {
    static const phev_day_help alone = {NULL, NULL, NULL, NAN};
    phev_day_run_helped(env, pack, carry, s, obj, out, profile, &alone);
}

void phev_day_run_helped(const phev_day_env *env, const phev_pack_day *pack,
                         const phev_carry *carry, const phev_strategy *s, const phev_objective *obj,
                         phev_day_result *out, phev_profile *profile, const phev_day_help *help) {
    const phev_vehicle *v = env->vehicle;
    const phev_prices *pr = env->prices;
    memset(out, 0, sizeof *out);
    snprintf(out->cycle, sizeof out->cycle, "%s", env->cycle->name);
    out->soc_start = carry->soc;
    out->capacity_ah = pack->capacity_ah;
    out->distance_km = env->demand->distance_m / 1000.0;
    out->wheel_kwh = env->demand->wheel_pos_j / J_PER_KWH;
    if (profile) profile->n = 0;
    drive_sums sum;
    memset(&sum, 0, sizeof sum);
    phev_charging beside;
    int stepping = !help->charge && !isnan(help->charge_from);
    if (stepping)
        phev_charging_begin(&beside, &v->charger, &v->battery, pack, help->charge_from, env->rest_s,
                            NULL);
    drive(env, pack, carry, s, obj, out, profile, &sum, help->soc_path, stepping ? &beside : NULL);
    out->infeasible_s += env->demand->motor_shortfall_s;
    out->shortfall_kwh += env->demand->motor_shortfall_j / J_PER_KWH;

    phev_charge_result ch;
    if (help->charge) {
        help->charge(help->ctx, env, pack, out->soc_end_drive, &ch);
    } else if (stepping && same_bits(out->soc_end_drive, help->charge_from)) {
        while (phev_charging_step(&beside)) {
        }
        phev_charging_end(&beside, &ch);
    } else {
        phev_charge(&v->charger, &v->battery, pack, out->soc_end_drive, env->rest_s, &ch, NULL);
    }
    double storage_wear = (env->rest_s - ch.time_s) * phev_pack_calendar_rate(pack, ch.soc_end);
    double rest_wear = ch.wear_cal + storage_wear;

    out->charge_s = ch.time_s;
    out->charge_complete = ch.reached_full;
    out->soc_next = ch.soc_end;
    out->stored_kwh = ch.stored_j / J_PER_KWH;
    out->grid_kwh = ch.wall_j / J_PER_KWH;
    out->h2_kg = sum.h2_kg;
    out->d_delta_b_cyc = sum.wear_cyc;
    out->d_delta_b_cal = sum.wear_cal + rest_wear;
    out->d_delta_b = out->d_delta_b_cyc + out->d_delta_b_cal;
    out->d_delta_fc = phev_fc_delta_of_uv(&v->fuelcell, sum.fc_uv);
    out->delta_b = carry->delta_b + out->d_delta_b;
    out->delta_fc = carry->delta_fc + out->d_delta_fc;
    out->fc_hours = sum.fc_on_s / 3600.0;
    out->phi_dod_mean = env->demand->n_steps > 0 ? sum.phi_sum / env->demand->n_steps : 0.0;

    out->cost_h2 = pr->h2_per_kg * out->h2_kg;
    out->cost_battery = env->battery_cost * out->d_delta_b;
    out->cost_grid = pr->grid_per_kwh * out->grid_kwh;
    out->cost_fc = env->fc_cost * out->d_delta_fc;
    out->cost_total = out->cost_h2 + out->cost_battery + out->cost_grid + out->cost_fc;

    out->penalty = sum.penalty;
    if (obj->kind == PHEV_OBJECTIVE_LINEAR) {
        out->objective = out->cost_h2 + out->cost_grid + out->cost_fc + sum.penalty +
                         (obj->battery_wear ? out->cost_battery : 0.0);
    } else {
        double c_rest = obj->battery_wear ? env->battery_cost * rest_wear : 0.0;
        out->objective = sum.quad + out->cost_grid * out->cost_grid + c_rest * c_rest + sum.penalty;
    }
}

phev_carry phev_day_next(const phev_carry *c, const phev_day_result *r) {
    phev_carry n = *c;
    n.soc = r->soc_next;
    n.delta_b = r->delta_b;
    n.delta_fc = r->delta_fc;
    return n;
}
