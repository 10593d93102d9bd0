#!/bin/sh
# Grid-convergence study of the optimiser (issue 3): the first day's cost and objective and the
# lifetime in days for sedan-lfp on commute as soc_points and u_points double and decision_s
# halves. Usage: tools/convergence.sh [path/to/phevlife] [--no-lifetime]. Takes several minutes.
BIN=${1:-build/phevlife}
LIFE=1
[ "$2" = "--no-lifetime" ] && LIFE=0
printf '%-10s %-10s %-8s %12s %12s %10s %10s %8s %10s\n' decision_s soc_points u_points \
    day1_cost day1_objective dp_gap day1_ms life_days life_s
for cfg in "400 51 6" "200 101 11" "100 201 21" "50 401 41"; do
    set -- $cfg
    day=$("$BIN" run --vehicle sedan-lfp --cycle commute --strategy ddp --days 1 --threads 2 \
        --dp decision_s=$1,soc_points=$2,u_points=$3 | head -1)
    fields=$(printf '%s' "$day" | python3 -c 'import json,sys; d=json.load(sys.stdin); print("%.6f %.6f %.2e %.1f" % (d["cost_total"], d["objective"], d["dp_gap"], d["compute_ms"]))')
    life="-"
    secs="-"
    if [ $LIFE -eq 1 ] && [ "$1" -ge 100 ]; then
        t0=$(python3 -c "import time; print(time.time())")
        life=$("$BIN" run --vehicle sedan-lfp --cycle commute --strategy ddp --threads 2 \
            --dp decision_s=$1,soc_points=$2,u_points=$3 | tail -1 |
            python3 -c 'import json,sys; print(json.load(sys.stdin)["summary"]["days"])')
        secs=$(python3 -c "import time; print(\"%.1f\" % (time.time() - $t0))")
    fi
    printf '%-10s %-10s %-8s %12s %12s %10s %10s %8s %10s\n' $1 $2 $3 $fields "$life" "$secs"
done
