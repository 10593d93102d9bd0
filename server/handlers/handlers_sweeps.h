/* Sweeps and preemptive-replacement studies (issue 7): queue (202 + Location, validated with
 * 422 and a JSON pointer before any work, limits of core/sweep.h), list (pages, as every list),
 * read (status, items done, progress, the spec, the base run), a sweep's cells (the fields of
 * `phevlife sweep --out`), one cell with its day's profile (recomputed: nothing per cell is
 * kept beyond its numbers) and ratio bounds (409 until computed), a study's rows, cancel,
 * delete. Bodies: api/sweep_json.h. Another team's sweep or study answers 404. */
#ifndef PHEV_HANDLERS_SWEEPS_H
#define PHEV_HANDLERS_SWEEPS_H

#include "http.h"

void phev_h_sweep_create(phev_request *rq, phev_response *rs);
void phev_h_sweep_list(phev_request *rq, phev_response *rs);
void phev_h_sweep_get(phev_request *rq, phev_response *rs);
void phev_h_sweep_cells(phev_request *rq, phev_response *rs);
void phev_h_sweep_cell(phev_request *rq, phev_response *rs);
void phev_h_sweep_bounds(phev_request *rq, phev_response *rs);
void phev_h_sweep_cancel(phev_request *rq, phev_response *rs);
void phev_h_sweep_delete(phev_request *rq, phev_response *rs);

void phev_h_replace_create(phev_request *rq, phev_response *rs);
void phev_h_replace_list(phev_request *rq, phev_response *rs);
void phev_h_replace_get(phev_request *rq, phev_response *rs);
void phev_h_replace_cancel(phev_request *rq, phev_response *rs);
void phev_h_replace_delete(phev_request *rq, phev_response *rs);

#endif
