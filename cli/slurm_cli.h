/* The command line's side of Slurm (docs/slurm.md): `sweep ... --slurm` and `replace-study ...
 * --slurm` write a spool and submit it as a job array; `phevlife task` computes one array task;
 * `phevlife collect` merges a spool into the output of the local command. */
#ifndef PHEV_CLI_SLURM_H
#define PHEV_CLI_SLURM_H

#include "args.h"
#include "error.h"
#include "options.h"
#include "slurm.h"
#include "sweep.h"

#define PHEV_CLI_SLURM_RETRIES PHEV_SLURM_DEFAULT_RETRIES
#define PHEV_CLI_SLURM_MAX_RETRIES PHEV_SLURM_MAX_RETRIES

typedef struct {
    int on; /* --slurm */
    const char *spool, *partition, *account, *extra;
    int max_array;     /* --slurm-max-array */
    long chunk;        /* --slurm-chunk; 0: the rule */
    long cpus;         /* --slurm-cpus: the CPUs to plan for; 0: the partition's (sinfo) */
    int retries;       /* --slurm-retries */
    int wait;          /* --wait */
    int dry_run;       /* --slurm-dry-run */
    const char *given; /* the first Slurm option given, to refuse it without --slurm */
} phev_slurm_args;

/* The Slurm options of sweep and replace-study (their --help and parsing). */
extern const phev_opt phev_slurm_opts[];

void phev_slurm_args_init(phev_slurm_args *a);
/* 0 if opt (with val, NULL for a flag) is a Slurm option and was taken, 1 if it is not one, -1
 * with err (naming the option) on a bad value. */
int phev_slurm_args_set(phev_slurm_args *a, const char *opt, const char *val, phev_error *err);
/* The options together: --slurm-spool required with --slurm, none of them without it. */
int phev_slurm_args_check(const phev_slurm_args *a, phev_error *err);

/* A study to submit: the options it was read from and what the spool's job holds. */
typedef struct {
    const phev_cli_options *o;
    const phev_sweep_spec *sweep; /* a sweep, or NULL for a replacement study */
    int bounds;
    double ratio_lo, ratio_hi;
    const double *thresholds;
    int n_thresholds, horizon_days;
    int jobs;
    const char *out; /* with --wait */
    int csv;
} phev_slurm_study;

/* Writes the spool, submits it, and with --wait watches it to the end and writes the output of
 * the local command. The exit status (2 bad input, 1 a failure), err set when not 0. */
int phev_slurm_run(const phev_slurm_args *a, const phev_slurm_study *st, phev_error *err);

#endif
