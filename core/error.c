#include "error.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

int phev_vfail(phev_error *err, const char *field, const char *fmt, va_list ap) {
    if (!err) return -1;
    snprintf(err->field, sizeof err->field, "%s", field ? field : "");
    vsnprintf(err->message, sizeof err->message, fmt, ap);
    return -1;
}

int phev_fail(phev_error *err, const char *field, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    phev_vfail(err, field, fmt, ap);
    va_end(ap);
    return -1;
}

int phev_check_ranges(const phev_range *r, int n, phev_error *err) {
    for (int i = 0; i < n; i++)
        if (!isfinite(r[i].value) || r[i].value < r[i].min || r[i].value > r[i].max)
            return phev_fail(err, r[i].field, "%g is outside [%g, %g]", r[i].value, r[i].min,
                             r[i].max);
    return 0;
}
