#!/usr/bin/env bash
# `make slurm-bench`: the overhead of running a study on Slurm rather than here, on a one-node
# cluster with this machine's real CPUs (tests/slurm/cluster.sh), for the README's 20 x 20 x 2
# lsv-leadacid day sweep (with its bounds) and a 16-cell lifetime sweep of sr and cdcs. For each:
# the wall time here and on Slurm (submission to merged output, `--wait`), the chunking, the
# tasks' own times (from the spool's timing files) and the share of the Slurm wall time spent
# outside cell computation, 1 - sum(task compute s x CPUs it holds) / (wall s x CPUs). The
# outputs are compared byte for byte. Then the lifetime sweep through the service: posted with
# "executor": "local" and "slurm" to one `phevlife serve --slurm-spool`, POST to done, cells
# compared. Usage: tests/slurm/overhead.sh path/to/phevlife [REPEATS]
set -u
REPEATS=${2:-1}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/cluster.sh"
WORK=$(mktemp -d /tmp/phevlife-slurm-bench.XXXXXX) || exit 1
chmod 755 "$WORK"
BIN=$WORK/phevlife # a copy: the tasks run it while the tree may be rebuilt
cp "${1:-build/phevlife}" "$BIN" || exit 1
trap 'cluster_stop >/dev/null 2>&1 || echo "daemons left behind" >&2; rm -rf "$WORK"' EXIT
trap 'exit 130' INT TERM
cluster_start "$WORK/cluster" >"$WORK/start.log" 2>&1 || { cat "$WORK/start.log"; exit 1; }
CPUS=$(sinfo -h -o %C | cut -d/ -f4)
cd "$WORK" || exit 1
now() { date +%s.%N; }

# NAME CPUS_PER_TASK LOCAL_OPTION ARGS...: here (with LOCAL_OPTION), then on Slurm, REPEATS times
# alternately
measure() {
    local name=$1 cpt=$2 here=$3; shift 3
    for r in $(seq "$REPEATS"); do
        local t0 t1 t2 t3
        t0=$(now)
        "$BIN" "$@" $here --out local.json --csv >local.csv || return 1
        t1=$(now)
        rm -rf spool
        t2=$(now)
        "$BIN" "$@" --slurm --slurm-spool "$WORK/spool" --wait --out slurm.json --csv >slurm.csv 2>submit.txt ||
            { cat submit.txt; return 1; }
        t3=$(now)
        local same=identical
        cmp -s local.json slurm.json && cmp -s local.csv slurm.csv || same=DIFFERENT
        python3 - "$name" "$t0" "$t1" "$t2" "$t3" "$CPUS" "$cpt" "$same" "$(uptime | sed 's/.*average: //')" \
            spool submit.txt <<'PY'
import glob, json, sys
name, t0, t1, t2, t3, cpus, cpt, same, load, spool, submit = sys.argv[1:]
t0, t1, t2, t3, cpus, cpt = float(t0), float(t1), float(t2), float(t3), int(cpus), int(cpt)
times = [json.load(open(f)) for f in sorted(glob.glob(spool + "/timing/*.json"))]
layout = json.load(open(spool + "/job.json"))["layout"]
compute = sum(t["compute_s"] for t in times)
setup = sum(t["setup_s"] + t["write_s"] for t in times)
local, slurm = t1 - t0, t3 - t2
first = min(t["started"] for t in times)
last = max(t["started"] + t["setup_s"] + t["compute_s"] + t["write_s"] for t in times)
walls = [t["setup_s"] + t["compute_s"] + t["write_s"] for t in times]
print(f"{name}: {open(submit).read().strip()}")
print(f"  here {local:.1f} s, on Slurm {slurm:.1f} s ({slurm / local - 1:+.1%}), outputs {same}; "
      f"load average {load}")
print(f"  {len(times)} tasks (items {layout['items']}, chunk {layout['chunk']}, lead tasks "
      f"{layout['lead_tasks']}), {cpt} CPU(s) each, {cpus} CPUs; task walls "
      + ", ".join(f"{w:.1f}" for w in walls) + " s")
print(f"  task compute {compute:.1f} s in all, setup + write {setup:.2f} s; first task began "
      f"{first - t2:.2f} s after the command, output written {t3 - last:.2f} s after the last "
      f"task ended")
print(f"  share of the Slurm wall outside cell computation, 1 - compute x CPUs per task / "
      f"(wall x CPUs): {1 - compute * cpt / (slurm * cpus):.1%}")
PY
    done
}

measure "20 x 20 x 2 lsv-leadacid day sweep, ddp, --threads 2, bounds" 2 "" \
    sweep --vehicle lsv-leadacid --cycle udds-lsv --strategies ddp --h2 1:20:1 --battery 150:1100:50 \
    --grid 0.10,0.12 --threads 2 --bounds 10:5000
measure "16-cell lifetime sweep of sr and cdcs, sedan-lfp on commute (here --jobs 2)" 1 "--jobs 2" \
    sweep --vehicle sedan-lfp --cycle commute --strategies sr,cdcs --h2 2,3,4,5 --battery 300,500 \
    --horizon lifetime

# --- the same lifetime sweep through the service, local workers against its Slurm executor
mkdir -p "$WORK/db" "$WORK/sspool"
"$BIN" serve --port 0 --db "$WORK/db/phevlife.db" --workers "$CPUS" --slurm-spool "$WORK/sspool" \
    >"$WORK/serve.log" 2>&1 &
SERVE=$!
trap 'kill $SERVE 2>/dev/null; wait $SERVE 2>/dev/null; cluster_stop >/dev/null 2>&1 || echo "daemons left behind" >&2; rm -rf "$WORK"' EXIT
for _ in $(seq 100); do grep -q "listening on" "$WORK/serve.log" && break; sleep 0.1; done
PORT=$(sed -n 's|.*listening on http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$WORK/serve.log" | head -1)
python3 - "$PORT" "$(cat "$WORK/db/default.token")" "$CPUS" "$REPEATS" <<'PY'
import glob, json, sys, time, urllib.request
port, token, cpus, repeats = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
def call(method, path, body=None):
    req = urllib.request.Request(f"http://127.0.0.1:{port}/api/v1{path}", method=method,
                                 data=json.dumps(body).encode() if body is not None else None,
                                 headers={"Authorization": f"Bearer {token}", "Content-Type": "application/json"})
    with urllib.request.urlopen(req) as r:
        return json.load(r)
body = {"vehicle": "sedan-lfp", "cycle": "commute", "strategies": ["sr", "cdcs"], "horizon": "lifetime",
        "axes": {"h2": [2, 3, 4, 5], "battery": [300, 500]}}
def run(executor):
    t0 = time.time()
    s = call("POST", "/sweeps", {**body, "executor": executor})
    while s["status"] in ("queued", "running"):
        time.sleep(0.05)
        s = call("GET", f"/sweeps/{s['id']}")
    return time.time() - t0, s, call("GET", f"/sweeps/{s['id']}/cells")["cells"]
for r in range(repeats):
    local, sl, cl = run("local")
    slurm, ss, cs = run("slurm")
    times = [json.load(open(f)) for f in glob.glob(ss["slurm"]["spool"] + "/timing/*.json")]
    compute = sum(t["compute_s"] for t in times)
    print(f"service, 16-cell lifetime sweep of sr and cdcs: local workers {local:.1f} s, Slurm executor "
          f"{slurm:.1f} s ({slurm / local - 1:+.1%}), cells {'identical' if cl == cs else 'DIFFERENT'}, "
          f"{ss['slurm']['tasks']} tasks of {ss['slurm']['items_per_task']}; outside cell computation "
          f"{1 - compute / (slurm * cpus):.1%} of {slurm:.1f} s x {cpus} CPUs")
PY
