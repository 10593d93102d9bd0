/* Interpolation tables: the curves of model.md (efficiencies, OCV, resistance, cycle life, ...).
 * Tables are fixed-size values (no allocation) so that a vehicle is a plain copyable struct.
 * Outside their x range, 1-D and 2-D tables hold their edge values (no extrapolation). */
#ifndef PHEV_TABLE_H
#define PHEV_TABLE_H

#include "error.h"

#define PHEV_TABLE_MAX 24
#define PHEV_MAP_MAX 16

typedef struct {
    int n;
    double x[PHEV_TABLE_MAX];
    double y[PHEV_TABLE_MAX];
} phev_table;

/* A 2-D map: z[i][j] at (x[i], y[j]). */
typedef struct {
    int nx, ny;
    double x[PHEV_MAP_MAX];
    double y[PHEV_MAP_MAX];
    double z[PHEV_MAP_MAX][PHEV_MAP_MAX];
} phev_map;

double phev_table_eval(const phev_table *t, double x);
double phev_map_eval(const phev_map *m, double x, double y);

/* Checks shape (1..max points, strictly ascending x) and that every y lies in [ymin, ymax]. */
int phev_table_check(const phev_table *t, double ymin, double ymax, const char *field,
                     phev_error *err);
int phev_map_check(const phev_map *m, double zmin, double zmax, const char *field, phev_error *err);

/* A table built from a literal list: PHEV_TABLE({x...}, {y...}). */
phev_table phev_table_make(int n, const double *x, const double *y);

#endif
