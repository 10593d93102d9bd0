/* All-electric range: the distance a vehicle drives a cycle over and over on the battery alone
 * (fuel cell off) from SOC_full until the pack reaches a stopping SOC or can no longer follow the
 * trace. The thesis quotes it for its vehicles (61 km for the sedan on repeated UDDS). */
#ifndef PHEV_RANGE_H
#define PHEV_RANGE_H

#include "cycle.h"
#include "error.h"
#include "vehicle.h"

typedef struct {
    double distance_km;
    double battery_kwh; /* energy out of the terminals */
    double soc_end;
    int repetitions;        /* whole cycles completed */
    const char *stopped_by; /* "soc" or "shortfall" */
} phev_range_result;

int phev_electric_range(const phev_vehicle *v, const phev_cycle *c, double soc_stop,
                        phev_range_result *out, phev_error *err);

#endif
