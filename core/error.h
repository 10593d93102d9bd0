/* Error reporting for the engine: a failing call fills a phev_error naming the offending field
 * (a JSON-pointer-like path such as "/battery/n_series") and returns -1. The library never exits.
 */
#ifndef PHEV_ERROR_H
#define PHEV_ERROR_H

#include <stdarg.h>

typedef struct {
    char field[128];
    char message[384];
} phev_error;

/* Always returns -1 so that callers can write `return phev_fail(err, "/x", "...")`. */
int phev_fail(phev_error *err, const char *field, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* The same with the arguments as a va_list, for wrappers that add their own. */
int phev_vfail(phev_error *err, const char *field, const char *fmt, va_list ap)
    __attribute__((format(printf, 3, 0)));

/* A named value and its allowed closed interval, for validating parameter structs. */
typedef struct {
    const char *field;
    double value, min, max;
} phev_range;

/* Fails on the first value that is not finite or lies outside its interval. */
int phev_check_ranges(const phev_range *r, int n, phev_error *err);

#endif
