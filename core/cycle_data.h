/* The standard EPA cycles compiled into the binary (generated data, see cycle_data.c). */
#ifndef PHEV_CYCLE_DATA_H
#define PHEV_CYCLE_DATA_H

typedef struct {
    const char *name;
    const double *speed_kmh; /* 1 Hz samples from t = 0 */
    int n;
} phev_cycle_data;

/* Terminated by an entry whose name is NULL. */
extern const phev_cycle_data phev_cycle_data_table[];

#endif
