/* Endpoints about the service itself: health, metrics, the OpenAPI document, the built-in
 * presets, and the static files of the dashboard (static/ served at /). */
#ifndef PHEV_HANDLERS_SYSTEM_H
#define PHEV_HANDLERS_SYSTEM_H

#include "http.h"

void phev_h_healthz(phev_request *rq, phev_response *rs);
void phev_h_metrics(phev_request *rq, phev_response *rs);
void phev_h_openapi(phev_request *rq, phev_response *rs);
void phev_h_presets(phev_request *rq, phev_response *rs);
/* Any method on a path under /api/ that is no endpoint: 404. */
void phev_h_no_endpoint(phev_request *rq, phev_response *rs);
/* GET/HEAD of a file under the static directory; "/" is index.html. Content type by extension,
 * ETag and Last-Modified, 304 on If-None-Match, revalidated every time (no-cache); an embedded
 * text file goes in its gzip form (built with the binary) to a client whose Accept-Encoding
 * takes gzip (Content-Encoding: gzip, Vary: Accept-Encoding, an ETag of its own). */
void phev_h_static(phev_request *rq, phev_response *rs);

#endif
