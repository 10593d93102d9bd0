#!/bin/sh
# Figures of the service (issue 5), on loopback only and bounded in time (about a minute):
#   1. the whole-run overhead of the service over the bare CLI for the same lifetime
#      (`phevlife run` to /dev/null vs the run's started_at..finished_at in the service)
#   2. the time to serve GET /runs/{id}/days for a 2000-day run
#   3. requests per second and p99 latency of GET /healthz and GET /runs/{id} (wrk, 2 threads,
#      32 connections, BENCH_SECONDS each) while two workers compute lifetimes
# Usage: tests/api/bench.sh   (PHEVLIFE_BIN=path/to/phevlife, BENCH_SECONDS=5, BENCH_REPEAT=3)
set -eu
cd "$(dirname "$0")/../.."
BIN=${PHEVLIFE_BIN:-build/phevlife}
SECONDS_EACH=${BENCH_SECONDS:-5}
REPEAT=${BENCH_REPEAT:-5}
command -v wrk >/dev/null || { echo "bench.sh: wrk is needed (apt-get install wrk)" >&2; exit 2; }
command -v curl >/dev/null || { echo "bench.sh: curl is needed" >&2; exit 2; }

TMP=$(mktemp -d)
PID=""
cleanup() {
    [ -n "$PID" ] && kill "$PID" 2>/dev/null && wait "$PID" 2>/dev/null || true
    rm -rf "$TMP"
}
trap cleanup EXIT INT TERM

# json EXPR < doc: EXPR evaluated with the document's members in scope ("status", "count + 1")
json() {
    node -e "let s='';process.stdin.on('data',d=>s+=d).on('end',()=>{
        console.log(new Function('j', 'with (j) return (' + process.argv[1] + ')')(JSON.parse(s)))})" "$1"
}
now_ms() { echo $(($(date +%s%N) / 1000000)); }
median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
minimum() { sort -n | head -1; }

"$BIN" serve --port 0 --db "$TMP/bench.db" --workers 2 --quiet >"$TMP/out" 2>"$TMP/err" &
PID=$!
for _ in $(seq 1 100); do grep -q 'listening on' "$TMP/out" 2>/dev/null && break; sleep 0.1; done
URL=$(sed -n 's/.*listening on \(http:\/\/127\.0\.0\.1:[0-9]*\)\/.*/\1/p' "$TMP/out")
[ -n "$URL" ] || { cat "$TMP/err" >&2; exit 1; }
AUTH="Authorization: Bearer $(cat "$TMP/default.token")"

post_run() {
    curl -sf -H "$AUTH" -H 'Content-Type: application/json' -d "$1" "$URL/api/v1/runs" | json id
}
# polled with curl and sed only: a node start per poll would take CPU from the run measured
wait_done() {
    while :; do
        st=$(curl -sf -H "$AUTH" "$URL/api/v1/runs/$1" | sed -n 's/.*"status":"\([a-z]*\)".*/\1/p')
        [ "$st" = done ] && return 0
        [ "$st" = failed ] && { echo "run $1 failed" >&2; exit 1; }
        sleep 0.1
    done
}
run_seconds() { # started_at .. finished_at of a done run
    curl -sf -H "$AUTH" "$URL/api/v1/runs/$1" |
        json '((Date.parse(finished_at) - Date.parse(started_at)) / 1000).toFixed(3)'
}

# The same lifetime both ways: the sedan on the commute, sr, pack replaced at delta_b 0.9, 2000
# days (cheap days, so the service's per-day cost weighs the most), and an optimised lifetime.
LIFE_SR='{"vehicle":"sedan-lfp","cycle":"commute","strategy":"sr","replace_at":0.9,"max_days":2000}'
CLI_SR="--vehicle sedan-lfp --cycle commute --strategy sr --replace-at 0.9 --days 2000"
LIFE_DDP='{"vehicle":"sedan-lfp","cycle":"udds","strategy":"ddp","max_days":300,"dp":{"soc_points":51,"u_points":6}}'
CLI_DDP="--vehicle sedan-lfp --cycle udds --strategy ddp --days 300 --dp soc_points=51,u_points=6"

# CLI and service runs alternate. Both report the engine's own time (the summary's compute_ms,
# the run's compute_s), which on a shared machine varies by tens of percent from run to run; so
# the overhead is the difference of the non-engine times (wall - engine) relative to the CLI's
# wall time, medians of REPEAT, with the fastest walls shown too.
overhead() { # $1 JSON body, $2 CLI options; prints "cli_s service_s percent"
    : >"$TMP/cli"
    : >"$TMP/svc"
    : >"$TMP/cli_extra"
    : >"$TMP/svc_extra"
    for _ in $(seq 1 "$REPEAT"); do
        t0=$(now_ms)
        # shellcheck disable=SC2086
        "$BIN" run $2 >"$TMP/cli_out"
        t1=$(now_ms)
        engine=$(tail -1 "$TMP/cli_out" | json 'summary.compute_ms')
        echo "scale=3; ($t1 - $t0) / 1000" | bc >>"$TMP/cli"
        echo "scale=4; ($t1 - $t0 - $engine) / 1000" | bc >>"$TMP/cli_extra"
        id=$(post_run "$1")
        wait_done "$id"
        curl -sf -H "$AUTH" "$URL/api/v1/runs/$id" >"$TMP/run.json"
        json '((Date.parse(finished_at) - Date.parse(started_at)) / 1000).toFixed(3)' <"$TMP/run.json" >>"$TMP/svc"
        json '((Date.parse(finished_at) - Date.parse(started_at)) / 1000 - compute_s).toFixed(4)' <"$TMP/run.json" >>"$TMP/svc_extra"
        echo "$id" >"$TMP/last_run"
    done
    c=$(minimum <"$TMP/cli")
    s=$(minimum <"$TMP/svc")
    ce=$(median <"$TMP/cli_extra")
    se=$(median <"$TMP/svc_extra")
    cw=$(median <"$TMP/cli")
    echo "$c $s $(echo "scale=1; 100 * ($se - $ce) / $cw" | bc) $ce $se"
}

set -- $(overhead "$LIFE_SR" "$CLI_SR")
SR_CLI=$1 SR_SVC=$2 SR_PCT=$3 SR_CE=$4 SR_SE=$5
RUN2000=$(cat "$TMP/last_run")
set -- $(overhead "$LIFE_DDP" "$CLI_DDP")
DDP_CLI=$1 DDP_SVC=$2 DDP_PCT=$3 DDP_CE=$4 DDP_SE=$5

: >"$TMP/days"
for _ in $(seq 1 5); do
    curl -sf -o "$TMP/days.json" -w '%{time_total}\n' -H "$AUTH" "$URL/api/v1/runs/$RUN2000/days" >>"$TMP/days"
done
DAYS_S=$(median <"$TMP/days")
DAYS_N=$(json count <"$TMP/days.json")
DAYS_MB=$(echo "scale=2; $(wc -c <"$TMP/days.json") / 1048576" | bc)

# a clicked sweep cell: its optimised day recomputed with the profile (lsv-leadacid, udds-lsv,
# the default optimiser grid, 1 thread), against the same day from the CLI
SWEEP=$(curl -sf -H "$AUTH" -H 'Content-Type: application/json' -d \
    '{"vehicle":"lsv-leadacid","cycle":"udds-lsv","strategies":["ddp"],"axes":{"h2":[2.88]}}' \
    "$URL/api/v1/sweeps" | json id)
while ! curl -sf -H "$AUTH" "$URL/api/v1/sweeps/$SWEEP" | grep -q '"status":"done"'; do sleep 0.1; done
: >"$TMP/cell"
: >"$TMP/cell_cli"
for _ in $(seq 1 5); do
    curl -sf -o /dev/null -w '%{time_total}\n' -H "$AUTH" "$URL/api/v1/sweeps/$SWEEP/cells/0" >>"$TMP/cell"
    t0=$(now_ms)
    "$BIN" run --vehicle lsv-leadacid --cycle udds-lsv --strategy ddp --days 1 --profile --threads 1 >/dev/null
    echo "scale=3; ($(now_ms) - $t0) / 1000" | bc >>"$TMP/cell_cli"
done
CELL_S=$(median <"$TMP/cell")
CELL_CLI_S=$(median <"$TMP/cell_cli")

# two workers busy for the whole load test: optimised lifetimes (tens of ms a day, far longer
# than the test), cancelled afterwards
BUSY1=$(post_run '{"vehicle":"sedan-lfp","cycle":"commute","strategy":"ddp","max_days":20000}')
BUSY2=$(post_run '{"vehicle":"sedan-lfp","cycle":"commute","strategy":"ddp_nodeg","max_days":20000}')
sleep 0.5
wrk_figures() { # $1 URL, [$2 header]; prints "requests/s p99"
    if [ $# -gt 1 ]; then wrk -t2 -c32 -d"${SECONDS_EACH}s" --latency -H "$2" "$1" >"$TMP/wrk"
    else wrk -t2 -c32 -d"${SECONDS_EACH}s" --latency "$1" >"$TMP/wrk"; fi
    rps=$(awk '/^Requests\/sec/ {print $2}' "$TMP/wrk")
    p99=$(awk '$1 == "99%" {print $2}' "$TMP/wrk")
    errors=$(awk '/Non-2xx/ {print $NF}' "$TMP/wrk")
    echo "$rps $p99 ${errors:-0}"
}
set -- $(wrk_figures "$URL/healthz")
H_RPS=$1 H_P99=$2 H_ERR=$3
set -- $(wrk_figures "$URL/api/v1/runs/$RUN2000" "$AUTH")
R_RPS=$1 R_P99=$2 R_ERR=$3
BUSY=$(curl -sf -H "Authorization: Bearer $(cat "$TMP/admin.token")" "$URL/metrics" |
    awk '/^phevlife_workers_busy/ {print $2}')
for id in $BUSY1 $BUSY2; do curl -s -X POST -H "$AUTH" "$URL/api/v1/runs/$id/cancel" >/dev/null; done

cat <<EOF
phevlife service figures ($(nproc) cores, loopback, $("$BIN" serve --help >/dev/null 2>&1 && echo "$BIN"))
whole-run overhead of the service over the CLI, $REPEAT alternating runs each: fastest wall
times, median time outside the engine (CLI: process, JSON to stdout; service: JSON, SQLite
commits), and the overhead = the difference of the latter over the CLI's median wall time
  sr, 2000 days, commute     wall CLI ${SR_CLI} s, service ${SR_SVC} s; outside the engine CLI ${SR_CE} s, service ${SR_SE} s; overhead ${SR_PCT} %
  ddp 51x6, 300 days, udds   wall CLI ${DDP_CLI} s, service ${DDP_SVC} s; outside the engine CLI ${DDP_CE} s, service ${DDP_SE} s; overhead ${DDP_PCT} %
GET /runs/{id}/days of the 2000-day run: ${DAYS_S} s for ${DAYS_N} days (${DAYS_MB} MiB), median of 5
GET /sweeps/{id}/cells/{index}, lsv-leadacid on udds-lsv (ddp day recomputed with its profile):
  ${CELL_S} s, median of 5 (the same day from the CLI, 1 thread, process included: ${CELL_CLI_S} s)
under load, ${BUSY} workers computing, wrk 2 threads x 32 connections x ${SECONDS_EACH} s:
  GET /healthz         ${H_RPS} requests/s   p99 ${H_P99}   non-2xx ${H_ERR}
  GET /runs/{id}       ${R_RPS} requests/s   p99 ${R_P99}   non-2xx ${R_ERR}
EOF
