# serve-one-job.sh — sourced by bench/http.sh and tests/load/run.sh: start a daemon on a
# free loopback port with a fresh database in $tmp and solve one design in it.
# Usage: serve_one_job BIN DESIGN.json; sets pid, port, base and job (exits on failure).
serve_one_job() {
    "$1" serve --listen 127.0.0.1 --port 0 --db "$tmp/serve.db" --web "$tmp/none" \
        --cases "$tmp/none" --workers 1 2>"$tmp/log" &
    pid=$!
    port=""
    for _ in $(seq 100); do
        port=$(sed -n 's/.*listening on http:\/\/[^:]*:\([0-9]*\).*/\1/p' "$tmp/log")
        [ -n "$port" ] && break
        sleep 0.1
    done
    [ -n "$port" ] || { cat "$tmp/log"; exit 1; }
    base="http://127.0.0.1:$port"
    job=$(curl -s -H 'Content-Type: application/json' --data-binary @"$2" \
        "$base/api/v1/designs" | sed -n 's/.*"job":\([0-9]*\).*/\1/p')
    for _ in $(seq 600); do
        curl -s "$base/api/v1/jobs/$job" | grep -q '"status":"done"' && return 0
        sleep 0.2
    done
    echo "job $job not done"
    exit 1
}
