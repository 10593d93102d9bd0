#!/bin/sh
# Installs the Debian packages the build and the tests need, only when one is missing
# (idempotent: a machine that has them all returns at once without touching apt).
set -e
PKGS="build-essential clang-format clang libclang-rt-14-dev libjansson-dev libcmocka-dev libmicrohttpd-dev libsqlite3-dev libssl-dev chromium curl wrk"
missing=""
for p in $PKGS; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
# the tests script in Python and Node.js (20 or later: playwright-core needs it); any on the
# PATH will do, Debian's packages otherwise
command -v python3 >/dev/null 2>&1 || missing="$missing python3"
command -v node >/dev/null 2>&1 || missing="$missing nodejs npm"
[ -z "$missing" ] && exit 0
echo "installing:$missing"
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $missing
