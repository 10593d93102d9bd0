/* The optimiser (model.md section 10): proven against exhaustive enumeration of schedules on
 * small cases, consistent with ddp_nodeg, deterministic over thread counts, and refusing grids
 * beyond its limits. */
#include "fixture.h"

#include <math.h>
#include <stddef.h>

typedef struct {
    double objective;
    double schedule[8];
} best_schedule;

static phev_day_result schedule_day(fixture *f, const double *sched, int n, int decision_s,
                                    double soc) {
    phev_strategy s = phev_strategy_default(PHEV_STRATEGY_SCHEDULE);
    s.decision_s = decision_s;
    s.schedule = sched;
    s.n_schedule = n;
    phev_carry c = fresh_carry(f, soc);
    phev_day_result d;
    phev_day_run(&f->env, &f->pack, &c, &s, &f->obj, &d, NULL);
    return d;
}

/* Every command sequence on n_u levels; days that broke a hard limit do not count. */
static best_schedule brute_force(fixture *f, int n_int, int n_u, int decision_s, double soc) {
    best_schedule best = {INFINITY, {0}};
    int total = 1;
    for (int i = 0; i < n_int; i++) total *= n_u;
    for (int code = 0; code < total; code++) {
        double sched[8];
        for (int i = 0, c = code; i < n_int; i++, c /= n_u)
            sched[i] = (double)(c % n_u) / (n_u - 1);
        phev_day_result d = schedule_day(f, sched, n_int, decision_s, soc);
        if (d.infeasible_s || d.curtailed_s) continue;
        if (d.objective < best.objective) {
            best.objective = d.objective;
            memcpy(best.schedule, sched, sizeof sched);
        }
    }
    return best;
}

static phev_day_result ddp_day_on(fixture *f, phev_dp_params p, double soc) {
    phev_dp *dp;
    phev_error err;
    assert_int_equal(phev_dp_create(&p, f->demand.n_steps, &dp, &err), 0);
    phev_carry c = fresh_carry(f, soc);
    phev_day_result d;
    assert_int_equal(phev_dp_day(dp, &f->env, &f->pack, &c, &f->obj, &d, NULL, &err), 0);
    phev_dp_destroy(dp);
    return d;
}

static const phev_kernel_kind vector_kernels[] = {PHEV_KERNEL_AVX2, PHEV_KERNEL_AVX512};

/* The day on the scalar path; every vector path this processor has must give the very same
 * day, bit for bit. */
static phev_day_result ddp_day(fixture *f, phev_dp_params p, double soc) {
    p.kernel = PHEV_KERNEL_SCALAR;
    phev_day_result d = ddp_day_on(f, p, soc);
    for (size_t k = 0; k < sizeof vector_kernels / sizeof vector_kernels[0]; k++) {
        if (!phev_kernel_available(vector_kernels[k])) continue;
        p.kernel = vector_kernels[k];
        assert_days_identical(d, ddp_day_on(f, p, soc));
    }
    return d;
}

typedef struct {
    const char *vehicle, *cycle;
    int cut, decision_s, n_u;
    double soc;
} small_case;

/* The DDP day's objective can never beat the enumeration (its schedule is one of the
 * enumerated ones) and must come within interpolation tolerance of it. */
static void ddp_equals_brute_force_on_small_cases(void **state) {
    (void)state;
    const small_case cases[] = {
        {"sedan-lfp", "udds", 801, 200, 4, 0.95},
        {"sedan-lfp", "udds", 801, 200, 5, 0.40},
        {"sedan-lfp", "us06", 601, 150, 4, 0.25},
        {"sedan-lfp", "nycc", 599, 120, 3, 0.10},
        {"lsv-leadacid", "udds-lsv", 1001, 250, 4, 0.95},
        {"lsv-leadacid", "udds-lsv", 1969, 500, 4, 0.5}, /* a compressed stop inside stage 3 */
        {"lsv-leadacid", "udds-lsv", 801, 200, 5, 0.15},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        const small_case *k = &cases[c];
        fixture *f = fixture_new(k->vehicle, k->cycle, k->cut);
        int n_int = (f->demand.n_steps + k->decision_s - 1) / k->decision_s;
        assert_true(n_int >= 3 && n_int <= 5);
        best_schedule bf = brute_force(f, n_int, k->n_u, k->decision_s, k->soc);
        assert_true(isfinite(bf.objective));
        phev_dp_params p = phev_dp_params_default();
        p.decision_s = k->decision_s;
        p.u_points = k->n_u;
        p.soc_points = 1001;
        phev_day_result d = ddp_day(f, p, k->soc);
        double tol = 2e-4 * fabs(bf.objective) + 1e-9;
        print_message("%s %s soc0 %.2f: brute force %.9f, ddp %.9f (gap %.2e)\n", k->vehicle,
                      k->cycle, k->soc, bf.objective, d.objective, d.dp_gap);
        assert_true(d.objective >= bf.objective - 1e-12 * fabs(bf.objective));
        assert_true(d.objective <= bf.objective + tol);
        assert_true(fabs(d.dp_gap) < 1e-2);
        fixture_free(f);
    }
}

/* When the whole optimum stays where the cost-to-go is exact (SOC never moves off the grid
 * point), the DDP and the enumeration agree to round-off: here a day that is all regenerative
 * braking is impossible, so use a zero-power cycle: standstill with only the auxiliary load
 * removed, where every command but 0 only adds cost. */
static void ddp_is_exact_when_interpolation_is(void **state) {
    (void)state;
    fixture *f = fixture_new("sedan-lfp", "udds", 601);
    for (int k = 0; k < f->demand.n_steps; k++) f->demand.bus_w[k] = f->demand.regen_w[k] = 0.0;
    f->vehicle.battery.wear.float_life_years = 1e9 / (365.0 * 86400.0) * 1e6; /* no calendar */
    fixture_refresh(f, 0.0);
    best_schedule bf = brute_force(f, 3, 4, 200, f->vehicle.battery.soc_full);
    phev_dp_params p = phev_dp_params_default();
    p.u_points = 4;
    p.soc_points = 21; /* soc_full = 0.95 is a grid point */
    phev_day_result d = ddp_day(f, p, f->vehicle.battery.soc_full);
    assert_true(fabs(d.objective - bf.objective) <= 1e-12);
    assert_true(fabs(d.dp_gap) < 1e-9);
    fixture_free(f);
}

static double full_objective(const phev_day_result *d) {
    return d->cost_total + d->penalty;
}

static void ddp_never_worse_than_nodeg_and_equal_without_wear_price(void **state) {
    (void)state;
    const char *presets[][2] = {{"sedan-lfp", "commute"}, {"lsv-leadacid", "udds-lsv"}};
    for (int i = 0; i < 2; i++) {
        fixture *f = fixture_new(presets[i][0], presets[i][1], 0);
        phev_dp_params p = phev_dp_params_default();
        p.soc_points = 201;
        phev_day_result with = ddp_day(f, p, 0.95);
        f->obj.battery_wear = 0;
        phev_day_result without = ddp_day(f, p, 0.95);
        print_message("%s: ddp %.6f, ddp_nodeg %.6f (full objective)\n", presets[i][0],
                      full_objective(&with), full_objective(&without));
        assert_true(full_objective(&with) <= full_objective(&without) * (1 + 1e-9));
        /* battery wear priced at zero: the two objectives are the same problem */
        f->prices.battery_per_kwh = 0.0;
        fixture_refresh(f, 0.0);
        f->obj.battery_wear = 1;
        with = ddp_day(f, p, 0.95);
        f->obj.battery_wear = 0;
        without = ddp_day(f, p, 0.95);
        assert_days_identical(with, without);
        fixture_free(f);
    }
}

static void results_identical_for_any_thread_count(void **state) {
    (void)state;
    fixture *f = fixture_new("sedan-lfp", "commute", 0);
    phev_dp_params p = phev_dp_params_default();
    phev_day_result one, two, three;
    p.threads = 1;
    one = ddp_day(f, p, 0.95);
    p.threads = 2;
    two = ddp_day(f, p, 0.95);
    p.threads = 3;
    three = ddp_day(f, p, 0.95);
    assert_days_identical(one, two);
    assert_days_identical(one, three);
    /* a tank too small for the schedule: the drive departs from it (the stack is stopped), so it
     * ends elsewhere than the charge a worker began beside it, which is then done again */
    f->vehicle.fuelcell.h2_tank_kg = 0.05;
    p.threads = 1;
    one = ddp_day(f, p, 0.95);
    p.threads = 2;
    two = ddp_day(f, p, 0.95);
    assert_true(one.curtailed_s > 0);
    assert_days_identical(one, two);
    fixture_free(f);
}

static void quadratic_objective_is_minimised_too(void **state) {
    (void)state;
    fixture *f = fixture_new("lsv-leadacid", "udds-lsv", 801);
    f->obj.kind = PHEV_OBJECTIVE_QUADRATIC;
    best_schedule bf = brute_force(f, 4, 4, 200, 0.9);
    phev_dp_params p = phev_dp_params_default();
    p.u_points = 4;
    p.soc_points = 1001;
    phev_day_result d = ddp_day(f, p, 0.9);
    assert_true(d.objective >= bf.objective * (1 - 1e-12));
    assert_true(d.objective <= bf.objective * (1 + 2e-4) + 1e-12);
    fixture_free(f);
}

/* The vector paths step exactly like the scalar one from any state, second by second (their
 * recorded paths) and at the end: random SOCs (grid edges,
 * hard limits and beyond included), fuel-cell powers from none to beyond the demand (charging
 * at the pack's limit), stages across pauses, on both presets (lead-acid's rate-dependent
 * capacity too), every count of states. */
static void vector_paths_step_exactly_like_the_scalar_one(void **state) {
    (void)state;
    const char *cases[][2] = {
        {"sedan-lfp", "us06"}, {"sedan-lfp", "commute"}, {"lsv-leadacid", "udds-lsv"}};
    unsigned long long rng = 12345;
    enum { N = 300 };
    double soc0[N], p_fc[N], e0[N], w0[N], pn0[N], e1[N], w1[N], pn1[N];
    enum { STRIDE = (N + 7) / 8 * 8, MAX_LEN = 50 + 11 * 150 };
    double *trace0 = aligned_alloc(64, sizeof(double) * STRIDE * MAX_LEN);
    double *trace1 = aligned_alloc(64, sizeof(double) * STRIDE * MAX_LEN);
    for (int c = 0; c < 3; c++) {
        fixture *f = fixture_new(cases[c][0], cases[c][1], 0);
        fixture_refresh(f, 0.4);
        phev_kernel_tables *tables = aligned_alloc(64, sizeof *tables);
        phev_kernel_tables_build(&f->pack, tables);
        phev_kernel_job job;
        phev_dp_kernel_job(&job, &f->env, &f->pack, tables, &f->obj);
        const double edges[] = {0.0, 1.0, 0.05, 0.95, -1e-3, 1.001, 0.5};
        double fc_max = phev_fc_bus_w(&f->vehicle.fuelcell, 1.0);
        for (int round = 0; round < 12; round++) {
            int n = 1 + (int)(rng % N), steps = f->demand.n_steps;
            for (int q = 0; q < n; q++) {
                rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
                double r = (double)(rng >> 11) / 9007199254740992.0;
                soc0[q] = q < 7 && round % 2 ? edges[q] : r;
                p_fc[q] = (round % 3 == 0 ? 1.0 : (double)(q % 11) / 10.0) * fc_max *
                          (round % 4 == 1 ? 3.0 : 1.0);
            }
            /* a soft window as wide as the hard limits in some rounds */
            int wide = round % 5 == 2;
            job.soc_min = wide ? f->pack.soc_hard_min : f->vehicle.battery.soc_min;
            job.soc_max = wide ? f->pack.soc_hard_max : f->vehicle.battery.soc_max;
            int k0 = (int)(rng % (unsigned)steps), len = 50 + round * 150;
            int k1 = k0 + len > steps ? steps : k0 + len;
            /* every other round records each second's SOC (the forward pass's path) */
            int traced = round % 2;
            job.trace = traced ? trace0 : NULL;
            job.trace_stride = STRIDE;
            phev_kernel_scalar(&job, k0, k1, p_fc, soc0, n, e0, w0, pn0);
            for (int q = 0; traced && q < n; q++) /* a state's last second is its end SOC */
                if (!isnan(e0[q]))
                    assert_memory_equal(&trace0[(k1 - k0 - 1) * STRIDE + q], &e0[q], 8);
            for (size_t k = 0; k < sizeof vector_kernels / sizeof vector_kernels[0]; k++) {
                if (!phev_kernel_available(vector_kernels[k])) continue;
                job.trace = traced ? trace1 : NULL;
                phev_kernel_get(vector_kernels[k])(&job, k0, k1, p_fc, soc0, n, e1, w1, pn1);
                assert_memory_equal(e0, e1, (size_t)n * sizeof *e0);
                assert_memory_equal(w0, w1, (size_t)n * sizeof *w0);
                assert_memory_equal(pn0, pn1, (size_t)n * sizeof *pn0);
                for (int t = 0; traced && t < k1 - k0; t++) /* the states within the limits */
                    for (int q = 0; q < n; q++)
                        if (!isnan(e0[q]))
                            assert_memory_equal(&trace0[t * STRIDE + q], &trace1[t * STRIDE + q],
                                                8);
            }
        }
        free(tables);
        fixture_free(f);
    }
    free(trace0);
    free(trace1);
}

/* What a lifetime computes once is what a day would compute: a pack aged from an earlier
 * age is the pack built at the new one, and kernel tables refreshed for it are the tables
 * built from it, bit for bit, on both presets; tables from another build are rebuilt whole. */
static void aged_tables_are_built_tables(void **state) {
    (void)state;
    const char *presets[] = {"sedan-lfp", "lsv-leadacid"};
    phev_pack_day *built = malloc(sizeof *built), *aged = malloc(sizeof *aged);
    phev_kernel_tables *t_built = aligned_alloc(64, sizeof *t_built);
    phev_kernel_tables *t_aged = aligned_alloc(64, sizeof *t_aged);
    for (int p = 0; p < 2; p++) {
        fixture *f = fixture_new(presets[p], "udds", 0);
        const phev_battery *b = &f->vehicle.battery;
        phev_pack_day_build(b, 0.0, aged);
        t_aged->fixed_id = 0;
        phev_kernel_tables_refresh(aged, t_aged); /* no build yet: a whole one */
        const double ages[] = {0.013, 0.4, 0.95, 0.2};
        for (int i = 0; i < 4; i++) {
            phev_pack_day_age(b, ages[i], aged);
            phev_kernel_tables_refresh(aged, t_aged);
            phev_pack_day_build(b, ages[i], built);
            assert_true(built->fixed_id != aged->fixed_id);
            assert_memory_equal(built->lut, aged->lut, sizeof built->lut);
            assert_memory_equal(built->inv_rate, aged->inv_rate, sizeof built->inv_rate);
            const double a[] = {built->inv_capacity_as, built->inv_kmax_as,  built->capacity_ah,
                                built->soc_hard_min,    built->soc_hard_max, built->rate_scale};
            const double z[] = {aged->inv_capacity_as, aged->inv_kmax_as,  aged->capacity_ah,
                                aged->soc_hard_min,    aged->soc_hard_max, aged->rate_scale};
            assert_memory_equal(a, z, sizeof a);
            assert_int_equal(built->has_rate, aged->has_rate);
            phev_kernel_tables_build(built, t_built);
            /* everything but the build they come from */
            assert_memory_equal(t_built, t_aged, offsetof(phev_kernel_tables, fixed_id));
            /* tables refreshed for another build of the pack: rebuilt whole */
            phev_kernel_tables_refresh(built, t_aged);
            assert_memory_equal(t_built, t_aged, offsetof(phev_kernel_tables, fixed_id));
            assert_true(t_aged->fixed_id == built->fixed_id);
        }
        fixture_free(f);
    }
    free(built);
    free(aged);
    free(t_built);
    free(t_aged);
}

/* Cross-day reuse is an option: off, every day is solved; on, a day keeps the solution of its
 * anchor (its state rounded), so it solves fewer days, stays close to the exact days, computes
 * the exact first day (anchor = the state itself), and resumes bit-identically on any day. */
static void cross_day_reuse_is_close_and_resumes_exactly(void **state) {
    (void)state;
    fixture *f = fixture_new("sedan-lfp", "udds", 0);
    f->vehicle.battery.wear.float_life_years = 0.25; /* fast wear: anchors change within days */
    phev_run_spec spec = fixture_spec(f, PHEV_STRATEGY_DDP);
    spec.dp.soc_points = 41; /* 0.95 is a grid point */
    spec.dp.u_points = 5;
    enum { DAYS = 10 };
    phev_day_result exact[DAYS], reuse[DAYS], resumed[DAYS];
    assert_int_equal(fixture_run_days(&spec, DAYS, 0, exact), DAYS);
    spec.dp.reuse_tol = 0.05;
    int solved = fixture_run_days(&spec, DAYS, 0, reuse);
    print_message("reuse_tol 0.05: %d of %d days solved, delta_b %.4f after %d days\n", solved,
                  DAYS, reuse[DAYS - 1].delta_b, DAYS);
    assert_true(solved >= 2 && solved < DAYS);
    assert_days_identical(exact[0], reuse[0]);
    for (int i = 0; i < DAYS; i++) {
        assert_true(fabs(reuse[i].objective - exact[i].objective) <= 1e-2 * exact[i].objective);
        assert_int_equal(reuse[i].infeasible_s, 0);
    }
    for (int split = 1; split < DAYS; split += 3) {
        fixture_run_days(&spec, DAYS, split, resumed);
        for (int i = 0; i < DAYS; i++) assert_days_identical(reuse[i], resumed[i]);
    }
    fixture_free(f);
}

static void grids_beyond_the_limits_are_refused(void **state) {
    (void)state;
    phev_error err;
    phev_dp_params p = phev_dp_params_default();
    assert_int_equal(phev_dp_check(&p, 5000, &err), 0);
    p.soc_points = PHEV_DP_MAX_SOC_POINTS + 1;
    assert_int_equal(phev_dp_check(&p, 5000, &err), -1);
    assert_string_equal(err.field, "/dp/soc_points");
    p = phev_dp_params_default();
    p.u_points = 1;
    assert_int_equal(phev_dp_check(&p, 5000, &err), -1);
    assert_string_equal(err.field, "/dp/u_points");
    p = phev_dp_params_default();
    p.decision_s = 0;
    assert_int_equal(phev_dp_check(&p, 5000, &err), -1);
    assert_string_equal(err.field, "/dp/decision_s");
    p = phev_dp_params_default();
    p.decision_s = 1;
    p.soc_points = 1001;
    p.u_points = 11;
    assert_int_equal(phev_dp_check(&p, 5000, &err), -1); /* 55 M cells */
    assert_string_equal(err.field, "/dp/decision_s");
    p = phev_dp_params_default();
    p.reuse_tol = -0.1;
    assert_int_equal(phev_dp_check(&p, 5000, &err), -1);
    assert_string_equal(err.field, "/dp/reuse_tol");
    p.reuse_tol = PHEV_DP_MAX_REUSE_TOL * 2;
    assert_int_equal(phev_dp_check(&p, 5000, &err), -1);
    assert_string_equal(err.field, "/dp/reuse_tol");
    p = phev_dp_params_default();
    p.threads = 0;
    assert_int_equal(phev_dp_check(&p, 5000, &err), -1);
    assert_string_equal(err.field, "/dp/threads");
    phev_dp *dp = NULL;
    p = phev_dp_params_default();
    p.soc_points = 2;
    assert_int_equal(phev_dp_create(&p, 5000, &dp, &err), -1);
    assert_null(dp);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(ddp_equals_brute_force_on_small_cases),
        cmocka_unit_test(ddp_is_exact_when_interpolation_is),
        cmocka_unit_test(ddp_never_worse_than_nodeg_and_equal_without_wear_price),
        cmocka_unit_test(results_identical_for_any_thread_count),
        cmocka_unit_test(quadratic_objective_is_minimised_too),
        cmocka_unit_test(vector_paths_step_exactly_like_the_scalar_one),
        cmocka_unit_test(aged_tables_are_built_tables),
        cmocka_unit_test(cross_day_reuse_is_close_and_resumes_exactly),
        cmocka_unit_test(grids_beyond_the_limits_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
