#!/usr/bin/env python3
"""The error estimate (numerics.error_estimate, src/io/estimate.c) against the true error.

For each scene: the run at a preset with its estimate, and a converged reference at a
quarter of the preset's cell size and time step (fine's tolerance and quadrature), whose
own error u is estimated the same way from half the cell size. The true error e of the
run is then known within e +- u; the estimate holds when (e - u) / 3 <= est <= 3 (e + u),
or when estimate and band both lie below 1e-4 (equilibrium noise). Writes a Markdown table
to stdout (`make bench-estimate` writes bench/estimate.md).

usage: estimate.py BINARY [--preset standard] [SCENE.json ...]
"""
import json
import math
import os
import subprocess
import sys
import tempfile

FIGURES = ["structure_force_n", "max_wire_tension_n", "max_anchor_force_n", "max_pole_force_n",
           "max_deflection_m"]
DEFAULT_SCENES = ["cases/reference/poles_only.json", "cases/reference/symmetric.json",
                  "cases/reference/two_span.json", "cases/reference/deep_row.json",
                  "cases/reference/free_row.json", "cases/example.json",
                  "bench/scenes/periodic_row_2x4m_deep.json"]
PRESET_KNOBS = {"draft": (0.1, 3600.0), "standard": (0.05, 1800.0), "fine": (0.0125, 900.0)}


def run(binary, design, sim):
    d = json.loads(json.dumps(design))
    d["simulation"].update(sim)
    d["simulation"]["output_every_s"] = d["simulation"]["duration_s"]
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as fh:
        json.dump(d, fh)
        path = fh.name
    try:
        out = subprocess.run([binary, "run", path, "--quiet"], capture_output=True, text=True,
                             check=True)
    finally:
        os.unlink(path)
    return json.loads(out.stdout)


def main(argv):
    binary, args = argv[1], argv[2:]
    preset = "standard"
    if args[:1] == ["--preset"]:
        preset, args = args[1], args[2:]
    scenes = args or DEFAULT_SCENES
    cell, step = PRESET_KNOBS[preset]
    print(f"Error estimate at {preset} ({cell} m, {step:g} s) against a reference at "
          f"{cell / 4} m, {step / 4:g} s (its own error u from {cell / 2} m).\n")
    print("| scene | figure | run | estimate | true error | ref. error u | est / true | holds |")
    print("|---|---|---|---|---|---|---|---|")
    for path in scenes:
        design = json.load(open(path))
        name = os.path.basename(path)[:-5]
        r = run(binary, design, {"accuracy": preset, "error_estimate": True, "cell_m": None,
                                 "time_step_s": None, "quadrature": None, "tolerance": None})
        fine = {"accuracy": "fine", "error_estimate": False, "quadrature": None,
                "tolerance": None}
        ref = run(binary, design, dict(fine, cell_m=cell / 4, time_step_s=step / 4))
        ref2 = run(binary, design, dict(fine, cell_m=cell / 2, time_step_s=step / 2))
        est = r["numerics"]["error_estimate"]
        for fig in FIGURES:
            f, fr, fr2 = r["summary"][fig], ref["summary"][fig], ref2["summary"][fig]
            x = (est or {}).get(fig, {}).get("relative")
            if not fr or x is None:
                continue
            e, u = abs(f - fr) / abs(fr), abs(fr - fr2) / abs(fr)
            holds = (e - u) / 3 <= x <= 3 * (e + u) or max(x, e + u) < 1e-4
            ratio = f"{x / e:.2f}" if e > 0 else "—"
            print(f"| {name} | {fig} | {f:.6g} | {x:.2e} | {e:.2e} | {u:.2e} | {ratio} | "
                  f"{'yes' if holds else 'no'} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
