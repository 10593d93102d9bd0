# The service (issue 5): `phevlife serve`. Include this from the Makefile right after the line
# that defines HDRS (before REL_OBJ and SAN_OBJ are computed from LIB_SRC):
#
#     include server/server.mk
#
# It adds server/*.c and its rooms (http/: daemon, routing, auth, replies; jobs/: queue and
# executors; store/: SQLite; handlers/: one file per resource) to the library objects of every
# binary (cli/main.c dispatches "serve" to phev_cmd_serve), the server's headers to the
# dependencies, the rooms' include paths (SERVER_INC, used by the Makefile's INC_server), the
# embedded data files (build/gen/embedded.c, made by tools/embed.c), and the libraries the
# service links: libmicrohttpd, SQLite and OpenSSL's libcrypto (SHA-256, CSPRNG, constant-time
# comparison). Targets:
#   make api-test    the API tests (Node's test runner) against the sanitizer build
#   make api-bench   the service figures (tests/api/bench.sh, needs wrk and curl) and the time
#                    from SIGTERM to exit and from cancel to cancelled per job kind
#                    (tests/api/bench_exit.mjs)
SERVER_DIRS := server server/http server/jobs server/store server/handlers
SERVER_SRC := $(sort $(foreach d,$(SERVER_DIRS),$(wildcard $(d)/*.c)))
SERVER_INC := $(addprefix -I,$(SERVER_DIRS))
LIB_SRC += $(SERVER_SRC) build/gen/embedded.c
HDRS += $(foreach d,$(SERVER_DIRS),$(wildcard $(d)/*.h))
LIBS += -lmicrohttpd -lsqlite3 -lcrypto

# The data files `phevlife serve` needs, embedded in the binary (server/embedded.h): it reads no
# file of the source tree at run time (--root DIR reads a tree's instead, for development).
EMBED_FILES := $(sort $(wildcard migrations/*.sql)) server/openapi.json \
	$(sort $(shell find static -type f ! -name '.*'))

build/tools/embed: tools/embed.c
	@mkdir -p $(dir $@)
	@$(CC) -std=c11 -O1 $(WARN) $< -o $@ -lz

build/gen/embedded.c: build/tools/embed $(EMBED_FILES)
	@mkdir -p $(dir $@)
	@echo "EMBED $(words $(EMBED_FILES)) files"
	@build/tools/embed $@ $(EMBED_FILES)

.PHONY: api-test api-bench

api-test: build/san/phevlife
	@PHEVLIFE_BIN=build/san/phevlife node --test tests/api/

api-bench: build/phevlife
	@PHEVLIFE_BIN=build/phevlife sh tests/api/bench.sh
	@echo "stopping and cancelling while a job computes (issue 15), 2 workers:"
	@PHEVLIFE_BIN=build/phevlife node tests/api/bench_exit.mjs
