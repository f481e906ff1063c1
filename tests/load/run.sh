#!/bin/sh
# make load: a fresh daemon on 127.0.0.1, one solved design, then tests/load/load.py with
# 200 connections for 60 s (AVANET_LOAD_SECONDS, AVANET_LOAD_CONNECTIONS to change).
# Prints the client's figures and the daemon's resident memory before and after; fails
# on any 5xx answer.
# Usage: tests/load/run.sh BUILD/avanet
set -e
BIN=${1:-build/avanet}
DESIGN=tests/data/designs/column.json
SECONDS_=${AVANET_LOAD_SECONDS:-60}
CONN=${AVANET_LOAD_CONNECTIONS:-200}
tmp=$(mktemp -d)
trap 'kill "$pid" 2>/dev/null; wait "$pid" 2>/dev/null; rm -rf "$tmp"' EXIT

. scripts/serve-one-job.sh
serve_one_job "$BIN" "$DESIGN"
rss() { sed -n 's/^VmRSS:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$pid/status"; }
before=$(rss)
/usr/bin/python3 tests/load/load.py "$port" "$job" "$DESIGN" --connections "$CONN" \
    --seconds "$SECONDS_" >"$tmp/out.json"
after=$(rss)
# Let the queue the submissions filled drain, then look again.
for _ in $(seq 300); do
    curl -s "$base/api/v1/health" | grep -q '"queue":0,' && break
    sleep 0.2
done
drained=$(rss)
cat "$tmp/out.json"
echo "daemon RSS: before $before kB, after the load $after kB, after the queue drained $drained kB"
echo "jobs: $(curl -s "$base/metrics" | grep '^avanet_jobs' | tr '\n' ' ')"
fivexx=$(sed -n 's/.*"5xx": \([0-9]*\).*/\1/p' "$tmp/out.json")
[ "$fivexx" = 0 ] || { echo "load: $fivexx answers were 5xx"; exit 1; }
