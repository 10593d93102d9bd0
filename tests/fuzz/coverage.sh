#!/bin/sh
# Replays each harness's corpus (the grown one in build/fuzz/corpus and the seeds) through its
# coverage build (tests/fuzz/fuzz.mk, make fuzz-coverage) and prints, per harness, the line
# coverage of the files it is there to exercise, then of the API and server files over the
# service harnesses together.
set -eu
out=build/fuzz/cov
rm -f "$out"/*.profraw "$out"/*.profdata
targets() {
    case $1 in
    body_* | request) echo api/*.c server/http/http.c server/http/routes.c server/handlers/*.c \
        server/http/utf8.c server/store/ids.c ;;
    vehicle_json) echo api/vehicle_json.c ;;
    cycle) echo core/cycle.c api/cycle_json.c ;;
    bank_json) echo api/bank_json.c core/bank.c core/markov.c ;;
    cli_options) echo cli/options.c cli/sweep_cmd.c cli/bank_cmd.c server/serve.c ;;
    esac
}
service=""
for h in "$@"; do
    corpus=build/fuzz/corpus/$h
    [ -d "$corpus" ] || corpus=""
    LLVM_PROFILE_FILE="$out/$h.profraw" "$out/fuzz_$h" -runs=0 $corpus tests/fuzz/corpus/"$h" \
        >"$out/$h.log" 2>&1 || { echo "coverage: $h failed (see $out/$h.log)" >&2; exit 1; }
    "$LLVM_PROFDATA" merge -sparse "$out/$h.profraw" -o "$out/$h.profdata"
    line=$("$LLVM_COV" report "$out/fuzz_$h" -instr-profile="$out/$h.profdata" $(targets "$h") |
        awk '/^TOTAL/ {print $8 " lines, " $9 " missed: " $10 " of lines, " $4 " of regions"}')
    echo "coverage $h ($(targets "$h" | wc -w) files): $line"
    case $h in body_* | request) service="$service $h" ;; esac
done
if [ -n "$service" ]; then
    profiles=""
    for h in $service; do profiles="$profiles $out/$h.profraw"; done
    "$LLVM_PROFDATA" merge -sparse $profiles -o "$out/service.profdata"
    first=$(echo $service | awk '{print $1}')
    echo "the service harnesses together, per file (lines, missed, cover):"
    "$LLVM_COV" report "$out/fuzz_$first" -instr-profile="$out/service.profdata" \
        $(targets request) | awk 'NR > 2 && NF > 9 {printf "  %-28s %6s %6s %8s\n", $1, $8, $9, $10}'
fi
