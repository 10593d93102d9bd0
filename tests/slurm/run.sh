#!/usr/bin/env bash
# `make slurm-test`: brings up a one-node Slurm cluster (tests/slurm/cluster.sh), runs the
# command line's Slurm path on it against the local computation (byte for byte), a task killed
# with scancel and resubmitted, an incomplete spool, a task out of attempts, the watcher's C
# interface (test_watch.c) and the service's Slurm executor over its API (server.test.mjs), then
# tears the cluster down, also when a test fails or the run is
# interrupted, and checks that no daemon of it is left.
# Usage: tests/slurm/run.sh path/to/phevlife path/to/test_watch
set -u
BIN=$(realpath "${1:-build/san/phevlife}")
WATCH=$(realpath "${2:-build/san/tests/slurm_watch}")
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/cluster.sh"
WORK=$(mktemp -d /tmp/phevlife-slurm.XXXXXX) || exit 1
chmod 755 "$WORK" # munged wants every directory above its socket world-executable
export ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1 PHEVLIFE_BIN=$BIN
passed=0
failed=0
T0=$(date +%s.%N)
at() { printf '%5.1fs' "$(echo "$(date +%s.%N) - $T0" | bc)"; }
ok() { passed=$((passed + 1)); echo "ok - $1 [$(at)]"; }
fail() { failed=$((failed + 1)); echo "FAIL - $1"; [[ -n ${2:-} ]] && sed 's/^/    /' "$2" | head -20; }

teardown() {
    local status=$?
    if ! cluster_stop >"$WORK/stop.log" 2>&1; then
        fail "the cluster stops and leaves no daemon behind" "$WORK/stop.log"
        status=1
    fi
    [[ -z $(grep -lzxF "PHEVLIFE_SLURM_TEST=$WORK/cluster" /proc/[0-9]*/environ 2>/dev/null) ]] ||
        { echo "FAIL - processes of the cluster are still running"; status=1; }
    rm -rf "$WORK"
    exit $status
}
trap teardown EXIT
trap 'exit 130' INT TERM

# 4 CPUs on this 2-core machine: the tests' short tasks start in fewer scheduling waves (Slurm
# schedules about once a second); the overhead figures of docs/slurm.md use the real 2
PHEVLIFE_SLURM_CPUS=4 cluster_start "$WORK/cluster" >"$WORK/start.log" 2>&1 || { cat "$WORK/start.log"; exit 1; }
echo "ok - one-node cluster up ($(sinfo -h -o '%c CPUs, %T'))"
cd "$WORK" || exit 1

# every Slurm client call bounded: with munge or slurmctld gone they would hang
SQUEUE=$(type -P squeue) SCANCEL=$(type -P scancel) SINFO=$(type -P sinfo)
squeue() { timeout 20 "$SQUEUE" "$@"; }
scancel() { timeout 20 "$SCANCEL" "$@"; }
sinfo() { timeout 20 "$SINFO" "$@"; }
# and every phevlife, whose --wait would otherwise watch a cluster that died
phev() { timeout 300 "$BIN" "$@"; }

same() { # NAME A B [C D]: files equal byte for byte
    local name=$1; shift
    if cmp "$1" "$2" >"$WORK/cmp" 2>&1 && { [[ $# -lt 4 ]] || cmp "$3" "$4" >>"$WORK/cmp" 2>&1; }; then
        ok "$name"
    else
        fail "$name" "$WORK/cmp"
    fi
}

job_of() { sed -n 's/^slurm job \([0-9,]*\):.*/\1/p' "$1" | head -1; }

# --- a small day sweep (cells and bounds): on Slurm equals local, whatever the chunking
DAY="sweep --vehicle lsv-leadacid --cycle nycc --strategies ddp,cdcs --h2 2,10 --battery 200,800
     --grid 0.1,0.12 --dp decision_s=300,soc_points=21,u_points=4 --bounds 50:2000"
phev $DAY --out day.json --csv >day.csv 2>err || fail "local day sweep" err
phev $DAY --slurm --slurm-spool "$WORK/day1" --slurm-chunk 3 --wait --out day1.json --csv \
    >day1.csv 2>err || fail "day sweep --slurm --wait" err
same "day sweep --slurm --wait (2 bounds + 6 tasks of 2-3 cells) = local, JSON and CSV" \
    day.json day1.json day.csv day1.csv
phev $DAY --slurm --slurm-spool "$WORK/day2" >sub2.txt 2>err || fail "day sweep --slurm" err
grep -q "3 array tasks (2 bounds tasks, then 1 task of 16 cells)" sub2.txt &&
    grep -q "collect with: phevlife collect $WORK/day2" sub2.txt &&
    ok "sweep --slurm prints the job, the chunking rule's split and the spool" ||
    fail "sweep --slurm output" sub2.txt
phev collect "$WORK/day2" --wait --out day2.json --csv >day2.csv 2>err || fail "collect --wait" err
same "day sweep --slurm then collect (the rule's chunk) = local, JSON and CSV" \
    day.json day2.json day.csv day2.csv
cp day1/results/task-000003.json before.json
phev task --spool "$WORK/day1" --index 3 2>err || fail "task rerun" err
same "a task rerun rewrites the same bytes" before.json day1/results/task-000003.json

# --- a small lifetime sweep of rule strategies, submitted then collected; one of its tasks
# killed with scancel on the way and resubmitted by `collect --wait`
LIFE="sweep --vehicle lsv-leadacid --cycle udds-lsv --strategies sr,cdcs --h2 2,6 --battery 200,800
      --horizon lifetime"
phev $LIFE --out life.json --csv >life.csv 2>err || fail "local lifetime sweep" err
phev $LIFE --slurm --slurm-spool "$WORK/life2" >sub.txt 2>err || fail "lifetime --slurm" err
grep -q "4 array tasks (4 tasks of 2 cells)" sub.txt &&
    ok "a lifetime sweep on 4 CPUs: 4 tasks (the partition's CPUs, from sinfo) of 2 cells" ||
    fail "lifetime sweep --slurm output" sub.txt
jid=$(job_of sub.txt)
victim=""
for _ in $(seq 300); do # a running task (task k: sr cell k, then cdcs cell k + 4)
    victim=$(squeue -h -r -j "$jid" -t R -o %i | sed -n 's/.*_\([0-3]\)$/\1/p' | head -1)
    [[ -n $victim ]] && break
    sleep 0.1
done
if [[ -n $victim ]]; then
    scancel "${jid}_$victim"
    for _ in $(seq 100); do
        [[ $(squeue -h -r -t all -j "${jid}_$victim" -o %T) == CANCELLED ]] && break
        sleep 0.1
    done
    phev collect "$WORK/life2" --csv >/dev/null 2>err
    rc=$?
    if [[ $rc -eq 2 && $(wc -l <err) -eq 1 ]] && grep -q "incomplete: " err && python3 -c '
import re, sys
listed = re.search(r"have no result: ([0-9,-]+)", open(sys.argv[1]).read()).group(1)
tasks = set()
for part in listed.split(","):
    a, _, b = part.partition("-")
    tasks.update(range(int(a), int(b or a) + 1))
sys.exit(0 if int(sys.argv[2]) in tasks else 1)' err "$victim"; then
        ok "collect of an incomplete spool exits 2 naming the cancelled task $victim"
    else
        echo "    exit $rc" >>err
        fail "collect of an incomplete spool" err
    fi
    phev collect "$WORK/life2" --wait --out life2.json --csv >life2.csv 2>err ||
        fail "collect --wait after scancel" err
    same "a task killed with scancel and resubmitted: results = local, JSON and CSV" \
        life.json life2.json life.csv life2.csv
    python3 -c '
import json, sys
r = json.load(open(sys.argv[1]))
t = int(sys.argv[2])
f = [x for x in r["failures"] if x["task"] == t]
ok = r["resubmissions"] >= 1 and r["tasks"][t]["attempts"] == 2 and f and f[0]["state"] == "CANCELLED" \
    and f[0]["exit_code"] in ("0:15", "0:9") and "CANCELLED" in f[0]["stderr_tail"]
sys.exit(0 if ok else 1)' life2/slurm.json "$victim" &&
        ok "the record keeps the cancelled attempt (state, killed by a signal, stderr tail) and the resubmission" ||
        fail "the record of the resubmission" life2/slurm.json
else
    fail "no task of job $jid ran within 30 s"
fi

# --- a replacement study: its horizon task first, then the thresholds after it (afterok)
RS="replace-study --vehicle lsv-leadacid --cycle udds-lsv --strategy cdcs --thresholds 0.5,0.75,1"
phev $RS --out rs.json >rs.txt 2>err || fail "local replace-study" err
phev $RS --slurm --slurm-spool "$WORK/rs1" --wait --out rs1.json >rs1.txt 2>err ||
    fail "replace-study --slurm --wait" err
same "replace-study --slurm --wait (horizon task, then 3 thresholds) = local, table and JSON" \
    rs.txt rs1.txt rs.json rs1.json
python3 -c '
import json, sys
s = json.load(open(sys.argv[1]))["submissions"]
sys.exit(0 if len(s) == 2 and s[0]["array"] == "0" and s[1]["array"] == "1-3" and s[1]["after"] == s[0]["job_id"] else 1)' \
    rs1/slurm.json && ok "the thresholds' array waits for the horizon task's (afterok)" ||
    fail "replace-study submissions" rs1/slurm.json

# --- a task that cannot write its result: resubmitted once, then the job fails with why
phev $RS --slurm --slurm-spool "$WORK/bad" --slurm-dry-run >/dev/null 2>err || fail "dry run" err
rm -r "$WORK/bad/results" && touch "$WORK/bad/results"
phev collect "$WORK/bad" --wait --slurm-retries 1 >out 2>err
rc=$?
if [[ $rc -eq 1 ]] && grep -q "task 0 (array task [0-9]*_0) ended FAILED, exit code 1:0, after 2 attempts" err &&
    grep -q "Not a directory" err && [[ ! -s out ]]; then
    ok "a task out of attempts fails the job: exit 1 with its state, exit code, note and stderr"
else
    echo "    exit $rc" >>err
    fail "a task out of attempts" err
fi

# --- the watcher's interface, as the server uses it
QUICK="sweep --vehicle lsv-leadacid --cycle udds-lsv --strategies cdcs --h2 2,3,4 --horizon lifetime"
phev $QUICK --slurm --slurm-spool "$WORK/wa" --slurm-dry-run >/dev/null 2>err &&
    phev $LIFE --slurm --slurm-spool "$WORK/wb" --slurm-dry-run >/dev/null 2>>err ||
    fail "dry runs" err
if timeout 300 "$WATCH" "$WORK/wa" "$WORK/wb" >watch.txt 2>&1; then
    ok "watcher: submit, restart, poll to the end, import each task once; cancel empties the queue"
else
    fail "watcher interface" watch.txt
fi

# --- the service's Slurm executor (tests/slurm/server.test.mjs, Node's test runner)
if (cd "$HERE/../.." && timeout 900 node --test --test-reporter=tap tests/slurm/server.test.mjs) \
    >server.tap 2>&1; then
    ok "the service on Slurm: $(sed -n 's/^# pass //p' server.tap) API tests (64-cell sweep = local, scancel, kill -9, cancel/delete, replacement study, 422, a restart without Slurm)"
else
    grep -E "^not ok|error:|expected|actual" server.tap >server.fail
    fail "the service on Slurm ($(sed -n 's/^# fail //p' server.tap) failed)" server.fail
fi

# --- no task reported a sanitizer error
if grep -l "Sanitizer\|runtime error" "$WORK"/*/logs/*.err >san.txt 2>/dev/null; then
    fail "sanitizer reports in the tasks' stderr" san.txt
else
    ok "no sanitizer report in any task's stderr"
fi

cd / || exit 1
echo "slurm: $passed passed, $failed failed"
[[ $failed -eq 0 ]]
