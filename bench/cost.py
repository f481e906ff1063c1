#!/usr/bin/env python3
"""Fit the cost model behind `avanet validate`'s estimated_cost_s and the job's first ETA.

Usage: bench/cost.py BUILD/avanet BUILD/bench/cost_terms [--reuse]

Runs the reference scenes, the hard cases, the example at each preset and periodic rows of
2-32 spans (bench/rows.py), reads each design's cost terms (cost_terms, the counts of
av_design_cost_terms), and fits the seconds per unit of each term by non-negative least
squares on the relative error (each row divided by its measured CPU time: user + system
of the run, which a shared machine disturbs less than the wall clock), so that small and
large runs weigh alike. Prints the coefficients as include/avanet/design.h's #defines, and
a table of estimate over measured time for every run, with the machine's load; writes
the runs to bench/cost_runs.json (--reuse fits again from that file without running).
"""
import glob
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.optimize import nnls

sys.path.insert(0, os.path.dirname(__file__))
import rows  # noqa: E402

NAMES = ["FLOOR", "SETUP", "STEP", "STEP_NET", "STEP_FAIL", "NODE", "DIR_FAIL", "DIR_NL",
         "DIR_NL_NET", "NET_SETTLE", "DIR_NL_STIFF", "STEP_PAPER", "NET_SAG", "NET_CREEP", "EXPLICIT",
         "EXPLICIT_DIR_FAIL", "EXPLICIT_DIR_NL"]
RUNS = os.path.join(os.path.dirname(__file__), "cost_runs.json")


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
        terms = json.loads(t.stdout)["terms"]
        r, wall, _ = rows.run(binary, d)
        os.unlink(path)
        records.append({"name": name, "terms": terms, "cpu_s": rows.run.cpu_s, "wall_s": wall,
                        "status": r["status"]})
        print(f"{name}: {rows.run.cpu_s:.2f} s CPU {r['status']}", file=sys.stderr, flush=True)
    return records


def main():
    binary, terms_bin = sys.argv[1], sys.argv[2]
    if "--reuse" in sys.argv and os.path.exists(RUNS):
        records = json.load(open(RUNS))["runs"]
    else:
        records = measure(binary, terms_bin)
        json.dump({"date": time.strftime("%Y-%m-%d %H:%M"), "load": os.getloadavg(),
                   "runs": records}, open(RUNS, "w"), indent=1)
    a = np.array([r["terms"] for r in records], dtype=float)
    y = np.array([r["cpu_s"] for r in records])
    # the fit is on the runs that ran to their end: a dynamic run past its step cap stops
    # at once (status failed), a diverging one at any time
    fit = np.array([r["status"] == "ok" for r in records])
    scale = a[fit].max(axis=0)
    scale[scale == 0] = 1.0
    coef, _ = nnls((a[fit] / scale) / y[fit][:, None], np.ones(int(fit.sum())))
    coef /= scale
    est = a @ coef
    print(f"cost model fitted {time.strftime('%Y-%m-%d')} on {int(fit.sum())} of {len(y)} runs, "
          f"load average {os.getloadavg()[0]:.2f}\n")
    for n, c in zip(NAMES, coef):
        print(f"#define AV_COST_{n}_S {c:.2g}")
    print("\n| run | status | cpu_s | estimate_s | ratio |\n|---|---|---|---|---|")
    for r, e in zip(records, est):
        print(f"| {r['name']} | {r['status']} | {r['cpu_s']:.3f} | {e:.3f} | {e / r['cpu_s']:.2f} |")
    ratio = est / y
    within = (ratio <= 1.5) & (ratio >= 1 / 1.5)
    print(f"\nratio estimate / measured over the {int(fit.sum())} runs fitted (status ok): "
          f"{ratio[fit].min():.2f} to {ratio[fit].max():.2f}, within 1.5x on "
          f"{int(np.sum(within & fit))}; over all {len(y)}: within 1.5x on {int(np.sum(within))}")


if __name__ == "__main__":
    main()
