# phevlife build. `make` builds build/phevlife; `make test` installs what is missing, builds with
# ASan+UBSan and runs every test; `make bench` prints the benchmark figures; `make run` runs the
# main job; `make reproduce` regenerates docs/validation.md; `make format` formats the sources.
CC ?= cc
.DEFAULT_GOAL := all
CSTD := -std=c11 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE
WARN := -Wall -Wextra -Werror
OPT ?= -O2 -g
CFLAGS_REL := $(CSTD) $(WARN) $(OPT) -fno-math-errno -ffp-contract=off -pthread
CFLAGS_SAN := $(CSTD) $(WARN) -O1 -g -fno-math-errno -ffp-contract=off -fno-omit-frame-pointer -fsanitize=address,undefined \
	-fno-sanitize-recover=all -pthread
LIBS := -ljansson -lm -pthread

CORE_SRC := $(sort $(wildcard core/*.c))
API_SRC := $(sort $(wildcard api/*.c))
CLI_SRC := $(sort $(wildcard cli/*.c))
SLURM_SRC := $(sort $(wildcard slurm/*.c))
LIB_SRC := $(CORE_SRC) $(API_SRC) $(SLURM_SRC) $(filter-out cli/main.c,$(CLI_SRC))
UNIT_SRC := $(sort $(wildcard tests/unit/test_*.c))
HDRS := $(wildcard core/*.h api/*.h cli/*.h slurm/*.h tests/unit/*.h)
include server/server.mk

# The layers, cli -> server -> slurm -> api -> core (the server hands studies to Slurm through
# slurm/, which knows nothing of HTTP or SQL), enforced by what each
# may include: a file is compiled with its own layer's folders and those below only, so that
# core/ cannot include a header of api/ or server/ at all (`$(call layer_inc,FILE)`).
INC_core := -Icore
INC_api := $(INC_core) -Iapi
INC_slurm := $(INC_api) -Islurm
INC_server := $(INC_slurm) $(SERVER_INC)
INC_cli := $(INC_slurm) $(INC_server) -Icli
INC_build := $(INC_server)
INC_ALL := $(INC_cli)
layer_inc = $(INC_$(firstword $(subst /, ,$(1))))
FORMATTED := $(filter-out core/cycle_data.c,$(CORE_SRC)) $(API_SRC) $(SLURM_SRC) $(CLI_SRC) $(UNIT_SRC) $(HDRS) tools/embed.c \
	$(SERVER_SRC) tests/bench/bench.c tests/slurm/test_watch.c
include tests/fuzz/fuzz.mk

REL_OBJ := $(patsubst %.c,build/rel/%.o,$(LIB_SRC))
SAN_OBJ := $(patsubst %.c,build/san/%.o,$(LIB_SRC))
UNIT_BIN := $(patsubst tests/unit/%.c,build/san/tests/%,$(UNIT_SRC))

.PHONY: all test unit cli-test openapi-check slurm-test slurm-bench browser-test bench run format deps clean check-format reproduce

all: build/phevlife

build/rel/%.o: %.c $(HDRS)
	@mkdir -p $(dir $@)
	@echo "CC $<"
	@$(CC) $(CFLAGS_REL) $(call layer_inc,$<) -c $< -o $@

build/san/%.o: %.c $(HDRS)
	@mkdir -p $(dir $@)
	@echo "CC (asan) $<"
	@$(CC) $(CFLAGS_SAN) $(call layer_inc,$<) -c $< -o $@

build/phevlife: $(REL_OBJ) build/rel/cli/main.o
	@echo "LD $@"
	@$(CC) $(CFLAGS_REL) $^ -o $@ $(LIBS)

build/san/phevlife: $(SAN_OBJ) build/san/cli/main.o
	@echo "LD $@"
	@$(CC) $(CFLAGS_SAN) $^ -o $@ $(LIBS)

# Unit tests link their layer and those below only: the engine's neither jansson,
# libmicrohttpd nor SQLite; the JSON ones jansson; the Slurm ones no server; the store and
# routing ones and the field table's (it reaches the stored run state) everything.
UNIT_API := test_bank test_vehicle_json
UNIT_SLURM := test_spool
UNIT_SERVER := test_store test_routes test_fields
UNIT_CORE := $(filter-out $(UNIT_API) $(UNIT_SLURM) $(UNIT_SERVER),$(patsubst tests/unit/%.c,%,$(UNIT_SRC)))
san_of = $(patsubst %.c,build/san/%.o,$(1))
SAN_CORE := $(call san_of,$(CORE_SRC))
SAN_API := $(SAN_CORE) $(call san_of,$(API_SRC))
SAN_SLURM := $(SAN_API) $(call san_of,$(SLURM_SRC) $(filter-out cli/main.c,$(CLI_SRC)))
LIBS_CORE := -lm -pthread
LIBS_API := -ljansson $(LIBS_CORE)

$(patsubst %,build/san/tests/%,$(UNIT_CORE)): build/san/tests/%: tests/unit/%.c $(SAN_CORE) $(HDRS)
	@mkdir -p $(dir $@)
	@echo "LD $@"
	@$(CC) $(CFLAGS_SAN) $(INC_core) -Itests/unit $< $(SAN_CORE) -o $@ $(LIBS_CORE) -lcmocka

$(patsubst %,build/san/tests/%,$(UNIT_API)): build/san/tests/%: tests/unit/%.c $(SAN_API) $(HDRS)
	@mkdir -p $(dir $@)
	@echo "LD $@"
	@$(CC) $(CFLAGS_SAN) $(INC_api) -Itests/unit $< $(SAN_API) -o $@ $(LIBS_API) -lcmocka

$(patsubst %,build/san/tests/%,$(UNIT_SLURM)): build/san/tests/%: tests/unit/%.c $(SAN_SLURM) $(HDRS)
	@mkdir -p $(dir $@)
	@echo "LD $@"
	@$(CC) $(CFLAGS_SAN) $(INC_slurm) -Icli -Itests/unit $< $(SAN_SLURM) -o $@ $(LIBS_API) -lcmocka

$(patsubst %,build/san/tests/%,$(UNIT_SERVER)): build/san/tests/%: tests/unit/%.c $(SAN_OBJ) $(HDRS)
	@mkdir -p $(dir $@)
	@echo "LD $@"
	@$(CC) $(CFLAGS_SAN) $(INC_server) -Itests/unit $< $(SAN_OBJ) -o $@ $(LIBS) -lcmocka

build/bench: tests/bench/bench.c $(REL_OBJ) $(HDRS)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_REL) $(INC_ALL) $< $(REL_OBJ) -o $@ $(LIBS)

deps:
	@sh tools/install-deps.sh

test: deps
	@$(MAKE) --no-print-directory check-format unit cli-test openapi-check slurm-test api-test fuzz-test browser-test

unit: $(UNIT_BIN) build/san/phevlife
	@sh tests/run-unit.sh $(UNIT_BIN)

cli-test: build/san/phevlife
	@sh tests/cli/run.sh build/san/phevlife

# A real one-node Slurm cluster (as root; tools/install-deps.sh installs it), torn down after.
build/san/tests/slurm_watch: tests/slurm/test_watch.c $(SAN_OBJ) $(HDRS)
	@mkdir -p $(dir $@)
	@echo "LD $@"
	@$(CC) $(CFLAGS_SAN) $(INC_ALL) $< $(SAN_OBJ) -o $@ $(LIBS) -lcmocka

slurm-test: deps build/san/phevlife build/san/tests/slurm_watch
	@bash tests/slurm/run.sh build/san/phevlife build/san/tests/slurm_watch

# Local against Slurm on this machine's CPUs (docs/slurm.md has the figures); minutes.
slurm-bench: build/phevlife
	@bash tests/slurm/overhead.sh build/phevlife

bench: deps build/bench build/phevlife
	@build/bench
	@$(MAKE) --no-print-directory api-bench slurm-bench

# `make run PORT=8090` when 8080 is taken.
PORT ?= 8080
run: deps build/phevlife
	build/phevlife serve --port $(PORT)

# The thesis's case studies beside its figures, full grids (docs/validation.md, README.md).
reproduce: deps build/phevlife
	build/phevlife reproduce all --write docs/validation.md --write README.md

# Node packages (uPlot, playwright-core) exactly as package-lock.json pins them.
NPM_STAMP := node_modules/.package-lock.json
$(NPM_STAMP): package.json package-lock.json
	npm ci --no-audit --no-fund
	@touch $@

# the API tests validate every answer with Ajv (tests/api/openapi.mjs)
api-test: $(NPM_STAMP)

# The OpenAPI document: generated from the route table (server/gen_openapi.py --check) and valid
# for a third-party validator (tests/api/openapi_lint.mjs: swagger-parser, operationIds, examples).
openapi-check: build/phevlife $(NPM_STAMP)
	@PHEVLIFE_BIN=build/phevlife python3 server/gen_openapi.py --check
	@node tests/api/openapi_lint.mjs

browser-test: build/phevlife $(NPM_STAMP)
	@PHEVLIFE_BIN=build/phevlife node --test tests/browser/

format:
	clang-format -i $(FORMATTED)

check-format:
	@clang-format --dry-run --Werror $(FORMATTED) && echo "format: clean"

clean:
	rm -rf build
