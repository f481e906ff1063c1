#!/bin/sh
# Install the Debian packages avanet needs, only those that are missing.
# Runs as root on a fresh Debian 12 machine (make run, make test, .ci/run).
set -e
need="build-essential pkg-config clang-format libmicrohttpd-dev libcjson-dev libsqlite3-dev \
sqlite3 libgsl-dev libcmocka-dev libssl-dev python3 python3-pytest curl \
libsuitesparse-dev libopenblas-dev zlib1g-dev \
postgresql libpq-dev"
# the independent SciPy references of tests/integration/test_coupled_reference.py
need="$need python3-scipy python3-numpy"
[ -n "$AVANET_EXTRA_DEPS" ] && need="$need $AVANET_EXTRA_DEPS"
missing=""
for p in $need; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
echo "deps: installing$missing"
if [ "$(id -u)" != 0 ]; then
    echo "deps: missing packages:$missing (run as root, or install them)" >&2
    exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends $missing >/dev/null
