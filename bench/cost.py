#!/usr/bin/env python3
"""Fit the cost model behind `avanet validate`'s estimated_cost_s and the job's first ETA.

Usage: bench/cost.py BUILD/avanet BUILD/bench/cost_terms [--reuse] [--price]

Runs the reference scenes, the hard cases, the example at each preset and periodic rows of
2-32 spans (bench/rows.py), reads each design's cost terms (cost_terms, the counts of
av_design_cost_terms), and fits the seconds per unit of each term by non-negative least
squares on the relative error (each row divided by its measured CPU time: user + system
of the run, which a shared machine disturbs less than the wall clock), so that small and
large runs weigh alike. The estimate is promised within a factor on every run, so the fit
minimises the largest factor between estimate and measured time over the runs (a linear
program on 1 - t <= ratio <= 1 + 1.5 t), not the sum of squares, which let the odd run
stray past the factor to bring many closer. A run under 0.3 s of CPU is timed three times
and its median kept: at 0.02 s a run's CPU time varies by a quarter between two
measurements. Prints the coefficients as include/avanet/design.h's #defines, and a table
of estimate over measured time for every run, with the machine's load; writes the runs to
bench/cost_runs.json (two passes over the runs for a fit, each held to the factor, so that
one pass's noise does not set a coefficient; one pass for --price). --reuse fits again
from that file without running; --price does not fit but prices the runs with the
estimate the build itself makes (cost_terms' estimate_s, design.h's coefficients):
`make bench-cost-price`, the check of a fit on runs it was not fitted to.
"""
import glob
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.optimize import linprog

sys.path.insert(0, os.path.dirname(__file__))
import rows  # noqa: E402

NAMES = ["FLOOR", "SETUP", "STEP", "STEP_NET", "STEP_FAIL", "NODE", "DIR_FAIL", "DIR_NL",
         "DIR_NL_NET", "NET_SETTLE", "DIR_NL_STIFF", "STEP_PAPER", "NET_SAG", "NET_CREEP", "EXPLICIT",
         "EXPLICIT_DIR_FAIL", "EXPLICIT_DIR_NL"]
RUNS = os.path.join(os.path.dirname(__file__), "cost_runs.json")
SHORT_S = 0.3


def minimax(a, y):
    """Non-negative c minimising t with 1 - t <= a_i c / y_i <= 1 + 1.5 t for every run
    (a factor f either way is 1 - 1/f .. 1 + (f - 1): at f = 1.5, -1/3 and +1/2), columns
    scaled to 1 for the solver; returns c and t."""
    rel = a / y[:, None]
    scale = rel.max(axis=0)
    scale[scale == 0] = 1.0
    rel = rel / scale
    m, k = rel.shape
    ones = np.ones((m, 1))
    res = linprog(np.r_[np.zeros(k), 1.0],
                  A_ub=np.vstack([np.hstack([rel, -1.5 * ones]), np.hstack([-rel, -ones])]),
                  b_ub=np.r_[np.ones(m), -np.ones(m)], bounds=[(0, None)] * (k + 1))
    if res.status != 0:
        raise SystemExit(f"cost fit: {res.message}")
    return res.x[:k] / scale, res.x[k]


def designs():
    out = []
    for path in sorted(glob.glob("cases/reference/*.json")) + sorted(glob.glob("cases/hard/*.json")):
        if path.endswith("expected.json"):
            continue
        out.append((path.split("/")[-1][:-5], json.load(open(path))))
    base = json.load(open("cases/example.json"))
    for preset in ("draft", "standard", "fine"):
        d = json.loads(json.dumps(base))
        d["simulation"]["accuracy"] = preset
        out.append((f"example_{preset}", d))
    # the per-direction terms: failing linear bonds at finer quadratures, non-linear bonds,
    # and the dynamic integrator on the same scenes
    for name in ("two_span", "poles_only"):
        ref = json.load(open(f"cases/reference/{name}.json"))
        for q in ([16, 16], [32, 32], [64, 64]):
            d = json.loads(json.dumps(ref))
            d["simulation"]["quadrature"] = q
            out.append((f"{name}_q{q[0]}", d))
        for tag, exponent in (("nl2", 2.0), ("nl3", 3.0)):
            d = json.loads(json.dumps(ref))
            for lay in d["snowpack"]["layers"]:
                lay["ice"]["exponent"] = exponent
            out.append((f"{name}_{tag}", d))
        d = json.loads(json.dumps(ref))
        d["simulation"]["integrator"] = "dynamic"
        out.append((f"{name}_dynamic", d))
        d = json.loads(json.dumps(d))
        for lay in d["snowpack"]["layers"]:
            lay["ice"]["exponent"] = 3.0
        out.append((f"{name}_dynamic_nl3", d))
        # the two above stop at once, past the explicit step cap: the same scenes over a
        # few hundred explicit steps run to their end and price the per-direction terms
        for tag, exponent, seconds in (("", 1.0, 0.05), ("_nl3", 3.0, 0.005)):
            d = json.loads(json.dumps(ref))
            d["simulation"].update(integrator="dynamic", duration_s=seconds,
                                   time_step_s=seconds, output_every_s=seconds)
            for lay in d["snowpack"]["layers"]:
                lay["ice"]["exponent"] = exponent
            out.append((f"{name}_dynamic{tag}_{int(seconds * 1000)}ms", d))
    for s in (2, 4, 8, 16, 32):
        out.append((f"row_{s}_draft", rows.row(s, "draft", 1.0)))
    out.append(("row_5_standard_5d", rows.row(5, "standard", 5.0)))
    return out


def measure(binary, terms_bin):
    records = []
    for name, d in designs():
        # the terms price one solve; the companion of an error estimate is priced as another
        d["simulation"]["error_estimate"] = False
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            json.dump(d, f)
            path = f.name
        t = subprocess.run([terms_bin, path], capture_output=True, text=True)
        if t.returncode != 0:
            print(f"skip {name}: {t.stderr.strip()[:120]}", file=sys.stderr)
            continue
        counted = json.loads(t.stdout)
        terms = counted["terms"]
        r, wall, _ = rows.run(binary, d)
        cpu = [rows.run.cpu_s]
        if cpu[0] < SHORT_S:
            for _ in range(2):
                rows.run(binary, d)
                cpu.append(rows.run.cpu_s)
        os.unlink(path)
        records.append({"name": name, "terms": terms, "estimate_s": counted["estimate_s"],
                        "cpu_s": float(np.median(cpu)), "wall_s": wall, "status": r["status"]})
        print(f"{name}: {rows.run.cpu_s:.2f} s CPU {r['status']}", file=sys.stderr, flush=True)
    return records


def main():
    binary, terms_bin = sys.argv[1], sys.argv[2]
    if "--reuse" in sys.argv and os.path.exists(RUNS):
        records = json.load(open(RUNS))["runs"]
    else:
        # a fit is made on two passes over the runs, each run's two measurements both held
        # to the factor: one pass's noise (some 5-10 % on the shortest runs) does not move
        # the coefficients; pricing (--price) measures once
        records = measure(binary, terms_bin)
        if "--price" not in sys.argv:
            records += measure(binary, terms_bin)
        json.dump({"date": time.strftime("%Y-%m-%d %H:%M"), "load": os.getloadavg(),
                   "runs": records}, open(RUNS, "w"), indent=1)
    a = np.array([r["terms"] for r in records], dtype=float)
    y = np.array([r["cpu_s"] for r in records])
    # the fit is on the runs that ran to their end: a dynamic run past its step cap stops
    # at once (status failed), a diverging one at any time
    fit = np.array([r["status"] == "ok" for r in records])
    if "--price" in sys.argv:
        # the build's own estimate, with the coefficients design.h compiled into it
        est = np.array([r["estimate_s"] for r in records])
        print(f"runs priced with design.h's coefficients {time.strftime('%Y-%m-%d')}, "
              f"load average {os.getloadavg()[0]:.2f}")
    else:
        coef, worst = minimax(a[fit], y[fit])
        # three significant digits, as design.h holds them: price with what is printed
        coef = np.array([float(f"{c:.3g}") for c in coef])
        print(f"cost model fitted {time.strftime('%Y-%m-%d')} on {int(fit.sum())} of {len(y)} "
              f"runs, load average {os.getloadavg()[0]:.2f}: estimates within "
              f"{1 - worst:.2f} to {1 + 1.5 * worst:.2f} of the measured times\n")
        for n, c in zip(NAMES, coef):
            print(f"#define AV_COST_{n}_S {c:.3g}")
        est = a @ coef
    print("\n| run | status | cpu_s | estimate_s | ratio |\n|---|---|---|---|---|")
    for r, e in zip(records, est):
        print(f"| {r['name']} | {r['status']} | {r['cpu_s']:.3f} | {e:.3f} | {e / r['cpu_s']:.2f} |")
    ratio = est / y
    within = (ratio <= 1.5) & (ratio >= 1 / 1.5)
    print(f"\nratio estimate / measured over the {int(fit.sum())} runs that end ok: "
          f"{ratio[fit].min():.2f} to {ratio[fit].max():.2f}, within 1.5x on "
          f"{int(np.sum(within & fit))}; over all {len(y)}: within 1.5x on {int(np.sum(within))}")
    outside = [f"{r['name']} {q:.2f}" for r, q, ok in zip(records, ratio, fit) if ok and
               not (1 / 1.5 <= q <= 1.5)]
    print("runs that end ok outside 1.5x: " + (", ".join(outside) if outside else "none"))


if __name__ == "__main__":
    main()
