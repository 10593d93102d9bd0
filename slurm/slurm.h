/* Running a spool (slurm/spool.h) on Slurm and watching it without accounting: the tasks are
 * submitted as `sbatch --array` of DIR/task.sh (which runs `phevlife task --spool DIR`), their
 * states read from `squeue` (and the exit code of a failed one from `scontrol show job`), never
 * from sacct or slurmdbd. A task whose attempt ended without a result file (failed, cancelled,
 * timed out, node failure, or gone from the queue) is resubmitted up to `retries` times; then
 * it fails for good, with its Slurm state, exit code and the tail of its stderr kept.
 *
 * The watcher keeps what it submitted in DIR/slurm.json (rewritten atomically), so a new
 * watcher (a restarted server, or `phevlife collect --wait`) carries on where the last one
 * stopped; a lock file keeps two watchers from resubmitting the same spool at once. A task is
 * done when its result file is there and reads back, whatever Slurm says; results are read with
 * phev_spool_read_result, and a caller importing them keeps its own record of what it imported.
 *
 * Every command runs without a shell (slurm/command.h); each failure is returned with the
 * command's message. Nothing here exits the process. */
#ifndef PHEV_SLURM_H
#define PHEV_SLURM_H

#include "error.h"
#include "spool.h"

#define PHEV_SLURM_RECORD_FORMAT "phevlife-slurm-1"
#define PHEV_SLURM_MAX_EXTRA 32
#define PHEV_SLURM_TAIL_BYTES 2000   /* of a failed task's stderr */
#define PHEV_SLURM_DEFAULT_RETRIES 2 /* resubmissions of a failed task */
#define PHEV_SLURM_MAX_RETRIES 10

typedef struct {
    const char *partition;                   /* NULL: the cluster's default */
    const char *account;                     /* NULL: the user's default */
    const char *extra[PHEV_SLURM_MAX_EXTRA]; /* further sbatch arguments, one word each */
    int n_extra;
    int retries;        /* resubmissions of a task before it fails for good */
    int cpus_per_task;  /* the optimiser's threads times the items side by side */
    const char *binary; /* the absolute path of the phevlife that runs the tasks */
    double command_timeout_s;
} phev_slurm_config;

/* A partition or account name: what Slurm allows in one, nothing a shell or sbatch would read
 * (1 to 64 letters, digits, '_', '.', ',', '-'); fails naming `opt`. */
int phev_slurm_check_name(const char *val, const char *opt, phev_error *err);
/* Splits "--qos=x --time=1:00:00" at spaces into cfg->extra (pointers into buf, which must
 * outlive cfg). Fails (field "--slurm-extra") on too many words or on an option phevlife sets
 * itself (--array, --output, --error, --chdir, --parsable, --wrap, --job-name, --dependency). */
int phev_slurm_parse_extra(char *buf, phev_slurm_config *cfg, phev_error *err);

typedef enum {
    PHEV_TASK_UNSUBMITTED,
    PHEV_TASK_PENDING,
    PHEV_TASK_RUNNING,
    PHEV_TASK_DONE,
    PHEV_TASK_RETRY, /* an attempt ended without a result: resubmitted at the next poll */
    PHEV_TASK_FAILED /* out of attempts */
} phev_task_state;

const char *phev_task_state_name(phev_task_state s); /* "pending", ... */

typedef struct {
    phev_task_state state;
    int attempts;   /* submissions so far */
    char job[32];   /* the array job of the latest submission */
    char slurm[24]; /* the Slurm state last seen ("RUNNING", "CANCELLED", ...) */
} phev_slurm_task;

typedef struct {
    int n_tasks;
    int unsubmitted, pending, running, done, retry, failed;
    int resubmissions;   /* over the job's life */
    int complete;        /* every task done */
    int failed_for_good; /* a task is out of attempts: the job has failed */
} phev_slurm_progress;

typedef struct phev_slurm_watch phev_slurm_watch;

/* Opens the watch of a spool (job must outlive it), reading DIR/slurm.json if an earlier watcher
 * wrote it, and takes the spool's watcher lock. The sbatch options (partition, account, extra,
 * cpus per task, binary) of the first submission are kept in the record and used for every
 * resubmission, whatever cfg says; cfg's retries and command timeout apply. */
int phev_slurm_open(const phev_spool_job *job, const phev_slurm_config *cfg, phev_slurm_watch **out,
                    phev_error *err);
void phev_slurm_close(phev_slurm_watch *w);

/* Submits every task not yet submitted (stage 1 after stage 0, with afterok), writing
 * DIR/task.sh first. The job ids are in the record; *first_job the first array's. */
int phev_slurm_submit(phev_slurm_watch *w, char first_job[32], phev_error *err);
/* One look at the queue and the result files: task states updated, attempts that ended without
 * a result resubmitted (or failed for good), the record saved. */
int phev_slurm_poll(phev_slurm_watch *w, phev_slurm_progress *p, phev_error *err);
/* scancel of every array with a task not done; the tasks count as failed, not retried. */
int phev_slurm_cancel(phev_slurm_watch *w, phev_error *err);

const phev_slurm_task *phev_slurm_task_states(const phev_slurm_watch *w, int *n);
/* The arrays with a task pending or running, "12,13" (malloc'd; NULL when out of memory). */
char *phev_slurm_jobs(const phev_slurm_watch *w);
/* The failure of a job that failed for good: "task 4 (array 12_4) CANCELLED, exit 0:15, after 3
 * attempts: <failure note>; stderr: <tail>", or NULL. */
const char *phev_slurm_failure(const phev_slurm_watch *w);

/* The CPUs of a partition (NULL: the default one) from `sinfo -h -o "%P %C"` (allocated/idle/
 * other/total: the total). */
int phev_slurm_partition_cpus(const char *partition, double timeout_s, int *cpus, phev_error *err);
/* Tasks of `cpus_per_task` CPUs the partition runs side by side: `cpus` when given (> 0), else
 * the partition's CPUs from sinfo, over the CPUs per task (at least 1); 0 when unknown (sinfo
 * cannot tell). */
int phev_slurm_tasks_at_once(const char *partition, long cpus, int cpus_per_task, double timeout_s);
/* DIR/task.sh: `exec BINARY task --spool DIR`, both paths quoted for /bin/sh. */
int phev_slurm_write_script(const phev_spool_job *job, const phev_slurm_config *cfg,
                            phev_error *err);
/* The sbatch command line of the first submission (for --slurm-dry-run), space-joined. */
int phev_slurm_describe(const phev_spool_job *job, const phev_slurm_config *cfg, char *out,
                        size_t size, phev_error *err);

#endif
