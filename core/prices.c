#include "prices.h"

#include <math.h>
#include <string.h>

phev_prices phev_prices_default(void) {
    phev_prices p = {2.88, 500.0, 0.11, 55.0, "CAD"};
    return p;
}

phev_prices phev_prices_paper1(void) {
    phev_prices p = phev_prices_default();
    p.grid_per_kwh = 0.10;
    return p;
}

int phev_prices_check(const phev_prices *p, phev_error *err) {
    const phev_range r[] = {{"/h2_per_kg", p->h2_per_kg, 0, 1e6},
                            {"/battery_per_kwh", p->battery_per_kwh, 0, 1e6},
                            {"/grid_per_kwh", p->grid_per_kwh, 0, 1e6},
                            {"/fc_per_kw", p->fc_per_kw, 0, 1e6}};
    return phev_check_ranges(r, (int)(sizeof r / sizeof r[0]), err);
}
