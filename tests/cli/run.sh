#!/bin/sh
# Command-line tests: drive the real `phevlife` binary (built with ASan+UBSan) and check what it
# prints, its numbers and its exit status. Usage: tests/cli/run.sh path/to/phevlife
BIN=${1:-build/phevlife}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
passed=0
failed=0
export ASAN_OPTIONS=detect_leaks=1
export UBSAN_OPTIONS=halt_on_error=1

ok() { passed=$((passed + 1)); echo "ok - $1"; }
fail() { failed=$((failed + 1)); echo "FAIL - $1"; [ -n "$2" ] && sed 's/^/    /' "$2" | head -20; }

# expect_exit CODE NAME PATTERN -- ARGS: status CODE and stderr matching PATTERN
expect_error() {
    name=$1; pattern=$2; shift 2
    "$BIN" "$@" >"$TMP/out" 2>"$TMP/err"
    rc=$?
    if [ $rc -eq 2 ] && [ "$(wc -l <"$TMP/err")" -eq 1 ] && grep -q -- "$pattern" "$TMP/err"; then
        ok "$name"
    else
        echo "    exit $rc" >>"$TMP/err"
        fail "$name" "$TMP/err"
    fi
}

# json_check NAME FILE PYTHON-EXPRESSION-OVER-lines
json_check() {
    name=$1; file=$2; expr=$3
    if python3 - "$file" "$expr" >"$TMP/py" 2>&1 <<'PY'
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
ok = eval(sys.argv[2], {"lines": lines, "abs": abs, "all": all, "len": len, "sum": sum})
sys.exit(0 if ok else 1)
PY
    then ok "$name"; else fail "$name" "$TMP/py"; fi
}

# on_tty.py OUT CMD...: CMD with standard error on a pseudo-terminal (what it draws there is
# printed) and standard output into OUT
cat >"$TMP/on_tty.py" <<'PY'
import os, pty, subprocess, sys
out, args = sys.argv[1], sys.argv[2:]
master, slave = pty.openpty()
with open(out, "wb") as stdout:
    p = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=stdout, stderr=slave)
os.close(slave)
seen = b""
while True:
    try:
        chunk = os.read(master, 65536)
    except OSError:
        break
    if not chunk: break
    seen += chunk
sys.stdout.buffer.write(seen)
sys.exit(p.wait())
PY

# --- run: the day contract
"$BIN" run --vehicle sedan-lfp --cycle commute --strategy cdcs --days 3 >"$TMP/run.jsonl" 2>"$TMP/err" \
    && ok "run exits 0" || fail "run exits 0" "$TMP/err"
json_check "run prints one object per day then the summary" "$TMP/run.jsonl" \
    'len(lines) == 4 and [l["day"] for l in lines[:3]] == [1, 2, 3] and "summary" in lines[3]'
json_check "day objects carry every contract field" "$TMP/run.jsonl" \
    'all(all(k in l for k in ["day","cycle","distance_km","h2_kg","grid_kwh","cost_h2","cost_battery","cost_grid","cost_fc","cost_total","delta_b","delta_fc","capacity_ah","soc_end_drive","soc_min","phi_dod_mean","fc_hours","fc_starts","infeasible_s","dp_gap","compute_ms"]) for l in lines[:3])'
json_check "summary totals are the sums of the days" "$TMP/run.jsonl" \
    'abs(lines[3]["summary"]["cost_total"] - sum(l["cost_total"] for l in lines[:3])) < 1e-9 and lines[3]["summary"]["days"] == 3 and lines[3]["summary"]["strategy"] == "cdcs"'
json_check "costs add up and degradation grows" "$TMP/run.jsonl" \
    'all(abs(l["cost_total"] - (l["cost_h2"]+l["cost_battery"]+l["cost_grid"]+l["cost_fc"]+l["cost_replacement"])) < 1e-9 for l in lines[:3]) and lines[0]["delta_b"] < lines[1]["delta_b"] < lines[2]["delta_b"]'
"$BIN" run --vehicle sedan-lfp --cycle commute --strategy cdcs --days 3 >"$TMP/run2.jsonl" 2>/dev/null
grep -v compute_ms "$TMP/run.jsonl" >/dev/null
if python3 -c '
import json,sys
a=[json.loads(l) for l in open(sys.argv[1])]; b=[json.loads(l) for l in open(sys.argv[2])]
for x in a+b:
    (x.get("summary") or x).pop("compute_ms")
sys.exit(0 if a==b else 1)' "$TMP/run.jsonl" "$TMP/run2.jsonl"; then ok "repeated runs print identical days"; else fail "repeated runs print identical days"; fi
# numbers read back bit-exact: every real has 17 significant digits or is exact
if python3 -c '
import json,sys
for l in open(sys.argv[1]):
    for k,v in json.loads(l).items():
        if isinstance(v,float) and json.loads(repr(v)) != v: sys.exit(1)
' "$TMP/run.jsonl"; then ok "reals read back exactly"; else fail "reals read back exactly"; fi

# --- profile, schedule, prices, custom files
"$BIN" run --vehicle sedan-lfp --cycle udds --strategy schedule --schedule 0,0.15,0.15,0,0,0,0.1 --days 1 --profile >"$TMP/p.jsonl" 2>"$TMP/err" || fail "schedule with profile" "$TMP/err"
json_check "profile holds the schedule per interval" "$TMP/p.jsonl" \
    'all(abs(a - b) < 1e-12 for a, b in zip(lines[0]["profile"]["u"], [0, 0.15, 0.15, 0, 0, 0, 0.1])) and lines[0]["curtailed_s"] == 0 and lines[0]["profile"]["t_s"][1] == 200'
"$BIN" run --vehicle sedan-lfp --cycle udds --strategy unmanaged --days 1 --prices h2=3,battery=0,grid=0.2 >"$TMP/pr.jsonl" 2>"$TMP/err" || fail "price spec" "$TMP/err"
json_check "price spec applies" "$TMP/pr.jsonl" \
    'lines[0]["cost_battery"] == 0 and abs(lines[0]["cost_grid"] - 0.2 * lines[0]["grid_kwh"]) < 1e-12'
"$BIN" run --vehicle lsv-leadacid --cycle nycc --strategy cdcs --days 1 --prices h2=2 >"$TMP/pr2.jsonl" 2>"$TMP/err" || fail "price spec on the vehicle's set" "$TMP/err"
json_check "a price spec changes the vehicle's own set (paper1: grid 0.10)" "$TMP/pr2.jsonl" \
    'lines[0]["grid_kwh"] > 0 and abs(lines[0]["cost_grid"] - 0.10 * lines[0]["grid_kwh"]) < 1e-12'
python3 -c 'import math
print("time_s,speed_kmh")
for t in range(601): print("%d,%.3f" % (t, 50 * math.sin(math.pi * t / 600) ** 2))' >"$TMP/c.csv"
"$BIN" run --vehicle sedan-lfp --cycle "$TMP/c.csv" --strategy cdcs --days 1 >"$TMP/c.jsonl" 2>"$TMP/err" \
    && ok "CSV cycle file runs" || fail "CSV cycle file runs" "$TMP/err"
"$BIN" presets --show sedan-lfp >"$TMP/v.json" 2>"$TMP/err" && ok "presets --show prints the vehicle" || fail "presets --show" "$TMP/err"
"$BIN" run --vehicle "$TMP/v.json" --cycle udds --strategy sr --days 2 >"$TMP/v1.jsonl" 2>"$TMP/err" || fail "vehicle file" "$TMP/err"
"$BIN" run --vehicle sedan-lfp --cycle udds --strategy sr --days 2 >"$TMP/v2.jsonl" 2>/dev/null
if python3 -c '
import json,sys
a=[json.loads(l) for l in open(sys.argv[1])]; b=[json.loads(l) for l in open(sys.argv[2])]
for x in a+b: (x.get("summary") or x).pop("compute_ms")
sys.exit(0 if a==b else 1)' "$TMP/v1.jsonl" "$TMP/v2.jsonl"; then ok "a preset written out and read back gives the same days"; else fail "preset file round trip"; fi
"$BIN" presets >"$TMP/list" 2>&1 && grep -q udds-lsv "$TMP/list" && grep -q lsv-leadacid "$TMP/list" && ok "presets lists vehicles and cycles" || fail "presets list" "$TMP/list"

# --- ddp through the CLI, threads give identical days
"$BIN" run --vehicle sedan-lfp --cycle commute --strategy ddp --days 2 --threads 1 >"$TMP/d1.jsonl" 2>"$TMP/err" || fail "ddp run" "$TMP/err"
"$BIN" run --vehicle sedan-lfp --cycle commute --strategy ddp --days 2 --threads 2 >"$TMP/d2.jsonl" 2>"$TMP/err" || fail "ddp run 2 threads" "$TMP/err"
if python3 -c '
import json,sys
a=[json.loads(l) for l in open(sys.argv[1])]; b=[json.loads(l) for l in open(sys.argv[2])]
for x in a+b: (x.get("summary") or x).pop("compute_ms")
sys.exit(0 if a==b and a[0]["dp_gap"] is not None else 1)' "$TMP/d1.jsonl" "$TMP/d2.jsonl"; then ok "ddp days identical with 1 and 2 threads"; else fail "ddp thread determinism"; fi
# --- the scalar stepping path gives the very same days as the one the processor picked
"$BIN" run --vehicle sedan-lfp --cycle commute --strategy ddp --days 2 --dp kernel=scalar >"$TMP/ds.jsonl" 2>"$TMP/err" || fail "ddp run scalar path" "$TMP/err"
if python3 -c '
import json,sys
strip=lambda f:[{k:v for k,v in json.loads(l).items() if k!="compute_ms"} for l in open(f) if l.strip() and "summary" not in l]
sys.exit(0 if strip(sys.argv[1])==strip(sys.argv[2]) else 1)' "$TMP/d1.jsonl" "$TMP/ds.jsonl"; then ok "ddp days identical on the scalar and the auto path"; else fail "kernel path determinism"; fi

# --- compare
"$BIN" compare --vehicle sedan-lfp --cycle udds --strategies sr,unmanaged --days 30 --json >"$TMP/cmp.json" 2>"$TMP/err" || fail "compare" "$TMP/err"
json_check "compare reports each strategy and ratios to the first" "$TMP/cmp.json" \
    'lines[0]["baseline"] == "sr" and [s["strategy"] for s in lines[0]["strategies"]] == ["sr","unmanaged"] and lines[0]["strategies"][0]["relative_total"]["total"] == 1 and lines[0]["strategies"][1]["days"] == 30'
"$BIN" compare --vehicle sedan-lfp --cycle udds --strategies sr,unmanaged --days 30 >"$TMP/cmp.txt" 2>"$TMP/err" \
    && grep -q "table 6" "$TMP/cmp.txt" && grep -q "table 7" "$TMP/cmp.txt" && ok "compare prints both tables" || fail "compare table" "$TMP/cmp.txt"

# --- strategy settings and the trace flag
"$BIN" run --vehicle sedan-lfp --cycle commute --strategy sr --days 2 --strategy-params setting=sr-paper2 >"$TMP/s1.jsonl" 2>"$TMP/err" || fail "setting sr-paper2" "$TMP/err"
"$BIN" run --vehicle sedan-lfp --cycle commute --strategy sr --days 2 --strategy-params u_sr=1,soc_on=0.25,soc_off=0.75 >"$TMP/s2.jsonl" 2>/dev/null
if python3 -c '
import json,sys
a=[json.loads(l) for l in open(sys.argv[1])]; b=[json.loads(l) for l in open(sys.argv[2])]
for x in a+b: (x.get("summary") or x).pop("compute_ms")
sys.exit(0 if a==b and a[0]["fc_hours"] > 0 else 1)' "$TMP/s1.jsonl" "$TMP/s2.jsonl"; then ok "setting sr-paper2 is u_sr=1 from 0.25 to 0.75"; else fail "setting sr-paper2"; fi
expect_error "setting after a value" "/strategy_params/setting" run --vehicle sedan-lfp --cycle udds --strategy sr --strategy-params u_sr=1,setting=sr-paper2
expect_error "unknown setting" "/strategy_params/setting" run --vehicle sedan-lfp --cycle udds --strategy sr --strategy-params setting=paper9
expect_error "filter out of range" "/strategy_params/cs_tau_s" run --vehicle sedan-lfp --cycle udds --strategy cdcs --strategy-params cs_tau_s=-1
"$BIN" presets --strategy-params >"$TMP/sp.json" 2>"$TMP/err" || fail "presets --strategy-params" "$TMP/err"
json_check "the strategy parameter table lists the cdcs filter and the settings" "$TMP/sp.json" \
    'any(p["name"] == "cs_tau_s" and p["default"] == 30 for p in lines[0]["params"]) and [s["name"] for s in lines[0]["settings"]] == ["sr-paper2", "sr-paper3", "cdcs-literal"]'
"$BIN" compare --vehicle sedan-lfp --cycle commute --strategies sr,unmanaged --days 3 >"$TMP/tr.txt" 2>"$TMP/err" || fail "compare on the commute" "$TMP/err"
grep -q "unmanaged .*NOT FOLLOWED on 3 days" "$TMP/tr.txt" && grep -q "sr .*followed" "$TMP/tr.txt" \
    && ok "compare says plainly that unmanaged did not follow the commute" || fail "trace flag in the table" "$TMP/tr.txt"
"$BIN" compare --vehicle sedan-lfp --cycle commute --strategies sr,unmanaged --days 3 --strategy-params fallback_cs=1 --json >"$TMP/tr.json" 2>"$TMP/err" || fail "compare with the fallback" "$TMP/err"
json_check "with fallback_cs unmanaged follows the trace" "$TMP/tr.json" \
    'all(s["followed_trace"] and s["infeasible_days"] == 0 for s in lines[0]["strategies"])'

# --- banks
"$BIN" bank --seed-cycle udds --count 5 --target-km 25 --seed 7 --out "$TMP/b.json" >"$TMP/bank.txt" 2>"$TMP/err" \
    && grep -q "bank mean" "$TMP/bank.txt" && ok "bank writes a bank file and its statistics" || fail "bank generate" "$TMP/err"
"$BIN" bank --show "$TMP/b.json" --index 3 --csv >"$TMP/b3.csv" 2>"$TMP/err" || fail "bank --show --csv" "$TMP/err"
"$BIN" bank --show "$TMP/b.json" --index 3 --csv >"$TMP/b3b.csv" 2>/dev/null
if head -1 "$TMP/b3.csv" | grep -qx "time_s,speed_kmh" && cmp -s "$TMP/b3.csv" "$TMP/b3b.csv" && [ "$(tail -1 "$TMP/b3.csv" | cut -d, -f2)" = 0 ] \
    && python3 -c '
import sys
rows=[l.strip().split(",") for l in open(sys.argv[1])][1:]
d=sum((float(a[1])+float(b[1]))/2 for a,b in zip(rows,rows[1:]))/3600
sys.exit(0 if abs(d-25)<0.5 else 1)' "$TMP/b3.csv"; then ok "a bank cycle prints as CSV, ends at rest, 25 km"; else fail "bank cycle CSV" "$TMP/b3.csv"; fi
"$BIN" run --vehicle sedan-lfp --cycle "$TMP/b3.csv" --strategy cdcs --days 1 >/dev/null 2>"$TMP/err" && ok "a bank cycle CSV drives as a cycle" || fail "bank CSV as cycle" "$TMP/err"
"$BIN" run --vehicle sedan-lfp --bank "$TMP/b.json" --strategy sr --days 4 >"$TMP/bk.jsonl" 2>"$TMP/err" || fail "run with a bank" "$TMP/err"
json_check "a bank run drives bank cycles" "$TMP/bk.jsonl" 'all(l["cycle"].startswith("udds-25#") and abs(l["distance_km"] - 25) < 0.5 for l in lines[:4])'
"$BIN" range --vehicle sedan-lfp >"$TMP/range.json" 2>"$TMP/err" || fail "range" "$TMP/err"
json_check "electric range on repeated UDDS" "$TMP/range.json" 'lines[0]["stopped_by"] == "soc" and 40 < lines[0]["range_km"] < 90'
expect_error "range bad stop" "/soc_stop" range --vehicle sedan-lfp --soc-stop abc
expect_error "range stop out of range" "/soc_stop" range --vehicle sedan-lfp --soc-stop 2
expect_error "bank count 0" "/count" bank --seed-cycle udds --count 0 --target-km 25 --seed 1 --out "$TMP/x.json"
expect_error "bank count huge" "/count" bank --seed-cycle udds --count 1000000 --target-km 25 --seed 1 --out "$TMP/x.json"
expect_error "bank unreachable target" "/target_km" bank --seed-cycle nycc --count 2 --target-km 900 --seed 1 --out "$TMP/x.json"
printf 'time_s,speed_kmh\n0,0\n1,5\n2,0\n' >"$TMP/short.csv"
expect_error "bank seed too short" "/seed_cycle" bank --seed-cycle "$TMP/short.csv" --count 2 --target-km 5 --seed 1 --out "$TMP/x.json"
expect_error "bank index out of range" "/index" bank --show "$TMP/b.json" --index 9 --csv
printf '{"format": "phevlife-bank-1"}' >"$TMP/badbank.json"
expect_error "bad bank file" "/" run --vehicle sedan-lfp --bank "$TMP/badbank.json" --strategy sr --days 1

# --- sweeps and the replacement study
"$BIN" sweep --vehicle lsv-leadacid --cycle udds-lsv --strategies ddp,cdcs --h2 2:10:8 --battery 200,800 \
    --dp soc_points=41,u_points=6 --out "$TMP/sw.json" --csv >"$TMP/sw.csv" 2>"$TMP/err" || fail "sweep" "$TMP/err"
if [ "$(wc -l <"$TMP/sw.csv")" -eq 9 ] && python3 -c '
import json,sys,csv
doc=json.load(open(sys.argv[1])); rows=list(csv.DictReader(open(sys.argv[2])))
cells=doc["cells"]; ddp=[c for c in cells if c["strategy"]=="ddp"]
assert len(cells)==8 and [a["name"] for a in doc["axes"]]==["h2","battery"]
by=lambda h,b:[c for c in ddp if c["h2"]==h and c["battery"]==b][0]
assert by(10,200)["h2_kg"] <= by(2,200)["h2_kg"] and by(2,800)["h2_kg"] >= by(2,200)["h2_kg"]
assert all(abs(float(r["cost_total"])-c["cost_total"])==0 for r,c in zip(rows,cells))
' "$TMP/sw.json" "$TMP/sw.csv"; then ok "sweep writes every cell, CSV and JSON agree, H2 use monotone"; else fail "sweep output" "$TMP/sw.csv"; fi
"$BIN" replace-study --vehicle sedan-lfp --cycle udds --strategy sr --thresholds 0.8,1 --horizon-days 40 >"$TMP/rs.txt" 2>"$TMP/err" \
    && [ "$(wc -l <"$TMP/rs.txt")" -eq 3 ] && ok "replace-study prints a row per threshold" || fail "replace-study" "$TMP/rs.txt"
# --jobs: cells and thresholds side by side, the same output bit for bit
"$BIN" sweep --vehicle lsv-leadacid --cycle udds-lsv --strategies ddp,cdcs --h2 2:10:8 --battery 200,800 \
    --dp soc_points=41,u_points=6 --out "$TMP/sw3.json" --csv --jobs 3 >"$TMP/sw3.csv" 2>"$TMP/err" || fail "sweep --jobs" "$TMP/err"
cmp -s "$TMP/sw.json" "$TMP/sw3.json" && cmp -s "$TMP/sw.csv" "$TMP/sw3.csv" \
    && ok "sweep --jobs 3 writes the same cells as one job" || fail "sweep --jobs" "$TMP/sw3.csv"
"$BIN" replace-study --vehicle sedan-lfp --cycle udds --strategy sr --thresholds 0.6,0.8,1 --horizon-days 40 >"$TMP/rs1.txt" 2>"$TMP/err" || fail "replace-study" "$TMP/err"
"$BIN" replace-study --vehicle sedan-lfp --cycle udds --strategy sr --thresholds 0.6,0.8,1 --horizon-days 40 --jobs 2 >"$TMP/rs2.txt" 2>"$TMP/err" || fail "replace-study --jobs" "$TMP/err"
cmp -s "$TMP/rs1.txt" "$TMP/rs2.txt" && [ "$(wc -l <"$TMP/rs2.txt")" -eq 4 ] \
    && ok "replace-study --jobs 2 prints the same rows" || fail "replace-study --jobs" "$TMP/rs2.txt"
expect_error "sweep bad jobs" "--jobs" sweep --vehicle lsv-leadacid --cycle udds-lsv --strategies ddp --h2 1 --jobs 0
expect_error "replace-study bad jobs" "--jobs" replace-study --vehicle sedan-lfp --cycle udds --strategy sr --jobs 65
expect_error "replace-study bad horizon" "/horizon_days" replace-study --vehicle sedan-lfp --cycle udds --strategy sr --horizon-days 2x
expect_error "replace-study threshold index" "threshold 1 (2)" replace-study --vehicle sedan-lfp --cycle udds --strategy sr --thresholds 0.5,2
expect_error "sweep bad range" "/axes/h2" sweep --vehicle lsv-leadacid --cycle udds-lsv --strategies ddp --h2 5:1:1
expect_error "sweep too many cells" "/axes" sweep --vehicle lsv-leadacid --cycle udds-lsv --strategies ddp --h2 1:1000:1 --battery 1:1000:1
expect_error "sweep bad horizon" "/horizon" sweep --vehicle lsv-leadacid --cycle udds-lsv --strategies ddp --h2 1 --horizon week
expect_error "replace-study bad threshold" "/thresholds" replace-study --vehicle sedan-lfp --cycle udds --strategy sr --thresholds 0.5,2 --horizon-days 5

# --- reproduce --quick: the tables' structure, and rows that come from the runs
cat >"$TMP/val.md" <<'MD'
prose kept
<!-- reproduce:paper2 -->
stale
<!-- /reproduce:paper2 -->
more prose
<!-- reproduce:headline -->
<!-- /reproduce:headline -->
MD
python3 "$TMP/on_tty.py" "$TMP/rq.json" "$BIN" reproduce --quick --json --write "$TMP/val.md" >"$TMP/err" && ok "reproduce --quick exits 0" || fail "reproduce --quick" "$TMP/err"
grep -q "reproduce paper1 (1 of 4): [0-9]* days, [0-9.]* days/s" "$TMP/err" && grep -q "reproduce sensitivities (4 of 4): [0-9]* days, .* left" "$TMP/err" \
    && ok "reproduce: the case running, days done and time left on a terminal" || fail "reproduce progress" "$TMP/err"
json_check "reproduce: four tables, every row with a figure, a number of ours and a reason" "$TMP/rq.json" \
    '[t["name"] for t in lines[0]["tables"]] == ["paper1", "paper2", "paper3", "sensitivities"] and all(r["figure"] and r["reason"] and (r["ours"] is None or abs(r["ours"]) >= 0) and (r["ratio"] is None or r["thesis"] is not None) for t in lines[0]["tables"] for r in t["rows"]) and all(len(t["rows"]) >= 10 and t["setup"] and t["wall_s"] > 0 for t in lines[0]["tables"])'
json_check "reproduce: the thesis's lives head papers 1-3" "$TMP/rq.json" \
    '[r["thesis"] for t in lines[0]["tables"][:3] for r in t["rows"] if r["headline"]] == [715, 589, 589, 527, 2297, 1874, 1602, 1365, 2000, 1824, 1667] and all(r["ratio"] == r["ours"] / r["thesis"] for t in lines[0]["tables"] for r in t["rows"] if r["ratio"] is not None)'
QUICK_DP=decision_s=400,soc_points=51,u_points=6
"$BIN" run --vehicle lsv-leadacid --cycle udds-lsv --strategy ddp --days 1 --dp $QUICK_DP --threads 2 >"$TMP/p1.jsonl" 2>"$TMP/err" || fail "paper 1 day" "$TMP/err"
if python3 - "$TMP/rq.json" "$TMP/p1.jsonl" <<'PY'
import json, sys
rep = json.load(open(sys.argv[1]))["tables"][0]["rows"]
day = json.loads(open(sys.argv[2]).readline())
life = [r for r in rep if r["figure"].startswith("optimal (ddp): projected battery life")][0]["ours"]
sys.exit(0 if abs(life - 1 / (day["d_delta_b_cyc"] + day["d_delta_b_cal"])) < 1e-9 * life else 1)
PY
then ok "reproduce paper 1: the optimal's life is 1 / the wear of an independent ddp day"; else fail "reproduce paper 1 row"; fi
"$BIN" compare --vehicle sedan-lfp --cycle commute --strategies ddp,sr,cdcs,unmanaged --strategy-params setting=sr-paper2,fallback_cs=1 \
    --days 60 --dp $QUICK_DP --threads 1 --json >"$TMP/p2.json" 2>"$TMP/err" || fail "paper 2 compare" "$TMP/err"
if python3 - "$TMP/rq.json" "$TMP/p2.json" <<'PY'
import json, sys
rep = json.load(open(sys.argv[1]))["tables"][1]["rows"]
cmp = json.load(open(sys.argv[2]))["strategies"]
lives = [r["ours"] for r in rep if r["headline"]]
want = [s["days"] / max(s["delta_b"], s["delta_fc"]) for s in cmp]
t7 = [r["ours"] for r in rep if "(table 7)" in r["figure"]]
ok = all(abs(a - b) < 1e-9 * b for a, b in zip(lives, want)) and len(lives) == 4
ok = ok and all(abs(a - s["relative_same_day"]["total"]) < 1e-12 for a, s in zip(t7, cmp[1:]))
sys.exit(0 if ok else 1)
PY
then ok "reproduce paper 2: lives and table 7 equal an independent compare of the same settings"; else fail "reproduce paper 2 rows"; fi
if grep -q "^prose kept" "$TMP/val.md" && grep -q "^more prose" "$TMP/val.md" && ! grep -q stale "$TMP/val.md" \
    && grep -q "| paper2 | optimal (ddp) | 2297 |" "$TMP/val.md" && grep -q "(table 7)" "$TMP/val.md"; then
    ok "reproduce --write fills the marked blocks and keeps the prose"; else fail "reproduce --write" "$TMP/val.md"; fi
expect_error "reproduce unknown case" "/paper" reproduce paper9 --quick
printf 'no markers\n' >"$TMP/none.md"
expect_error "reproduce --write without a block" "--write" reproduce paper2 --quick --write "$TMP/none.md"
# --- Slurm without a cluster: a spool written (--slurm-dry-run), its tasks run by hand, merged
SW="sweep --vehicle lsv-leadacid --cycle nycc --strategies ddp,sr --h2 2,10 --battery 200,800 --grid 0.1,0.12
    --dp decision_s=300,soc_points=21,u_points=4 --bounds 50:2000"
"$BIN" $SW --out "$TMP/local.json" --csv >"$TMP/local.csv" 2>"$TMP/err" || fail "local sweep for the spool" "$TMP/err"
for k in 1 3 16; do
    "$BIN" $SW --slurm --slurm-spool "$TMP/spool$k" --slurm-chunk $k --slurm-dry-run >"$TMP/dry$k" 2>"$TMP/err" || fail "dry run" "$TMP/err"
    n=$(sed -n 's/.*: \([0-9]*\) array tasks.*/\1/p' "$TMP/dry$k")
    for i in $(seq 0 $((n - 1))); do "$BIN" task --spool "$TMP/spool$k" --index "$i" 2>>"$TMP/err" || fail "task $i" "$TMP/err"; done
    "$BIN" collect "$TMP/spool$k" --out "$TMP/c$k.json" --csv >"$TMP/c$k.csv" 2>"$TMP/err" || fail "collect" "$TMP/err"
    cmp -s "$TMP/local.json" "$TMP/c$k.json" && cmp -s "$TMP/local.csv" "$TMP/c$k.csv" \
        && ok "spool in tasks of $k cell(s) ($n tasks), run by hand and collected = local sweep, JSON and CSV" \
        || fail "spool of chunk $k collected" "$TMP/c$k.csv"
done
grep -q "spool $TMP/spool3: 8 array tasks (2 bounds tasks, then 6 tasks of 2-3 cells)" "$TMP/dry3" \
    && grep -q "^sbatch --parsable --job-name=phevlife-[0-9a-f]* --array=0-7 --chdir=$TMP/spool3 " "$TMP/dry3" \
    && grep -q "^exec '.*phevlife' task --spool '$TMP/spool3'$" "$TMP/spool3/task.sh" \
    && ok "--slurm-dry-run prints the split and the sbatch command; task.sh runs this phevlife" || fail "dry run output" "$TMP/dry3"
cp "$TMP/spool3/results/task-000004.json" "$TMP/t4.json"
SLURM_ARRAY_TASK_ID=4 "$BIN" task --spool "$TMP/spool3" 2>"$TMP/err" && cmp -s "$TMP/t4.json" "$TMP/spool3/results/task-000004.json" \
    && ok "a task rerun (index from SLURM_ARRAY_TASK_ID) rewrites the same bytes" || fail "task rerun" "$TMP/err"
rm "$TMP/spool3/results/task-000002.json" "$TMP/spool3/results/task-000005.json"
expect_error "collect of an incomplete spool names the tasks" "incomplete: 2 of 8 tasks have no result: 2,5 " collect "$TMP/spool3"
sed 's/"job":"[0-9a-f]*"/"job":"0000000000000000"/' "$TMP/t4.json" >"$TMP/spool3/results/task-000002.json"
expect_error "collect refuses a result of another job" "results/task-000002.json" collect "$TMP/spool3"
RSW="replace-study --vehicle lsv-leadacid --cycle udds-lsv --strategy cdcs --thresholds 0.5,1"
"$BIN" $RSW --out "$TMP/rs.json" --csv >"$TMP/rs.csv" 2>"$TMP/err" || fail "replace-study --out --csv" "$TMP/err"
"$BIN" $RSW --slurm --slurm-spool "$TMP/rspool" --slurm-dry-run >/dev/null 2>"$TMP/err" || fail "replace dry run" "$TMP/err"
"$BIN" task --spool "$TMP/rspool" --index 1 >/dev/null 2>"$TMP/err1"
[ $? -eq 1 ] && grep -q "horizon task (task 0) has no result yet" "$TMP/err1" \
    && grep -q "horizon task (task 0) has no result yet" "$TMP/rspool/failed/task-000001.txt" \
    && ok "a threshold task run before its horizon task fails (exit 1) and leaves its note" || fail "threshold task first" "$TMP/err1"
for i in 0 1 2; do "$BIN" task --spool "$TMP/rspool" --index $i 2>>"$TMP/err" || fail "replace task $i" "$TMP/err"; done
"$BIN" collect "$TMP/rspool" --out "$TMP/rsc.json" --csv >"$TMP/rsc.csv" 2>"$TMP/err" || fail "collect replace" "$TMP/err"
[ ! -e "$TMP/rspool/failed/task-000001.txt" ] && cmp -s "$TMP/rs.json" "$TMP/rsc.json" && cmp -s "$TMP/rs.csv" "$TMP/rsc.csv" \
    && [ "$(head -1 "$TMP/rs.csv")" = "threshold,days,replacements,cost_h2,cost_battery,cost_grid,cost_fc,cost_forfeit,total_with_forfeit,total_without_forfeit" ] \
    && ok "replace-study spool merged = local --out/--csv; the note is gone once the task succeeds" || fail "replace-study spool" "$TMP/rsc.csv"
expect_error "--slurm needs a spool" "--slurm-spool" $SW --slurm
expect_error "a --slurm-* option needs --slurm" "--slurm-partition: needs --slurm" $SW --slurm-partition debug
expect_error "bad --slurm-max-array" "--slurm-max-array" $SW --slurm --slurm-spool "$TMP/x1" --slurm-max-array 0
expect_error "bad --slurm-chunk" "--slurm-chunk" $SW --slurm --slurm-spool "$TMP/x1" --slurm-chunk 2x
expect_error "--slurm-chunk too small for --slurm-max-array" "--slurm-chunk: 1 items per task make 18 tasks" $SW --slurm --slurm-spool "$TMP/x1" --slurm-chunk 1 --slurm-max-array 10
expect_error "--slurm-max-array without room after the bounds" "--slurm-max-array" $SW --slurm --slurm-spool "$TMP/x1" --slurm-max-array 2
expect_error "bad --slurm-partition" "--slurm-partition" $SW --slurm --slurm-spool "$TMP/x1" --slurm-partition "a b"
expect_error "bad --slurm-account" "--slurm-account" $SW --slurm --slurm-spool "$TMP/x1" --slurm-account ""
expect_error "--slurm-extra with an option phevlife sets" "--slurm-extra" $SW --slurm --slurm-spool "$TMP/x1" --slurm-extra "--qos=x --array=1-3"
expect_error "bad --slurm-retries" "--slurm-retries" $SW --slurm --slurm-spool "$TMP/x1" --slurm-retries 11
expect_error "bad --slurm-cpus" "--slurm-cpus" $SW --slurm --slurm-spool "$TMP/x1" --slurm-cpus -4
expect_error "unknown --slurm- option" "--slurm-qos" $SW --slurm --slurm-spool "$TMP/x1" --slurm-qos high
expect_error "--out with --slurm needs --wait" "--out" $SW --slurm --slurm-spool "$TMP/x1" --out "$TMP/x.json"
expect_error "a spool holds one job" "--slurm-spool" $SW --slurm --slurm-spool "$TMP/spool1" --slurm-dry-run
expect_error "a spool path with %" "--slurm-spool" $SW --slurm --slurm-spool "$TMP/a%b" --slurm-dry-run
expect_error "task without an index" "--index" task --spool "$TMP/spool1"
expect_error "task index outside the spool" "--index" task --spool "$TMP/spool1" --index 99
expect_error "collect of no spool" "job.json" collect "$TMP/none"

# --- --help: every command prints its synopsis and options (exit 0), and its parser reads each
# option the help lists: a flag alone is taken as one, an option that takes a value asks for it
"$BIN" --help >"$TMP/help" 2>"$TMP/err" && grep -q "^usage: phevlife COMMAND" "$TMP/help" \
    && ok "phevlife --help exits 0 with the command list" || fail "phevlife --help" "$TMP/err"
help_bad=""
for cmd in $(sed -n 's/^  \([a-z-]*\) .*/\1/p' "$TMP/help"); do
    "$BIN" $cmd --help >"$TMP/h_$cmd" 2>"$TMP/err" || help_bad="$help_bad $cmd(exit)"
    grep -q "^usage: phevlife $cmd" "$TMP/h_$cmd" || help_bad="$help_bad $cmd(usage)"
    "$BIN" $cmd -h >"$TMP/h2_$cmd" 2>/dev/null && cmp -s "$TMP/h_$cmd" "$TMP/h2_$cmd" || help_bad="$help_bad $cmd(-h)"
    [ "$cmd" = serve ] && continue
    grep -q -- "--help" "$TMP/h_$cmd" || help_bad="$help_bad $cmd(no --help line)"
    # "  --opt VALUE  help" (a value) or "  --opt  help" (a flag); long heads stand alone
    sed -n 's/^  \(--[a-z0-9-]*\)\( [^ ]*\)\{0,1\}\( .*\)\{0,1\}$/\1\2/p' "$TMP/h_$cmd" | grep -v -- "^--help" >"$TMP/opts_$cmd"
    [ -s "$TMP/opts_$cmd" ] || help_bad="$help_bad $cmd(no options)"
    # a flag is read as one when parsing goes on to the unknown option after it (nothing runs)
    while read -r opt value; do
        if [ -n "$value" ]; then
            "$BIN" $cmd "$opt" >"$TMP/o" 2>"$TMP/e"
            grep -q -- "^phevlife: $opt: needs a value" "$TMP/e" || help_bad="$help_bad $cmd:$opt(value)"
        else
            "$BIN" $cmd "$opt" --no-such-option >"$TMP/o" 2>"$TMP/e"
            grep -q -- "^phevlife: --no-such-option: unknown option" "$TMP/e" || help_bad="$help_bad $cmd:$opt(flag)"
        fi
    done <"$TMP/opts_$cmd"
done
[ -z "$help_bad" ] && [ "$(grep -c . "$TMP/opts_run")" -ge 14 ] && [ "$(grep -c . "$TMP/opts_sweep")" -ge 30 ] \
    && ok "CMD --help for every command; each option listed is parsed as listed (flag or value)" \
    || { echo "$help_bad" >"$TMP/hb"; fail "CMD --help" "$TMP/hb"; }
"$BIN" sweep --vehicle lsv-leadacid --cycle udds-lsv --strategies cdcs --h2 2 --slurm-extra --help --help >"$TMP/o" 2>&1
grep -q "^usage: phevlife sweep" "$TMP/o" && ok "--help is found after an option's value that reads --help" || fail "--help after a value" "$TMP/o"
expect_error "a word where no argument belongs" "stray" run stray --vehicle sedan-lfp --cycle udds --strategy sr

# --- --strategy is required where one strategy runs
expect_error "run without --strategy" "^phevlife: --strategy: required" run --vehicle sedan-lfp --cycle udds --days 1
expect_error "replace-study without --strategy" "^phevlife: --strategy: required" replace-study --vehicle sedan-lfp --cycle udds --horizon-days 5

# --- CSV: the same values as the JSON, bit for bit
"$BIN" run --vehicle sedan-lfp --cycle udds --strategy sr --days 3 --csv >"$TMP/run.csv" 2>"$TMP/err" || fail "run --csv" "$TMP/err"
"$BIN" run --vehicle sedan-lfp --cycle udds --strategy sr --days 3 >"$TMP/runj.jsonl" 2>/dev/null
if python3 - "$TMP/run.csv" "$TMP/runj.jsonl" <<'PY'
import csv, json, sys
rows = list(csv.DictReader(open(sys.argv[1])))
days = [json.loads(l) for l in open(sys.argv[2])][:-1]
assert len(rows) == 3 and list(rows[0].keys()) == list(days[0].keys())
for r, d in zip(rows, days):
    for k, v in d.items():
        if k == "compute_ms": continue
        want = "" if v is None else json.dumps(v) if isinstance(v, bool) else str(v) if isinstance(v, str) else v
        got = r[k] if isinstance(v, (str, bool)) or v is None else json.loads(r[k])
        assert got == want and type(got) == type(want), (k, r[k], v)
PY
then ok "run --csv: the header is the day fields, every value the JSON's"; else fail "run --csv" "$TMP/run.csv"; fi
"$BIN" run --vehicle sedan-lfp --cycle udds --strategy schedule --schedule 0,0.15,0.15,0,0,0,0.1 --days 1 --profile --csv >"$TMP/prof.csv" 2>"$TMP/err" || fail "run --profile --csv" "$TMP/err"
if python3 - "$TMP/prof.csv" "$TMP/p.jsonl" <<'PY'
import csv, json, sys
rows = list(csv.DictReader(open(sys.argv[1])))
prof = json.loads(open(sys.argv[2]).readline())["profile"]
cols = [k for k, v in prof.items() if isinstance(v, list)]
assert list(rows[0].keys()) == cols and len(rows) == len(prof["u"])
assert all(float(r[c]) == prof[c][i] for i, r in enumerate(rows) for c in cols)
PY
then ok "run --profile --csv: the profile's columns, one row per interval"; else fail "run --profile --csv" "$TMP/prof.csv"; fi
"$BIN" compare --vehicle sedan-lfp --cycle udds --strategies sr,unmanaged --days 30 --csv >"$TMP/cmp.csv" 2>"$TMP/err" || fail "compare --csv" "$TMP/err"
if python3 - "$TMP/cmp.csv" "$TMP/cmp.json" <<'PY'
import csv, json, sys
rows = list(csv.DictReader(open(sys.argv[1])))
strategies = json.load(open(sys.argv[2]))["strategies"]
assert [r["strategy"] for r in rows] == ["sr", "unmanaged"]
for r, s in zip(rows, strategies):
    for k in ["days", "cost_total", "delta_b", "infeasible_days"]:
        assert json.loads(r[k]) == s[k], k
    for k, v in s["relative_total"].items():
        assert (r["relative_total." + k] == "") if v is None else json.loads(r["relative_total." + k]) == v
    assert r["followed_trace"] == json.dumps(s["followed_trace"])
PY
then ok "compare --csv: a row per strategy, the --json values, ratios flattened as relative_total.h2"; else fail "compare --csv" "$TMP/cmp.csv"; fi
SWS="sweep --vehicle lsv-leadacid --cycle udds-lsv --strategies cdcs --h2 2,6 --battery 200,800"
"$BIN" $SWS --out "$TMP/swo.json" >"$TMP/swo.txt" 2>"$TMP/err" || fail "sweep --out" "$TMP/err"
"$BIN" $SWS >"$TMP/sws.json" 2>"$TMP/err" || fail "sweep to stdout" "$TMP/err"
printf '\n' >>"$TMP/swo.json"
cmp -s "$TMP/swo.json" "$TMP/sws.json" && grep -q "^4 cells computed" "$TMP/swo.txt" \
    && ok "sweep without --out or --csv prints the document --out writes" || fail "sweep to stdout" "$TMP/sws.json"

# --- presets --show: the shortest decimal that reads back to the same double; the 17-digit
# reference is the vehicle and prices a spool freezes (job.json, written by jansson at 17 digits)
for v in sedan-lfp lsv-leadacid; do
    "$BIN" presets --show $v >"$TMP/show_$v.json" 2>"$TMP/err" || fail "presets --show $v" "$TMP/err"
    "$BIN" sweep --vehicle $v --cycle udds --strategies sr --h2 2 --slurm --slurm-spool "$TMP/ref_$v" --slurm-dry-run >/dev/null 2>"$TMP/err" || fail "reference spool $v" "$TMP/err"
done
"$BIN" presets --show default >"$TMP/show_default.json" 2>/dev/null
"$BIN" presets --show paper1 >"$TMP/show_paper1.json" 2>/dev/null
if python3 - "$TMP" <<'PY'
import json, re, sys
tmp = sys.argv[1]
def digits(tok):  # significant digits of a decimal
    m = tok.lower().lstrip("-").split("e")[0].replace(".", "").lstrip("0").rstrip("0")
    return max(len(m), 1)
def walk(a, b, path=""):
    if isinstance(a, dict):
        assert list(a) == list(b), path
        for k in a: walk(a[k], b[k], path + "/" + k)
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)): walk(x, y, "%s/%d" % (path, i))
    else:
        assert a == b and type(a) == type(b), (path, a, b)
checked = 0
for name, ref in [("sedan-lfp", ("ref_sedan-lfp", "vehicle")), ("lsv-leadacid", ("ref_lsv-leadacid", "vehicle")),
                  ("paper1", ("ref_lsv-leadacid", "prices")), ("default", ("ref_sedan-lfp", "prices"))]:
    text = open("%s/show_%s.json" % (tmp, name)).read()
    walk(json.loads(text), json.load(open("%s/%s/job.json" % (tmp, ref[0])))["snapshot"][ref[1]])
    for tok in re.findall(r'(?<=[:\[,\s])-?\d+\.\d+(?:[eE][-+]?\d+)?|-?\d+[eE][-+]?\d+', re.sub(r'"(?:[^"\\]|\\.)*"', '""', text)):
        assert digits(tok) <= digits(repr(float(tok))), tok  # no longer than the shortest
        checked += 1
assert checked > 100 and '0.287,' in open(tmp + "/show_sedan-lfp.json").read()
PY
then ok "presets --show: every number the shortest that reads back to the 17-digit double (0.287)"; else fail "presets --show shortest"; fi
"$BIN" run --vehicle "$TMP/show_lsv-leadacid.json" --prices "$TMP/show_paper1.json" --cycle udds-lsv --strategy ddp --dp soc_points=41,u_points=6 --days 2 >"$TMP/l1.jsonl" 2>"$TMP/err" || fail "run from the shown files" "$TMP/err"
"$BIN" run --vehicle lsv-leadacid --cycle udds-lsv --strategy ddp --dp soc_points=41,u_points=6 --days 2 >"$TMP/l2.jsonl" 2>/dev/null
sed 's/"compute_ms":[^,}]*//' "$TMP/l1.jsonl" >"$TMP/l1s"; sed 's/"compute_ms":[^,}]*//' "$TMP/l2.jsonl" >"$TMP/l2s"
cmp -s "$TMP/l1s" "$TMP/l2s" && ok "a vehicle and price file made by presets --show give byte-identical days" || fail "presets --show files run" "$TMP/l1s"

# --- the progress line: on standard error when it is a terminal (a pty here), rewritten in
# place; none with --quiet, none when standard error is a file
RUNP="run --vehicle sedan-lfp --cycle udds --strategy cdcs --days 40"
python3 "$TMP/on_tty.py" "$TMP/pty_out" "$BIN" $RUNP >"$TMP/pty_err" || fail "run on a pty" "$TMP/pty_err"
"$BIN" $RUNP >"$TMP/plain_out" 2>"$TMP/plain_err"
sed 's/"compute_ms":[^,}]*//' "$TMP/pty_out" >"$TMP/a1"; sed 's/"compute_ms":[^,}]*//' "$TMP/plain_out" >"$TMP/a2"
if python3 - "$TMP/pty_err" <<'PY'
import re, sys
t = open(sys.argv[1], "rb").read().decode()
lines = re.findall(r"\r(run cdcs: (\d+)/40 days, [0-9.]+ days/s, \d+:\d\d left)\x1b\[K", t)
assert lines and int(lines[0][1]) >= 1, t
assert t.endswith("\r\x1b[K"), repr(t[-40:])  # erased at the end
PY
then ok "run: a progress line on a terminal (days done, rate, time left), erased at the end"; else fail "progress on a pty" "$TMP/pty_err"; fi
cmp -s "$TMP/a1" "$TMP/a2" && [ ! -s "$TMP/plain_err" ] \
    && ok "no progress when standard error is a file; standard output the same either way" || fail "progress off a tty" "$TMP/plain_err"
python3 "$TMP/on_tty.py" "$TMP/pty_out" "$BIN" $RUNP --quiet >"$TMP/pty_err" || fail "run --quiet on a pty" "$TMP/pty_err"
[ ! -s "$TMP/pty_err" ] && ok "--quiet: no progress line on a terminal" || fail "--quiet" "$TMP/pty_err"
python3 "$TMP/on_tty.py" "$TMP/pty_out" "$BIN" $SWS --jobs 2 >"$TMP/pty_err" || fail "sweep on a pty" "$TMP/pty_err"
grep -q "sweep: [0-9]/4 cells, [0-9.]* cells/s" "$TMP/pty_err" && cmp -s "$TMP/pty_out" "$TMP/sws.json" \
    && ok "sweep: cells done on a terminal; the same document on standard output" || fail "sweep progress" "$TMP/pty_err"
python3 "$TMP/on_tty.py" "$TMP/pty_out" "$BIN" compare --vehicle sedan-lfp --cycle udds --strategies sr,cdcs --days 20 >"$TMP/pty_err" || fail "compare on a pty" "$TMP/pty_err"
grep -q "compare: cdcs (2 of 2): [0-9]* days, " "$TMP/pty_err" && ok "compare: the strategy running and days done on a terminal" || fail "compare progress" "$TMP/pty_err"
python3 "$TMP/on_tty.py" "$TMP/pty_out" "$BIN" replace-study --vehicle sedan-lfp --cycle udds --strategy sr --thresholds 0.8,1 --horizon-days 30 >"$TMP/pty_err" || fail "replace-study on a pty" "$TMP/pty_err"
grep -q "replace-study: [0-9]*/60 days" "$TMP/pty_err" && ok "replace-study: days of the thresholds' horizon on a terminal" || fail "replace-study progress" "$TMP/pty_err"
python3 "$TMP/on_tty.py" "$TMP/pty_out" "$BIN" bank --seed-cycle udds --count 5 --target-km 25 --seed 7 --out "$TMP/pb.json" >"$TMP/pty_err" || fail "bank on a pty" "$TMP/pty_err"
grep -q "bank: [0-9]*/5 attempts" "$TMP/pty_err" && cmp -s "$TMP/pb.json" "$TMP/b.json" \
    && ok "bank: attempts on a terminal; the same bank file" || fail "bank progress" "$TMP/pty_err"

# --- serve on a port another program holds: said so, with the way out
python3 -c '
import socket, sys, time
s = socket.socket(); s.bind(("127.0.0.1", 0)); s.listen()
open(sys.argv[1], "w").write(str(s.getsockname()[1])); time.sleep(20)' "$TMP/port" &
holder=$!
for i in 1 2 3 4 5 6 7 8 9 10; do [ -s "$TMP/port" ] && break; sleep 0.5; done
"$BIN" serve --port "$(cat "$TMP/port")" --db "$TMP/serve.db" >"$TMP/o" 2>"$TMP/e"
rc=$?
kill $holder 2>/dev/null; wait $holder 2>/dev/null
[ $rc -ne 0 ] && grep -q "^phevlife serve: --port: 127.0.0.1:$(cat "$TMP/port") is already in use .*--port N (make run PORT=N)" "$TMP/e" \
    && ok "serve on a port in use says so and suggests --port / make run PORT=" || fail "serve on a taken port" "$TMP/e"

# --- serve's Slurm options: the executor needs the spool, and so does every --slurm-* option
expect_error "serve --executor slurm without a spool" "^phevlife: --executor: slurm needs --slurm-spool" serve --executor slurm --db "$TMP/serve.db"
expect_error "serve --executor of another name" "^phevlife: --executor: must be local or slurm" serve --executor cluster
expect_error "serve --slurm-partition without a spool" "^phevlife: --slurm-partition: needs --slurm-spool" serve --slurm-partition batch
expect_error "serve --slurm-partition with a shell character" "^phevlife: --slurm-partition: must be 1 to 64" serve --slurm-spool "$TMP" --slurm-partition 'a;b'
expect_error "serve --slurm-extra setting what phevlife sets" "^phevlife: --slurm-extra: " serve --slurm-spool "$TMP" --slurm-extra "--array=1-3"
expect_error "serve --slurm-retries out of range" "^phevlife: --slurm-retries: must be an integer from 0 to 10" serve --slurm-spool "$TMP" --slurm-retries 11
expect_error "serve --slurm-give-up of 0 s" "^phevlife: --slurm-give-up: must be an integer from 1 to 86400" serve --slurm-spool "$TMP" --slurm-give-up 0
"$BIN" serve --slurm-spool "$TMP/no-such-dir" --port 0 --db "$TMP/serve2.db" >"$TMP/o" 2>"$TMP/e"
[ $? -eq 1 ] && grep -q "^phevlife: --slurm-spool: '$TMP/no-such-dir': No such file or directory" "$TMP/e" \
    && ok "serve with a spool root that does not exist: exit 1 naming it" || fail "serve with a missing spool root" "$TMP/e"

# --- bad input: exit 2, one line naming the field
expect_error "missing vehicle" "/vehicle" run --cycle udds --strategy sr
expect_error "unknown vehicle" "/vehicle" run --vehicle tesla --cycle udds --strategy sr
expect_error "unknown cycle" "/cycle" run --vehicle sedan-lfp --cycle nope --strategy sr
expect_error "unknown strategy" "/strategy" run --vehicle sedan-lfp --cycle udds --strategy magic
expect_error "unknown option" "--frobnicate" run --vehicle sedan-lfp --cycle udds --strategy sr --frobnicate 1
expect_error "bad days" "/max_days" run --vehicle sedan-lfp --cycle udds --strategy sr --days 0
expect_error "bad price" "/h2_per_kg" run --vehicle sedan-lfp --cycle udds --strategy sr --prices h2=-1
expect_error "unknown price key" "/gold" run --vehicle sedan-lfp --cycle udds --strategy sr --prices gold=1
expect_error "grid too large" "/dp/soc_points" run --vehicle sedan-lfp --cycle udds --strategy ddp --dp soc_points=5000
expect_error "cells over the limit" "/dp/decision_s" run --vehicle sedan-lfp --cycle commute --strategy ddp --dp decision_s=1,soc_points=1001
expect_error "unknown dp key" "/dp/bogus" run --vehicle sedan-lfp --cycle udds --strategy ddp --dp bogus=1
expect_error "unknown kernel" "/dp/kernel" run --vehicle sedan-lfp --cycle udds --strategy ddp --dp kernel=neon
expect_error "reuse tolerance out of range" "/dp/reuse_tol" run --vehicle sedan-lfp --cycle udds --strategy ddp --dp reuse_tol=0.5
expect_error "schedule length" "/schedule" run --vehicle sedan-lfp --cycle udds --strategy schedule --schedule 0.5,0.5
expect_error "schedule range" "/schedule" run --vehicle sedan-lfp --cycle udds --strategy schedule --schedule 0,0,0,0,0,0,2
expect_error "strategy param" "/strategy_params/u_sr" run --vehicle sedan-lfp --cycle udds --strategy sr --strategy-params u_sr=0
expect_error "replace-at range" "/replace_at" run --vehicle sedan-lfp --cycle udds --strategy sr --replace-at 1.5
expect_error "profile needs one day" "--profile" run --vehicle sedan-lfp --cycle udds --strategy sr --profile
printf 'time_s,speed\n0,0\n' >"$TMP/bad1.csv"
expect_error "CSV header" "header" run --vehicle sedan-lfp --cycle "$TMP/bad1.csv" --strategy sr
printf 'time_s,speed_kmh\n0,0\n1,20\n3,0\n' >"$TMP/bad2.csv"
expect_error "CSV gap in time" "line 4" run --vehicle sedan-lfp --cycle "$TMP/bad2.csv" --strategy sr
expect_error "missing CSV file" "cannot open" run --vehicle sedan-lfp --cycle "$TMP/none.csv" --strategy sr
printf '{"base": "sedan-lfp", "battery": {"n_series": 0}}' >"$TMP/bad.json"
expect_error "impossible vehicle" "/battery/n_series" run --vehicle "$TMP/bad.json" --cycle udds --strategy sr
printf '{"base": "sedan-lfp", "battery": {"colour": 1}}' >"$TMP/bad2.json"
expect_error "unknown vehicle field" "/battery/colour" run --vehicle "$TMP/bad2.json" --cycle udds --strategy sr
printf '{"base": "sedan-lfp", ' >"$TMP/bad3.json"
expect_error "malformed JSON" "/vehicle" run --vehicle "$TMP/bad3.json" --cycle udds --strategy sr
expect_error "presets show unknown" "--show" presets --show nothing
expect_error "compare bad list" "/strategies" compare --vehicle sedan-lfp --cycle udds --strategies sr,nope

echo "cli: $passed passed, $failed failed"
[ $failed -eq 0 ]
