#!/bin/sh
# Run the libFuzzer targets (make fuzz, make fuzz-regress; mk/reliability.mk).
# Usage: scripts/fuzz.sh FUZZ_BUILD SECONDS TARGET...
# SECONDS 0 runs every input of tests/fuzz/corpus/TARGET once (the regression inputs
# included). Otherwise each target fuzzes for SECONDS, starting from that corpus; new
# inputs go to FUZZ_BUILD/work/TARGET (the committed corpus stays as it is) and a crash
# to FUZZ_BUILD/artifacts/TARGET/, to be copied into the corpus with its fix.
# FUZZ_RUNS=N (as `make test` sets it) replaces the time limit by N executions from seed
# FUZZ_SEED (default 1) and an empty work folder: the same inputs on every machine, so a
# run that passed here passes in CI.
set -u
build=$1
seconds=$2
shift 2
status=0
for t in "$@"; do
    bin="$build/fuzz_$t"
    corpus="tests/fuzz/corpus/$t"
    work="$build/work/$t"
    art="$build/artifacts/$t/"
    mkdir -p "$work" "$art"
    if [ "$seconds" -eq 0 ]; then
        "$bin" -runs=0 "$corpus" 2>"$build/fuzz_$t.log" || {
            cat "$build/fuzz_$t.log"
            status=1
        }
        echo "fuzz $t: $(ls "$corpus" | wc -l) corpus inputs replayed, status $status"
        continue
    fi
    if [ -n "${FUZZ_RUNS:-}" ]; then
        rm -rf "$work"
        mkdir -p "$work"
        limit="-runs=$FUZZ_RUNS -seed=${FUZZ_SEED:-1}"
    else
        limit="-max_total_time=$seconds"
    fi
    t0=$(date +%s)
    # shellcheck disable=SC2086
    "$bin" $limit -max_len=65536 -timeout=30 -rss_limit_mb=2048 \
        -print_final_stats=1 -artifact_prefix="$art" "$work" "$corpus" \
        2>"$build/fuzz_$t.log"
    rc=$?
    grep -E "^stat::number_of_executed_units|^stat::new_units_added|cov: " "$build/fuzz_$t.log" |
        tail -n 3
    if [ $rc -ne 0 ]; then
        tail -n 60 "$build/fuzz_$t.log"
        echo "fuzz $t: FAILED (artifacts in $art)"
        status=1
    else
        echo "fuzz $t: clean ($(echo $limit | sed 's/-max_total_time=\([0-9]*\)/\1 s/')) in $(($(date +%s) - t0)) s"
    fi
done
exit $status
