#!/bin/sh
# Runs the libFuzzer harnesses (tests/fuzz/fuzz.mk), one after the other.
#   run.sh replay NAME...   replay tests/fuzz/corpus/NAME, then fuzz FUZZ_SECONDS into a scratch
#                           corpus (what make test does: a regression catches at once)
#   run.sh long NAME...     fuzz FUZZ_SECONDS (or FUZZ_RUNS executions, whichever comes first)
#                           each into build/fuzz/corpus/NAME, seeded from tests/fuzz/corpus/NAME,
#                           niced (FUZZ_NICE); crashes in build/fuzz/artifacts; the stats of each
#                           run in build/fuzz/NAME.log
# Exits non-zero at the first harness that finds a crash, a leak or a time-out.
set -u
mode=$1
shift
secs=${FUZZ_SECONDS:-3}
nice_level=${FUZZ_NICE:-0}
mkdir -p build/fuzz/artifacts
status=0
for h in "$@"; do
    seeds=tests/fuzz/corpus/$h
    [ -d "$seeds" ] || { echo "fuzz: no seed corpus $seeds" >&2; exit 1; }
    if [ "$mode" = long ]; then
        work=build/fuzz/corpus/$h
    else
        work=$(mktemp -d)
    fi
    mkdir -p "$work"
    # the long run's statistics stay apart from a replay's (make test may run during make fuzz)
    if [ "$mode" = long ]; then log=build/fuzz/$h.log; else mkdir -p build/fuzz/replay; log=build/fuzz/replay/$h.log; fi
    # -timeout: one input may take at most this long, wall clock (a hang is a finding too; the
    # first use of the preset bank generates it, seconds under the sanitizers on a busy machine);
    # -rss_limit_mb: a runaway allocation is one as well
    # FUZZ_RUNS: stop after that many executions instead (whichever comes first)
    runs=${FUZZ_RUNS:+-runs=$FUZZ_RUNS}
    nice -n "$nice_level" build/fuzz/fuzz_"$h" -max_total_time="$secs" $runs -timeout=60 \
        -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix=build/fuzz/artifacts/"$h"- \
        "$work" "$seeds" >"$log" 2>&1
    rc=$?
    [ "$mode" = long ] || rm -rf "$work"
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
    cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1)
    ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1)
    if [ $rc -ne 0 ]; then
        echo "FAIL - fuzz $h (exit $rc; $log):"
        grep -E 'ERROR|SUMMARY|Test unit written|fuzz fixture' "$log" | head -8 | sed 's/^/    /'
        status=1
    else
        echo "ok - fuzz $h: ${execs:-0} executions, $cov, $ft"
    fi
done
exit $status
