#!/bin/sh
# A small mutation check of the physics tests (docs/testing.md): put one deliberate error
# at a time into a copy of the source, build the copy, run the suites that guard the
# coupled scene, and print which of them catch it. Not part of `make test`: about two
# minutes per mutation on the 2-core build machine.
#
# Usage: scripts/mutate.sh [NAME...]      (no name: every mutation below)
# Env:   MUTATE_DIR (default /tmp/avanet-mutate), MUTATE_SUITES (default: the four below).
# Exit:  0 when every mutation is caught by at least one suite, 1 otherwise.
set -u
ROOT=$(cd "$(dirname "$0")/.." && pwd)
DIR=${MUTATE_DIR:-/tmp/avanet-mutate}
SUITES=${MUTATE_SUITES:-"coupled_reference test_hard test_scene test_property"}

# name|file|text to find (fixed string)|text to put instead|what it breaks
MUTATIONS='coulomb_sign|src/core/friction.c|force = force > 0 ? cap : -cap;|force = force > 0 ? -cap : cap;|Coulomb return mapping with the wrong sign
pole_wider|src/core/poles.c|int inside = off <= 0.5 * pole->width_m + 1e-9;|int inside = off <= 0.5 * pole->width_m + m->w_e + 1e-9;|poles block one column too many on each side
pole_wall_distance|src/core/poles.c|f->dist_m = av_wall_dist(f->dist_m, m->w_e - edge, m->w_e);|(void)edge;|the face beside a pole loses its wall distance
release_minus_1n|src/core/contact.c|cell_force[c] < -tiny|cell_force[c] < -tiny - 1.0|a cell released from its node at R < -1 N instead of R < 0
friction_halved|src/core/friction.c|double cap = m->mu_ground * m->column_normal[c / m->n3];|double cap = 0.5 * m->mu_ground * m->column_normal[c / m->n3];|friction capacity halved
net_weight|src/core/net_mesh.c|double half = 0.5 * AV_STEEL_DENSITY_KG_M3 * prop->area_m2 * net->l0_m[w];|double half = AV_STEEL_DENSITY_KG_M3 * prop->area_m2 * net->l0_m[w];|net nodes twice as heavy as their steel
layer_series|src/core/grid.c|*dist = a_weak ? 0.5 * ha + 0.5 * hb * ratio : 0.5 * hb + 0.5 * ha * ratio;|*dist = 0.5 * (ha + hb) + 0.0 * ratio;|a layer boundary face without the two half cells in series'

run_suite() { # $1 suite, $2 copy; returns 0 when the suite passes
    case $1 in
    coupled_reference)
        (cd "$2" && AVANET_BIN="$2/build/avanet" /usr/bin/python3 -m pytest -q \
            -p no:cacheprovider tests/integration/test_coupled_reference.py) ;;
    test_*) (cd "$2" && "build/tests/$1") ;;
    *) echo "unknown suite $1" >&2; return 2 ;;
    esac
}

failures() { # $1 a suite's log: how many of its tests failed
    n=$(sed -n 's/^\[  FAILED  \] \([0-9][0-9]*\) test.*/\1/p; s/.* \([0-9][0-9]*\) failed.*/\1/p; s/^\([0-9][0-9]*\) failed.*/\1/p' "$1" | tail -n 1)
    echo "${n:-?}"
}

mkdir -p "$DIR"
base="$DIR/base"
rm -rf "$base"
echo "mutate: building a clean copy of the present tree in $base"
mkdir -p "$base"
(cd "$ROOT" && tar cf - --exclude=./build --exclude='./build-*' --exclude=./node_modules \
    --exclude=./web/vendor --exclude=./.git .) | (cd "$base" && tar xf -)
suites_bin=""
for s in $SUITES; do case $s in test_*) suites_bin="$suites_bin build/tests/$s" ;; esac; done
(cd "$base" && make -s -j2 build/avanet $suites_bin >/dev/null) || { echo "mutate: clean build failed"; exit 1; }

missed=0
report="$DIR/report.txt"
: >"$report"
echo "$MUTATIONS" | while IFS='|' read -r name file find put what; do
    if [ $# -gt 0 ]; then
        case " $* " in *" $name "*) ;; *) continue ;; esac
    fi
    copy="$DIR/$name"
    rm -rf "$copy"
    cp -a "$base" "$copy"
    FIND=$find PUT=$put /usr/bin/python3 - "$copy/$file" <<'EOF' || { echo "$name: text not found in $file (the source moved: update the mutation)"; echo "$name|STALE" >>"$report"; continue; }
import os, sys
p = sys.argv[1]
s = open(p).read()
f, t = os.environ["FIND"], os.environ["PUT"]
if s.count(f) != 1:
    sys.exit(1)
open(p, "w").write(s.replace(f, t))
EOF
    if ! (cd "$copy" && make -s -j2 build/avanet $suites_bin >/dev/null 2>&1); then
        echo "$name|does not build" >>"$report"
        continue
    fi
    caught=""
    for s in $SUITES; do
        if ! run_suite "$s" "$copy" >"$copy/$s.log" 2>&1; then
            caught="$caught $s ($(failures "$copy/$s.log"))"
        fi
    done
    echo "$name|${caught:- NONE}|$what" >>"$report"
    echo "mutate: $name:${caught:- NOT CAUGHT}"
    rm -rf "$copy/build"
done
rm -rf "$base/build"

echo
echo "| mutation | what it breaks | caught by (failing tests) |"
echo "|---|---|---|"
while IFS='|' read -r name caught what; do
    echo "| $name | $what | $caught |"
    case $caught in *NONE* | STALE | "does not build") missed=1 ;; esac
done <"$report"
exit $missed
