/* Drive cycles (model.md sections 1 and 12): a 1 Hz speed trace plus time-compressed pauses.
 *
 * Sample k is the speed at t = k s; step k runs from sample k to k + 1, so a cycle of n samples
 * drives n - 1 seconds. A pause at sample `at` parks the vehicle there for `duration_s` seconds
 * that are not in the trace (time-compressed): the battery still ages by calendar over it. */
#ifndef PHEV_CYCLE_H
#define PHEV_CYCLE_H

#include "error.h"

#define PHEV_CYCLE_MAX_SAMPLES 86401 /* a day at 1 Hz */
#define PHEV_CYCLE_MAX_PAUSES 64
#define PHEV_CYCLE_MAX_KMH 250.0
#define PHEV_CYCLE_NAME_MAX 64

typedef struct {
    int at;            /* sample index where the vehicle is parked (speed 0 there) */
    double duration_s; /* real parked time, not in the trace */
} phev_pause;

typedef struct {
    char name[PHEV_CYCLE_NAME_MAX];
    int n;            /* samples */
    double *speed_ms; /* n samples, owned */
    int n_pauses;
    phev_pause pauses[PHEV_CYCLE_MAX_PAUSES];
} phev_cycle;

/* Names of the built-in cycles, NULL-terminated: udds hwfet us06 nycc la92 ftp commute udds-lsv. */
const char *const *phev_cycle_builtin_names(void);
/* One line describing how a built-in cycle is made (for `presets`). */
const char *phev_cycle_builtin_description(const char *name);
int phev_cycle_builtin(const char *name, phev_cycle *out, phev_error *err);

/* From CSV text with header `time_s,speed_kmh`, rows at 1 Hz from t = 0. */
int phev_cycle_from_csv(const char *text, const char *name, phev_cycle *out, phev_error *err);
/* From speeds in km/h at 1 Hz; `field` names the input in errors. */
int phev_cycle_from_kmh(const double *kmh, int n, const char *name, const char *field,
                        phev_cycle *out, phev_error *err);
void phev_cycle_free(phev_cycle *c);

double phev_cycle_distance_m(const phev_cycle *c);
double phev_cycle_pause_s(const phev_cycle *c);
double phev_cycle_max_speed_ms(const phev_cycle *c);
/* Driving seconds plus pauses: the part of the 24 h day the cycle takes. */
double phev_cycle_duration_s(const phev_cycle *c);

#endif
