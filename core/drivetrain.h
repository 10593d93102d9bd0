/* Vehicle body and electric drivetrain (model.md section 2): from a speed trace to the power the
 * DC bus must supply each second. Everything here is independent of the battery state, so it is
 * computed once per cycle and reused by every strategy and every SOC grid point. */
#ifndef PHEV_DRIVETRAIN_H
#define PHEV_DRIVETRAIN_H

#include "cycle.h"
#include "error.h"
#include "table.h"

typedef struct {
    double mass_kg;    /* curb mass including the battery */
    double payload_kg; /* added to the mass */
    double drag_coefficient;
    double frontal_area_m2;
    double air_density_kg_m3;
    double rolling_resistance; /* mu_rr */
    double grade_percent;      /* road slope, 0 = flat */
    double wheel_radius_m;
    double gear_ratio;       /* motor speed / wheel speed */
    double eta_transmission; /* constant */
    double regen_fraction;   /* share of braking power the motor may recover */
    double aux_power_w;      /* constant auxiliary load on the bus while driving */
    double motor_power_max_w;
    double motor_torque_max_nm;
    double motor_speed_max_rpm;
    /* Motor efficiency over (speed / motor_speed_max_rpm, |torque| / motor_torque_max_nm);
     * symmetric for generating. */
    phev_map motor_efficiency;
    /* Controller (inverter) efficiency over |electrical power| / motor_power_max_w. */
    phev_table controller_efficiency;
} phev_drivetrain;

/* Per-second bus demand of one cycle. Step k covers samples k -> k+1 (forward difference,
 * forces evaluated at the step's mean speed). */
typedef struct {
    int n_steps;
    double *bus_w;    /* electrical power the bus must deliver: motor + aux (negative: regen) */
    double *regen_w;  /* >= 0: regenerated power that friction brakes may take over instead */
    double *speed_ms; /* mean speed of the step, for profiles */
    double wheel_pos_j, wheel_neg_j; /* traction and braking energy at the wheels */
    double motor_shortfall_j;        /* traction the motor could not deliver (clamped) */
    int motor_shortfall_s;
    double distance_m;
} phev_demand;

int phev_drivetrain_check(const phev_drivetrain *d, phev_error *err);
int phev_demand_build(const phev_drivetrain *d, const phev_cycle *c, phev_demand *out,
                      phev_error *err);
void phev_demand_free(phev_demand *d);

#endif
