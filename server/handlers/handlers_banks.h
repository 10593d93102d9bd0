/* Markov drive-cycle banks (model.md section 12). POST /banks takes the parameters of
 * `phevlife bank` ({name, seed_cycle, count, target_km, seed, speed_bin_kmh, accel_bin_ms2,
 * max_attempts, tolerances}), checks them at once (422 before any work) and queues the
 * generation on a worker (202; status queued, running, done, failed or cancelled like a run;
 * `stalled` while its worker cannot write). Banks count against --max-queued (per team) and are
 * taken fairly with the runs. Listing and
 * reading show the built-in presets too; a done bank shows its statistics against the seed, and
 * any of its cycles can be fetched as JSON or CSV. */
#ifndef PHEV_HANDLERS_BANKS_H
#define PHEV_HANDLERS_BANKS_H

#include "http.h"

void phev_h_bank_create(phev_request *rq, phev_response *rs);
void phev_h_bank_list(phev_request *rq, phev_response *rs);
void phev_h_bank_get(phev_request *rq, phev_response *rs);
void phev_h_bank_delete(phev_request *rq, phev_response *rs);
void phev_h_bank_cycle(phev_request *rq, phev_response *rs);
/* A queued bank is cancelled at once; a running one stops before its next cycle attempt. */
void phev_h_bank_cancel(phev_request *rq, phev_response *rs);

#endif
