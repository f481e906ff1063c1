#!/bin/sh
# Run the test suites under one sanitizer (make test-sanitize, mk/reliability.mk).
# Usage: scripts/sanitize.sh asan|tsan|valgrind BUILD_DIR
#   asan      the unit binaries and the integration suite, built with ASan+UBSan; the
#             property test on 50 of its 200 designs and the hard cases without their
#             refinement runs (the same code on finer grids; the plain run checks them all)
#   tsan      the integration suite (the daemon's threads), built with TSan
#   valgrind  `avanet run` on two reference cases under memcheck (a plain build)
# Sanitizer reports go to files in BUILD_DIR/san-reports (a daemon's stderr is a test's
# log file, and a report there could go unseen); any report file fails the run. Stacks of
# allocations are unwound the fast way (by frame pointers): the slow unwinder, which also
# goes through the uninstrumented libraries (cJSON, SQLite), made the ASan run several
# times slower (the kill -9 test 52 s against 10 s). For a leak report whose stack stops at such
# a library, run again with ASAN_OPTIONS=fast_unwind_on_malloc=0.
set -u
mode=$1
build=$2
root=$(pwd)
reports="$root/$build/san-reports"
rm -rf "$reports"
mkdir -p "$reports"
status=0
t0=$(date +%s)

# AVANET_HARD_REFINE=0: the coupled references' runs on the finest grids and longest spans
# are left to the plain run, as the hard cases' refinements are (the same code again).
integration() {
    AVANET_HARD_REFINE=0 AVANET_BIN="$root/$build/avanet" /usr/bin/python3 -m pytest -q -p no:cacheprovider \
        --durations=5 tests/integration || status=1
}

case "$mode" in
asan)
    export ASAN_OPTIONS="log_path=$reports/asan:detect_leaks=1:halt_on_error=1:strict_string_checks=1"
    export UBSAN_OPTIONS="log_path=$reports/ubsan:print_stacktrace=1:halt_on_error=1"
    AVANET_PROPERTY_DESIGNS=50 AVANET_HARD_REFINE=0 sh tests/run.sh "$build" unit || status=1
    integration
    ;;
tsan)
    export TSAN_OPTIONS="log_path=$reports/tsan:halt_on_error=1:second_deadlock_stack=1"
    integration
    ;;
valgrind)
    out="$reports/result.json"
    # Poles only, then a net (the net's mesh, contact and wire code).
    for case in poles_only two_span; do
        valgrind --error-exitcode=1 --leak-check=full --log-file="$reports/valgrind.%p" \
            "$build/avanet" run "cases/reference/$case.json" -o "$out" --quiet || status=1
    done
    # A clean run leaves its log with "ERROR SUMMARY: 0 errors"; keep only bad logs.
    for f in "$reports"/valgrind.*; do
        grep -q "ERROR SUMMARY: 0 errors" "$f" && rm -f "$f"
    done
    rm -f "$out"
    ;;
*)
    echo "usage: scripts/sanitize.sh asan|tsan|valgrind BUILD_DIR" >&2
    exit 2
    ;;
esac

for f in "$reports"/*; do
    [ -f "$f" ] || continue
    echo "== $mode report $f"
    cat "$f"
    status=1
done
echo "sanitize $mode: $([ $status -eq 0 ] && echo clean || echo FAILED) in $(($(date +%s) - t0)) s"
exit $status
