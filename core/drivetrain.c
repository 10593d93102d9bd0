#include "drivetrain.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define GRAVITY 9.80665
#define RPM_TO_RAD_S (M_PI / 30.0)

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

int phev_drivetrain_check(const phev_drivetrain *d, phev_error *err) {
    const phev_range r[] = {
        {"/drivetrain/mass_kg", d->mass_kg, 50, 50000},
        {"/drivetrain/payload_kg", d->payload_kg, 0, 50000},
        {"/drivetrain/drag_coefficient", d->drag_coefficient, 0, 3},
        {"/drivetrain/frontal_area_m2", d->frontal_area_m2, 0, 20},
        {"/drivetrain/air_density_kg_m3", d->air_density_kg_m3, 0.5, 2},
        {"/drivetrain/rolling_resistance", d->rolling_resistance, 0, 0.1},
        {"/drivetrain/grade_percent", d->grade_percent, -30, 30},
        {"/drivetrain/wheel_radius_m", d->wheel_radius_m, 0.1, 1.5},
        {"/drivetrain/gear_ratio", d->gear_ratio, 0.5, 50},
        {"/drivetrain/eta_transmission", d->eta_transmission, 0.5, 1},
        {"/drivetrain/regen_fraction", d->regen_fraction, 0, 1},
        {"/drivetrain/aux_power_w", d->aux_power_w, 0, 50000},
        {"/drivetrain/motor_power_max_w", d->motor_power_max_w, 100, 2e6},
        {"/drivetrain/motor_torque_max_nm", d->motor_torque_max_nm, 1, 20000},
        {"/drivetrain/motor_speed_max_rpm", d->motor_speed_max_rpm, 100, 50000},
    };
    if (phev_check_ranges(r, (int)(sizeof r / sizeof r[0]), err)) return -1;
    if (phev_map_check(&d->motor_efficiency, 0.05, 1.0, "/drivetrain/motor_efficiency", err))
        return -1;
    return phev_table_check(&d->controller_efficiency, 0.05, 1.0,
                            "/drivetrain/controller_efficiency", err);
}

void phev_demand_free(phev_demand *d) {
    if (!d) return;
    free(d->bus_w);
    free(d->regen_w);
    free(d->speed_ms);
    memset(d, 0, sizeof *d);
}

/* Electrical motor power for a mechanical shaft power at a motor speed, with torque and power
 * limits applied; *short_w receives the traction power that could not be delivered. */
static double motor_electrical_w(const phev_drivetrain *d, double shaft_w, double omega,
                                 double *short_w) {
    *short_w = 0.0;
    double tmax = d->motor_torque_max_nm;
    if (omega > 0.0) tmax = fmin(tmax, d->motor_power_max_w / omega);
    double pmax = omega > 0.0 ? tmax * omega : 0.0;
    double shaft = shaft_w;
    if (shaft > pmax) {
        *short_w = shaft - pmax;
        shaft = pmax;
    } else if (shaft < -pmax) {
        shaft = -pmax; /* the rest goes to the friction brakes */
    }
    if (shaft == 0.0) return 0.0;
    double torque = fabs(shaft) / omega;
    double eta_m =
        phev_map_eval(&d->motor_efficiency, omega / (d->motor_speed_max_rpm * RPM_TO_RAD_S),
                      torque / d->motor_torque_max_nm);
    if (shaft > 0.0) {
        double p_e = shaft / eta_m;
        double eta_c = phev_table_eval(&d->controller_efficiency, p_e / d->motor_power_max_w);
        return p_e / eta_c;
    }
    double p_e = shaft * eta_m;
    double eta_c = phev_table_eval(&d->controller_efficiency, -p_e / d->motor_power_max_w);
    return p_e * eta_c;
}

int phev_demand_build(const phev_drivetrain *d, const phev_cycle *c, phev_demand *out,
                      phev_error *err) {
    memset(out, 0, sizeof *out);
    int n = c->n - 1;
    out->bus_w = malloc((size_t)n * sizeof *out->bus_w);
    out->regen_w = malloc((size_t)n * sizeof *out->regen_w);
    out->speed_ms = malloc((size_t)n * sizeof *out->speed_ms);
    if (!out->bus_w || !out->regen_w || !out->speed_ms) {
        phev_demand_free(out);
        return phev_fail(err, "/cycle", "out of memory for %d steps", n);
    }
    out->n_steps = n;
    const double m = d->mass_kg + d->payload_kg;
    const double theta = atan(d->grade_percent / 100.0);
    const double f_grade = m * GRAVITY * sin(theta);
    const double f_roll = m * GRAVITY * d->rolling_resistance * cos(theta);
    const double k_aero = 0.5 * d->air_density_kg_m3 * d->drag_coefficient * d->frontal_area_m2;
    for (int k = 0; k < n; k++) {
        double v0 = c->speed_ms[k], v1 = c->speed_ms[k + 1];
        double v = 0.5 * (v0 + v1), a = v1 - v0;
        /* rolling resistance acts only while the wheels turn */
        double force = m * a + k_aero * v * v + f_grade + (v > 0.0 ? f_roll : 0.0);
        double p_wheel = force * v;
        double omega = v / d->wheel_radius_m * d->gear_ratio;
        double p_motor = 0.0, short_w = 0.0, regen = 0.0;
        if (p_wheel >= 0.0) {
            out->wheel_pos_j += p_wheel;
            p_motor = motor_electrical_w(d, p_wheel / d->eta_transmission, omega, &short_w);
        } else {
            out->wheel_neg_j += -p_wheel;
            double shaft = p_wheel * d->eta_transmission * d->regen_fraction;
            p_motor = motor_electrical_w(d, shaft, omega, &short_w);
            regen = -p_motor;
        }
        if (short_w > 0.0) {
            out->motor_shortfall_j += short_w;
            out->motor_shortfall_s++;
        }
        out->bus_w[k] = p_motor + d->aux_power_w;
        out->regen_w[k] = regen;
        out->speed_ms[k] = v;
        out->distance_m += v;
    }
    return 0;
}
