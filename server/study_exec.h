/* Computing one claimed sweep or replacement study on a worker thread (issue 7): decode its
 * frozen run snapshot and its spec, then compute its items in order from the first not yet
 * committed (a sweep's cells by index with phev_sweep_run_cell, a study's thresholds one
 * phev_replace_study each), committing them in batches together with the count done
 * (store_study_commit): a restart resumes after the last committed item, and since every item
 * is computed from (spec, index) alone, a resumed sweep's cells equal an uninterrupted one's. A
 * batch closes every PHEV_STUDY_BATCH_ITEMS items or PHEV_EXEC_BATCH_S seconds; a cancel request
 * is seen at each commit, a server stop after the current item. A sweep's ratio bounds, when
 * asked for, are computed after its cells and committed with the end. */
#ifndef PHEV_STUDY_EXEC_H
#define PHEV_STUDY_EXEC_H

#include <jansson.h>

#include "error.h"
#include "run_exec.h"
#include "store.h"

#define PHEV_STUDY_BATCH_ITEMS 200
/* The bounds search's log-spaced scan and bisection tolerance (as `phevlife sweep --bounds`). */
#define PHEV_STUDY_BOUNDS_SCAN 16
#define PHEV_STUDY_BOUNDS_TOL 1e-3

phev_exec_outcome phev_study_exec(phev_store *s, const store_study_claim *c,
                                  const phev_exec_control *ctl);

/* The first day of sweep cell `index` with its profile, as a day of `phevlife run --profile`,
 * recomputed from the sweep's frozen snapshot and spec texts (deterministic: the day the cell
 * was computed from). NULL with err set on bad input. */
json_t *phev_study_cell_day(const char *snapshot, const char *spec, long index, phev_error *err);

#endif
