#!/bin/sh
# Installs the Debian packages the build and the tests need, only when one is missing
# (idempotent: a machine that has them all returns at once without touching apt).
set -e
PKGS="build-essential clang-format clang libclang-rt-14-dev libjansson-dev libcmocka-dev libmicrohttpd-dev libsqlite3-dev libssl-dev zlib1g-dev chromium curl wrk"
# The one-node Slurm cluster of `make slurm-test` (tests/slurm/): the daemons, the clients and
# munge, without their recommends (42 packages instead of 8, none of them needed).
SLURM_PKGS="slurmctld slurmd slurm-client munge"
is_missing() {
    ! dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"
}
missing=""
for p in $PKGS; do is_missing "$p" && missing="$missing $p"; done
slurm_missing=""
for p in $SLURM_PKGS; do is_missing "$p" && slurm_missing="$slurm_missing $p"; done
# the tests script in Python and Node.js (20 or later: playwright-core needs it); any on the
# PATH will do, Debian's packages otherwise
command -v python3 >/dev/null 2>&1 || missing="$missing python3"
command -v node >/dev/null 2>&1 || missing="$missing nodejs npm"
[ -z "$missing$slurm_missing" ] && exit 0
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
# apt may be held by another apt-get for a while: wait for its locks, and retry a few times
apt() {
    tries=0
    until DEBIAN_FRONTEND=noninteractive $SUDO apt-get -o DPkg::Lock::Timeout=60 "$@"; do
        tries=$((tries + 1))
        [ $tries -ge 5 ] && return 1
        echo "apt-get $1 failed (locked?); retrying in 10 s" >&2
        sleep 10
    done
}
apt update -qq
if [ -n "$missing" ]; then
    echo "installing:$missing"
    apt install -y -qq $missing
fi
if [ -n "$slurm_missing" ]; then
    echo "installing (no recommends):$slurm_missing"
    apt install -y -qq --no-install-recommends $slurm_missing
fi
