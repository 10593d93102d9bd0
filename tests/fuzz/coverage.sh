#!/bin/sh
# Replays each harness's corpus through its coverage build (tests/fuzz/fuzz.mk, fuzz-coverage)
# and prints the line coverage of the project's files it reaches: one line per harness (the
# files of core/, api/, cli/ and server/ it executes at least once), then the union over all.
set -eu
out=build/fuzz/cov
rm -f "$out"/*.profraw "$out"/*.profdata
objects=""
for h in "$@"; do
    corpus=build/fuzz/corpus/$h
    [ -d "$corpus" ] || corpus=""
    LLVM_PROFILE_FILE="$out/$h.profraw" "$out/fuzz_$h" -runs=0 $corpus tests/fuzz/corpus/"$h" \
        >"$out/$h.log" 2>&1 || { echo "coverage: $h failed (see $out/$h.log)" >&2; exit 1; }
    "$LLVM_PROFDATA" merge -sparse "$out/$h.profraw" -o "$out/$h.profdata"
    line=$("$LLVM_COV" report "$out/fuzz_$h" -instr-profile="$out/$h.profdata" \
        -ignore-filename-regex='tests/|/usr/' 2>/dev/null | awk '/^TOTAL/ {print $8, $9, $10}')
    echo "coverage $h: lines, missed, line coverage: $line"
    objects="$objects -object $out/fuzz_$h"
done
"$LLVM_PROFDATA" merge -sparse "$out"/*.profraw -o "$out/all.profdata"
first=$(echo "$objects" | awk '{print $2}')
rest=$(echo "$objects" | cut -d' ' -f4-)
"$LLVM_COV" report "$first" $rest -instr-profile="$out/all.profdata" \
    -ignore-filename-regex='tests/|/usr/' | awk 'NR <= 2 || /^(api|server|cli)\// || /^TOTAL/'
