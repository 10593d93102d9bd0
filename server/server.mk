# The service (issue 5): `phevlife serve`. Include this from the Makefile right after the line
# that defines HDRS (before REL_OBJ and SAN_OBJ are computed from LIB_SRC):
#
#     include server/server.mk
#
# It adds server/*.c to the library objects of every binary (cli/main.c dispatches "serve" to
# phev_cmd_serve), the server's headers to the dependencies, -Iserver, and the libraries the
# service links: libmicrohttpd, SQLite and OpenSSL's libcrypto (SHA-256, CSPRNG, constant-time
# comparison). Targets:
#   make api-test    the API tests (Node's test runner) against the sanitizer build
#   make api-bench   the service figures (tests/api/bench.sh, needs wrk and curl) and the time
#                    from SIGTERM to exit and from cancel to cancelled per job kind
#                    (tests/api/bench_exit.mjs)
SERVER_SRC := $(sort $(wildcard server/*.c))
LIB_SRC += $(SERVER_SRC)
HDRS += $(wildcard server/*.h)
CFLAGS_REL += -Iserver
CFLAGS_SAN += -Iserver
LIBS += -lmicrohttpd -lsqlite3 -lcrypto

.PHONY: api-test api-bench

api-test: build/san/phevlife
	@PHEVLIFE_BIN=build/san/phevlife node --test tests/api/

api-bench: build/phevlife
	@PHEVLIFE_BIN=build/phevlife sh tests/api/bench.sh
	@echo "stopping and cancelling while a job computes (issue 15), 2 workers:"
	@PHEVLIFE_BIN=build/phevlife node tests/api/bench_exit.mjs
