#!/bin/sh
# HTTP latency of avanet serve under wrk (32 connections, 2 threads, 10 s each):
#   GET  /api/v1/health
#   GET  /api/v1/jobs/{id}/result   a finished job's result, read from the SQLite cache
#   POST /api/v1/designs            a design solved before (answered "cached": true)
# Usage: bench/http.sh BUILD/avanet [DESIGN.json]. Prints p50 and p99 per endpoint.
set -e
BIN=${1:-build/avanet}
DESIGN=${2:-tests/data/designs/two_span.json}
DUR=${AVANET_BENCH_DURATION:-10s}
tmp=$(mktemp -d)
trap 'kill "$pid" 2>/dev/null; wait "$pid" 2>/dev/null; rm -rf "$tmp"' EXIT

. scripts/serve-one-job.sh
serve_one_job "$BIN" "$DESIGN"

cat >"$tmp/post.lua" <<LUA
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
local f = io.open("$DESIGN", "rb")
wrk.body = f:read("*a")
f:close()
LUA

run() { # label, then wrk arguments
    label=$1
    shift
    out=$(wrk -t2 -c32 -d"$DUR" --latency "$@")
    p50=$(echo "$out" | awk '$1 == "50%" {print $2}')
    p99=$(echo "$out" | awk '$1 == "99%" {print $2}')
    rps=$(echo "$out" | awk '/Requests\/sec/ {print $2}')
    non2xx=$(echo "$out" | awk '/Non-2xx/ {print $NF}')
    printf '%-34s p50 %-9s p99 %-9s %10s req/s%s\n' "$label" "$p50" "$p99" "$rps" \
        "${non2xx:+ (non-2xx: $non2xx)}"
}

echo "bench-http: wrk -t2 -c32 -d$DUR, $(nproc) cores, design $DESIGN"
run "GET /api/v1/health" "$base/api/v1/health"
run "GET /api/v1/jobs/$job/result (cached)" "$base/api/v1/jobs/$job/result"
run "POST /api/v1/designs (cached: true)" -s "$tmp/post.lua" "$base/api/v1/designs"
