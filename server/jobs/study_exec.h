/* Computing claimed sweeps and replacement studies on the worker threads (issue 7). The worker
 * that claims a study decodes its frozen run snapshot and its spec and computes its items (a
 * sweep's cells by index with phev_sweep_run_cell, a study's thresholds one phev_replace_study
 * each); any worker that finds no queued work joins it (phev_study_help), each worker taking
 * the next item not yet stored from a shared counter and committing its items in batches
 * (store_study_commit). Every item is computed from (spec, index) alone, so the items are the
 * same with any number of workers, and a restart resumes with the items not yet stored. A batch
 * closes every PHEV_STUDY_BATCH_ITEMS items or PHEV_EXEC_BATCH_S seconds. A cancel request
 * (phev_study_halt, and at each commit) and a server stop are seen before the next simulated
 * day of any worker: the item being computed is dropped and computed again at resume (items
 * are deterministic), the items computed before it are committed; a helper goes back to the
 * queue when new work is posted, after its current item. The last worker to leave ends the study: a
 * sweep's ratio bounds, when asked for, are computed then, after its cells. */
#ifndef PHEV_STUDY_EXEC_H
#define PHEV_STUDY_EXEC_H

#include <jansson.h>

#include "error.h"
#include "exec.h"
#include "store.h"

#define PHEV_STUDY_BATCH_ITEMS 200
/* The bounds search's log-spaced scan and bisection tolerance (as `phevlife sweep --bounds`). */
#define PHEV_STUDY_BOUNDS_SCAN 16
#define PHEV_STUDY_BOUNDS_TOL 1e-3

phev_exec_outcome phev_study_exec(phev_store *s, const store_study_claim *c,
                                  const phev_exec_control *ctl);
/* Whether a study other workers compute has items left to hand out. */
int phev_study_open(void);
/* Joins a study other workers compute, if one has items left: 1 if it helped, 0 if none. */
int phev_study_help(phev_store *s, const phev_exec_control *ctl);
/* Workers computing the study now (0 when none). */
int phev_study_workers(store_study_kind kind, int64_t id);
/* Makes the workers on the study stop it before their next simulated day (the store must
 * already hold the cancel request); the last to leave records it cancelled. */
void phev_study_halt(store_study_kind kind, int64_t id);

/* The first day of sweep cell `index` with its profile, as a day of `phevlife run --profile`,
 * recomputed from the sweep's frozen snapshot and spec texts (deterministic: the day the cell
 * was computed from). NULL with err set on bad input. */
json_t *phev_study_cell_day(const char *snapshot, const char *spec, long index, phev_error *err);

#endif
