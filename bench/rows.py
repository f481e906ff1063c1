#!/usr/bin/env python3
"""Cost of periodic rows of barriers against their length, and the linear pole scene
against SciPy's sparse LU of the same system.

Usage: bench/rows.py BUILD/avanet [--spans 2,4,8,16,32] [--preset draft] [--days 1]
       bench/rows.py BUILD/avanet --five     (five spans, 2.5 m of snow, 5 days, standard)
       bench/rows.py BUILD/avanet --emit N   (print the N-span design and stop)

A row of N spans of 4 m on periodic sides: poles 3 m high every 4 m, a "row" net with a
0.3 m mesh, 2.5 m of snow in three layers (350 / 250 / 150 kg/m3) on a 38 degree slope.
Prints one row per length: unknowns' scale (cells), wall time, iterations, time per
iteration, peak resident memory of the run, and the fitted exponent of time per iteration
against the number of spans.
"""
import json
import math
import resource
import subprocess
import sys
import tempfile
import time

LAYERS = [(1.0, 350), (0.9, 250), (0.6, 150)]


def layer(thickness, density):
    return {"thickness_m": thickness, "density_kg_m3": density, "coordination": 3.5,
            "grain_diameter_m": 0.002,
            "ice": {"young_pa": 9.0e9, "viscosity_pa_s": 1.0e11, "exponent": 1.0,
                    "failure_stress_pa": 2.0e5},
            "fabric": {"phi_density": "uniform"}}


def row(spans, preset="draft", days=1.0):
    width = 4.0 * spans
    return {
        "name": f"Periodic row of {spans} spans of 4 m, 2.5 m of snow in three layers",
        "slope": {"angle_deg": 38, "ground_friction_deg": 28, "ground_class": "III"},
        "snowpack": {"length_m": 6.0, "width_m": width, "sides": "periodic",
                     "layers": [layer(t, d) for t, d in LAYERS]},
        "structure": {
            "poles": [{"x2_m": 2.0 + 4.0 * k, "width_m": 0.15, "height_m": 3.0}
                      for k in range(spans)],
            "net": {"layout": "row", "mesh_m": 0.3, "sag_m": 0.3, "contact_size_m": 0.1,
                    "wire": {"young_pa": 1.6e11, "area_m2": 2.0e-5, "breaking_load_n": 3.0e4},
                    "perimeter": {"young_pa": 1.6e11, "area_m2": 1.2e-4,
                                  "breaking_load_n": 2.0e5}}},
        "simulation": {"duration_s": days * 86400.0, "accuracy": preset,
                       "integrator": "quasi-static", "stencil": "compact"},
    }


def run(binary, design):
    """Runs one design; returns (result, wall seconds, peak RSS in MiB of the child)."""
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(design, f)
        path = f.name
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t0 = time.monotonic()
    out = subprocess.run([binary, "run", path, "--quiet"], capture_output=True, text=True)
    wall = time.monotonic() - t0
    rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    if out.returncode not in (0, 1):
        raise SystemExit(f"{path}: exit {out.returncode}: {out.stdout[:400]} {out.stderr[:400]}")
    return json.loads(out.stdout), wall, max(rss, before) / 1024.0


def fit(xs, ys):
    lx = [math.log(x) for x in xs]
    ly = [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)


def main():
    binary = sys.argv[1]
    args = sys.argv[2:]
    opt = {"--spans": "2,4,8,16,32", "--preset": "draft", "--days": "1"}
    five = "--five" in args
    if "--emit" in args:
        print(json.dumps(row(int(args[args.index("--emit") + 1])), indent=2))
        return
    for k in opt:
        if k in args:
            opt[k] = args[args.index(k) + 1]
    if five:
        r, wall, rss = run(binary, row(5, "standard", 5.0))
        n = r["numerics"]
        print(f"five-span row, 2.5 m of snow, 5 days, standard: {wall:.1f} s, "
              f"{n['steps']} steps, {n['iterations']} iterations, status {r['status']}, "
              f"estimated {estimate(binary, row(5, 'standard', 5.0)):.1f} s")
        return
    spans = [int(s) for s in opt["--spans"].split(",")]
    print("| spans | cells | status | wall_s | estimate_s | iterations | ms/iteration | peak_rss_mib |")
    print("|---|---|---|---|---|---|---|---|")
    per = []
    for s in spans:
        d = row(s, opt["--preset"], float(opt["--days"]))
        r, wall, rss = run(binary, d)
        n = r["numerics"]
        it = max(n["iterations"], 1)
        per.append(wall / it)
        print(f"| {s} | {n['cells'][0]} x {n['cells'][1]} | {r['status']} | {wall:.2f} | "
              f"{estimate(binary, d):.2f} | {it} | {1e3 * wall / it:.1f} | {rss:.0f} |",
              flush=True)
    if len(spans) > 1:
        print(f"\nexponent of time per iteration against spans: {fit(spans, per):.2f}")


def estimate(binary, design):
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(design, f)
        path = f.name
    out = subprocess.run([binary, "validate", path], capture_output=True, text=True)
    try:
        return json.loads(out.stdout)["estimated_cost_s"]
    except (ValueError, KeyError):
        return float("nan")


if __name__ == "__main__":
    main()
