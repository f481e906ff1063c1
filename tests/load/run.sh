#!/bin/sh
# make load: a fresh daemon on 127.0.0.1, one solved design, then tests/load/load.py with
# 200 connections for 60 s (AVANET_LOAD_SECONDS, AVANET_LOAD_CONNECTIONS to change).
# Prints the client's figures, the daemon's resident memory before, after the load and
# after its queue drained, and the jobs by state. Fails on
#   - any 5xx answer;
#   - any request left unanswered (load.py's failures: no answer, or none within 10 s);
#   - any job not done once the queue drained (every accepted submission is solved);
#   - resident memory growth past AVANET_LOAD_RSS_MB (default 16 MB): drained RSS above
#     the RSS before the load + the bound. Measured growth: 7.1 MB after 10 s, 7.2 MB
#     after 60 s (180 000 requests), so it is the 200 connections' buffers and SQLite's
#     page cache, not the requests; a leak of 100 bytes a request (12 MB over 120 000)
#     would not pass.
# Usage: tests/load/run.sh BUILD/avanet
set -e
BIN=${1:-build/avanet}
DESIGN=tests/data/designs/column.json
SECONDS_=${AVANET_LOAD_SECONDS:-60}
CONN=${AVANET_LOAD_CONNECTIONS:-200}
RSS_MB=${AVANET_LOAD_RSS_MB:-16}
tmp=$(mktemp -d)
trap 'kill "$pid" 2>/dev/null; wait "$pid" 2>/dev/null; rm -rf "$tmp"' EXIT

. scripts/serve-one-job.sh
serve_one_job "$BIN" "$DESIGN"
rss() { sed -n 's/^VmRSS:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$pid/status"; }
# jobs_in STATE: how many jobs the daemon's database holds in that state.
jobs_in() { curl -s "$base/metrics" | sed -n "s/^avanet_jobs{status=\"$1\"} \([0-9]*\)$/\1/p"; }
before=$(rss)
/usr/bin/python3 tests/load/load.py "$port" "$job" "$DESIGN" --connections "$CONN" \
    --seconds "$SECONDS_" >"$tmp/out.json"
after=$(rss)
# Let the jobs the submissions queued be solved (none queued, none running), then look again.
for _ in $(seq 600); do
    [ "$(jobs_in queued)" = 0 ] && [ "$(jobs_in running)" = 0 ] && break
    sleep 0.2
done
drained=$(rss)
cat "$tmp/out.json"
echo "daemon RSS: before $before kB, after the load $after kB, after the queue drained $drained kB"
echo "jobs: $(curl -s "$base/metrics" | grep '^avanet_jobs' | tr '\n' ' ')"

field() { sed -n "s/^ \"$1\": \([0-9]*\).*/\1/p" "$tmp/out.json"; }
fail=0
fivexx=$(field 5xx)
[ "$fivexx" = 0 ] || { echo "load: $fivexx answers were 5xx"; fail=1; }
failures=$(field failures)
[ "$failures" = 0 ] || { echo "load: $failures requests got no answer (see \"failed\")"; fail=1; }
done_=$(jobs_in "done")
accepted=$(sed -n 's/^  "202": \([0-9]*\).*/\1/p' "$tmp/out.json")
for s in queued running failed cancelled; do
    n=$(jobs_in $s)
    [ "$n" = 0 ] || { echo "load: $n jobs $s after the drain"; fail=1; }
done
# the first design and every accepted (202) submission, each a job of its own
[ "$done_" -ge $((1 + ${accepted:-0})) ] ||
    { echo "load: $done_ jobs done, fewer than 1 + $accepted accepted"; fail=1; }
growth=$((drained - before))
[ "$growth" -le $((RSS_MB * 1024)) ] ||
    { echo "load: RSS grew by $growth kB, beyond the bound of $RSS_MB MB"; fail=1; }
[ $fail = 0 ] && echo "load: passed (no 5xx, all answered, all jobs done, RSS +$growth kB <= $RSS_MB MB)"
exit $fail
