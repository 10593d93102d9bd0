/* The physical engine: energy and mass balances, wear laws, charger, rule-based strategies,
 * the lifetime loop, determinism and bad input (model.md sections 1-9 and 11). */
#include "fixture.h"

#include <math.h>

#include "charger.h"
#include "compare.h"
#include "fuelcell.h"
#include "range.h"

static phev_day_result run_day(fixture *f, const phev_strategy *s, double soc, phev_profile *prof) {
    phev_carry c = fresh_carry(f, soc);
    phev_day_result d;
    phev_day_run(&f->env, &f->pack, &c, s, &f->obj, &d, prof);
    return d;
}

/* Bus, fuel cell and battery balance every second of a day that meets its trace. */
static void energy_balance_closes_every_second(void **state) {
    (void)state;
    fixture *f = fixture_new("sedan-lfp", "commute", 0);
    phev_strategy s = phev_strategy_default(PHEV_STRATEGY_SR);
    phev_profile prof;
    assert_int_equal(phev_profile_alloc(&prof, f->demand.n_steps, 1), 0);
    phev_day_result d = run_day(f, &s, 0.95, &prof);
    assert_int_equal(d.infeasible_s, 0);
    assert_int_equal(prof.n, f->demand.n_steps);
    int charging_seconds = 0;
    for (int k = 0; k < prof.n; k++) {
        double bus = f->demand.bus_w[k];
        double supplied = prof.p_batt_w[k] + prof.p_fc_w[k];
        double dumped = supplied - bus; /* regen the friction brakes took over */
        if (fabs(dumped) > 1e-9 * (fabs(bus) + 1.0)) {
            assert_true(dumped > 0.0);
            assert_true(dumped <= f->demand.regen_w[k] * (1 + 1e-12) + 1e-9);
        }
        charging_seconds += prof.p_fc_w[k] > bus;
    }
    assert_true(charging_seconds > 0); /* sr charged the pack on this day */
    phev_profile_free(&prof);
    fixture_free(f);
}

/* The pack step satisfies P = E I - R I^2 and moves SOC by the charge over the capacity. */
static void battery_step_matches_circuit(void **state) {
    (void)state;
    fixture *f = fixture_new("sedan-lfp", "udds", 0);
    const phev_battery *b = &f->vehicle.battery;
    double cap_as = phev_battery_capacity_ah(b) * 3600.0;
    const double powers[] = {-40e3, -5e3, -100.0, 0.0, 100.0, 20e3, 90e3};
    for (size_t i = 0; i < sizeof powers / sizeof powers[0]; i++) {
        double soc = 0.6, cyc = 0.0, cal = 0.0, cur;
        double next = phev_pack_step(&f->pack, soc, powers[i], &cyc, &cal, &cur);
        double em = b->n_series * phev_table_eval(&b->ocv_v, soc);
        double r = b->n_series *
                   phev_table_eval(powers[i] >= 0 ? &b->r_discharge_ohm : &b->r_charge_ohm, soc) /
                   b->n_parallel;
        assert_true(fabs(em * cur - r * cur * cur - powers[i]) < 1e-6 * (fabs(powers[i]) + 1.0));
        double eps = powers[i] < 0 ? phev_table_eval(&b->charge_acceptance, soc) : 1.0;
        assert_true(fabs((soc - next) - eps * cur / cap_as) < 1e-12);
        assert_true(cal > 0.0);
        assert_true(powers[i] > 0 ? cyc > 0.0 : cyc == 0.0);
    }
    fixture_free(f);
}

/* Hydrogen = P_fc / (eta_fc (1 - L_v)) / HHV, summed over the seconds the stack ran. */
static void hydrogen_mass_is_energy_over_hhv_and_efficiency(void **state) {
    (void)state;
    fixture *f = fixture_new("sedan-lfp", "udds", 0);
    const phev_fuelcell *fc = &f->vehicle.fuelcell;
    double u = 0.3, delta_fc = 0.5;
    double expect = u * fc->power_max_w /
                    (phev_table_eval(&fc->efficiency, u) * (1.0 - 0.5 * fc->eol_voltage_loss)) /
                    141.9e6;
    assert_true(fabs(phev_fc_h2_kg_s(fc, u, delta_fc) - expect) < 1e-18);
    assert_true(phev_fc_h2_kg_s(fc, 0.0, delta_fc) == 0.0);
    int n_int = (f->demand.n_steps + 199) / 200;
    double sched[64];
    for (int i = 0; i < n_int; i++) sched[i] = u;
    phev_strategy s = phev_strategy_default(PHEV_STRATEGY_SCHEDULE);
    s.schedule = sched;
    s.n_schedule = n_int;
    phev_day_result d = run_day(f, &s, 0.6, NULL);
    assert_int_equal(d.curtailed_s, 0);
    double per_s = phev_fc_h2_kg_s(fc, u, 0.0);
    assert_true(fabs(d.h2_kg - per_s * f->demand.n_steps) < 1e-12);
    assert_true(fabs(d.cost_h2 - f->prices.h2_per_kg * d.h2_kg) < 1e-12);
    fixture_free(f);
}

static void pei_terms_add_up(void **state) {
    (void)state;
    phev_vehicle v;
    phev_error err;
    assert_int_equal(phev_vehicle_preset("sedan-lfp", &v, &err), 0);
    const phev_fuelcell *fc = &v.fuelcell;
    double k = fc->k_field;
    assert_true(fabs(phev_fc_transition_uv(fc, 0.0, 0.5) - k * (13.79 + 0.5 * 0.4185)) < 1e-12);
    assert_true(fabs(phev_fc_transition_uv(fc, 0.7, 0.2) - k * 0.5 * 0.4185) < 1e-12);
    assert_true(phev_fc_transition_uv(fc, 0.4, 0.4) == 0.0);
    assert_true(fabs(phev_fc_time_uv_per_s(fc, 0.05) * 3600 - k * 8.662) < 1e-12);
    assert_true(fabs(phev_fc_time_uv_per_s(fc, 0.9) * 3600 - k * 10.0) < 1e-12);
    assert_true(phev_fc_time_uv_per_s(fc, 0.5) == 0.0 && phev_fc_time_uv_per_s(fc, 0.0) == 0.0);
    /* end of life at a 10 % loss of the 0.7 V nominal cell voltage */
    assert_true(fabs(phev_fc_delta_of_uv(fc, 0.07e6) - 1.0) < 1e-12);
    /* a day's delta_fc is the sum of its events */
    fixture *f = fixture_new("sedan-lfp", "udds", 0);
    double sched[7] = {0.3, 0.3, 0.0, 0.05, 0.85, 0.85, 0.0};
    phev_strategy s = phev_strategy_default(PHEV_STRATEGY_SCHEDULE);
    s.schedule = sched;
    s.n_schedule = 7;
    phev_day_result d = run_day(f, &s, 0.2, NULL);
    double uv = phev_fc_transition_uv(fc, 0, 0.3) + 400 * phev_fc_time_uv_per_s(fc, 0.3) +
                phev_fc_transition_uv(fc, 0.3, 0) + phev_fc_transition_uv(fc, 0, 0.05) +
                200 * phev_fc_time_uv_per_s(fc, 0.05) + phev_fc_transition_uv(fc, 0.05, 0.85) +
                400 * phev_fc_time_uv_per_s(fc, 0.85) + phev_fc_transition_uv(fc, 0.85, 0.0);
    assert_int_equal(d.curtailed_s, 0);
    assert_true(fabs(d.d_delta_fc - phev_fc_delta_of_uv(fc, uv)) < 1e-15);
    assert_int_equal(d.fc_starts, 2);
    assert_true(fabs(d.fc_hours - 1000.0 / 3600.0) < 1e-12);
    fixture_free(f);
}

static void charger_reaches_full_and_wall_exceeds_stored(void **state) {
    (void)state;
    const char *presets[] = {"sedan-lfp", "lsv-leadacid"};
    for (int p = 0; p < 2; p++) {
        fixture *f = fixture_new(presets[p], "udds", 0);
        const phev_battery *b = &f->vehicle.battery;
        phev_charge_result ch;
        phev_charge(&f->vehicle.charger, b, &f->pack, 0.2, 86400, &ch, NULL);
        assert_true(ch.reached_full);
        assert_true(ch.soc_end >= b->soc_full && ch.soc_end < b->soc_full + 0.002);
        assert_true(ch.wall_j > ch.stored_j);
        double stored_min = 0.75 * phev_battery_capacity_ah(b) * 3600.0 * b->n_series *
                            phev_table_eval(&b->ocv_v, 0.2);
        assert_true(ch.stored_j > stored_min);
        assert_true(ch.time_s * f->vehicle.charger.power_max_w >= ch.wall_j * (1 - 1e-12));
        /* too little time: it stops short and says so */
        phev_charge(&f->vehicle.charger, b, &f->pack, 0.2, 600, &ch, NULL);
        assert_false(ch.reached_full);
        assert_true(ch.time_s <= 600);
        fixture_free(f);
    }
}

/* The help a day's simulation may take (day.h phev_day_help: a predicted SOC path, a charge
 * stepped beside the drive from a predicted end) never changes its result: right, wrong by one
 * unit in the last place, or wrong from the start, every field is bit for bit the day alone,
 * for a schedule, a rule-based strategy and a day whose drive departs from its schedule (the
 * pack's charge limit curtails the fuel cell). */
static void help_never_changes_a_day(void **state) {
    (void)state;
    const char *presets[] = {"sedan-lfp", "lsv-leadacid"};
    double sched[7] = {0.0, 0.25, 1.0, 0.5, 0.0, 0.75, 0.1};
    int departed = 0;
    for (int p = 0; p < 2; p++) {
        fixture *f = fixture_new(presets[p], "udds", 0);
        phev_strategy strategies[2] = {phev_strategy_default(PHEV_STRATEGY_SCHEDULE),
                                       phev_strategy_default(PHEV_STRATEGY_CDCS)};
        strategies[0].schedule = sched;
        strategies[0].n_schedule = 7;
        const double starts[] = {0.6, 0.94};
        for (int k = 0; k < 2; k++)
            for (int st = 0; st < 2; st++) {
                phev_profile prof;
                assert_int_equal(phev_profile_alloc(&prof, f->demand.n_steps, 1), 0);
                phev_carry c = fresh_carry(f, starts[st]);
                phev_day_result alone, helped;
                phev_day_run(&f->env, &f->pack, &c, &strategies[k], &f->obj, &alone, &prof);
                departed += k == 0 && alone.curtailed_s > 0;
                int n = f->demand.n_steps;
                double *path = malloc(((size_t)n + 1) * sizeof *path);
                path[0] = c.soc;
                for (int i = 0; i < n; i++) path[i + 1] = prof.soc[i];
                double off = nextafter(alone.soc_end_drive, 1.0);
                for (int variant = 0; variant < 4; variant++) {
                    if (variant == 2) /* one second off by one ulp, halfway */
                        path[n / 2] = nextafter(path[n / 2], 2.0);
                    if (variant == 3)
                        for (int i = 1; i <= n; i++) path[i] = 0.5;
                    phev_day_help help = {NULL, NULL, path,
                                          variant == 0 ? alone.soc_end_drive : off};
                    if (variant == 1) help.soc_path = NULL;
                    phev_day_run_helped(&f->env, &f->pack, &c, &strategies[k], &f->obj, &helped,
                                        NULL, &help);
                    assert_days_identical(alone, helped);
                }
                free(path);
                phev_profile_free(&prof);
            }
        fixture_free(f);
    }
    assert_true(departed > 0);
}

/* phev_charging steps the very charge phev_charge computes, second by second. */
static void a_stepped_charge_is_the_charge(void **state) {
    (void)state;
    fixture *f = fixture_new("sedan-lfp", "udds", 0);
    const phev_battery *b = &f->vehicle.battery;
    const double starts[] = {0.2, 0.7, 0.949};
    for (int i = 0; i < 3; i++) {
        phev_charge_result whole, stepped;
        phev_charge(&f->vehicle.charger, b, &f->pack, starts[i], 86400, &whole, NULL);
        phev_charging g;
        phev_charging_begin(&g, &f->vehicle.charger, b, &f->pack, starts[i], 86400, NULL);
        int seconds = 0;
        while (phev_charging_step(&g)) seconds++;
        assert_int_equal(phev_charging_step(&g), 0); /* ended stays ended */
        phev_charging_end(&g, &stepped);
        const double a[] = {whole.wall_j, whole.stored_j, whole.time_s, whole.wear_cal,
                            whole.soc_end};
        const double b2[] = {stepped.wall_j, stepped.stored_j, stepped.time_s, stepped.wear_cal,
                             stepped.soc_end};
        assert_memory_equal(a, b2, sizeof a); /* bit for bit (the struct's padding aside) */
        assert_int_equal(whole.reached_full, stepped.reached_full);
        assert_int_equal(seconds, (int)whole.time_s);
    }
    fixture_free(f);
}

/* model.md's rule as written (setting cdcs-literal): battery only down to soc_cs, then the raw
 * load while SOC <= soc_cs, so the SOC stays at soc_cs. */
static void cdcs_literal_holds_its_soc(void **state) {
    (void)state;
    fixture *f = fixture_new("sedan-lfp", "commute", 0);
    phev_strategy s = phev_strategy_default(PHEV_STRATEGY_CDCS);
    phev_error err;
    assert_int_equal(phev_strategy_apply_setting("cdcs-literal", &s, &err), 0);
    phev_profile prof;
    assert_int_equal(phev_profile_alloc(&prof, f->demand.n_steps, 1), 0);
    phev_day_result d = run_day(f, &s, 0.5, &prof);
    int reached = -1;
    for (int k = 0; k < prof.n; k++) {
        if (reached < 0 && prof.soc[k] <= s.soc_cs) reached = k;
        if (reached < 0)
            assert_true(prof.u[k] == 0.0);
        else
            assert_true(fabs(prof.soc[k] - s.soc_cs) < 0.02);
    }
    assert_true(reached > 0);
    assert_true(d.h2_kg > 0.0);
    assert_true(fabs(d.soc_end_drive - s.soc_cs) < 0.02);
    assert_true(d.fc_starts > 10); /* it stops at every brake */
    phev_profile_free(&prof);
    fixture_free(f);
}

/* The default cdcs, as vehicles run it: once sustaining starts the stack stays on, at least at
 * the idle floor, following the first-order filtered demand, until the vehicle parks; after the
 * park the battery drives alone until soc_cs is reached again. Each second is checked against
 * the filter recomputed here. */
static void cdcs_default_follows_filtered_demand_until_park(void **state) {
    (void)state;
    fixture *f = fixture_new("sedan-lfp", "commute", 0);
    const phev_fuelcell *fc = &f->vehicle.fuelcell;
    phev_strategy s = phev_strategy_default(PHEV_STRATEGY_CDCS);
    assert_true(s.u_min_cs == 0.1 && s.cs_tau_s == 30.0 && s.cs_band == 1.0);
    phev_profile prof;
    assert_int_equal(phev_profile_alloc(&prof, f->demand.n_steps, 1), 0);
    phev_day_result d = run_day(f, &s, 0.3, &prof);
    assert_int_equal(f->cycle.n_pauses, 1);
    int park = f->cycle.pauses[0].at, mode = 0, entries = 0;
    double filtered = 0.0, a = 1.0 - exp(-1.0 / s.cs_tau_s), soc = 0.3;
    for (int k = 0; k < prof.n; k++) {
        if (k == park) mode = 0, filtered = 0.0;
        filtered += a * (f->demand.bus_w[k] - filtered);
        if (!mode && soc <= s.soc_cs) mode = 1, entries++;
        double u = mode ? fmax(phev_fc_command_for_bus_w(fc, filtered), s.u_min_cs) : 0.0;
        assert_true(fabs(prof.u[k] - u) < 1e-12);
        if (mode) assert_true(prof.soc[k] > s.soc_cs - 0.03 && prof.soc[k] < s.soc_cs + 0.1);
        soc = prof.soc[k];
    }
    assert_int_equal(entries, 2); /* on the way out and again after the park */
    assert_int_equal(d.fc_starts, entries);
    assert_int_equal(d.curtailed_s, 0);
    phev_profile_free(&prof);
    fixture_free(f);
}

/* A start is an off -> on transition of the stack, and only that: level changes while on are
 * load changes, and a park stops the stack (the next command is a restart). The day's count and
 * its Pei microvolts equal those recounted from the 1 s profile. */
static void fuel_cell_starts_are_off_to_on_transitions(void **state) {
    (void)state;
    fixture *f = fixture_new("sedan-lfp", "commute", 0);
    const phev_fuelcell *fc = &f->vehicle.fuelcell;
    int n_int = (f->demand.n_steps + 199) / 200;
    double sched[64];
    for (int i = 0; i < n_int; i++) sched[i] = (i / 3) % 2 ? 0.0 : 0.1 + 0.05 * (i % 3);
    phev_strategy s = phev_strategy_default(PHEV_STRATEGY_SCHEDULE);
    s.schedule = sched;
    s.n_schedule = n_int;
    phev_profile prof;
    assert_int_equal(phev_profile_alloc(&prof, f->demand.n_steps, 1), 0);
    phev_day_result d = run_day(f, &s, 0.6, &prof);
    assert_int_equal(d.curtailed_s, 0);
    int park = f->cycle.pauses[0].at, starts = 0;
    double u_prev = 0.0, uv = 0.0;
    for (int k = 0; k < prof.n; k++) {
        if (k == park) u_prev = 0.0;
        double u = prof.u[k];
        if (u_prev <= 0.0 && u > 0.0) starts++;
        uv += phev_fc_transition_uv(fc, u_prev, u) + phev_fc_time_uv_per_s(fc, u);
        u_prev = u;
    }
    int blocks = 0; /* runs of three intervals on, each one start */
    for (int i = 0; i < n_int; i++) blocks += sched[i] > 0.0 && (i == 0 || sched[i - 1] == 0.0);
    int on_at_park = sched[park / 200] > 0.0 && park % 200 != 0;
    assert_int_equal(starts, blocks + on_at_park);
    assert_int_equal(d.fc_starts, starts);
    assert_true(fabs(d.d_delta_fc - phev_fc_delta_of_uv(fc, uv)) < 1e-15);
    phev_profile_free(&prof);
    fixture_free(f);
}

/* When the pack cannot deliver the demand, a rule-based stack covers the rest at once (power
 * assist): a pack of two strings fails US06's peaks alone, but not with the fallback of
 * unmanaged or with cdcs, which start the stack only for those seconds. */
static void power_assist_covers_what_the_pack_cannot(void **state) {
    (void)state;
    fixture *f = fixture_new("sedan-lfp", "us06", 0);
    f->vehicle.battery.n_parallel = 2;
    fixture_refresh(f, 0.0);
    phev_strategy bare = phev_strategy_default(PHEV_STRATEGY_UNMANAGED);
    phev_day_result alone = run_day(f, &bare, 0.95, NULL);
    assert_true(alone.infeasible_s > 5 && alone.fc_starts == 0);
    phev_strategy kinds[2] = {bare, phev_strategy_default(PHEV_STRATEGY_CDCS)};
    kinds[0].fallback_cs = 1;
    for (int i = 0; i < 2; i++) {
        phev_profile prof;
        assert_int_equal(phev_profile_alloc(&prof, f->demand.n_steps, 1), 0);
        phev_day_result d = run_day(f, &kinds[i], 0.95, &prof);
        assert_int_equal(d.infeasible_s, 0);
        assert_true(d.fc_starts >= 1 && d.soc_end_drive > kinds[1].soc_cs);
        double soc = 0.95;
        for (int k = 0; k < prof.n; k++) {
            double p_max, p_min;
            phev_pack_limits(&f->pack, soc, &p_max, &p_min);
            double short_w = f->demand.bus_w[k] - p_max;
            if (short_w > 0.0) assert_true(prof.p_fc_w[k] >= short_w);
            if (short_w < -1.0) assert_true(prof.u[k] == 0.0); /* above soc_cs: off otherwise */
            soc = prof.soc[k];
        }
        phev_profile_free(&prof);
    }
    fixture_free(f);
}

static void sr_switches_as_specified(void **state) {
    (void)state;
    fixture *f = fixture_new("sedan-lfp", "commute", 0);
    phev_strategy s = phev_strategy_default(PHEV_STRATEGY_SR);
    s.u_sr = 1.0;
    s.soc_off = 0.6;
    phev_profile prof;
    assert_int_equal(phev_profile_alloc(&prof, f->demand.n_steps, 1), 0);
    run_day(f, &s, 0.4, &prof);
    int on = 0, switched_on = 0, switched_off = 0;
    double soc = 0.4;
    for (int k = 0; k < prof.n; k++) {
        if (!on && soc <= s.soc_on)
            on = 1, switched_on++;
        else if (on && soc >= s.soc_off)
            on = 0, switched_off++;
        assert_true(prof.u[k] == (on ? s.u_sr : 0.0));
        soc = prof.soc[k];
    }
    assert_true(switched_on >= 1 && switched_off >= 1);
    phev_profile_free(&prof);
    fixture_free(f);
}

static void schedule_applies_what_it_is_given(void **state) {
    (void)state;
    fixture *f = fixture_new("lsv-leadacid", "udds", 0);
    double sched[7] = {0.0, 0.25, 1.0, 0.5, 0.0, 0.75, 0.1};
    phev_strategy s = phev_strategy_default(PHEV_STRATEGY_SCHEDULE);
    s.schedule = sched;
    s.n_schedule = 7;
    phev_profile prof;
    assert_int_equal(phev_profile_alloc(&prof, f->demand.n_steps, 200), 0);
    phev_day_result d = run_day(f, &s, 0.8, &prof);
    assert_int_equal(d.curtailed_s, 0);
    assert_int_equal(prof.n, 7);
    for (int i = 0; i < 7; i++) {
        assert_true(fabs(prof.u[i] - sched[i]) < 1e-12);
        assert_true(fabs(prof.t_s[i] - 200.0 * i) < 1e-12);
    }
    phev_profile_free(&prof);
    fixture_free(f);
}

static void lifetime_stops_at_end_of_life(void **state) {
    (void)state;
    fixture *f = fixture_new("sedan-lfp", "udds", 0);
    f->vehicle.battery.wear.float_life_years = 0.5; /* a short life keeps the test quick */
    phev_run_spec spec = fixture_spec(f, PHEV_STRATEGY_UNMANAGED);
    phev_run *run;
    phev_error err;
    assert_int_equal(phev_run_create(&spec, &run, &err), 0);
    phev_day_result d, prev;
    memset(&prev, 0, sizeof prev);
    int rc, days = 0;
    while ((rc = phev_run_next(run, &d, NULL, &err)) == 0) {
        days++;
        assert_true(d.delta_b < 1.0 && d.delta_b > prev.delta_b);
        assert_true(d.capacity_ah <= prev.capacity_ah || days == 1);
        prev = d;
    }
    assert_int_equal(rc, 1);
    assert_int_equal(d.day, days + 1);
    assert_true(d.delta_b >= 1.0);
    assert_string_equal(phev_run_end_reason(&spec, &d, d.day), "battery");
    assert_int_equal(phev_run_next(run, &d, NULL, &err), 1); /* stays ended */
    assert_int_equal(d.day, 0);
    phev_run_destroy(run);
    /* max_days caps it */
    spec.max_days = 7;
    assert_int_equal(phev_run_create(&spec, &run, &err), 0);
    days = 0;
    while ((rc = phev_run_next(run, &d, NULL, &err)) == 0) days++;
    assert_int_equal(d.day, 7);
    assert_string_equal(phev_run_end_reason(&spec, &d, d.day), "max_days");
    phev_run_destroy(run);
    fixture_free(f);
}

static void runs_are_bit_identical_and_resume_exactly(void **state) {
    (void)state;
    fixture *f = fixture_new("lsv-leadacid", "udds-lsv", 0);
    phev_strategy_kind kinds[] = {PHEV_STRATEGY_SR, PHEV_STRATEGY_CDCS, PHEV_STRATEGY_DDP};
    for (int k = 0; k < 3; k++) {
        phev_run_spec spec = fixture_spec(f, kinds[k]);
        spec.dp.soc_points = 41;
        spec.dp.u_points = 5;
        phev_day_result a[4], b[4], c[4];
        fixture_run_days(&spec, 4, 0, a);
        fixture_run_days(&spec, 4, 0, b);
        fixture_run_days(&spec, 4, 2, c);
        for (int i = 0; i < 4; i++) {
            assert_days_identical(a[i], b[i]);
            assert_days_identical(a[i], c[i]);
        }
    }
    fixture_free(f);
}

static void replacement_resets_the_pack_and_charges_forfeited_life(void **state) {
    (void)state;
    fixture *f = fixture_new("sedan-lfp", "udds", 0);
    f->vehicle.battery.wear.float_life_years = 0.2;
    phev_run_spec spec = fixture_spec(f, PHEV_STRATEGY_UNMANAGED);
    spec.replace_at = 0.5;
    spec.max_days = 60;
    phev_run *run;
    phev_error err;
    assert_int_equal(phev_run_create(&spec, &run, &err), 0);
    phev_day_result d;
    int replaced = 0;
    while (phev_run_next(run, &d, NULL, &err) == 0)
        if (d.replacement_cost > 0) {
            replaced++;
            assert_true(d.delta_b >= 0.5);
            fixture_refresh(f, 0.0);
            assert_true(fabs(d.replacement_cost - f->env.battery_cost * (1 - d.delta_b)) < 1e-9);
            assert_true(phev_run_get_carry(run).state.delta_b == 0.0);
        }
    assert_true(replaced >= 1);
    phev_run_destroy(run);
    fixture_free(f);
}

/* Table 6 divides each run's totals by the baseline's; table 7 by the baseline's cumulative
 * money on the run's last day, which equals the baseline run stopped on that day. */
static void compare_rows_are_ratios_to_the_baseline(void **state) {
    (void)state;
    fixture *f = fixture_new("sedan-lfp", "commute", 0);
    phev_run_spec specs[2] = {fixture_spec(f, PHEV_STRATEGY_SR),
                              fixture_spec(f, PHEV_STRATEGY_UNMANAGED)};
    specs[0].max_days = 12;
    specs[1].max_days = 7;
    phev_compare_row rows[2];
    phev_error err;
    assert_int_equal(phev_compare_runs(specs, 2, NULL, NULL, rows, &err), 0);
    phev_run_spec base7 = specs[0];
    base7.max_days = 7;
    phev_summary s7;
    assert_int_equal(phev_run_to_end(&base7, 0, NULL, NULL, &s7, &err), 0);
    double t7[PHEV_COMPARE_COSTS];
    phev_compare_costs_of_summary(&s7, t7);
    for (int i = 0; i < PHEV_COMPARE_COSTS; i++) {
        assert_true(rows[0].relative_total[i] == 1.0 || isnan(rows[0].relative_total[i]));
        if (t7[i] != 0.0)
            assert_true(fabs(rows[1].relative_same_day[i] - rows[1].total[i] / t7[i]) <=
                        1e-12 * fabs(rows[1].relative_same_day[i]));
        if (rows[0].total[i] != 0.0)
            assert_true(rows[1].relative_total[i] == rows[1].total[i] / rows[0].total[i]);
    }
    assert_true(rows[1].has_same_day && rows[0].has_same_day);
    assert_true(rows[0].followed_trace && !rows[1].followed_trace); /* commute's last US06 */
    assert_int_equal(rows[1].summary.infeasible_days, 7);
    /* a run longer than the baseline has no same day */
    specs[1].max_days = 13;
    assert_int_equal(phev_compare_runs(specs, 2, NULL, NULL, rows, &err), 0);
    assert_false(rows[1].has_same_day);
    assert_true(isnan(rows[1].relative_same_day[4]));
    fixture_free(f);
}

static void bad_cycle_input_is_rejected_with_its_field(void **state) {
    (void)state;
    phev_cycle c;
    phev_error err;
    assert_int_equal(phev_cycle_from_csv("time,speed\n0,0\n", "x", &c, &err), -1);
    assert_string_equal(err.field, "/cycle");
    assert_non_null(strstr(err.message, "header"));
    assert_int_equal(phev_cycle_from_csv("time_s,speed_kmh\n0,0\n2,5\n", "x", &c, &err), -1);
    assert_non_null(strstr(err.message, "line 3"));
    assert_int_equal(phev_cycle_from_csv("time_s,speed_kmh\n0,0\n1,abc\n", "x", &c, &err), -1);
    assert_int_equal(phev_cycle_from_csv("time_s,speed_kmh\n0,0\n1,-3\n", "x", &c, &err), -1);
    assert_int_equal(phev_cycle_from_csv("time_s,speed_kmh\n0,0\n", "x", &c, &err), -1);
    assert_int_equal(phev_cycle_from_csv("time_s,speed_kmh\n0,0\n1,12.5\n2,0\n", "x", &c, &err), 0);
    assert_int_equal(c.n, 3);
    assert_true(fabs(phev_cycle_distance_m(&c) - 12.5 / 3.6) < 1e-12);
    phev_cycle_free(&c);
    assert_int_equal(phev_cycle_builtin("nope", &c, &err), -1);
}

static void impossible_vehicles_are_rejected(void **state) {
    (void)state;
    phev_vehicle v;
    phev_error err;
    assert_int_equal(phev_vehicle_preset("sedan-lfp", &v, &err), 0);
    assert_int_equal(phev_vehicle_check(&v, &err), 0);
    v.battery.n_series = 0;
    assert_int_equal(phev_vehicle_check(&v, &err), -1);
    assert_string_equal(err.field, "/battery/n_series");
    assert_int_equal(phev_vehicle_preset("sedan-lfp", &v, &err), 0);
    v.battery.soc_min = 0.99;
    assert_int_equal(phev_vehicle_check(&v, &err), -1);
    assert_string_equal(err.field, "/battery/soc_min");
    assert_int_equal(phev_vehicle_preset("sedan-lfp", &v, &err), 0);
    v.drivetrain.mass_kg = NAN;
    assert_int_equal(phev_vehicle_check(&v, &err), -1);
    assert_string_equal(err.field, "/drivetrain/mass_kg");
    assert_int_equal(phev_vehicle_preset("sedan-lfp", &v, &err), 0);
    v.charger.v_cell_cv = 3.0; /* below the OCV at SOC_full: the charger could never fill it */
    assert_int_equal(phev_vehicle_check(&v, &err), -1);
    assert_string_equal(err.field, "/charger/v_cell_cv");
}

static void built_in_cycles_match_their_definitions(void **state) {
    (void)state;
    phev_cycle c;
    phev_error err;
    assert_int_equal(phev_cycle_builtin("udds", &c, &err), 0);
    assert_true(fabs(phev_cycle_distance_m(&c) - 11990) < 5);
    phev_cycle_free(&c);
    assert_int_equal(phev_cycle_builtin("commute", &c, &err), 0);
    assert_true(fabs(phev_cycle_distance_m(&c) - 2 * (12888 + 11990 + 1898)) < 20);
    assert_int_equal(c.n_pauses, 1);
    phev_cycle_free(&c);
    assert_int_equal(phev_cycle_builtin("udds-lsv", &c, &err), 0);
    assert_true(fabs(phev_cycle_distance_m(&c) - 97030) < 300);
    assert_true(fabs(phev_cycle_max_speed_ms(&c) * 3.6 - 40.0) < 1e-9);
    assert_true(fabs(phev_cycle_duration_s(&c) - 8 * 3600) < 1e-6);
    phev_cycle_free(&c);
}

/* Day d of a bank run drives the bank's cycle for (bank seed, d). */
static void bank_runs_drive_the_cycle_of_each_day(void **state) {
    (void)state;
    fixture *f = fixture_new("sedan-lfp", "udds", 0);
    phev_bank_params bp;
    phev_bank_params_default(&bp);
    bp.seed_cycle = f->cycle;
    bp.count = 6;
    bp.target_km = 30.0;
    phev_bank bank;
    phev_error err;
    assert_int_equal(phev_bank_generate(&bp, &bank, &err), 0);
    phev_run_spec spec = fixture_spec(f, PHEV_STRATEGY_CDCS);
    spec.cycle = NULL;
    spec.bank = &bank;
    spec.max_days = 5;
    phev_run *run;
    assert_int_equal(phev_run_create(&spec, &run, &err), 0);
    phev_day_result d;
    for (int day = 1; day <= 5; day++) {
        assert_true(phev_run_next(run, &d, NULL, &err) >= 0);
        phev_cycle c;
        assert_int_equal(phev_bank_cycle(&bank, phev_bank_index_for_day(&bank, day), &c, &err), 0);
        assert_string_equal(d.cycle, c.name);
        assert_true(fabs(d.distance_km - phev_cycle_distance_m(&c) / 1000.0) < 1e-9);
        assert_true(fabs(d.distance_km - 30.0) < 0.5);
        phev_cycle_free(&c);
    }
    phev_run_destroy(run);
    phev_bank_free(&bank);
    fixture_free(f);
}

static void electric_range_stops_at_the_soc_floor(void **state) {
    (void)state;
    phev_vehicle v;
    phev_cycle c;
    phev_error err;
    assert_int_equal(phev_vehicle_preset("sedan-lfp", &v, &err), 0);
    assert_int_equal(phev_cycle_builtin("udds", &c, &err), 0);
    phev_range_result r;
    assert_int_equal(phev_electric_range(&v, &c, 0.05, &r, &err), 0);
    assert_string_equal(r.stopped_by, "soc");
    assert_true(r.soc_end <= 0.05 && r.soc_end > 0.049);
    assert_true(r.distance_km > 40 && r.distance_km < 90);
    assert_true(r.repetitions == (int)(r.distance_km / 11.99));
    /* a smaller pack goes proportionally less far */
    v.battery.n_parallel = 2;
    phev_range_result half;
    assert_int_equal(phev_electric_range(&v, &c, 0.05, &half, &err), 0);
    assert_true(fabs(half.distance_km / r.distance_km - 2.0 / 3.0) < 0.03);
    assert_int_equal(phev_electric_range(&v, &c, 0.99, &r, &err), -1);
    assert_string_equal(err.field, "/soc_stop");
    phev_cycle_free(&c);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(energy_balance_closes_every_second),
        cmocka_unit_test(battery_step_matches_circuit),
        cmocka_unit_test(hydrogen_mass_is_energy_over_hhv_and_efficiency),
        cmocka_unit_test(pei_terms_add_up),
        cmocka_unit_test(charger_reaches_full_and_wall_exceeds_stored),
        cmocka_unit_test(cdcs_literal_holds_its_soc),
        cmocka_unit_test(cdcs_default_follows_filtered_demand_until_park),
        cmocka_unit_test(fuel_cell_starts_are_off_to_on_transitions),
        cmocka_unit_test(power_assist_covers_what_the_pack_cannot),
        cmocka_unit_test(sr_switches_as_specified),
        cmocka_unit_test(schedule_applies_what_it_is_given),
        cmocka_unit_test(help_never_changes_a_day),
        cmocka_unit_test(a_stepped_charge_is_the_charge),
        cmocka_unit_test(lifetime_stops_at_end_of_life),
        cmocka_unit_test(runs_are_bit_identical_and_resume_exactly),
        cmocka_unit_test(replacement_resets_the_pack_and_charges_forfeited_life),
        cmocka_unit_test(compare_rows_are_ratios_to_the_baseline),
        cmocka_unit_test(bad_cycle_input_is_rejected_with_its_field),
        cmocka_unit_test(impossible_vehicles_are_rejected),
        cmocka_unit_test(built_in_cycles_match_their_definitions),
        cmocka_unit_test(bank_runs_drive_the_cycle_of_each_day),
        cmocka_unit_test(electric_range_stops_at_the_soc_floor),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
