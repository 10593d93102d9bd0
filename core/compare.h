/* The comparison of lifetime runs (thesis tables 6 and 7): each run's money by component at its
 * own end of life over the baseline's (table 6), and over the baseline's cumulative money on the
 * run's last day (table 7), with whether each run followed its trace. The pieces work from
 * summaries and days wherever they come from (runs computed here, or stored days). */
#ifndef PHEV_COMPARE_H
#define PHEV_COMPARE_H

#include "error.h"
#include "lifetime.h"

#define PHEV_COMPARE_COSTS 5     /* h2, battery (pack replacements included), grid, fc, total */
#define PHEV_COMPARE_MAX_SPECS 8 /* runs phev_compare_runs computes in one call */

extern const char *const phev_compare_cost_keys[PHEV_COMPARE_COSTS];

void phev_compare_costs_of_summary(const phev_summary *s, double out[PHEV_COMPARE_COSTS]);
void phev_compare_costs_of_day(const phev_day_result *d, double out[PHEV_COMPARE_COSTS]);

/* The baseline's cumulative money after each of its days. */
typedef struct {
    int n, cap;
    double (*cum)[PHEV_COMPARE_COSTS];
    double acc[PHEV_COMPARE_COSTS];
} phev_cost_history;

/* Adds one day's money (in day order); -1 when out of memory. */
int phev_cost_history_add(phev_cost_history *h, const double day[PHEV_COMPARE_COSTS]);
void phev_cost_history_free(phev_cost_history *h);

typedef struct {
    phev_summary summary;
    double total[PHEV_COMPARE_COSTS];
    double relative_total[PHEV_COMPARE_COSTS]; /* over the baseline's totals; NAN over 0 */
    int has_same_day;                          /* the baseline lived to this run's last day */
    double relative_same_day[PHEV_COMPARE_COSTS];
    int followed_trace; /* no day on which the trace could not be fully driven */
} phev_compare_row;

/* One row from a run's summary, the baseline's totals and the baseline's history. */
void phev_compare_row_build(const phev_summary *s, const double base_total[PHEV_COMPARE_COSTS],
                            const phev_cost_history *base, phev_compare_row *out);

/* Called after each day of each run of phev_compare_runs. */
typedef void (*phev_compare_day_fn)(void *ctx, int run, const phev_day_result *d);

/* Runs specs[0..n-1] to their ends (the first is the baseline) and builds their rows. Returns 0;
 * -1 if a spec is refused (err names the field); -2 if a day fails. */
int phev_compare_runs(const phev_run_spec *specs, int n, phev_compare_day_fn on_day, void *ctx,
                      phev_compare_row *rows, phev_error *err);

#endif
