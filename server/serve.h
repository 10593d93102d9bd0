/* `phevlife serve`: the REST service (issue 5). Opens (or creates) the database, applies the
 * migrations, puts runs interrupted by a crash back in the queue, makes the tokens of a new
 * database (team "default" in default.token, the admin token in admin.token, both next to the
 * database, mode 0600), starts the workers and the HTTP daemon, prints the dashboard URL with
 * #token=..., and runs until SIGINT or SIGTERM, when running runs are checkpointed to resume at
 * the next start. Exit status: 0 after a clean stop, 1 if it cannot start, 2 on bad options.
 *
 * Options: --port N (8080; 0 picks a free port), --bind ADDR (127.0.0.1), --db PATH
 * (var/phevlife.db), --workers N (the number of cores), --admin-token-file PATH, --max-body BYTES
 * (8 MiB; K and M suffixes), --max-queued N (queued runs per team, 100), --http-threads N,
 * --dp-threads-max N (optimiser threads a run may ask for; the number of cores), --root DIR (where
 * migrations/, static/ and server/openapi.json are: the current directory if it has migrations/,
 * else the directory above the executable's), --quiet. */
#ifndef PHEV_SERVE_H
#define PHEV_SERVE_H

int phev_cmd_serve(int argc, char **argv);

#endif
