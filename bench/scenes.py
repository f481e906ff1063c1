#!/usr/bin/env python3
"""Run every reference scene and the example at each accuracy preset and print what it costs.

Usage: bench/scenes.py BUILD/avanet [CASE.json ...]
Prints one row per scene and preset: wall time, steps, iterations per step and the
headline figures of the result, so accuracy and its price can be read side by side.
"""
import glob
import json
import subprocess
import sys
import tempfile
import time


def run(binary, design):
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(design, f)
        path = f.name
    t0 = time.monotonic()
    out = subprocess.run([binary, "run", path, "--quiet"], capture_output=True, text=True)
    wall = time.monotonic() - t0
    if out.returncode not in (0, 1):
        raise SystemExit(f"{path}: exit {out.returncode}: {out.stdout[:400]} {out.stderr[:400]}")
    return json.loads(out.stdout), wall


def main():
    binary = sys.argv[1]
    cases = sys.argv[2:] or sorted(glob.glob("cases/reference/*.json")) + ["cases/example.json"]
    head = ("scene", "preset", "status", "wall_s", "steps", "iter/step", "force_n",
            "max_tension_n", "deflection_m", "min_bond")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for case in cases:
        base = json.load(open(case))
        for preset in ("draft", "standard", "fine"):
            design = json.loads(json.dumps(base))
            sim = design.setdefault("simulation", {})
            sim["accuracy"] = preset
            for knob in ("cell_m", "time_step_s", "quadrature", "tolerance"):
                sim.pop(knob, None)
            r, wall = run(binary, design)
            n, s = r["numerics"], r["summary"]
            per_step = n["iterations"] / n["steps"] if n["steps"] else 0
            row = (case.split("/")[-1][:-5], preset, r["status"], f"{wall:.2f}",
                   str(n["steps"]), f"{per_step:.1f}", f"{s['structure_force_n']:.1f}",
                   f"{s['max_wire_tension_n']:.1f}", f"{s['max_deflection_m']:.4f}",
                   f"{s['min_bond_fraction']:.3f}")
            print("| " + " | ".join(row) + " |", flush=True)


if __name__ == "__main__":
    main()
