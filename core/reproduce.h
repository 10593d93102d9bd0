/* The thesis's three case studies run with its settings, side by side with its figures
 * (`phevlife reproduce`): for each paper a table of figures, each with the thesis's number (from
 * the OCR text, cited by line in reproduce.c), ours as this run measured it, and one line on why
 * they differ; and a table of sensitivities (calendar model, fuel-cell start pricing, the
 * alternative cycle-life curves, the curve fitted to the thesis's own lives).
 *
 * Every figure comes from the runs made here. The quick mode (coarse grids, short horizons,
 * lives projected linearly from the horizon) checks the machinery, not the figures. */
#ifndef PHEV_REPRODUCE_H
#define PHEV_REPRODUCE_H

#include "cancel.h"
#include "error.h"

#define PHEV_REPRO_MAX_ROWS 48

typedef struct {
    int quick;   /* coarse grids and short horizons */
    int threads; /* optimiser threads (the results do not depend on it) */
    /* asked before every simulated day of every run (lifetime.h); NULL: never stop. The CLI
     * counts days with it for its progress line. */
    const phev_cancel *cancel;
} phev_repro_options;

typedef struct {
    char figure[128];
    char unit[24];
    double thesis; /* NAN: the thesis states no number for it */
    double ours;
    int decimals;
    int headline; /* one of the lives the README quotes */
    char reason[512];
} phev_repro_row;

typedef struct {
    char name[16];
    char title[128];
    char setup[1024]; /* what was run */
    int n_rows;
    phev_repro_row rows[PHEV_REPRO_MAX_ROWS];
    double wall_s;
} phev_repro_table;

/* "paper1", "paper2", "paper3", "sensitivities", then NULL. */
extern const char *const phev_repro_names[];

/* Runs one of phev_repro_names into *out. */
int phev_reproduce(const char *name, const phev_repro_options *o, phev_repro_table *out,
                   phev_error *err);

#endif
