#include "range.h"

#include <stdlib.h>
#include <string.h>

#include "battery.h"
#include "drivetrain.h"

#define MAX_REPETITIONS 1000

int phev_electric_range(const phev_vehicle *v, const phev_cycle *c, double soc_stop,
                        phev_range_result *out, phev_error *err) {
    memset(out, 0, sizeof *out);
    if (!(soc_stop >= v->battery.soc_hard_min && soc_stop < v->battery.soc_full))
        return phev_fail(err, "/soc_stop", "must lie in [soc_hard_min, soc_full)");
    phev_demand d;
    if (phev_demand_build(&v->drivetrain, c, &d, err)) return -1;
    phev_pack_day *pack = malloc(sizeof *pack);
    if (!pack) {
        phev_demand_free(&d);
        return phev_fail(err, "/", "out of memory");
    }
    phev_pack_day_build(&v->battery, 0.0, pack);
    double soc = v->battery.soc_full, cyc = 0.0, cal = 0.0, cur;
    out->stopped_by = "soc";
    for (int r = 0; r < MAX_REPETITIONS; r++) {
        for (int k = 0; k < d.n_steps; k++) {
            double p_max, p_min, p = d.bus_w[k];
            phev_pack_limits(pack, soc, &p_max, &p_min);
            if (p > p_max) {
                out->stopped_by = "shortfall";
                goto done;
            }
            if (p < p_min) p = p_min;
            soc = phev_pack_step(pack, soc, p, &cyc, &cal, &cur);
            out->distance_km += d.speed_ms[k] / 1000.0;
            if (p > 0) out->battery_kwh += p / 3.6e6;
            if (soc <= soc_stop) goto done;
        }
        out->repetitions++;
    }
done:
    out->soc_end = soc;
    free(pack);
    phev_demand_free(&d);
    return 0;
}
