/* `--slurm` on `phevlife sweep` and `phevlife replace-study`, `phevlife task` and `phevlife
 * collect` (docs/slurm.md). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "args.h"
#include "commands.h"
#include "day_json.h"
#include "slurm.h"
#include "slurm_cli.h"
#include "study.h"
#include "sweep_json.h"

/* ------------------------------------------------------------------------------------------ */
/* Options                                                                                    */

void phev_slurm_args_init(phev_slurm_args *a) {
    memset(a, 0, sizeof *a);
    a->max_array = PHEV_SPOOL_DEFAULT_MAX_ARRAY;
    a->retries = PHEV_CLI_SLURM_RETRIES;
}

static int whole(const char *val, const char *opt, long lo, long hi, long *out, phev_error *err) {
    char *end;
    errno = 0;
    long v = val ? strtol(val, &end, 10) : 0;
    if (!val || *end || end == val || errno || v < lo || v > hi)
        return phev_fail(err, opt, "must be a whole number from %ld to %ld, got '%s'", lo, hi,
                         val ? val : "");
    *out = v;
    return 0;
}

const phev_opt phev_slurm_opts[] = {
    {"--slurm", NULL, "compute on Slurm: one job array of `phevlife task` (docs/slurm.md)"},
    {"--slurm-spool", "DIR", "a new directory that the compute nodes share"},
    {"--slurm-partition", "P", "sbatch --partition"},
    {"--slurm-account", "A", "sbatch --account"},
    {"--slurm-max-array", "N", "at most N array tasks"},
    {"--slurm-extra", "\"...\"", "more sbatch options, e.g. \"--qos=long\""},
    {"--slurm-chunk", "K", "K cells or thresholds per task (default: the CPUs' rule)"},
    {"--slurm-cpus", "N", "the CPUs to plan for (default: the partition's, from sinfo)"},
    {"--slurm-retries", "N", "resubmissions of a failed task (0 to 10; default 2)"},
    {"--wait", NULL, "watch the array, resubmit failures, then write the output here"},
    {"--slurm-dry-run", NULL, "write the spool and print the sbatch command, submit nothing"},
    {NULL, NULL, NULL},
};

int phev_slurm_args_set(phev_slurm_args *a, const char *opt, const char *val, phev_error *err) {
    if (!strcmp(opt, "--slurm")) return a->on = 1, 0;
    if (!strcmp(opt, "--wait") || !strcmp(opt, "--slurm-dry-run")) {
        if (!a->given) a->given = opt;
        if (opt[2] == 'w')
            a->wait = 1;
        else
            a->dry_run = 1;
        return 0;
    }
    if (strncmp(opt, "--slurm-", 8)) return 1;
    if (!a->given) a->given = opt;
    long v;
    if (!strcmp(opt, "--slurm-spool")) {
        if (!val || !*val) return phev_fail(err, opt, "needs a directory");
        a->spool = val;
    } else if (!strcmp(opt, "--slurm-partition")) {
        if (phev_slurm_check_name(val, opt, err)) return -1;
        a->partition = val;
    } else if (!strcmp(opt, "--slurm-account")) {
        if (phev_slurm_check_name(val, opt, err)) return -1;
        a->account = val;
    } else if (!strcmp(opt, "--slurm-extra")) {
        if (!val) return phev_fail(err, opt, "needs sbatch options, e.g. \"--qos=long\"");
        a->extra = val;
    } else if (!strcmp(opt, "--slurm-max-array")) {
        if (whole(val, opt, 1, PHEV_SPOOL_MAX_TASKS, &v, err)) return -1;
        a->max_array = (int)v;
    } else if (!strcmp(opt, "--slurm-chunk")) {
        if (whole(val, opt, 1, PHEV_SWEEP_MAX_DAY_CELLS, &v, err)) return -1;
        a->chunk = v;
    } else if (!strcmp(opt, "--slurm-cpus")) {
        if (whole(val, opt, 1, 10000000, &v, err)) return -1;
        a->cpus = v;
    } else if (!strcmp(opt, "--slurm-retries")) {
        if (whole(val, opt, 0, PHEV_CLI_SLURM_MAX_RETRIES, &v, err)) return -1;
        a->retries = (int)v;
    } else {
        return 1;
    }
    return 0;
}

int phev_slurm_args_check(const phev_slurm_args *a, phev_error *err) {
    if (!a->on && a->given) return phev_fail(err, a->given, "needs --slurm");
    if (a->on && !a->spool)
        return phev_fail(err, "--slurm-spool",
                         "--slurm needs --slurm-spool DIR, a new directory that the compute "
                         "nodes share");
    if (a->wait && a->dry_run)
        return phev_fail(err, "--wait", "--wait and --slurm-dry-run exclude each other");
    return 0;
}

/* ------------------------------------------------------------------------------------------ */
/* Watching and merging                                                                       */

static int self_path(char out[PHEV_SPOOL_PATH_MAX], phev_error *err) {
    ssize_t n = readlink("/proc/self/exe", out, PHEV_SPOOL_PATH_MAX - 1);
    if (n <= 0)
        return phev_fail(err, "/slurm", "cannot find this program's path: %s", strerror(errno));
    out[n] = '\0';
    return 0;
}

static void sleep_s(double s) {
    struct timespec t = {(time_t)s, (long)((s - (double)(time_t)s) * 1e9)};
    nanosleep(&t, NULL);
}

static void show_progress(const phev_slurm_progress *p, phev_slurm_progress *last) {
    if (!isatty(2) || !memcmp(p, last, sizeof *p)) return;
    fprintf(stderr, "slurm: %d of %d tasks done, %d running, %d pending, %d resubmitted\n", p->done,
            p->n_tasks, p->running, p->pending + p->unsubmitted + p->retry, p->resubmissions);
    *last = *p;
}

/* Polls until every task is done (0) or one is out of attempts (1: the rest cancelled). The
 * interval grows from 0.5 s to 10 s as the job runs longer; errors of Slurm's commands (in err)
 * end the watch at the fifth in a row. */
static int watch(phev_slurm_watch *w, phev_error *err) {
    phev_slurm_progress p, last;
    memset(&last, 0, sizeof last);
    for (int polls = 0, errors = 0;; polls++) {
        /* a controller busy or restarting answers again: a few failed polls in a row are
         * waited out, the fifth ends the watch */
        if (phev_slurm_poll(w, &p, err)) {
            if (++errors == 5) return 1;
            sleep_s(2.0 * errors);
            continue;
        }
        errors = 0;
        show_progress(&p, &last);
        if (p.complete) return 0;
        if (p.failed_for_good) {
            const char *why = phev_slurm_failure(w);
            char msg[sizeof err->message];
            snprintf(msg, sizeof msg, "%s", why ? why : "a task failed");
            phev_error ignored;
            phev_slurm_cancel(w, &ignored);
            return phev_fail(err, "slurm", "%s", msg), 1;
        }
        sleep_s(polls < 120 ? 0.5 : polls < 300 ? 2.0 : 10.0);
    }
}

static int incomplete(const phev_spool_job *job, const phev_spool_merged *m, phev_error *err) {
    char list[200], note[300] = "";
    phev_task_list_format(m->missing, m->n_missing, list, sizeof list);
    for (int i = 0; i < m->n_missing && !note[0]; i++) {
        char why[256];
        if (phev_spool_read_failure(job, m->missing[i], why, sizeof why))
            snprintf(note, sizeof note, "; task %d failed: %s", m->missing[i], why);
    }
    return phev_fail(err, job->dir,
                     "incomplete: %d of %d tasks have no result: %s%s (`phevlife collect %s "
                     "--wait` resubmits them)",
                     m->n_missing, job->layout.n_tasks, list, note, job->dir);
}

/* The output of the local command from a finished spool: 0, 1 (writing) or 2 (incomplete). */
static int write_merged(const phev_spool_job *job, const char *out, int csv, phev_error *err) {
    phev_spool_merged m;
    if (phev_spool_merge(job, &m, err)) return 2; /* a result file that is not this job's */
    int rc = 2;
    if (m.n_missing)
        incomplete(job, &m, err);
    else if (job->kind == PHEV_SPOOL_SWEEP)
        rc = phev_sweep_write(&job->spec, m.cells, m.bounds, m.n_bounds, out, csv, err);
    else
        rc = phev_replace_write(m.rows, (int)job->layout.items, m.horizon_days, out, csv, err);
    phev_spool_merged_free(&m);
    return rc;
}

/* ------------------------------------------------------------------------------------------ */
/* Submitting                                                                                 */

static json_t *study_spec(const phev_slurm_study *st) {
    if (st->sweep) {
        phev_sweep_params p;
        memset(&p, 0, sizeof p);
        p.n_axes = st->sweep->n_axes;
        for (int a = 0; a < p.n_axes; a++) {
            p.kind[a] = st->sweep->axes[a].kind;
            p.n[a] = st->sweep->axes[a].n;
            p.values[a] = (double *)st->sweep->axes[a].values; /* borrowed: p is not freed */
        }
        p.n_strategies = st->sweep->n_strategies;
        memcpy(p.strategies, st->sweep->strategies, sizeof p.strategies);
        p.horizon = st->sweep->horizon;
        p.bounds = st->bounds;
        p.ratio_lo = st->ratio_lo;
        p.ratio_hi = st->ratio_hi;
        return phev_sweep_params_to_json(&p);
    }
    phev_replace_params p = {st->n_thresholds, (double *)st->thresholds, st->horizon_days};
    return phev_replace_params_to_json(&p);
}

/* The job document, decoded back exactly as the tasks will decode it (so a job that a task
 * would refuse is refused here, before anything is submitted). */
/* Tasks the partition runs side by side: --slurm-cpus, else its CPUs from sinfo, over the CPUs
 * a task asks for; 0 (unknown) when sinfo cannot tell. */
static int build_job(const phev_slurm_args *a, const phev_slurm_study *st, int cpus_per_task,
                     phev_spool_job *job, phev_error *err) {
    memset(job, 0, sizeof *job); /* freed by the caller whatever happens */
    int sweep = st->sweep != NULL;
    long items = sweep ? phev_sweep_count(st->sweep) : st->n_thresholds;
    int lead = sweep ? (st->bounds ? phev_study_bound_count(st->sweep) : 0) : st->horizon_days == 0;
    int day = sweep && st->sweep->horizon == PHEV_HORIZON_DAY;
    phev_spool_layout layout;
    char id[PHEV_SPOOL_ID_LEN + 1];
    int at_once = a->chunk ? 0 : phev_slurm_tasks_at_once(a->partition, a->cpus, cpus_per_task, 20);
    if (phev_spool_plan(items, lead, day, a->chunk, a->max_array, at_once, st->jobs, &layout,
                        err) ||
        phev_spool_new_id(id, err))
        return 2;
    phev_strategy_kind kind = sweep ? st->sweep->strategies[0] : st->o->strategy.kind;
    json_t *snap = phev_cli_snapshot(st->o, kind, err), *spec = snap ? study_spec(st) : NULL;
    json_t *doc = spec ? phev_spool_job_json(sweep ? PHEV_SPOOL_SWEEP : PHEV_SPOOL_REPLACE, id,
                                             snap, spec, &layout)
                       : NULL;
    int rc = doc ? phev_spool_job_from_json(doc, NULL, job, err) : -1;
    json_decref(snap);
    json_decref(spec);
    json_decref(doc);
    return rc ? 2 : 0;
}

static void describe_layout(const phev_spool_job *job, char *out, size_t size) {
    const phev_spool_layout *l = &job->layout;
    int sweep = job->kind == PHEV_SPOOL_SWEEP, item_tasks = l->n_tasks - l->lead_tasks;
    const char *item = sweep ? "cell" : "threshold";
    char lead[64] = "";
    if (l->lead_tasks)
        snprintf(lead, sizeof lead, "%d %s task%s, then ", l->lead_tasks,
                 sweep ? "bounds" : "horizon", l->lead_tasks == 1 ? "" : "s");
    /* strided: the first items % T tasks hold chunk items, the others one fewer */
    long fewer = (long)item_tasks * l->chunk - l->items;
    char count[48];
    if (fewer > 0)
        snprintf(count, sizeof count, "%ld-%ld", l->chunk - 1, l->chunk);
    else
        snprintf(count, sizeof count, "%ld", l->chunk);
    snprintf(out, size, "%s%d task%s of %s %s%s", lead, item_tasks, item_tasks == 1 ? "" : "s",
             count, item, l->chunk == 1 && fewer <= 0 ? "" : "s");
}

static int configure(const phev_slurm_args *a, const phev_slurm_study *st, char *extra_buf,
                     char *binary, phev_slurm_config *cfg, phev_error *err) {
    memset(cfg, 0, sizeof *cfg);
    cfg->partition = a->partition;
    cfg->account = a->account;
    cfg->retries = a->retries;
    cfg->cpus_per_task =
        (st && st->o->dp.threads > 0 ? st->o->dp.threads : 1) * (st && st->jobs > 0 ? st->jobs : 1);
    if (a->extra && phev_slurm_parse_extra(extra_buf, cfg, err)) return 2;
    if (self_path(binary, err)) return 1;
    cfg->binary = binary;
    return 0;
}

static int submit(phev_spool_job *job, const phev_slurm_config *cfg, int wait, const char *out,
                  int csv, phev_error *err) {
    phev_slurm_watch *w;
    if (phev_slurm_open(job, cfg, &w, err)) return 1;
    char first[32], layout[160];
    int rc = phev_slurm_submit(w, first, err) ? 1 : 0;
    if (!rc) {
        char *jobs = phev_slurm_jobs(w);
        describe_layout(job, layout, sizeof layout);
        /* with --wait, stdout is the local command's output alone */
        fprintf(wait ? stderr : stdout, "slurm job %s: %d array tasks (%s), spool %s\n",
                jobs ? jobs : first, job->layout.n_tasks, layout, job->dir);
        if (!wait) printf("collect with: phevlife collect %s\n", job->dir);
        free(jobs);
        if (wait) rc = watch(w, err);
    }
    phev_slurm_close(w);
    return rc ? rc : wait ? write_merged(job, out, csv, err) : 0;
}

int phev_slurm_run(const phev_slurm_args *a, const phev_slurm_study *st, phev_error *err) {
    if (!a->wait && (st->out || st->csv))
        return phev_fail(err, st->out ? "--out" : "--csv",
                         "with --slurm, give it to `phevlife collect` (or add --wait)"),
               2;
    char extra[1024], binary[PHEV_SPOOL_PATH_MAX];
    if (a->extra && strlen(a->extra) >= sizeof extra)
        return phev_fail(err, "--slurm-extra", "at most %zu bytes", sizeof extra - 1), 2;
    snprintf(extra, sizeof extra, "%s", a->extra ? a->extra : "");
    phev_slurm_config cfg;
    int rc = configure(a, st, extra, binary, &cfg, err);
    if (rc) return rc;
    phev_spool_job job;
    if ((rc = build_job(a, st, cfg.cpus_per_task, &job, err))) {
        phev_spool_job_free(&job);
        return rc;
    }
    char abs[PHEV_SPOOL_PATH_MAX];
    if (phev_spool_create(a->spool, job.doc, abs, err)) {
        phev_spool_job_free(&job);
        return 2;
    }
    snprintf(job.dir, sizeof job.dir, "%s", abs);
    if (a->dry_run) {
        char line[8192], layout[160];
        rc = phev_slurm_write_script(&job, &cfg, err) ||
                     phev_slurm_describe(&job, &cfg, line, sizeof line, err)
                 ? 1
                 : 0;
        describe_layout(&job, layout, sizeof layout);
        if (!rc)
            printf("spool %s: %d array tasks (%s)\n%s\n", abs, job.layout.n_tasks, layout, line);
    } else {
        rc = submit(&job, &cfg, a->wait, st->out, st->csv, err);
    }
    phev_spool_job_free(&job);
    return rc;
}

/* ------------------------------------------------------------------------------------------ */
/* phevlife task                                                                              */

static double wall_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* Computes the task's share into r, from the job alone (and a study's horizon task). */
static int compute_task(const phev_spool_job *job, phev_task_result *r, phev_error *err) {
    const phev_task_work *w = &r->work;
    int horizon;
    switch (w->kind) {
    case PHEV_WORK_CELLS:
        return phev_study_cells(&job->spec, w->first, w->stride, w->count, job->layout.jobs, NULL,
                                r->cells, err);
    case PHEV_WORK_BOUNDS:
        return phev_study_bound(&job->spec, job->sweep.ratio_lo, job->sweep.ratio_hi, (int)w->first,
                                &r->bounds, err);
    case PHEV_WORK_HORIZON:
        return phev_replace_horizon(&job->base, 0, &r->horizon_days, err);
    case PHEV_WORK_THRESHOLDS:
        if (phev_spool_horizon(job, &horizon, err)) return -1;
        return phev_study_thresholds(&job->base, job->replace.thresholds, w->first, w->stride,
                                     w->count, horizon, job->layout.jobs, r->rows, err);
    }
    return 0;
}

static int task_index(const char *given, int *task, phev_error *err) {
    const char *val = given ? given : getenv("SLURM_ARRAY_TASK_ID");
    long v;
    if (!val)
        return phev_fail(err, "--index",
                         "give --index I, or run as a Slurm array task (SLURM_ARRAY_TASK_ID)");
    if (whole(val, given ? "--index" : "SLURM_ARRAY_TASK_ID", 0, PHEV_SPOOL_MAX_TASKS - 1, &v, err))
        return -1;
    *task = (int)v;
    return 0;
}

static int run_task(phev_spool_job *job, int task, double t0, phev_error *err) {
    phev_task_timing tm;
    memset(&tm, 0, sizeof tm);
    tm.started = t0;
    gethostname(tm.host, sizeof tm.host - 1);
    phev_task_result r;
    if (phev_task_result_init(job, task, &r, err)) return 2;
    phev_spool_clear_failure(job, task); /* a note says why this attempt failed, if it does */
    double t1 = wall_s();
    tm.setup_s = t1 - t0;
    int rc = compute_task(job, &r, err);
    double t2 = wall_s();
    tm.compute_s = t2 - t1;
    if (rc) {
        char msg[sizeof err->field + sizeof err->message + 4];
        snprintf(msg, sizeof msg, "%s: %s", err->field, err->message);
        phev_error ignored;
        phev_spool_write_failure(job, task, msg, &ignored);
    } else {
        rc = phev_spool_write_result(job, &r, err);
        tm.write_s = wall_s() - t2;
        phev_error ignored;
        if (!rc) phev_spool_write_timing(job, task, &tm, &ignored);
    }
    phev_task_result_free(&r);
    return rc ? 1 : 0;
}

static const phev_opt task_opts[] = {
    {"--spool", "DIR", "the spool of a sweep or study (required)"},
    {"--index", "I", "the array task (default SLURM_ARRAY_TASK_ID)"},
    {NULL, NULL, NULL},
};
static const phev_opt_group task_groups[] = {
    {"options", task_opts},
    {"help", phev_help_opts},
    {NULL, NULL},
};
const phev_cmd_doc phev_doc_task = {
    "task", "--spool DIR [--index I]",
    "Computes one array task of a spool from the job file and its index alone (what the Slurm\n"
    "array runs; docs/slurm.md).\n",
    NULL, task_groups};

int phev_cmd_task(int argc, char **argv) {
    double t0 = wall_s();
    phev_error err = {{0}, {0}};
    const char *spool = NULL, *index = NULL;
    phev_args a;
    phev_args_init(&a, &phev_doc_task, argc, argv);
    const phev_opt *opt;
    const char *val;
    int got;
    while ((got = phev_args_next(&a, &opt, &val, &err)) == 1)
        *(opt->name[2] == 's' ? &spool : &index) = val;
    if (got < 0) return phev_cli_bad_input(err.field, err.message);
    if (!spool) return phev_cli_bad_input("--spool", "the spool directory is required");
    int task = -1;
    if (task_index(index, &task, &err)) return phev_cli_bad_input(err.field, err.message);
    phev_spool_job job;
    if (phev_spool_open(spool, &job, &err)) {
        phev_spool_job_free(&job);
        return phev_cli_bad_input(err.field, err.message);
    }
    int rc = run_task(&job, task, t0, &err);
    phev_spool_job_free(&job);
    if (rc == 2) return phev_cli_bad_input(err.field, err.message);
    if (rc) fprintf(stderr, "phevlife: %s: %s\n", err.field, err.message);
    return rc;
}

/* ------------------------------------------------------------------------------------------ */
/* phevlife collect                                                                           */

static int collect_wait(phev_spool_job *job, int retries, phev_error *err) {
    phev_slurm_config cfg;
    char binary[PHEV_SPOOL_PATH_MAX];
    memset(&cfg, 0, sizeof cfg);
    cfg.retries = retries;
    if (self_path(binary, err)) return 1;
    cfg.binary = binary; /* the record's own, once it has one */
    phev_slurm_watch *w;
    if (phev_slurm_open(job, &cfg, &w, err)) return 1;
    int rc = watch(w, err);
    phev_slurm_close(w);
    return rc;
}

static const phev_opt collect_opts[] = {
    {"--out", "F.json", "write the sweep or study as JSON, as the local command's --out"},
    {"--csv", NULL, "print the CSV, as the local command's --csv"},
    {"--wait", NULL, "watch the array to its end first, resubmitting failed tasks"},
    {"--slurm-retries", "N", "resubmissions of a failed task (0 to 10; default 2)"},
    {NULL, NULL, NULL},
};
static const phev_opt_group collect_groups[] = {
    {"options", collect_opts},
    {"help", phev_help_opts},
    {NULL, NULL},
};
const phev_cmd_doc phev_doc_collect = {
    "collect", "DIR [--out F.json] [--csv] [--wait] [--slurm-retries N]",
    "Merges a spool's results into exactly what the local sweep or study prints and writes,\n"
    "or exits 2 naming the tasks still missing.\n",
    "DIR", collect_groups};

int phev_cmd_collect(int argc, char **argv) {
    phev_error err = {{0}, {0}};
    const char *dir = NULL, *out = NULL;
    int csv = 0, wait = 0, got;
    long retries = PHEV_CLI_SLURM_RETRIES;
    phev_args a;
    phev_args_init(&a, &phev_doc_collect, argc, argv);
    const phev_opt *o;
    const char *val;
    while ((got = phev_args_next(&a, &o, &val, &err)) == 1) {
        if (!o) {
            if (dir) return phev_cli_bad_input(val, "one spool directory only");
            dir = val;
        } else if (!strcmp(o->name, "--csv")) {
            csv = 1;
        } else if (!strcmp(o->name, "--wait")) {
            wait = 1;
        } else if (!strcmp(o->name, "--out")) {
            out = val;
        } else if (whole(val, o->name, 0, PHEV_CLI_SLURM_MAX_RETRIES, &retries, &err)) {
            return phev_cli_bad_input(err.field, err.message);
        }
    }
    if (got < 0) return phev_cli_bad_input(err.field, err.message);
    if (!dir) return phev_cli_bad_input("DIR", "phevlife collect DIR: the spool is required");
    phev_spool_job job;
    int rc = phev_spool_open(dir, &job, &err) ? 2 : 0;
    if (!rc && wait) rc = collect_wait(&job, (int)retries, &err);
    if (!rc) rc = write_merged(&job, out, csv, &err);
    phev_spool_job_free(&job);
    if (rc == 2) return phev_cli_bad_input(err.field, err.message);
    if (rc) fprintf(stderr, "phevlife: %s: %s\n", err.field, err.message);
    return rc;
}
