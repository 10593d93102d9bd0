#include "table.h"

#include <math.h>
#include <string.h>

/* Index i of the segment [x[i], x[i+1]] holding v, and the fraction within it, edges held. */
static int locate(const double *x, int n, double v, double *frac) {
    if (n < 2 || v <= x[0]) {
        *frac = 0.0;
        return 0;
    }
    if (v >= x[n - 1]) {
        *frac = 1.0;
        return n - 2;
    }
    int lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (x[mid] <= v)
            lo = mid;
        else
            hi = mid;
    }
    *frac = (v - x[lo]) / (x[lo + 1] - x[lo]);
    return lo;
}

double phev_table_eval(const phev_table *t, double x) {
    if (t->n == 1) return t->y[0];
    double f;
    int i = locate(t->x, t->n, x, &f);
    return t->y[i] + f * (t->y[i + 1] - t->y[i]);
}

double phev_map_eval(const phev_map *m, double x, double y) {
    double fx = 0.0, fy = 0.0;
    int i = m->nx > 1 ? locate(m->x, m->nx, x, &fx) : 0;
    int j = m->ny > 1 ? locate(m->y, m->ny, y, &fy) : 0;
    int i1 = m->nx > 1 ? i + 1 : i, j1 = m->ny > 1 ? j + 1 : j;
    double a = m->z[i][j] + fy * (m->z[i][j1] - m->z[i][j]);
    double b = m->z[i1][j] + fy * (m->z[i1][j1] - m->z[i1][j]);
    return a + fx * (b - a);
}

static int check_axis(const double *x, int n, int max, const char *field, const char *axis,
                      phev_error *err) {
    if (n < 1 || n > max)
        return phev_fail(err, field, "%s: needs 1 to %d points, got %d", axis, max, n);
    for (int i = 0; i < n; i++) {
        if (!isfinite(x[i])) return phev_fail(err, field, "%s: point %d is not finite", axis, i);
        if (i > 0 && !(x[i] > x[i - 1]))
            return phev_fail(err, field, "%s must be strictly ascending (point %d)", axis, i);
    }
    return 0;
}

int phev_table_check(const phev_table *t, double ymin, double ymax, const char *field,
                     phev_error *err) {
    if (check_axis(t->x, t->n, PHEV_TABLE_MAX, field, "x", err)) return -1;
    for (int i = 0; i < t->n; i++)
        if (!isfinite(t->y[i]) || t->y[i] < ymin || t->y[i] > ymax)
            return phev_fail(err, field, "y[%d] = %g is outside [%g, %g]", i, t->y[i], ymin, ymax);
    return 0;
}

int phev_map_check(const phev_map *m, double zmin, double zmax, const char *field,
                   phev_error *err) {
    if (check_axis(m->x, m->nx, PHEV_MAP_MAX, field, "x", err)) return -1;
    if (check_axis(m->y, m->ny, PHEV_MAP_MAX, field, "y", err)) return -1;
    for (int i = 0; i < m->nx; i++)
        for (int j = 0; j < m->ny; j++)
            if (!isfinite(m->z[i][j]) || m->z[i][j] < zmin || m->z[i][j] > zmax)
                return phev_fail(err, field, "z[%d][%d] = %g is outside [%g, %g]", i, j, m->z[i][j],
                                 zmin, zmax);
    return 0;
}

phev_table phev_table_make(int n, const double *x, const double *y) {
    phev_table t;
    memset(&t, 0, sizeof t);
    t.n = n;
    memcpy(t.x, x, (size_t)n * sizeof *x);
    memcpy(t.y, y, (size_t)n * sizeof *y);
    return t;
}
