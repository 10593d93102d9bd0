/* Computing one claimed run on a worker thread: decode its frozen snapshot, continue from its
 * stored carry state (phev_run_restore), and compute day after day with phev_run_next,
 * committing the days in batches together with the carry state and the summary sums, in one
 * transaction each (store_commit_batch). A batch closes every PHEV_EXEC_BATCH_DAYS days or
 * PHEV_EXEC_BATCH_S seconds, at the end of the run, and when the run is cancelled (checked after
 * every day) or the server stops (the run goes back to the queue and resumes at the next start).
 * Per-stage profiles are kept for the first day, every 100th, the last and the run's
 * profile_days. Failing writes are retried as exec.h says. */
#ifndef PHEV_RUN_EXEC_H
#define PHEV_RUN_EXEC_H

#include "exec.h"

#define PHEV_EXEC_BATCH_DAYS 500

phev_exec_outcome phev_run_exec(phev_store *s, const store_claim *c, const phev_exec_control *ctl);

#endif
