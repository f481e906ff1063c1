#!/bin/sh
# Run every test: the cmocka unit suites, then the integration and browser suites.
# Usage: tests/run.sh BUILD_DIR [unit|integration]. Exits non-zero on any failure and
# ends with one line "tests: N passed, M failed, K skipped" (a skipped test is one that
# ran its checks but reports a part it cannot check yet, as the hard cases' pending
# refinements). Each suite's output ends with the seconds it took ("-- 12 s"), so a slow CI
# log shows where its time went.
BUILD=${1:-build}
ONLY=${2:-all}
passed=0
failed=0
skipped=0
log=$(mktemp)
trap 'rm -f "$log"' EXIT

count() { # $1 = pattern with one number group, from $log
    sed -n "$1" "$log" | head -n 1
}

if [ "$ONLY" = all ] || [ "$ONLY" = unit ]; then
    for t in "$BUILD"/tests/test_*; do
        [ -x "$t" ] || continue
        echo "== $(basename "$t")"
        t0=$(date +%s)
        "$t" >"$log" 2>&1
        rc=$?
        cat "$log"
        echo "-- $(($(date +%s) - t0)) s"
        p=$(count 's/^\[  PASSED  \] \([0-9]*\) test.*/\1/p')
        f=$(count 's/^\[  FAILED  \] \([0-9]*\) test.*/\1/p')
        k=$(count 's/^\[  SKIPPED \] \([0-9][0-9]*\) test.*/\1/p')
        skipped=$((skipped + ${k:-0}))
        passed=$((passed + ${p:-0}))
        failed=$((failed + ${f:-0}))
        if [ $rc -ne 0 ] && [ -z "$f" ]; then failed=$((failed + 1)); fi
    done
fi

if [ "$ONLY" = all ] || [ "$ONLY" = integration ]; then
    if ls tests/integration/test_*.py >/dev/null 2>&1; then
        echo "== integration (pytest)"
        t0=$(date +%s)
        AVANET_BIN="$PWD/$BUILD/avanet" /usr/bin/python3 -m pytest -q -p no:cacheprovider \
            --durations=5 tests/integration >"$log" 2>&1
        rc=$?
        cat "$log"
        echo "-- $(($(date +%s) - t0)) s"
        p=$(sed -n 's/.* \([0-9][0-9]*\) passed.*/\1/p; s/^\([0-9][0-9]*\) passed.*/\1/p' "$log" | tail -n 1)
        f=$(sed -n 's/.* \([0-9][0-9]*\) failed.*/\1/p; s/^\([0-9][0-9]*\) failed.*/\1/p' "$log" | tail -n 1)
        e=$(sed -n 's/.* \([0-9][0-9]*\) error.*/\1/p' "$log" | tail -n 1)
        k=$(sed -n 's/.* \([0-9][0-9]*\) skipped.*/\1/p; s/^\([0-9][0-9]*\) skipped.*/\1/p' "$log" | tail -n 1)
        skipped=$((skipped + ${k:-0}))
        passed=$((passed + ${p:-0}))
        failed=$((failed + ${f:-0} + ${e:-0}))
        if [ $rc -ne 0 ] && [ -z "$f$e" ]; then failed=$((failed + 1)); fi
    fi
    for t in tests/browser/*.test.mjs; do
        [ -f "$t" ] || continue
        echo "== browser suite (node --test)"
        t0=$(date +%s)
        sh tests/browser/run.sh "$BUILD" >"$log" 2>&1
        rc=$?
        cat "$log"
        echo "-- $(($(date +%s) - t0)) s"
        p=$(sed -n 's/^# pass \([0-9]*\)/\1/p' "$log" | tail -n 1)
        f=$(sed -n 's/^# fail \([0-9]*\)/\1/p' "$log" | tail -n 1)
        k=$(sed -n 's/^# skipped \([0-9]*\)/\1/p' "$log" | tail -n 1)
        skipped=$((skipped + ${k:-0}))
        passed=$((passed + ${p:-0}))
        failed=$((failed + ${f:-0}))
        if [ $rc -ne 0 ] && [ "${f:-0}" = 0 ]; then failed=$((failed + 1)); fi
        break
    done
fi

echo "tests: $passed passed, $failed failed, $skipped skipped"
[ "$failed" -eq 0 ] && [ "$passed" -gt 0 ]
