/* Sweeps and replacement studies on Slurm (issue 16, docs/slurm.md): the service's second
 * executor. One thread claims the studies created with executor "slurm", writes each one's
 * frozen job to a spool under --slurm-spool (slurm/spool.h: the same job file `phevlife sweep
 * --slurm` writes, planned by the same chunk rule), submits it as `sbatch --array` of
 * `phevlife task`, and watches every study it holds with slurm/slurm.h (squeue and scontrol,
 * never accounting), resubmitting failed tasks up to --slurm-retries.
 *
 * Each finished task's items are imported in one transaction with those of the other tasks that
 * finished since the last look (store_study_commit), converted to the JSON a local worker stores,
 * so the results are the local ones bit for bit. A task counts as imported when its first item
 * is stored, so a restart (clean or after kill -9) re-reads the spool recorded on the study and
 * the queue and carries on without importing anything twice. A server stop leaves the arrays
 * running and the study queued; cancelling or deleting a study runs scancel of its arrays; a
 * task out of attempts fails the study with the task's Slurm state, exit code and stderr tail.
 * A submission or a look that fails (the controller down) is repeated at the next look, the
 * error shown in the record meanwhile; only a submission refused for the site's give_up_s fails
 * the study.
 * The study's `slurm` record (its spool and task states) is rewritten whenever they change. */
#ifndef PHEV_SLURM_EXEC_H
#define PHEV_SLURM_EXEC_H

#include "lifecycle.h"
#include "spool.h"
#include "store.h"

/* Seconds between looks at a study's tasks: the first minute, then up to ten, then later. */
#define PHEV_SLURM_EXEC_POLL_FIRST_S 0.5
#define PHEV_SLURM_EXEC_POLL_S 2.0
#define PHEV_SLURM_EXEC_POLL_LATE_S 5.0
/* Slurm's commands answer within this or count as failed (the look is repeated later). */
#define PHEV_SLURM_EXEC_COMMAND_S 30.0
/* A submission that sbatch keeps refusing this long fails the study (--slurm-give-up): a
 * controller restarting answers again within it; an option the site refuses never does. */
#define PHEV_SLURM_EXEC_SUBMIT_GIVE_UP_S 600

/* What `phevlife serve` was told about the site. */
typedef struct {
    char spool_root[PHEV_SPOOL_PATH_MAX]; /* absolute; each study's spool is a directory in it */
    char partition[128];                  /* "": the cluster's default */
    char account[128];                    /* "": the user's default */
    char extra[1024];                     /* further sbatch options, split at spaces */
    int max_array;                        /* tasks of one array at most */
    int retries;
    int give_up_s; /* sbatch refusing a submission this long fails the study */
} phev_slurm_site;

typedef struct phev_slurm_exec phev_slurm_exec;

/* Checks the site (the spool root a writable directory, the extra options allowed) and starts
 * the thread. Fails with a message in err. */
int phev_slurm_exec_start(const phev_slurm_site *site, phev_slurm_exec **out, phev_error *err);
/* New work was posted: claim it at once rather than at the next look. */
void phev_slurm_exec_notify(phev_slurm_exec *x);
/* Whether the executor holds the study now. */
int phev_slurm_exec_holds(phev_slurm_exec *x, store_study_kind kind, int64_t id);
/* The study's cancel request (already in the store) or deletion: its arrays are cancelled and
 * the executor lets go of it at its next look, which comes at once. */
void phev_slurm_exec_halt(phev_slurm_exec *x, store_study_kind kind, int64_t id);
/* The studies held now, with the latest failed Slurm command's error in `error` ("" when the
 * latest worked). */
int phev_slurm_exec_health(phev_slurm_exec *x, char *error, size_t n);
const char *phev_slurm_exec_spool_root(const phev_slurm_exec *x);
/* A deleted study's spool, named by its `slurm` record (JSON text; NULL: none), is removed
 * when it is a directory of this executor's spool root. Nothing to do without an executor (a
 * server without --slurm-spool knows no root to check the path against). */
int phev_slurm_exec_discard(const phev_slurm_exec *x, const char *record, phev_error *err);
/* Stops the thread: every study held goes back to the queue, its arrays left running. */
void phev_slurm_exec_stop(phev_slurm_exec *x);
void phev_slurm_exec_free(phev_slurm_exec *x);

#endif
