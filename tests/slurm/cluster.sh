#!/usr/bin/env bash
# A throw-away one-node Slurm cluster for the tests: munged, slurmctld and slurmd as root, no
# systemd, no cgroups, no slurmdbd, every file under one directory, on free ports.
#
#   cluster.sh start DIR   bring it up in DIR (created); prints `export SLURM_CONF=...` on success,
#                          exits 1 with the daemon's log tail and nothing left running on failure
#   cluster.sh stop DIR    cancel every job, shut the daemons down, kill what they left behind;
#                          exits 1 if any process of the cluster is still alive afterwards
#   cluster.sh left DIR    lists the cluster's processes still alive (none: exit 0)
#
# PHEVLIFE_SLURM_CPUS=N advertises N CPUs whatever the machine has.
#
# Sourced (`. cluster.sh`), it defines cluster_start DIR, cluster_stop and cluster_left instead:
# the daemons then run in the foreground as children of the sourcing shell, which reaps them
# when they stop (a daemon that forks away is reparented to PID 1, and a PID 1 that does not
# reap leaves it a zombie).
#
# Written for Debian 12 (Slurm 22.05, munge 0.5.15) from the pitfalls that
# ../shared/tools/slurm-one-node/README.md records: slurmd needs a cgroup.conf even without
# cgroups; munged wants every directory above its socket world-executable and its key apart
# from the socket; slurmctld wants SlurmctldHost to be the short host name; clients need
# SLURM_CONF; slurmd leaves running jobs behind when it exits; a broken munge makes every client
# call hang, so each one is bounded with `timeout`.
PATH=$PATH:/usr/sbin:/sbin

cluster_dir() {
    DIR=$(realpath -m "$1")
    CONF=$DIR/etc/slurm.conf
    SOCK=$DIR/run/munge.socket
    LOG=$DIR/log
    MARK="PHEVLIFE_SLURM_TEST=$DIR" # in every daemon's environment, inherited by the job steps
    export SLURM_CONF=$CONF
}

say() { echo "cluster: $*" >&2; }
bounded() { timeout 10 "$@"; }

# Is pid alive and not a zombie?
alive() {
    local state
    [[ $1 =~ ^[0-9]+$ ]] || return 1
    state=$(sed -n 's/^[^)]*) \(.\).*/\1/p' "/proc/$1/stat" 2>/dev/null) || return 1
    [[ -n $state && $state != Z && $state != X ]]
}

# Every live process whose environment carries the marker (daemons, slurmstepd, job tasks).
marked() {
    local f p
    for f in $(grep -lzxF "$MARK" /proc/[0-9]*/environ 2>/dev/null); do
        p=${f#/proc/}; p=${p%/environ}
        [[ $p != "$$" && $p != "$BASHPID" ]] && alive "$p" && echo "$p"
    done
    return 0
}

wait_until() { # TIMEOUT_S COMMAND...: 0 as soon as COMMAND succeeds
    local deadline=$(($(date +%s) + $1)); shift
    until "$@"; do
        (($(date +%s) >= deadline)) && return 1
        sleep 0.1
    done
}

free_port() {
    python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

write_conf() {
    local host cpus mem
    host=$(hostname -s) && host=${host%%.*}
    [[ -n $host ]] || { say "no short host name"; return 1; }
    read -r cpus mem < <(slurmd -C | head -1 | sed -n 's/.* CPUs=\([0-9]*\).* RealMemory=\([0-9]*\).*/\1 \2/p')
    [[ -n ${cpus:-} && -n ${mem:-} ]] || { say "cannot read 'slurmd -C': $(slurmd -C 2>&1 | head -2)"; return 1; }
    # more CPUs than the machine has, if asked (fewer scheduling waves for short test tasks)
    local overrides=""
    if [[ -n ${PHEVLIFE_SLURM_CPUS:-} ]]; then
        cpus=$PHEVLIFE_SLURM_CPUS
        overrides="SlurmdParameters=config_overrides"
    fi
    local ctld_port slurmd_port
    ctld_port=$(free_port) && slurmd_port=$(free_port) || return 1
    [[ $ctld_port != "$slurmd_port" ]] || slurmd_port=$(free_port)
    cat >"$CONF" <<CONF
# One-node test cluster written by tests/slurm/cluster.sh; state in $DIR
ClusterName=phevlife-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$SOCK
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0
MpiDefault=none
ReturnToService=2
MinJobAge=3600
KillWait=5
MailProg=/bin/true
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/run/slurmctld.daemon.pid
SlurmdPidFile=$DIR/run/slurmd.daemon.pid
SlurmctldLogFile=$LOG/slurmctld.log
SlurmdLogFile=$LOG/slurmd.log
$overrides
NodeName=$host NodeHostname=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
    # slurmd initialises a cgroup plugin whatever the proctrack/task plugins; the default
    # (autodetect) fails without a usable /sys/fs/cgroup, cgroup/v1 does nothing at init.
    echo "CgroupPlugin=cgroup/v1" >"$DIR/etc/cgroup.conf"
    NODE=$host
}

munge_ok() { munge -n -S "$SOCK" 2>/dev/null | unmunge -S "$SOCK" >/dev/null 2>&1; }
ctld_ok() { bounded scontrol ping 2>/dev/null | grep -q 'is UP'; }
node_ok() { [[ $(bounded sinfo -h -N -n "$NODE" -o %T 2>/dev/null) == idle ]]; }

fail_start() {
    say "$1"
    [[ -n ${2:-} && -f $2 ]] && tail -n 15 "$2" | grep -v pmix >&2
    cluster_stop >/dev/null 2>&1
    return 1
}

# daemon NAME COMMAND...: runs it in the foreground, in the background of this shell, in a
# session of its own (a Ctrl-C of the tests reaches the tests, whose trap stops the cluster
# cleanly, not the daemons)
daemon() {
    local name=$1; shift
    setsid env "$MARK" "$@" >>"$LOG/$name.stdout" 2>&1 &
    echo $! >"$DIR/run/$name.pid"
}

cluster_start() {
    cluster_dir "$1"
    [[ $(id -u) == 0 ]] || { say "must run as root (slurmd and munged run as root here)"; return 1; }
    local p
    for p in munged munge unmunge slurmctld slurmd sbatch squeue scontrol scancel sinfo; do
        command -v $p >/dev/null || { say "missing $p: run tools/install-deps.sh"; return 1; }
    done
    [[ $DIR != *[[:space:]\#=\(\),%]* ]] || { say "bad directory name '$DIR'"; return 1; }
    [[ -z $(marked) ]] || { say "a cluster is already running in $DIR"; return 1; }
    mkdir -p "$DIR"/{etc,munge,run,state,spool,log} || return 1
    # munged: the socket's directory and all above it o+x, the key in a private directory
    chmod 0755 "$DIR" "$DIR"/{etc,run,state,spool,log}
    chmod 0700 "$DIR/munge"
    local d=$DIR
    while d=$(dirname "$d"); [[ $d != / ]]; do
        (($(stat -c %a "$d" | sed 's/^.*\(.\)$/\1/') & 1)) || { say "$d is not world-executable (munged refuses)"; return 1; }
    done
    mungekey --create --keyfile="$DIR/munge/munge.key" --bits=1024 >/dev/null 2>&1 ||
        dd if=/dev/urandom of="$DIR/munge/munge.key" bs=1 count=1024 status=none || return 1
    chmod 0400 "$DIR/munge/munge.key"
    daemon munged munged --foreground --origin=127.0.0.1 --key-file="$DIR/munge/munge.key" \
        --socket="$SOCK" --pid-file="$DIR/run/munged.daemon.pid" --log-file="$LOG/munged.log" \
        --seed-file="$DIR/munge/munged.seed"
    wait_until 10 munge_ok || { fail_start "munged does not answer on $SOCK" "$LOG/munged.stdout"; return 1; }
    write_conf || { fail_start "cannot write slurm.conf"; return 1; }
    daemon slurmctld slurmctld -D -i -f "$CONF"
    wait_until 20 ctld_ok || { fail_start "slurmctld does not answer" "$LOG/slurmctld.log"; return 1; }
    daemon slurmd slurmd -D -f "$CONF" -N "$NODE"
    wait_until 20 node_ok || { fail_start "node $NODE is not idle: $(bounded sinfo -h -N -o %T 2>&1)" "$LOG/slurmd.log"; return 1; }
    echo "export SLURM_CONF=$CONF"
}

cluster_stop() {
    local ids p
    if [[ -f $CONF ]] && ctld_ok; then
        # slurmd leaves running jobs alone when it exits: cancel them first
        ids=$(bounded squeue -h -o %A 2>/dev/null | sort -u | tr '\n' ' ')
        [[ -n ${ids// /} ]] && bounded scancel $ids >/dev/null 2>&1
        wait_until 10 test -z "$(bounded squeue -h -t R,CG,S,CF -o %A 2>/dev/null)"
        bounded scontrol shutdown >/dev/null 2>&1
    fi
    for p in slurmctld slurmd munged; do
        local pid
        pid=$(cat "$DIR/run/$p.pid" 2>/dev/null) || continue
        if alive "$pid"; then
            [[ $p == munged ]] && kill -TERM "$pid" 2>/dev/null
            wait_until 10 eval '! alive '"$pid" || kill -KILL "$pid" 2>/dev/null
        fi
        wait "$pid" 2>/dev/null # reaped, when this shell started it
    done
    # whatever is left (job steps of a daemon that died, or a daemon that ignored TERM)
    for p in $(marked); do kill -KILL "$p" 2>/dev/null; done
    wait_until 5 test -z "$(marked)"
    rm -f "$DIR"/run/*.pid
    cluster_left
}

cluster_left() {
    local left p
    left=$(marked)
    [[ -z $left ]] && return 0
    for p in $left; do say "still running: $p $(tr '\0' ' ' <"/proc/$p/cmdline" 2>/dev/null)"; done
    return 1
}

# executed rather than sourced
if [[ ${BASH_SOURCE[0]} == "$0" ]]; then
    set -uo pipefail
    [[ -n ${2:-} ]] || { echo "usage: $0 start|stop|left DIR" >&2; exit 2; }
    case $1 in
    start) cluster_start "$2" ;;
    stop) cluster_dir "$2" && cluster_stop ;;
    left) cluster_dir "$2" && cluster_left ;;
    *) echo "usage: $0 start|stop|left DIR" >&2; exit 2 ;;
    esac
fi
