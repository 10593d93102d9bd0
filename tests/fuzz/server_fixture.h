/* The service as the fuzz harnesses see it (issue 15): a server context with its defaults, no
 * workers (a NULL queue), and a real store in a temporary directory holding one team and one of
 * each kind of resource, computed by the same worker code the service runs. Requests go through
 * phev_http_answer: the framing checks, routing, authentication, UTF-8 and content checks, the
 * handlers and their readers, and the store, exactly as for a request off the network.
 *
 * In a request text the placeholders {run}, {bank}, {sweep}, {study}, {veh}, {prc} and {cyc}
 * stand for the ids of those resources (random per process), {token} and {admin} for the team
 * and admin tokens. */
#ifndef PHEV_FUZZ_SERVER_FIXTURE_H
#define PHEV_FUZZ_SERVER_FIXTURE_H

#include <stddef.h>

#include "http.h"

/* Once per process: the store and the resources. Aborts on failure (a harness bug). */
void fuzz_server_init(void);
/* The server context (cfg as `phevlife serve` defaults, queue NULL). */
phev_server *fuzz_server(void);
/* Replaces the placeholders of text[0..n) into a NUL-terminated malloc'd string. */
char *fuzz_expand(const char *text, size_t n, size_t *out_len);
/* The database grows with every accepted body: it is put back as it was made every this many
 * requests, and at once after a request that deleted, cancelled or changed a resource (2xx to
 * DELETE, PATCH or .../cancel), so that every input finds the same resources. */
#define FUZZ_STORE_RESET_EVERY 4000
/* Counts a request, and puts the store back when it is time. */
void fuzz_server_tick(void);

/* One request: method, path (decoded), NUL-terminated key/value pairs of query arguments and
 * headers, and the body. The response is checked (a status, a problem document whose members
 * are all there) and freed; returns its status. */
int fuzz_request(const char *method, const char *path, const char *const *args,
                 const char *const *headers, const char *body, size_t body_len);

#endif
