/* `phevlife sweep` and `phevlife replace-study`: the thesis's price maps, ratio band and
 * preemptive-replacement question from the command line. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "day_json.h"
#include "options.h"
#include "parallel.h"
#include "slurm_cli.h"
#include "study.h"
#include "sweep.h"
#include "sweep_json.h"

static const struct {
    const char *option;
    phev_axis_kind kind;
} axis_options[] = {
    {"--h2", PHEV_AXIS_H2},
    {"--battery", PHEV_AXIS_BATTERY},
    {"--grid", PHEV_AXIS_GRID},
    {"--fc", PHEV_AXIS_FC},
    {"--cells-parallel", PHEV_AXIS_CELLS_PARALLEL},
    {"--fc-power-kw", PHEV_AXIS_FC_POWER_KW},
};
#define N_AXIS_OPTIONS ((int)(sizeof axis_options / sizeof axis_options[0]))

typedef struct {
    double *values[PHEV_SWEEP_MAX_AXES];
    phev_sweep_spec spec;
    const char *out;
    int csv;
    int bounds;
    int jobs;
    double ratio_lo, ratio_hi;
    phev_slurm_args slurm;
    char **rest;
    int n_rest;
} sweep_args;

/* --jobs N: threads computing cells (or thresholds) side by side. */
static int parse_jobs(const char *val, int *jobs, phev_error *err) {
    char *end;
    long v = val ? strtol(val, &end, 10) : 0;
    if (!val || *end || end == val || v < 1 || v > PHEV_CLI_MAX_JOBS)
        return phev_fail(err, "--jobs", "must be 1 to %d", PHEV_CLI_MAX_JOBS);
    *jobs = (int)v;
    return 0;
}

static int strict_number(const char *s, double *v) {
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    return end == s || *end || errno || !isfinite(*v) ? -1 : 0;
}

/* "start:stop:step" (stop included) or "a,b,c". */
static int parse_values(const char *text, const char *field, double **out, int *n,
                        phev_error *err) {
    *out = NULL;
    *n = 0;
    double a, b, step;
    char buf[4096];
    if (strlen(text) >= sizeof buf) return phev_fail(err, field, "list too long");
    strcpy(buf, text);
    char *c1 = strchr(buf, ':');
    if (c1) {
        char *c2 = strchr(c1 + 1, ':');
        if (!c2) return phev_fail(err, field, "a range is start:stop:step");
        *c1 = *c2 = '\0';
        if (strict_number(buf, &a) || strict_number(c1 + 1, &b) || strict_number(c2 + 1, &step) ||
            step <= 0.0 || b < a)
            return phev_fail(err, field, "a range needs numbers start <= stop and step > 0");
        double count = floor((b - a) / step + 1e-9) + 1;
        if (count > PHEV_SWEEP_MAX_POINTS)
            return phev_fail(err, field, "%.0f values exceed %d", count, PHEV_SWEEP_MAX_POINTS);
        *out = malloc((size_t)count * sizeof(double));
        for (int i = 0; i < (int)count; i++) (*out)[i] = a + i * step;
        if (fabs((*out)[(int)count - 1] - b) < 1e-9 * step)
            (*out)[(int)count - 1] = b; /* exact stop */
        *n = (int)count;
        return 0;
    }
    *out = malloc(PHEV_SWEEP_MAX_POINTS * sizeof(double));
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok;
         tok = strtok_r(NULL, ",", &save)) {
        if (*n == PHEV_SWEEP_MAX_POINTS || strict_number(tok, &(*out)[*n])) {
            free(*out);
            *out = NULL;
            return phev_fail(err, field, "'%s' is not a number (or too many values)", tok);
        }
        (*n)++;
    }
    if (*n == 0) return phev_fail(err, field, "no values");
    return 0;
}

static void free_args(sweep_args *a) {
    for (int i = 0; i < PHEV_SWEEP_MAX_AXES; i++) free(a->values[i]);
    free(a->rest);
}

/* Takes the sweep's own options out of argv; the rest are run options. */
static int parse_sweep_args(int argc, char **argv, sweep_args *a, phev_error *err) {
    memset(a, 0, sizeof *a);
    a->rest = calloc((size_t)argc + 1, sizeof *a->rest);
    a->ratio_lo = 50;
    a->ratio_hi = 5000;
    a->jobs = 1;
    phev_slurm_args_init(&a->slurm);
    for (int i = 0; i < argc; i++) {
        const char *opt = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        int took = phev_slurm_args_take(argc, argv, i, &a->slurm, err);
        if (took < 0) return -1;
        if (took) {
            i += took - 1;
            continue;
        }
        int axis = -1;
        for (int k = 0; k < N_AXIS_OPTIONS; k++)
            if (!strcmp(opt, axis_options[k].option)) axis = k;
        if (!strcmp(opt, "--csv")) {
            a->csv = 1;
            continue;
        }
        if (!strcmp(opt, "--jobs")) {
            if (parse_jobs(val, &a->jobs, err)) return -1;
            i++;
            continue;
        }
        if (axis < 0 && strcmp(opt, "--horizon") && strcmp(opt, "--out") &&
            strcmp(opt, "--bounds")) {
            a->rest[a->n_rest++] = argv[i];
            continue;
        }
        if (!val) return phev_fail(err, opt, "needs a value");
        i++;
        if (axis >= 0) {
            int n_ax = a->spec.n_axes;
            if (n_ax == PHEV_SWEEP_MAX_AXES) return phev_fail(err, opt, "too many axes");
            char field[64];
            snprintf(field, sizeof field, "/axes/%s", phev_axis_name(axis_options[axis].kind));
            phev_axis *ax = &a->spec.axes[n_ax];
            if (parse_values(val, field, &a->values[n_ax], &ax->n, err)) return -1;
            ax->kind = axis_options[axis].kind;
            ax->values = a->values[n_ax];
            a->spec.n_axes++;
        } else if (!strcmp(opt, "--horizon")) {
            if (phev_horizon_parse(val, &a->spec.horizon, err)) return -1;
        } else if (!strcmp(opt, "--out")) {
            a->out = val;
        } else {
            a->bounds = 1;
            if (sscanf(val, "%lf:%lf", &a->ratio_lo, &a->ratio_hi) != 2 || !(a->ratio_lo > 0) ||
                !(a->ratio_hi > a->ratio_lo))
                return phev_fail(err, "/bounds", "--bounds LO:HI with 0 < LO < HI (pack:H2 ratio)");
        }
    }
    return phev_slurm_args_check(&a->slurm, err);
}

static int sweep_cells(sweep_args *a, phev_sweep_spec *s, phev_error *err);

static int run_sweep(sweep_args *a, phev_cli_options *o, phev_error *err) {
    phev_sweep_spec *s = &a->spec;
    s->base = phev_cli_spec(o, o->strategies[0]);
    s->n_strategies = o->n_strategies;
    memcpy(s->strategies, o->strategies, sizeof s->strategies);
    if (phev_sweep_check(s, err)) return 2;
    if (a->slurm.on) {
        phev_slurm_study st = {.o = o,
                               .sweep = s,
                               .bounds = a->bounds,
                               .ratio_lo = a->ratio_lo,
                               .ratio_hi = a->ratio_hi,
                               .jobs = a->jobs,
                               .out = a->out,
                               .csv = a->csv};
        return phev_slurm_run(&a->slurm, &st, err);
    }
    /* the cycle's bus demand, built once for every cell and bisection day */
    phev_demand demand;
    memset(&demand, 0, sizeof demand);
    if (s->base.cycle) {
        if (phev_demand_build(&s->base.vehicle->drivetrain, s->base.cycle, &demand, err)) return 2;
        s->base.demand = &demand;
    }
    int rc = sweep_cells(a, s, err);
    s->base.demand = NULL;
    phev_demand_free(&demand);
    return rc;
}

static int sweep_cells(sweep_args *a, phev_sweep_spec *s, phev_error *err) {
    long n = phev_sweep_count(s);
    int n_bounds = a->bounds ? phev_study_bound_count(s) : 0;
    phev_sweep_cell *cells = calloc((size_t)n, sizeof *cells);
    phev_ratio_bounds *bounds = calloc((size_t)n_bounds + 1, sizeof *bounds);
    int rc = 0;
    if (!cells || !bounds) {
        phev_fail(err, "/axes", "no memory for %ld cells", n);
        rc = 2;
    } else if (phev_study_cells(s, 0, 1, n, a->jobs, cells, err))
        rc = 2;
    for (int g = 0; !rc && g < n_bounds; g++)
        if (phev_study_bound(s, a->ratio_lo, a->ratio_hi, g, &bounds[g], err)) rc = 2;
    if (!rc) rc = phev_sweep_write(s, cells, bounds, n_bounds, a->out, a->csv, err);
    free(cells);
    free(bounds);
    return rc;
}

int phev_cmd_sweep(int argc, char **argv) {
    sweep_args a;
    phev_error err = {{0}, {0}};
    phev_cli_options o;
    memset(&o, 0, sizeof o);
    int rc = 2;
    if (!parse_sweep_args(argc, argv, &a, &err) && !phev_cli_parse(a.n_rest, a.rest, 1, &o, &err))
        rc = run_sweep(&a, &o, &err);
    phev_cli_options_free(&o);
    free_args(&a);
    if (rc) phev_cli_bad_input(err.field, err.message);
    return rc;
}

static int parse_horizon_days(const char *val, int *out, phev_error *err) {
    char *end;
    long v = strtol(val, &end, 10);
    if (*end || end == val || v < 0 || v > PHEV_MAX_DAYS)
        return phev_fail(err, "/horizon_days", "--horizon-days must be 0 (twice the life) to %d",
                         PHEV_MAX_DAYS);
    *out = (int)v;
    return 0;
}

int phev_cmd_replace_study(int argc, char **argv) {
    phev_error err = {{0}, {0}};
    double *thr = NULL;
    const char *out = NULL;
    int n = 0, horizon = 0, n_rest = 0, rc = 2, jobs = 1, csv = 0, took;
    char **rest = calloc((size_t)argc + 1, sizeof *rest);
    phev_cli_options o;
    memset(&o, 0, sizeof o);
    phev_slurm_args slurm;
    phev_slurm_args_init(&slurm);
    for (int i = 0; i < argc; i++) {
        if ((took = phev_slurm_args_take(argc, argv, i, &slurm, &err)) < 0) goto out;
        if (took) {
            i += took - 1;
        } else if (!strcmp(argv[i], "--thresholds") && i + 1 < argc) {
            free(thr);
            if (parse_values(argv[++i], "/thresholds", &thr, &n, &err)) goto out;
        } else if (!strcmp(argv[i], "--horizon-days") && i + 1 < argc) {
            if (parse_horizon_days(argv[++i], &horizon, &err)) goto out;
        } else if (!strcmp(argv[i], "--jobs")) {
            if (parse_jobs(i + 1 < argc ? argv[i + 1] : NULL, &jobs, &err)) goto out;
            i++;
        } else if (!strcmp(argv[i], "--out") && i + 1 < argc) {
            out = argv[++i];
        } else if (!strcmp(argv[i], "--csv")) {
            csv = 1;
        } else {
            rest[n_rest++] = argv[i];
        }
    }
    if (phev_slurm_args_check(&slurm, &err)) goto out;
    if (!thr && parse_values("0.5:1:0.05", "/thresholds", &thr, &n, &err)) goto out;
    int bad;
    /* up front: before the horizon's lifetime, and with each threshold's own index (the
     * study below runs one threshold per call) */
    if (phev_replace_check(thr, n, &bad, &err)) goto out;
    if (phev_cli_parse(n_rest, rest, 0, &o, &err)) goto out;
    if (slurm.on) {
        phev_slurm_study st = {.o = &o,
                               .thresholds = thr,
                               .n_thresholds = n,
                               .horizon_days = horizon,
                               .jobs = jobs,
                               .out = out,
                               .csv = csv};
        rc = phev_slurm_run(&slurm, &st, &err);
        goto out;
    }
    phev_run_spec base = phev_cli_spec(&o, o.strategy.kind);
    phev_replace_row *rows = calloc((size_t)n, sizeof *rows);
    int horizon_days;
    /* the horizon once (a whole lifetime when it is twice the life), then each threshold */
    if (!rows || phev_replace_horizon(&base, horizon, &horizon_days, &err) ||
        phev_study_thresholds(&base, thr, 0, 1, n, horizon_days, jobs, rows, &err)) {
        if (!rows) phev_fail(&err, "/thresholds", "no memory for %d rows", n);
        free(rows);
        goto out;
    }
    rc = phev_replace_write(rows, n, horizon_days, out, csv, &err);
    free(rows);
out:
    if (rc == 2) phev_cli_bad_input(err.field, err.message);
    if (rc == 1) fprintf(stderr, "phevlife: %s: %s\n", err.field, err.message);
    phev_cli_options_free(&o);
    free(thr);
    free(rest);
    return rc;
}
