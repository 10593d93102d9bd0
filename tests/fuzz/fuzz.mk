# libFuzzer harnesses (issue 15), included from the Makefile after server/server.mk. Every parser
# of outside input has one (tests/fuzz/README.md): the bodies of the endpoints and whole requests
# through the service's own request path, vehicle and price JSON, cycles (CSV and JSON), bank
# files and the CLI's option values. Built with clang and -fsanitize=fuzzer,address,undefined.
#   make fuzz        each harness for FUZZ_SECONDS (default 60; or FUZZ_RUNS executions, if
#                    sooner), FUZZ_PARALLEL at once (default 1; 2 on two cores), niced;
#                    FUZZ_ONLY="cycle request" for some;
#                    the corpus grows in build/fuzz/corpus, crashes land in build/fuzz/artifacts
#   make fuzz-test   (part of make test) each harness replays tests/fuzz/corpus/NAME (the
#                    seeds, every crash found, minimised, and the latest campaign's merged
#                    corpus) and fuzzes FUZZ_TEST_SECONDS more
FUZZ_CC ?= $(shell command -v clang-14 || command -v clang)
FUZZ_SECONDS ?= 60
FUZZ_RUNS ?=
FUZZ_TEST_SECONDS ?= 3
FUZZ_JOBS_NICE ?= 19
FUZZ_PARALLEL ?= 1
FUZZ_HARNESSES := body_runs body_sweeps body_replace body_banks body_library request \
	vehicle_json cycle bank_json cli_options
FUZZ_SAN := -fsanitize=address,undefined -fno-sanitize-recover=undefined
FUZZ_CFLAGS := $(CSTD) $(INC_ALL) -Itests/fuzz $(WARN) -Wno-unused-function -O1 -g \
	-fno-omit-frame-pointer -fno-math-errno -pthread $(FUZZ_SAN) -DFUZZ_ROOT='"$(CURDIR)"'
FUZZ_OBJ := $(patsubst %.c,build/fuzz/obj/%.o,$(LIB_SRC))
# the CLI harness compiles these files itself, to reach their static parsers
FUZZ_CLI_OWN := build/fuzz/obj/cli/bank_cmd.o build/fuzz/obj/cli/sweep_cmd.o \
	build/fuzz/obj/server/serve.o
FUZZ_BIN := $(patsubst %,build/fuzz/fuzz_%,$(FUZZ_HARNESSES))
FUZZ_FIXTURE := build/fuzz/obj/tests/fuzz/server_fixture.o
# binaries are linked under a temporary name and renamed: a harness may be running (make fuzz
# while make test rebuilds), and an executable in use cannot be written over
FORMATTED += $(wildcard tests/fuzz/*.c tests/fuzz/*.h)

.PHONY: fuzz fuzz-build fuzz-test

build/fuzz/obj/%.o: %.c $(HDRS) $(wildcard tests/fuzz/*.h)
	@mkdir -p $(dir $@)
	@echo "CC (fuzz) $<"
	@$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer-no-link -c $< -o $@

build/fuzz/fuzz_body_%: tests/fuzz/fuzz_body.c $(FUZZ_OBJ) $(FUZZ_FIXTURE)
	@echo "LD $@"
	@$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer \
		-DENDPOINT=ENDPOINT_$(shell echo $* | tr a-z A-Z) $< $(FUZZ_FIXTURE) $(FUZZ_OBJ) \
		-o $@.tmp $(LIBS) && mv $@.tmp $@

build/fuzz/fuzz_request: tests/fuzz/fuzz_request.c $(FUZZ_OBJ) $(FUZZ_FIXTURE)
	@echo "LD $@"
	@$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer $< $(FUZZ_FIXTURE) $(FUZZ_OBJ) -o $@.tmp $(LIBS) && mv $@.tmp $@

build/fuzz/fuzz_cli_options: tests/fuzz/fuzz_cli_options.c cli/bank_cmd.c cli/sweep_cmd.c \
		server/serve.c $(FUZZ_OBJ)
	@echo "LD $@"
	@$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer $< $(filter-out $(FUZZ_CLI_OWN),$(FUZZ_OBJ)) \
		-o $@.tmp $(LIBS) && mv $@.tmp $@

build/fuzz/fuzz_%: tests/fuzz/fuzz_%.c $(FUZZ_OBJ)
	@echo "LD $@"
	@$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer $< $(FUZZ_OBJ) -o $@.tmp $(LIBS) && mv $@.tmp $@

fuzz-build: $(FUZZ_BIN)

FUZZ_ONLY ?= $(FUZZ_HARNESSES)

fuzz: deps fuzz-build
	@FUZZ_SECONDS=$(FUZZ_SECONDS) FUZZ_RUNS=$(FUZZ_RUNS) FUZZ_NICE=$(FUZZ_JOBS_NICE) \
		FUZZ_PARALLEL=$(FUZZ_PARALLEL) sh tests/fuzz/run.sh long $(FUZZ_ONLY)

fuzz-test: fuzz-build
	@FUZZ_SECONDS=$(FUZZ_TEST_SECONDS) FUZZ_NICE=0 sh tests/fuzz/run.sh replay $(FUZZ_HARNESSES)

# Line coverage of the corpus (the grown one in build/fuzz/corpus and the seeds): each harness
# rebuilt with clang's source-based coverage, its corpus replayed once, and llvm-cov's report of
# the files it reaches.   make fuzz-coverage   (after make fuzz)
FUZZ_COV_CFLAGS := $(CSTD) $(INC_ALL) -Itests/fuzz -O0 -g -pthread -fprofile-instr-generate \
	-fcoverage-mapping -DFUZZ_ROOT='"$(CURDIR)"'
FUZZ_COV_OBJ := $(patsubst %.c,build/fuzz/cov/obj/%.o,$(LIB_SRC))
LLVM_PROFDATA ?= $(shell command -v llvm-profdata-14 || command -v llvm-profdata)
LLVM_COV ?= $(shell command -v llvm-cov-14 || command -v llvm-cov)

build/fuzz/cov/obj/%.o: %.c $(HDRS)
	@mkdir -p $(dir $@)
	@$(FUZZ_CC) $(FUZZ_COV_CFLAGS) -c $< -o $@

build/fuzz/cov/fuzz_body_%: tests/fuzz/fuzz_body.c tests/fuzz/server_fixture.c $(FUZZ_COV_OBJ)
	@mkdir -p $(dir $@)
	@$(FUZZ_CC) $(FUZZ_COV_CFLAGS) -fsanitize=fuzzer -DENDPOINT=ENDPOINT_$(shell echo $* | tr a-z A-Z) \
		$< tests/fuzz/server_fixture.c $(FUZZ_COV_OBJ) -o $@.tmp $(LIBS) && mv $@.tmp $@

build/fuzz/cov/fuzz_request: tests/fuzz/fuzz_request.c tests/fuzz/server_fixture.c $(FUZZ_COV_OBJ)
	@mkdir -p $(dir $@)
	@$(FUZZ_CC) $(FUZZ_COV_CFLAGS) -fsanitize=fuzzer $< tests/fuzz/server_fixture.c $(FUZZ_COV_OBJ) \
		-o $@.tmp $(LIBS) && mv $@.tmp $@

build/fuzz/cov/fuzz_cli_options: tests/fuzz/fuzz_cli_options.c $(FUZZ_COV_OBJ)
	@mkdir -p $(dir $@)
	@$(FUZZ_CC) $(FUZZ_COV_CFLAGS) -fsanitize=fuzzer $< \
		$(filter-out $(subst build/fuzz/obj,build/fuzz/cov/obj,$(FUZZ_CLI_OWN)),$(FUZZ_COV_OBJ)) \
		-o $@.tmp $(LIBS) && mv $@.tmp $@

build/fuzz/cov/fuzz_%: tests/fuzz/fuzz_%.c $(FUZZ_COV_OBJ)
	@mkdir -p $(dir $@)
	@$(FUZZ_CC) $(FUZZ_COV_CFLAGS) -fsanitize=fuzzer $< $(FUZZ_COV_OBJ) -o $@.tmp $(LIBS) && mv $@.tmp $@

.PHONY: fuzz-coverage
fuzz-coverage: $(patsubst %,build/fuzz/cov/fuzz_%,$(FUZZ_HARNESSES))
	@LLVM_PROFDATA=$(LLVM_PROFDATA) LLVM_COV=$(LLVM_COV) sh tests/fuzz/coverage.sh $(FUZZ_HARNESSES)
