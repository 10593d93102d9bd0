#include "vehicle.h"

#include "wear_curves.h"

#include <stdio.h>
#include <string.h>

#define N_OF(a) ((int)(sizeof(a) / sizeof((a)[0])))
#define TABLE(xs, ys) phev_table_make(N_OF(xs), xs, ys)
#define LHV_OVER_HHV (119.96 / 141.88)

static const char *const preset_names[] = {"sedan-lfp", "lsv-leadacid", NULL};

const char *const *phev_vehicle_preset_names(void) {
    return preset_names;
}

const char *phev_vehicle_preset_description(const char *name) {
    if (!strcmp(name, "sedan-lfp"))
        return "Volt-like mid-size series PHEV: 111 kW motor, 62 kW PEMFC, 96s3p 15 Ah LFP "
               "(13.8 kWh), 3.3 kW charger (thesis papers 2-3)";
    if (!strcmp(name, "lsv-leadacid"))
        return "low-speed light-duty truck: 10 kW peak AC motor (4.8-5 kW rated), ~3 kW PEMFC, "
               "9 x 8 V flooded lead-acid (72 V, 170 Ah), 2.5 kW charger (thesis paper 1)";
    return NULL;
}

const char *phev_vehicle_preset_prices(const char *name) {
    return !strcmp(name, "lsv-leadacid") ? "paper1" : "default";
}

/* ADVISOR MC_PM32 (UQM SR180P, 32 kW PM motor with controller), motoring quadrant, in
 * normalised coordinates: speed / 7000 rpm, torque / 58.7 N m (reference-data.md 3c, grade A).
 * The source's 20 % placeholders at zero speed and torque are left out: the map holds its edge
 * values there instead. */
static phev_map pm32_map(void) {
    static const double rpm[] = {500, 1000, 1500, 2000, 2500, 3000, 4000, 5000, 6000, 7000};
    static const double nm[] = {4.5, 9.0, 13.6, 18.1, 22.6, 27.1, 36.2, 45.2, 54.2, 58.7};
    static const double eff[10][10] = {
        {38, 49, 52, 57, 60, 60, 52, 45, 43, 43},
        {50, 62, 67, 71.5, 72.5, 73, 72, 71, 70, 70},
        {52, 65, 71, 74, 76.5, 77, 77.5, 77.5, 76.7, 76.7},
        {54, 67, 73, 77, 78.5, 78, 80, 80.5, 80.8, 80.8},
        {58, 70, 76, 78.5, 81, 82, 83, 83.5, 83, 83},
        {59, 72, 77, 80, 82.5, 83.5, 84.5, 84.7, 84.6, 84.6},
        {60, 75.5, 80.5, 83, 84.5, 85.4, 86.5, 86.6, 86.8, 86.8},
        {60, 77, 81.5, 84, 86, 86.7, 88.3, 88.8, 88.7, 88.7},
        {55, 77.5, 83, 86, 87, 88.4, 89.7, 90.5, 91, 91},
        {50, 76, 84, 87, 88.5, 89.3, 90.5, 91.5, 92, 92},
    };
    phev_map m;
    memset(&m, 0, sizeof m);
    m.nx = 10;
    m.ny = 10;
    for (int i = 0; i < 10; i++) {
        m.x[i] = rpm[i] / 7000.0;
        m.y[i] = nm[i] / 58.7;
        for (int j = 0; j < 10; j++) m.z[i][j] = eff[i][j] / 100.0;
    }
    return m;
}

/* ADVISOR FC_ANL50H2 system efficiency (reference-data.md 3a, grade A, LHV basis), converted to
 * the HHV basis that model.md section 3 divides by: eta_HHV = eta_LHV * LHV / HHV. */
static phev_table anl50_efficiency_hhv(void) {
    static const double u[] = {0, 0.04, 0.10, 0.15, 0.20, 0.40, 0.60, 0.80, 1.00};
    static const double lhv[] = {0.10, 0.33, 0.492, 0.533, 0.559, 0.596, 0.591, 0.562, 0.508};
    double hhv[N_OF(lhv)];
    for (int i = 0; i < N_OF(lhv); i++) hhv[i] = lhv[i] * LHV_OVER_HHV;
    return TABLE(u, hhv);
}

/* Nissan Leaf on-board charger, measured (reference-data.md 3b, grade B); held below 25 % load. */
static phev_table leaf_charger_efficiency(void) {
    static const double load[] = {0.25, 0.37, 0.52, 0.67, 0.83, 0.95};
    static const double eta[] = {0.78, 0.79, 0.85, 0.85, 0.86, 0.88};
    return TABLE(load, eta);
}

static phev_table flat(double y) {
    static const double x[] = {0.0};
    return phev_table_make(1, x, &y);
}

/* Pei et al. 2008 terms with model.md's defaults. */
static void pei_terms(phev_fuelcell *fc) {
    fc->efficiency = anl50_efficiency_hhv();
    fc->converter_efficiency = flat(0.95); /* assumed: typical boost DC/DC efficiency */
    fc->eol_voltage_loss = 0.10;
    fc->v_cell_nom = 0.7;
    fc->k_field = 1.72;
    fc->v_start_stop_uv = 13.79;
    fc->v_load_change_uv = 0.4185;
    fc->v_idle_uv_per_h = 8.662;
    fc->v_high_uv_per_h = 10.00;
    fc->u_idle = 0.1;
    fc->u_high = 0.8;
}

static void sedan_lfp(phev_vehicle *v) {
    phev_drivetrain *d = &v->drivetrain;
    d->mass_kg = 1721; /* thesis paper 2 */
    d->payload_kg = 0;
    d->drag_coefficient = 0.287; /* thesis paper 2 */
    d->frontal_area_m2 = 2.2;    /* ~ model.md 13 */
    d->air_density_kg_m3 = 1.2;
    d->rolling_resistance = 0.009; /* assumed: low-rolling-resistance passenger tyres */
    d->grade_percent = 0;
    d->wheel_radius_m = 0.32;     /* R17, model.md 13 */
    d->gear_ratio = 7.05;         /* assumed: 9500 rpm at ~160 km/h */
    d->eta_transmission = 0.97;   /* assumed: single-reduction gear */
    d->regen_fraction = 0.9;      /* assumed */
    d->aux_power_w = 700;         /* FASTSim default auxiliary load, 0.7 kW */
    d->motor_power_max_w = 111e3; /* thesis paper 2: 111 kW peak */
    d->motor_torque_max_nm = 370; /* assumed: Volt-class traction motor */
    d->motor_speed_max_rpm = 9500;
    d->motor_efficiency = pm32_map();
    d->controller_efficiency = flat(1.0); /* the PM32 map already includes its controller */

    phev_battery *b = &v->battery;
    b->n_series = 96; /* thesis paper 2: 288 cells, 96s3p, 3.2 V 15 Ah, 307.2 V 45 Ah */
    b->n_parallel = 3;
    b->cell_capacity_ah = 15;
    { /* A123 ANR26650 OCV, average of C/20 charge and discharge (reference-data.md 2a, A) */
        static const double soc[] = {0,   0.05, 0.1, 0.2, 0.3,  0.4, 0.5,
                                     0.6, 0.7,  0.8, 0.9, 0.95, 1.0};
        static const double ocv[] = {2.224, 3.054, 3.197, 3.252, 3.286, 3.304, 3.311,
                                     3.323, 3.339, 3.348, 3.355, 3.370, 3.578};
        b->ocv_v = TABLE(soc, ocv);
    }
    { /* A123 R0 + R1 at 25 C, discharge (2a, A), scaled 2.3 Ah -> 15 Ah (R x 2.3/15, 2a rule,
         B). Quasi-static: the first RC branch (tau ~ 40 s) is folded into R, the slow R2 is not.
         No charge-side data: the same values serve for charge. */
        static const double soc[] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9};
        static const double r0[] = {10.61, 10.48, 10.48, 10.61, 10.57, 10.48, 10.39, 10.30, 10.26};
        static const double r1[] = {17.82, 17.28, 15.89, 18.00, 16.94, 14.03, 12.78, 14.70, 15.00};
        double r[9];
        for (int i = 0; i < 9; i++) r[i] = (r0[i] + r1[i]) * 1e-3 * 2.3 / 15.0;
        b->r_discharge_ohm = TABLE(soc, r);
        b->r_charge_ohm = TABLE(soc, r);
    }
    b->charge_acceptance = flat(0.995); /* assumed: LFP coulombic efficiency */
    b->rate_capacity = flat(1.0);       /* LFP: capacity nearly independent of rate */
    b->v_cell_min = 2.0;                /* A123 / Sony LFP window, 2.0-3.6 V (2b) */
    b->v_cell_max = 3.65;
    b->i_cell_discharge_max_a = 150; /* assumed: 10 C pulse */
    b->i_cell_charge_max_a = 60;     /* assumed: 4 C pulse (regen) */
    b->soc_hard_min = 0.0;
    b->soc_hard_max = 1.0;
    b->soc_min = 0.05;
    b->soc_max = 0.95;
    b->soc_full = 0.95;
    b->soc_initial = 0.95;
    b->temp_c = 20;
    /* Naumann et al. 2020 LFP/graphite cycle-aging model at 1C, DOD 0.2-1 (reference-data.md
       1b-ii, B); lifetime throughput falls with depth. SAM's matrix and Wang 2011's no-DOD
       reading are the named alternatives "sam-lfp" and "wang2011-a123". */
    phev_wear_curve("cycle_life", "naumann2020-lfp", "/battery/cycle_life", &b->wear.cycle_life,
                    NULL);
    b->wear.eol_capacity = 0.80;
    b->wear.activation_energy_j_mol = 47.0e3; /* BLAST-Lite LFP-Gr 250 Ah at SOC 0.5 (4a) */
    b->wear.temp_ref_c = 20.0;
    b->wear.float_life_years = 8.0;         /* thesis paper 2 (lambda_b = 8 years), model.md 6.2 */
    b->wear.storage_soc_stress = flat(1.0); /* paper 2: no storage-SOC term */
    b->wear.calendar_model = PHEV_CALENDAR_THESIS; /* eq. 20/21 */

    phev_fuelcell *fc = &v->fuelcell;
    fc->power_max_w = 62e3; /* thesis paper 2 */
    pei_terms(fc);
    fc->h2_tank_kg = 5.0; /* assumed: FCEV-class tank, refuelled daily */

    phev_charger *c = &v->charger;
    c->power_max_w = 3300; /* ~3.3 kW, model.md 13 */
    c->efficiency = leaf_charger_efficiency();
    c->v_cell_cv = 3.60;
    c->cutoff_c_rate = 0.05;
}

static void lsv_leadacid(phev_vehicle *v) {
    phev_drivetrain *d = &v->drivetrain;
    d->mass_kg = 896; /* thesis paper 1, table 1 (payload capacity 453 kg) */
    d->payload_kg = 0;
    d->drag_coefficient = 0.55; /* ~ model.md 13 */
    d->frontal_area_m2 = 2.5;   /* ~ model.md 13 */
    d->air_density_kg_m3 = 1.2;
    d->rolling_resistance = 0.012; /* assumed: light-truck tyres 175/70R13 */
    d->grade_percent = 0;
    d->wheel_radius_m = 0.29;         /* 175/70R13 */
    d->gear_ratio = 12.44;            /* thesis paper 1 */
    d->eta_transmission = 0.96;       /* model.md 2: two-stage gearbox */
    d->regen_fraction = 0.9;          /* assumed */
    d->aux_power_w = 200;             /* assumed: lights, controller, pumps of a small truck */
    d->motor_power_max_w = 10e3;      /* assumed peak of the 4.8-5 kW rated AC motor (x2) */
    d->motor_torque_max_nm = 45;      /* assumed: 0-40 km/h in 6.5 s (paper 1) needs ~40 N m */
    d->motor_speed_max_rpm = 5000;    /* 40 km/h top speed = 4550 rpm at 12.44:1 */
    d->motor_efficiency = pm32_map(); /* no public AC-motor map: PM32 shape, scaled */
    d->controller_efficiency = flat(1.0);

    phev_battery *b = &v->battery;
    b->n_series = 36; /* 9 x 8 V batteries of 4 cells (thesis paper 1) */
    b->n_parallel = 1;
    b->cell_capacity_ah = 170; /* Trojan T-875 C20 (reference-data.md 5) */
    { /* Trojan flooded OCV per cell (2c, A); SOC 0 from the table's linear fit */
        static const double soc[] = {0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0};
        static const double ocv[] = {1.900, 1.918, 1.943, 1.969, 1.993, 2.017,
                                     2.040, 2.062, 2.083, 2.103, 2.122};
        b->ocv_v = TABLE(soc, ocv);
    }
    { /* assumed (grade C): ~4-5 mOhm per 8 V golf-cart battery, rising at low SOC */
        static const double soc[] = {0.0, 0.2, 0.5, 1.0};
        static const double r_dis[] = {1.8e-3, 1.3e-3, 1.1e-3, 1.0e-3};
        static const double r_chg[] = {1.6e-3, 1.3e-3, 1.2e-3, 1.4e-3};
        b->r_discharge_ohm = TABLE(soc, r_dis);
        b->r_charge_ohm = TABLE(soc, r_chg);
    }
    { /* assumed (grade C): flooded lead-acid charge acceptance, falling near full charge */
        static const double soc[] = {0.0, 0.7, 0.8, 0.9, 1.0};
        static const double eps[] = {0.95, 0.93, 0.90, 0.82, 0.60};
        b->charge_acceptance = TABLE(soc, eps);
    }
    { /* Trojan T2 capacity ratios to C20, T-875 scaled (reference-data.md 5, B/C): discharge
         currents of the 100, 20, 10, 5, 2 and 1 h rates */
        static const double amps[] = {1.89, 8.5, 15.6, 28.0, 54.5, 96.0};
        static const double ratio[] = {1.111, 1.0, 0.920, 0.822, 0.641, 0.565};
        b->rate_capacity = TABLE(amps, ratio);
    }
    b->v_cell_min = 1.75;
    b->v_cell_max = 2.50;
    b->i_cell_discharge_max_a = 300; /* assumed */
    b->i_cell_charge_max_a = 60;     /* assumed: ~0.35 C */
    b->soc_hard_min = 0.0;
    b->soc_hard_max = 1.0;
    b->soc_min = 0.05;
    b->soc_max = 0.95;
    b->soc_full = 0.95;
    b->soc_initial = 0.95;
    b->temp_c = 20;
    /* NREL SAM lead-acid cycling matrix, cycles to 80 % (reference-data.md 1a-i, B); below 30 %
       DOD its throughput is held (the grade-C extrapolation rows are not used) */
    phev_wear_curve("cycle_life", "sam-leadacid", "/battery/cycle_life", &b->wear.cycle_life, NULL);
    b->wear.eol_capacity = 0.80;
    b->wear.activation_energy_j_mol = 50.0e3; /* thesis paper 1, lead-acid */
    b->wear.temp_ref_c = 20.0;
    b->wear.float_life_years = 8.0; /* thesis paper 1: manufacturer's float life, ~8 years */
    b->wear.storage_soc_stress = flat(1.0);
    b->wear.calendar_model = PHEV_CALENDAR_THESIS;

    phev_fuelcell *fc = &v->fuelcell;
    fc->power_max_w = 3e3; /* ~ not stated in the thesis: "a few kW" */
    pei_terms(fc);
    fc->h2_tank_kg = 2.0; /* assumed */

    phev_charger *c = &v->charger;
    c->power_max_w = 2500;                     /* thesis paper 1 */
    c->efficiency = leaf_charger_efficiency(); /* no golf-cart charger data found (3b) */
    c->v_cell_cv = 2.45;                       /* flooded absorption set point */
    c->cutoff_c_rate = 0.02;
}

int phev_vehicle_preset(const char *name, phev_vehicle *out, phev_error *err) {
    memset(out, 0, sizeof *out);
    if (!strcmp(name, "sedan-lfp"))
        sedan_lfp(out);
    else if (!strcmp(name, "lsv-leadacid"))
        lsv_leadacid(out);
    else
        return phev_fail(err, "/vehicle", "unknown vehicle preset '%s'", name);
    snprintf(out->name, sizeof out->name, "%s", name);
    return 0;
}

int phev_vehicle_check(const phev_vehicle *v, phev_error *err) {
    if (phev_drivetrain_check(&v->drivetrain, err) || phev_battery_check(&v->battery, err) ||
        phev_fuelcell_check(&v->fuelcell, err) || phev_charger_check(&v->charger, &v->battery, err))
        return -1;
    return 0;
}

#define P(grp, member, field, kind, unit, doc)                                                     \
    { #grp, #field, kind, offsetof(phev_vehicle, member.field), unit, doc, NULL }
#define PN(grp, field, unit, doc) P(grp, grp, field, PHEV_PARAM_NUMBER, unit, doc)
#define PT(grp, field, unit, doc) P(grp, grp, field, PHEV_PARAM_TABLE, unit, doc)
#define PW(field, kind, unit, doc)                                                                 \
    { "battery", #field, kind, offsetof(phev_vehicle, battery.wear.field), unit, doc, NULL }

static const phev_param params[] = {
    PN(drivetrain, mass_kg, "kg", "curb mass including the battery"),
    PN(drivetrain, payload_kg, "kg", "payload added to the mass"),
    PN(drivetrain, drag_coefficient, "", "aerodynamic drag coefficient Cd"),
    PN(drivetrain, frontal_area_m2, "m2", "frontal area"),
    PN(drivetrain, air_density_kg_m3, "kg/m3", "air density"),
    PN(drivetrain, rolling_resistance, "", "rolling resistance coefficient mu_rr"),
    PN(drivetrain, grade_percent, "%", "road grade"),
    PN(drivetrain, wheel_radius_m, "m", "wheel radius"),
    PN(drivetrain, gear_ratio, "", "motor speed / wheel speed"),
    PN(drivetrain, eta_transmission, "", "transmission efficiency"),
    PN(drivetrain, regen_fraction, "", "share of braking power the motor recovers"),
    PN(drivetrain, aux_power_w, "W", "auxiliary load while driving"),
    PN(drivetrain, motor_power_max_w, "W", "motor peak power"),
    PN(drivetrain, motor_torque_max_nm, "N m", "motor peak torque"),
    PN(drivetrain, motor_speed_max_rpm, "rpm", "motor top speed"),
    P(drivetrain, drivetrain, motor_efficiency, PHEV_PARAM_MAP, "",
      "motor+controller efficiency over (speed / max speed, torque / max torque)"),
    PT(drivetrain, controller_efficiency, "", "controller efficiency over |P| / motor peak"),
    P(battery, battery, n_series, PHEV_PARAM_INT, "", "cells in series"),
    P(battery, battery, n_parallel, PHEV_PARAM_INT, "", "strings in parallel"),
    PN(battery, cell_capacity_ah, "Ah", "cell capacity at the reference rate"),
    PT(battery, ocv_v, "V", "cell open-circuit voltage over SOC"),
    PT(battery, r_discharge_ohm, "ohm", "cell resistance over SOC, discharging"),
    PT(battery, r_charge_ohm, "ohm", "cell resistance over SOC, charging"),
    PT(battery, charge_acceptance, "", "charge acceptance eps_b over SOC"),
    PT(battery, rate_capacity, "", "capacity factor f_C over cell discharge current (A)"),
    PN(battery, v_cell_min, "V", "cell voltage floor under load"),
    PN(battery, v_cell_max, "V", "cell voltage ceiling under charge"),
    PN(battery, i_cell_discharge_max_a, "A", "cell discharge current limit"),
    PN(battery, i_cell_charge_max_a, "A", "cell charge current limit"),
    PN(battery, soc_hard_min, "", "hard SOC floor"),
    PN(battery, soc_hard_max, "", "hard SOC ceiling"),
    PN(battery, soc_min, "", "optimiser's soft SOC floor"),
    PN(battery, soc_max, "", "optimiser's soft SOC ceiling"),
    PN(battery, soc_full, "", "SOC the charger stops at"),
    PN(battery, soc_initial, "", "SOC of the new pack on day 1"),
    PN(battery, temp_c, "degC", "pack temperature (constant)"),
    PW(cycle_life, PHEV_PARAM_TABLE, "cycles", "cycles to end of life over DOD"),
    PW(eol_capacity, PHEV_PARAM_NUMBER, "", "capacity fraction at end of life"),
    PW(activation_energy_j_mol, PHEV_PARAM_NUMBER, "J/mol", "calendar activation energy Ea"),
    PW(temp_ref_c, PHEV_PARAM_NUMBER, "degC", "calendar reference temperature"),
    PW(float_life_years, PHEV_PARAM_NUMBER, "years", "calendar float life lambda_float"),
    PW(storage_soc_stress, PHEV_PARAM_TABLE, "", "storage SOC stress phi_soc over SOC"),
    {"battery", "calendar_model", PHEV_PARAM_ENUM,
     offsetof(phev_vehicle, battery.wear.calendar_model), "",
     "calendar stress: thesis (phi_dod * phi_soc, eq. 20/21) or storage_soc (phi_soc alone)",
     phev_calendar_model_names},
    PN(fuelcell, power_max_w, "W", "rated net power P_fc_max"),
    PT(fuelcell, efficiency, "", "system efficiency (HHV) over command u"),
    PT(fuelcell, converter_efficiency, "", "DC/DC efficiency over command u"),
    PN(fuelcell, eol_voltage_loss, "", "cell voltage loss at end of life (1 - EoL_fc)"),
    PN(fuelcell, v_cell_nom, "V", "nominal cell voltage"),
    PN(fuelcell, k_field, "", "field-vs-lab degradation factor"),
    PN(fuelcell, v_start_stop_uv, "uV", "loss per start"),
    PN(fuelcell, v_load_change_uv, "uV", "loss per full 0-1 load swing"),
    PN(fuelcell, v_idle_uv_per_h, "uV/h", "loss per hour at 0 < u < u_idle"),
    PN(fuelcell, v_high_uv_per_h, "uV/h", "loss per hour at u > u_high"),
    PN(fuelcell, u_idle, "", "idling threshold"),
    PN(fuelcell, u_high, "", "high-load threshold"),
    PN(fuelcell, h2_tank_kg, "kg", "hydrogen on board each morning"),
    PN(charger, power_max_w, "W", "wall-side power limit"),
    PT(charger, efficiency, "", "efficiency over wall power / power_max_w"),
    PN(charger, v_cell_cv, "V", "constant-voltage set point per cell"),
    PN(charger, cutoff_c_rate, "1/h", "cut-off current as a fraction of C_nom"),
    {NULL, NULL, PHEV_PARAM_NUMBER, 0, NULL, NULL, NULL},
};

const phev_param *phev_vehicle_params(void) {
    return params;
}
