# phevlife build. `make` builds build/phevlife; `make test` installs what is missing, builds with
# ASan+UBSan and runs every test; `make bench` prints the benchmark figures; `make run` runs the
# main job; `make reproduce` regenerates docs/validation.md; `make format` formats the sources.
CC ?= cc
.DEFAULT_GOAL := all
CSTD := -std=c11 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE -Icore -Iapi -Icli -Islurm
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
FORMATTED := $(filter-out core/cycle_data.c,$(CORE_SRC)) $(API_SRC) $(SLURM_SRC) $(CLI_SRC) $(UNIT_SRC) $(HDRS) \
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
	@$(CC) $(CFLAGS_REL) -c $< -o $@

build/san/%.o: %.c $(HDRS)
	@mkdir -p $(dir $@)
	@echo "CC (asan) $<"
	@$(CC) $(CFLAGS_SAN) -c $< -o $@

build/phevlife: $(REL_OBJ) build/rel/cli/main.o
	@echo "LD $@"
	@$(CC) $(CFLAGS_REL) $^ -o $@ $(LIBS)

build/san/phevlife: $(SAN_OBJ) build/san/cli/main.o
	@echo "LD $@"
	@$(CC) $(CFLAGS_SAN) $^ -o $@ $(LIBS)

build/san/tests/%: tests/unit/%.c $(SAN_OBJ) $(HDRS)
	@mkdir -p $(dir $@)
	@echo "LD $@"
	@$(CC) $(CFLAGS_SAN) $< $(SAN_OBJ) -o $@ $(LIBS) -lcmocka

build/bench: tests/bench/bench.c $(REL_OBJ) $(HDRS)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_REL) $< $(REL_OBJ) -o $@ $(LIBS)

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
	@$(CC) $(CFLAGS_SAN) $< $(SAN_OBJ) -o $@ $(LIBS) -lcmocka

slurm-test: build/san/phevlife build/san/tests/slurm_watch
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
