/* The Slurm spool (docs/slurm.md): a directory on a filesystem the compute nodes share, holding
 * one sweep or replacement study as a frozen job file and, once its array tasks ran, one result
 * file per task. Every task computes its share from (job file, task index) alone, so a task can
 * be rerun, resubmitted or computed anywhere and always writes the same bytes.
 *
 *   DIR/job.json                  the frozen job (PHEV_SPOOL_FORMAT), written once
 *   DIR/results/task-NNNNNN.json  the result of task N (PHEV_SPOOL_RESULT_FORMAT)
 *   DIR/failed/task-NNNNNN.txt    why task N failed, when it failed with an error
 *   DIR/timing/task-NNNNNN.json   the wall and compute times of task N's last run
 *   DIR/logs/JOB_N.out, .err      Slurm's output and error files of task N in array JOB
 *   DIR/task.sh, DIR/slurm.json   the batch script and the submission record (slurm/slurm.h)
 *
 * Every file is written atomically (temporary file, fsync, rename, fsync of the directory), so
 * a reader sees a whole file or none. No Slurm command runs here. */
#ifndef PHEV_SPOOL_H
#define PHEV_SPOOL_H

#include <jansson.h>

#include "bank.h"
#include "error.h"
#include "run_json.h"
#include "sweep.h"
#include "sweep_json.h"

#define PHEV_SPOOL_FORMAT "phevlife-spool-1"
#define PHEV_SPOOL_RESULT_FORMAT "phevlife-spool-result-1"
#define PHEV_SPOOL_PATH_MAX 1024
#define PHEV_SPOOL_ID_LEN 16 /* hex digits */
#define PHEV_SPOOL_MAX_TASKS 100000
/* The least cells per task of a day sweep, unless chunked explicitly (docs/slurm.md). */
#define PHEV_SPOOL_DAY_CHUNK_MIN 25
#define PHEV_SPOOL_DEFAULT_MAX_ARRAY 1000

typedef enum { PHEV_SPOOL_SWEEP, PHEV_SPOOL_REPLACE } phev_spool_kind;

typedef enum {
    PHEV_WORK_BOUNDS,    /* a sweep's ratio bounds at one grid price */
    PHEV_WORK_CELLS,     /* a run of a sweep's cells */
    PHEV_WORK_HORIZON,   /* a study's horizon (twice the life without replacement) */
    PHEV_WORK_THRESHOLDS /* a run of a study's thresholds */
} phev_work_kind;

/* How a job splits into array tasks: first the lead tasks (a sweep's bounds, one per grid
 * price, which are the longest; or a study's horizon task), then T = n_tasks - lead_tasks item
 * tasks, item task k holding the items (cells or thresholds) k, k + T, k + 2T, ...: strided, so
 * that every task gets the same mix of strategies and axis values, and tasks of one wave end
 * together. At most `chunk` items per task. */
typedef struct {
    long items;
    long chunk;
    int lead_tasks;
    int n_tasks;
    int jobs; /* items a task computes side by side (threads) */
} phev_spool_layout;

typedef struct {
    phev_work_kind kind;
    long first, stride, count; /* items first + j * stride, j < count; bounds: the grid price's
                                  index, 1, 1 */
    int stage;                 /* a study's thresholds wait for its horizon task: stage 1 */
} phev_task_work;

/* The chunk rule (docs/slurm.md). With `chunk` > 0 it is taken as given (the tasks must fit in
 * max_array). Otherwise the item tasks are as many as can run at once, no more than max_array
 * allows: T = min(max_array - lead_tasks, cpus) (cpus: tasks the partition runs side by side,
 * 0 when unknown), and chunk = max(ceil(items / T), day_cells ? PHEV_SPOOL_DAY_CHUNK_MIN : 1),
 * at most items. Fails (field "--slurm-chunk" or "--slurm-max-array") when the tasks cannot fit. */
int phev_spool_plan(long items, int lead_tasks, int day_cells, long chunk, int max_array, int cpus,
                    int jobs, phev_spool_layout *out, phev_error *err);

/* A job decoded from its job file, with everything a task needs. */
typedef struct {
    phev_spool_kind kind;
    char dir[PHEV_SPOOL_PATH_MAX];
    char id[PHEV_SPOOL_ID_LEN + 1];
    json_t *doc;
    phev_run_inputs in;
    int has_inputs;
    phev_bank bank;
    int has_bank;
    phev_run_spec base;
    phev_sweep_params sweep; /* kind SWEEP */
    phev_sweep_spec spec;    /* its base is `base` */
    phev_replace_params replace;
    phev_spool_layout layout;
} phev_spool_job;

/* Sixteen random hex digits. */
int phev_spool_new_id(char id[PHEV_SPOOL_ID_LEN + 1], phev_error *err);
/* The job document: {"format", "id", "kind": "sweep"|"replace_study", "snapshot" (a
 * phevlife-run-1 run snapshot, api/run_json.h), "spec" (the sweep or study parameters as
 * phev_sweep_params_to_json / phev_replace_params_to_json write them), "layout"}. */
json_t *phev_spool_job_json(phev_spool_kind kind, const char *id, const json_t *snapshot,
                            const json_t *spec, const phev_spool_layout *layout);
/* Decodes a job document exactly as a task does, checking its layout against its items. `dir`
 * may be NULL (a document not yet written). Takes its own reference to doc. */
int phev_spool_job_from_json(const json_t *doc, const char *dir, phev_spool_job *job,
                             phev_error *err);
/* The job of a frozen run snapshot and study spec (their JSON as the service stores them), its
 * layout planned by the chunk rule (phev_spool_plan, one item at a time per task) and written
 * into job->doc: the document phev_spool_create writes. Fails on what a task would refuse. */
int phev_spool_job_planned(phev_spool_kind kind, const char *id, const json_t *snapshot,
                           const json_t *spec, int max_array, int cpus, phev_spool_job *job,
                           phev_error *err);
void phev_spool_job_free(phev_spool_job *job);
/* The items and lead tasks of a decoded document whose layout is not yet known: cells or
 * thresholds, and bounds (one per grid price) or the horizon task. */
void phev_spool_job_counts(const phev_spool_job *job, long *items, int *lead_tasks);

/* Creates DIR (its parent must exist; an existing DIR must be empty) and its folders and writes
 * job.json once; *abs receives DIR's absolute path. Fails (field "--slurm-spool") if DIR holds
 * anything or its path has '%' or control characters (Slurm reads '%' in file names). */
int phev_spool_create(const char *dir, const json_t *doc, char abs[PHEV_SPOOL_PATH_MAX],
                      phev_error *err);
/* Deletes the spool DIR made by phev_spool_create: everything in it, then DIR. It refuses a
 * directory without a job.json (so that a wrong path removes nothing) and follows no links. 0
 * also when DIR does not exist. */
int phev_spool_remove(const char *dir, phev_error *err);
/* Reads and decodes DIR/job.json. */
int phev_spool_open(const char *dir, phev_spool_job *job, phev_error *err);

int phev_spool_task_work(const phev_spool_job *job, int task, phev_task_work *w, phev_error *err);
/* Tasks [*first, *last] of stage 0 or 1; 0 when the stage is empty. */
int phev_spool_stage(const phev_spool_job *job, int stage, int *first, int *last);
int phev_spool_task_stage(const phev_spool_job *job, int task);

/* A task's result. */
typedef struct {
    int task;
    phev_task_work work;
    phev_sweep_cell *cells;   /* work.count, for cells (cell first + j * stride at j) */
    phev_replace_row *rows;   /* work.count, for thresholds */
    phev_ratio_bounds bounds; /* for bounds */
    int horizon_days;         /* for the horizon */
} phev_task_result;

/* An empty result of `task`, its arrays allocated. */
int phev_task_result_init(const phev_spool_job *job, int task, phev_task_result *r,
                          phev_error *err);
void phev_task_result_free(phev_task_result *r);
/* results/task-N.json, atomically; removes a failure note of an earlier attempt. */
int phev_spool_write_result(const phev_spool_job *job, const phev_task_result *r, phev_error *err);
/* 0 read (r initialised: free it), 1 no result yet, -1 an unreadable or foreign file. */
int phev_spool_read_result(const phev_spool_job *job, int task, phev_task_result *r,
                           phev_error *err);
/* A study's horizon: the job's own horizon_days, or what its horizon task found (1 when that
 * task has no result yet). */
int phev_spool_horizon(const phev_spool_job *job, int *horizon_days, phev_error *err);

/* failed/task-N.txt: the task's error in one line. */
int phev_spool_write_failure(const phev_spool_job *job, int task, const char *message,
                             phev_error *err);
/* Removes task's note (a new attempt starts). */
void phev_spool_clear_failure(const phev_spool_job *job, int task);
/* 1 and the note in buf when task has one, else 0. */
int phev_spool_read_failure(const phev_spool_job *job, int task, char *buf, size_t size);

typedef struct {
    double started;   /* Unix time the task began */
    double setup_s;   /* reading and decoding the job */
    double compute_s; /* computing its items */
    double write_s;   /* writing the result */
    char host[64];
} phev_task_timing;

int phev_spool_write_timing(const phev_spool_job *job, int task, const phev_task_timing *t,
                            phev_error *err);
/* 0 read, 1 none, -1 unreadable. */
int phev_spool_read_timing(const phev_spool_job *job, int task, phev_task_timing *t,
                           phev_error *err);

/* Every result of a spool gathered. */
typedef struct {
    phev_sweep_cell *cells; /* layout.items, for a sweep */
    phev_ratio_bounds *bounds;
    int n_bounds;
    phev_replace_row *rows; /* layout.items, for a study */
    int horizon_days;
    int *missing; /* tasks without a result, ascending */
    int n_missing;
} phev_spool_merged;

/* -1 on an unreadable result file; otherwise 0, with the tasks that have no result listed (the
 * merged values are complete only when n_missing is 0). */
int phev_spool_merge(const phev_spool_job *job, phev_spool_merged *m, phev_error *err);
void phev_spool_merged_free(phev_spool_merged *m);

/* "3,7-9,12": a sorted list of task indices as ranges (as sbatch --array takes them), cut to
 * fit size. */
void phev_task_list_format(const int *tasks, int n, char *out, size_t size);

/* Writes `n` bytes to DIR/NAME atomically (DIR/.NAME.tmp.PID, fsync, rename, fsync DIR). */
int phev_spool_write_file(const char *dir, const char *name, const char *data, size_t n,
                          const char *field, phev_error *err);
/* j as one compact line (reals with 17 digits) to DIR/NAME, atomically. */
int phev_spool_write_json(const char *dir, const char *name, const json_t *j, const char *field,
                          phev_error *err);
/* snprintf that may cut its output where the caller accepts a cut (messages, and paths whose
 * length phev_spool_create checked). */
void phev_spool_format(char *out, size_t size, const char *f, ...)
    __attribute__((format(printf, 3, 4)));
/* DIR/SUB/task-NNNNNN.EXT */
void phev_spool_task_path(const phev_spool_job *job, const char *sub, int task, const char *ext,
                          char out[PHEV_SPOOL_PATH_MAX]);

#endif
