#!/usr/bin/env python3
"""Cost of periodic rows of barriers against their length, and the linear pole scene
against SciPy's sparse LU of the same system.

Usage: bench/rows.py BUILD/avanet [--spans 2,4,8,16,32] [--preset draft] [--days 1]
       bench/rows.py BUILD/avanet --five     (five spans, 2.5 m of snow, 5 days, standard)
       bench/rows.py BUILD/avanet --emit N   (print the N-span design and stop)
       bench/rows.py BUILD/avanet --scipy    (the linear pole scene against SciPy)

A row of N spans of 4 m on periodic sides: poles 3 m high every 4 m, a "row" net with a
0.3 m mesh, 2.5 m of snow in three layers (350 / 250 / 150 kg/m3) on a 38 degree slope.
Prints one row per length: unknowns' scale (cells), wall time, iterations, time per
iteration, peak resident memory of the run, and the fitted exponent of time per iteration
against the number of spans.

The pole scene: steady linear creep (linear bonds that never fail, one creep step) past one
pole on periodic sides, 160 x 80 cells (4 m across, 2 m of snow, 2.5 cm cells). Its
reference is SciPy's sparse LU (`spsolve`) of a linear system of the same size and
pattern, assembled in Python: one unknown per free cell, a face to each neighbour across
the slope (periodic) and up the pack, the ground under the first row, the pole's cells
held. Both times are of the whole job: avanet's run from the design file to the result
(process start included), SciPy's assembly and solve; each the best of five, both on
one BLAS thread.
"""
import json
import math
import os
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


def pole_scene():
    lay = layer(2.0, 300)
    lay["ice"]["failure_stress_pa"] = None
    return {
        "name": "Steady linear creep past one pole, periodic, 160 x 80 cells",
        "slope": {"angle_deg": 35, "ground_friction_deg": 40, "ground_class": "III"},
        "snowpack": {"length_m": 4.0, "width_m": 4.0, "sides": "periodic", "layers": [lay]},
        "structure": {"poles": [{"x2_m": 2.0, "width_m": 0.2, "height_m": 2.5}]},
        "simulation": {"duration_s": 3600, "time_step_s": 3600, "accuracy": "draft",
                       "cell_m": 0.025, "integrator": "quasi-static", "stencil": "compact"},
    }


def scipy_pole(n2=160, n3=80, pole=(76, 84)):
    """Assemble and solve the pole scene's linear system with SciPy; returns seconds."""
    import numpy as np
    import scipy.sparse as sp
    from scipy.sparse.linalg import spsolve
    t0, c0 = time.monotonic(), time.process_time()
    free = np.ones((n2, n3), dtype=bool)
    free[pole[0]:pole[1], :] = False
    index = -np.ones((n2, n3), dtype=np.int64)
    index[free] = np.arange(free.sum())
    rows_, cols, vals = [], [], []
    diag = np.zeros(free.sum())
    k_side, k_up, k_ground = 1.0, 4.0, 8.0
    for c2 in range(n2):
        for c3 in range(n3):
            i = index[c2, c3]
            if i < 0:
                continue
            for d2, d3, k in ((1, 0, k_side), (-1, 0, k_side), (0, 1, k_up), (0, -1, k_up)):
                b2, b3 = (c2 + d2) % n2, c3 + d3
                if b3 < 0:
                    diag[i] += k_ground
                    continue
                if b3 >= n3:
                    continue
                diag[i] += k
                j = index[b2, b3]
                if j >= 0:
                    rows_.append(i)
                    cols.append(j)
                    vals.append(-k)
    n = len(diag)
    a = sp.csc_matrix((np.concatenate([vals, diag]),
                       (np.concatenate([rows_, np.arange(n)]), np.concatenate([cols, np.arange(n)]))),
                      shape=(n, n))
    c1 = time.process_time()
    x = spsolve(a, np.ones(n))
    assert np.all(np.isfinite(x))
    return time.monotonic() - t0, time.process_time() - c0, time.process_time() - c1


def run(binary, design, env=None):
    """Runs one design; returns (result, wall seconds, peak RSS in MiB of the child)."""
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(design, f)
        path = f.name
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    out = subprocess.run([binary, "run", path, "--quiet"], capture_output=True, text=True,
                         env=env)
    wall = time.monotonic() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    try:  # a failed run (exit 3) still writes its result
        result = json.loads(out.stdout)
    except ValueError:
        raise SystemExit(f"{path}: exit {out.returncode}: {out.stdout[:400]} {out.stderr[:400]}")
    os.unlink(path)
    run.cpu_s = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    return result, wall, max(after.ru_maxrss, before.ru_maxrss) / 1024.0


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
    if "--scipy" in args:
        # Both sides on one BLAS thread: avanet runs one by default, and numpy's OpenBLAS
        # (loaded with scipy, after this) would otherwise add its threads' spinning to the
        # Python process's CPU time. avanet keeps the caller's environment.
        child_env = dict(os.environ)
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
        runs, refs = [], []
        for _ in range(5):  # the best of five of each: the machine is shared
            r, wall, rss = run(binary, pole_scene(), child_env)
            runs.append((run.cpu_s, wall))
            refs.append(scipy_pole())
        cpu, wall = min(runs)
        ref_wall = min(x[0] for x in refs)
        ref_cpu = min(x[1] for x in refs)
        ref_solve = min(x[2] for x in refs)
        print(f"linear pole scene {r['numerics']['cells'][0]} x {r['numerics']['cells'][1]} "
              f"(status {r['status']}), CPU s, best of 5: avanet's whole run {cpu:.3f} "
              f"(wall {wall:.3f}); SciPy assembly + spsolve {ref_cpu:.3f} (wall {ref_wall:.3f}), "
              f"spsolve alone {ref_solve:.3f}; ratio avanet / SciPy {cpu / ref_cpu:.2f}, "
              f"to spsolve alone {cpu / ref_solve:.2f}; load {os.getloadavg()[0]:.2f}")
        return
    if five:
        r, wall, rss = run(binary, row(5, "standard", 5.0))
        n = r["numerics"]
        print(f"five-span row, 2.5 m of snow, 5 days, standard: {wall:.1f} s "
              f"({run.cpu_s:.1f} s CPU), "
              f"{n['steps']} steps, {n['iterations']} iterations, status {r['status']}, "
              f"estimated {estimate(binary, row(5, 'standard', 5.0)):.1f} s")
        return
    spans = [int(s) for s in opt["--spans"].split(",")]
    print("| spans | cells | status | wall_s | cpu_s | estimate_s | iterations | "
          "cpu ms/iteration | peak_rss_mib |")
    print("|---|---|---|---|---|---|---|---|---|")
    per = []
    for s in spans:
        d = row(s, opt["--preset"], float(opt["--days"]))
        r, wall, rss = run(binary, d)
        n = r["numerics"]
        it = max(n["iterations"], 1)
        per.append(run.cpu_s / it)
        print(f"| {s} | {n['cells'][0]} x {n['cells'][1]} | {r['status']} | {wall:.2f} | "
              f"{run.cpu_s:.2f} | {estimate(binary, d):.2f} | {it} | {1e3 * run.cpu_s / it:.1f} | "
              f"{rss:.0f} |", flush=True)
    if len(spans) > 1:
        print(f"\nexponent of CPU time per iteration against spans: {fit(spans, per):.2f} "
              f"(load average {os.getloadavg()[0]:.2f})")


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
