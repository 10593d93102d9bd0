/* Battery wear (model.md section 6): the cycle-life interpolant (log n over log DOD, throughput
 * held outside the points), K_max, phi_dod, the two calendar models, and the named sourced
 * curves the presets use. */
#include "fixture.h"

#include <math.h>

#include "battery_wear.h"
#include "wear_curves.h"

static phev_wear_params wear_with(const double *dod, const double *n, int count) {
    phev_vehicle v;
    phev_error err;
    assert_int_equal(phev_vehicle_preset("sedan-lfp", &v, &err), 0);
    v.battery.wear.cycle_life = phev_table_make(count, dod, n);
    assert_int_equal(phev_wear_check(&v.battery.wear, &err), 0);
    return v.battery.wear;
}

/* n = c / DOD has the same lifetime throughput at every depth, so phi_dod must be 1 everywhere
 * whatever points describe it (a linear interpolant of n on 8 points gave K_max 14 200 for
 * c = 7900 and a mean phi of 1.41). */
static void constant_throughput_gives_phi_one_on_any_points(void **state) {
    (void)state;
    static const double sets[][8] = {
        {0.1, 1.0},
        {0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9, 1.0},
        {0.2, 0.21, 0.6, 0.61, 0.95},
        {0.013, 0.4, 0.45, 0.8},
    };
    static const int counts[] = {2, 8, 5, 4};
    const double c = 7900.0, cap = 45.0;
    for (int s = 0; s < 4; s++) {
        double n[8];
        for (int i = 0; i < counts[s]; i++) n[i] = c / sets[s][i];
        phev_wear_params w = wear_with(sets[s], n, counts[s]);
        double kmax = phev_wear_kmax_ah(&w, cap);
        assert_true(fabs(kmax / cap - c) < 1e-9 * c);
        for (int i = 0; i <= 2000; i++) {
            double soc = i / 2000.0;
            assert_true(fabs(phev_wear_phi_dod(&w, cap, kmax, soc) - 1.0) < 1e-9);
            if (soc < 1.0)
                assert_true(fabs(phev_wear_cycles(&w, 1.0 - soc) * (1.0 - soc) - c) < 1e-9 * c);
        }
    }
}

/* Between points the interpolant is a power law, exact for any n = a DOD^-b. */
static void power_laws_are_reproduced_exactly(void **state) {
    (void)state;
    const double a = 3000.0, b[] = {0.4, 1.0, 1.7, 2.5};
    static const double dod[] = {0.2, 0.35, 0.5, 0.8, 1.0};
    for (int k = 0; k < 4; k++) {
        double n[5];
        for (int i = 0; i < 5; i++) n[i] = a * pow(dod[i], -b[k]);
        phev_wear_params w = wear_with(dod, n, 5);
        for (double x = 0.2; x <= 1.0; x += 0.0137) {
            double exact = a * pow(x, -b[k]);
            assert_true(fabs(phev_wear_cycles(&w, x) - exact) < 1e-12 * exact);
        }
    }
}

/* Monotone points give a monotone interpolant, and the throughput never overshoots the largest
 * throughput of the points, so K_max is read off the points. */
static void monotone_tables_interpolate_monotonically(void **state) {
    (void)state;
    static const double dod[] = {0.1, 0.25, 0.3, 0.6, 0.65, 1.0};
    static const double falling[] = {90000, 12000, 11000, 3000, 2990, 100};
    static const double rising[] = {100, 120, 900, 1000, 5000, 5001};
    const double *tables[] = {falling, rising};
    for (int t = 0; t < 2; t++) {
        phev_wear_params w = wear_with(dod, tables[t], 6);
        double kmax_fec = phev_wear_kmax_fec(&w), prev_n = phev_wear_cycles(&w, 0.1);
        double best_node = 0.0;
        for (int i = 0; i < 6; i++) best_node = fmax(best_node, dod[i] * tables[t][i]);
        assert_true(kmax_fec == best_node);
        for (int i = 1; i <= 9000; i++) {
            double x = 0.1 + 0.9 * i / 9000.0, n = phev_wear_cycles(&w, x);
            assert_true(t == 0 ? n <= prev_n * (1 + 1e-12) : n >= prev_n * (1 - 1e-12));
            assert_true(phev_wear_throughput_fec(&w, x) <= kmax_fec * (1 + 1e-12));
            prev_n = n;
        }
    }
    /* outside the points the throughput is held at the nearest point's */
    phev_wear_params w = wear_with(dod, falling, 6);
    assert_true(fabs(phev_wear_throughput_fec(&w, 0.01) - 0.1 * 90000) < 1e-9);
    assert_true(fabs(phev_wear_throughput_fec(&w, 0.0) - 0.1 * 90000) < 1e-9);
}

static void cycle_life_points_must_be_positive_depths(void **state) {
    (void)state;
    phev_vehicle v;
    phev_error err;
    assert_int_equal(phev_vehicle_preset("sedan-lfp", &v, &err), 0);
    static const double dod[] = {0.0, 0.5, 1.0}, n[] = {9000, 9000, 5000};
    v.battery.wear.cycle_life = phev_table_make(3, dod, n);
    assert_int_equal(phev_vehicle_check(&v, &err), -1);
    assert_string_equal(err.field, "/battery/cycle_life");
    assert_non_null(strstr(err.message, "(0, 1]"));
}

/* phi_dod is 1 at the depth of the largest throughput and grows to at most 2 away from it; a
 * worn pack is stressed more at the same depth (model.md 6.1). */
static void phi_dod_is_one_at_best_depth_and_grows_away(void **state) {
    (void)state;
    const char *presets[] = {"sedan-lfp", "lsv-leadacid"};
    for (int p = 0; p < 2; p++) {
        phev_vehicle v;
        phev_error err;
        assert_int_equal(phev_vehicle_preset(presets[p], &v, &err), 0);
        const phev_wear_params *w = &v.battery.wear;
        double c = phev_battery_capacity_ah(&v.battery), kmax = phev_wear_kmax_ah(w, c);
        double best_dod = 0.0, best = 0.0;
        for (int i = 1; i <= 10000; i++) {
            double dod = i / 10000.0, k = phev_wear_throughput_fec(w, dod);
            if (k > best) best = k, best_dod = dod;
        }
        assert_true(fabs(best * c - kmax) < 1e-9 * kmax);
        assert_true(fabs(phev_wear_phi_dod(w, c, kmax, 1.0 - best_dod) - 1.0) < 1e-9);
        double prev = 1.0;
        for (double dod = best_dod + 0.01; dod <= 1.0; dod += 0.01) { /* deeper: more stress */
            double phi = phev_wear_phi_dod(w, c, kmax, 1.0 - dod);
            assert_true(phi >= prev - 1e-12 && phi <= 2.0);
            prev = phi;
        }
        assert_true(phev_wear_phi_dod(w, c, kmax, 0.0) > 1.2);
        assert_true(phev_wear_phi_dod(w, 0.9 * c, kmax, 0.5) > phev_wear_phi_dod(w, c, kmax, 0.5));
    }
}

/* The sedan's default: Naumann et al. 2020 at 1C, whose throughput falls with depth from the
 * shallowest point; at the 95 % storage SOC a new pack sees phi = 1. */
static void default_lfp_curve_is_naumann_and_falls_with_depth(void **state) {
    (void)state;
    phev_vehicle v;
    phev_error err;
    assert_int_equal(phev_vehicle_preset("sedan-lfp", &v, &err), 0);
    const phev_wear_params *w = &v.battery.wear;
    const phev_table *t = &w->cycle_life;
    assert_true(t->x[0] == 0.2 && t->x[t->n - 1] == 1.0);
    for (int i = 0; i < t->n; i++) {
        double k = t->x[i] * t->y[i];
        double model = phev_naumann2020_fec_to_eol(t->x[i], 1.0);
        assert_true(fabs(k - model) < 1e-9 * model);
        if (i > 0) assert_true(k < t->x[i - 1] * t->y[i - 1]);
    }
    /* (20 / ((0.0630 + 0.0971) (4.0253 (DOD - 0.6)^3 + 1.0923)))^2 by hand */
    assert_true(fabs(phev_wear_kmax_fec(w) - 22398.0) < 5.0);
    assert_true(fabs(phev_wear_throughput_fec(w, 1.0) - 8563.0) < 5.0);
    double c = phev_battery_capacity_ah(&v.battery), kmax = phev_wear_kmax_ah(w, c);
    assert_true(fabs(phev_wear_phi_dod(w, c, kmax, v.battery.soc_full) - 1.0) < 1e-12);
    assert_int_equal(w->calendar_model, PHEV_CALENDAR_THESIS);
}

/* Eq. 20/21 multiplies the storage-SOC stress by phi_dod; the storage-SOC model uses the table
 * alone. Both reach delta = 1 after the float life at phi = 1 and the reference temperature. */
static void calendar_models_differ_only_by_phi_dod(void **state) {
    (void)state;
    phev_vehicle v;
    phev_error err;
    assert_int_equal(phev_vehicle_preset("sedan-lfp", &v, &err), 0);
    phev_wear_params w = v.battery.wear;
    double life_s = w.float_life_years * 365.0 * 86400.0, t = w.temp_ref_c;
    assert_int_equal(
        phev_wear_curve("storage_soc_stress", "naumann2018-lfp", "/x", &w.storage_soc_stress, &err),
        0);
    double phi_soc = phev_table_eval(&w.storage_soc_stress, 0.3);
    assert_true(fabs(phev_wear_calendar_rate(&w, 1.7, 0.3, t) * life_s - 1.7 * phi_soc) < 1e-12);
    w.calendar_model = PHEV_CALENDAR_STORAGE_SOC;
    assert_true(fabs(phev_wear_calendar_rate(&w, 1.7, 0.3, t) * life_s - phi_soc) < 1e-12);
    /* the LFP table: 1 at the storage SOC, lower when stored emptier (Naumann 2018) */
    assert_true(fabs(phev_table_eval(&w.storage_soc_stress, 0.95) - 1.0) < 1e-12);
    double k = phev_naumann2018_k_soc(0.5) / phev_naumann2018_k_soc(0.95);
    assert_true(fabs(phev_table_eval(&w.storage_soc_stress, 0.5) - k) < 1e-12);
    for (int i = 1; i <= 100; i++)
        assert_true(phev_table_eval(&w.storage_soc_stress, i / 100.0) >
                    phev_table_eval(&w.storage_soc_stress, (i - 1) / 100.0));
    /* Arrhenius: hotter ages faster, by exp(Ea/R (1/T_ref - 1/T)) */
    double hot = phev_wear_calendar_rate(&w, 1.0, 0.95, t + 10.0) * life_s;
    double tk = t + 273.15;
    assert_true(fabs(hot - exp(w.activation_energy_j_mol / 8.314 * (1 / tk - 1 / (tk + 10)))) <
                1e-9);
}

/* Every named curve builds a valid table for its field; unknown names list the known ones. */
static void named_curves_are_valid_tables(void **state) {
    (void)state;
    phev_vehicle v;
    phev_error err;
    int n = 0;
    for (const phev_wear_curve_info *c = phev_wear_curves(); c->name; c++, n++) {
        assert_int_equal(phev_vehicle_preset("sedan-lfp", &v, &err), 0);
        phev_table *t = !strcmp(c->field, "cycle_life") ? &v.battery.wear.cycle_life
                                                        : &v.battery.wear.storage_soc_stress;
        assert_int_equal(phev_wear_curve(c->field, c->name, "/p", t, &err), 0);
        if (phev_vehicle_check(&v, &err)) fail_msg("%s: %s %s", c->name, err.field, err.message);
        assert_true(strlen(c->source) > 20);
    }
    assert_true(n >= 7);
    /* the A123 reading has no DOD effect: phi = 1 at every SOC */
    assert_int_equal(
        phev_wear_curve("cycle_life", "wang2011-a123", "/p", &v.battery.wear.cycle_life, &err), 0);
    double c = phev_battery_capacity_ah(&v.battery), kmax = phev_wear_kmax_ah(&v.battery.wear, c);
    assert_true(fabs(kmax / c - 7900.0) < 1e-9);
    for (int i = 0; i <= 100; i++)
        assert_true(fabs(phev_wear_phi_dod(&v.battery.wear, c, kmax, i / 100.0) - 1.0) < 1e-9);
    /* the curve fitted to the thesis's lives is the power law it names, and no preset's */
    phev_table fit;
    assert_int_equal(phev_wear_curve("cycle_life", "fit-thesis-paper2", "/p", &fit, &err), 0);
    v.battery.wear.cycle_life = fit;
    assert_true(fabs(phev_wear_cycles(&v.battery.wear, 0.37) - 640.0 * pow(0.37, -2.9)) <
                1e-12 * 640.0 * pow(0.37, -2.9));
    for (const char *const *name = phev_vehicle_preset_names(); *name; name++) {
        phev_vehicle p;
        assert_int_equal(phev_vehicle_preset(*name, &p, &err), 0);
        assert_true(memcmp(&p.battery.wear.cycle_life, &fit, sizeof fit) != 0);
    }
    phev_table t;
    assert_int_equal(phev_wear_curve("cycle_life", "nope", "/battery/cycle_life", &t, &err), -1);
    assert_string_equal(err.field, "/battery/cycle_life");
    assert_non_null(strstr(err.message, "naumann2020-lfp"));
    assert_int_equal(phev_wear_curve("cycle_life", "flat", "/p", &t, &err), -1);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(constant_throughput_gives_phi_one_on_any_points),
        cmocka_unit_test(power_laws_are_reproduced_exactly),
        cmocka_unit_test(monotone_tables_interpolate_monotonically),
        cmocka_unit_test(cycle_life_points_must_be_positive_depths),
        cmocka_unit_test(phi_dod_is_one_at_best_depth_and_grows_away),
        cmocka_unit_test(default_lfp_curve_is_naumann_and_falls_with_depth),
        cmocka_unit_test(calendar_models_differ_only_by_phi_dod),
        cmocka_unit_test(named_curves_are_valid_tables),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
