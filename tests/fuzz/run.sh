#!/bin/sh
# Runs the libFuzzer harnesses (tests/fuzz/fuzz.mk).
#   run.sh replay NAME...   replay tests/fuzz/corpus/NAME, then fuzz FUZZ_SECONDS into a scratch
#                           corpus (what make test does: a regression catches at once), one
#                           harness after the other
#   run.sh long NAME...     fuzz FUZZ_SECONDS (or FUZZ_RUNS executions, whichever comes first)
#                           each into build/fuzz/corpus/NAME, seeded from tests/fuzz/corpus/NAME,
#                           niced (FUZZ_NICE), FUZZ_PARALLEL harnesses at once (default 1; a
#                           campaign gives each core one); crashes in build/fuzz/artifacts; the
#                           stats of each run in build/fuzz/NAME.log
# Exits non-zero if any harness finds a crash, a leak or a time-out (every harness runs).
set -u
mode=$1
shift
secs=${FUZZ_SECONDS:-3}
nice_level=${FUZZ_NICE:-0}
mkdir -p build/fuzz/artifacts

# One harness; 0, or 1 after printing what it found.
run_one() {
    h=$1
    seeds=tests/fuzz/corpus/$h
    [ -d "$seeds" ] || { echo "fuzz: no seed corpus $seeds" >&2; return 1; }
    if [ "$mode" = replay ]; then
        work=$(mktemp -d)
        # a replay's statistics stay apart from a long run's (make test may run during make fuzz)
        mkdir -p build/fuzz/replay
        log=build/fuzz/replay/$h.log
    else
        work=build/fuzz/corpus/$h
        log=build/fuzz/$h.log
    fi
    mkdir -p "$work"
    # -timeout: one input may take at most this long, wall clock (a hang is a finding too; the
    # first use of the preset bank generates it, seconds under the sanitizers on a busy machine);
    # -rss_limit_mb: a runaway allocation is one as well
    # FUZZ_RUNS: stop after that many executions instead (whichever comes first)
    runs=${FUZZ_RUNS:+-runs=$FUZZ_RUNS}
    nice -n "$nice_level" build/fuzz/fuzz_"$h" -max_total_time="$secs" $runs -timeout=60 \
        -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix=build/fuzz/artifacts/"$h"- \
        "$work" "$seeds" >"$log" 2>&1
    rc=$?
    [ "$mode" = replay ] && rm -rf "$work"
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
    cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1)
    ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1)
    if [ $rc -ne 0 ]; then
        echo "FAIL - fuzz $h (exit $rc; $log):"
        grep -E 'ERROR|SUMMARY|Test unit written|fuzz fixture' "$log" | head -8 | sed 's/^/    /'
        return 1
    fi
    echo "ok - fuzz $h: ${execs:-0} executions, $cov, $ft"
}

case $mode in
replay)
    status=0
    for h in "$@"; do run_one "$h" || status=1; done
    exit $status
    ;;
long)
    # each harness in a run.sh of its own, so that FUZZ_PARALLEL of them share the cores
    printf '%s\n' "$@" | xargs -P "${FUZZ_PARALLEL:-1}" -n 1 sh "$0" one || exit 1
    ;;
one)
    mode=long
    run_one "$1"
    ;;
*)
    echo "usage: run.sh replay|long NAME..." >&2
    exit 2
    ;;
esac
