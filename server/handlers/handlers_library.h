/* A team's library of inputs: vehicles and price sets (bodies in the JSON schema of the CLI
 * files, docs/json-formats.md) and uploaded drive cycles (JSON {name, speed_kmh} at 1 Hz, or
 * text/csv with `time_s,speed_kmh`, named by ?name=). Each is stored resolved (a vehicle with
 * "base" is stored complete), listed newest first, and may be deleted unless a queued or running
 * run was made from it (409). Built-in cycles are listed and read like uploaded ones. */
#ifndef PHEV_HANDLERS_LIBRARY_H
#define PHEV_HANDLERS_LIBRARY_H

#include "http.h"

void phev_h_vehicle_create(phev_request *rq, phev_response *rs);
void phev_h_vehicle_list(phev_request *rq, phev_response *rs);
void phev_h_vehicle_get(phev_request *rq, phev_response *rs);
void phev_h_vehicle_delete(phev_request *rq, phev_response *rs);

void phev_h_prices_create(phev_request *rq, phev_response *rs);
void phev_h_prices_list(phev_request *rq, phev_response *rs);
void phev_h_prices_get(phev_request *rq, phev_response *rs);
void phev_h_prices_delete(phev_request *rq, phev_response *rs);

void phev_h_cycle_create(phev_request *rq, phev_response *rs);
void phev_h_cycle_list(phev_request *rq, phev_response *rs);
void phev_h_cycle_get(phev_request *rq, phev_response *rs);
void phev_h_cycle_delete(phev_request *rq, phev_response *rs);

#endif
