#!/usr/bin/env python3
"""What the net forces' remaining error is made of: the grid's alignment or a bias.

Five measurements on the reference scenes (docs/accuracy.md, "Alignment, bias and the
finest cell"), each a run at draft's knobs with one change:

1. Alignment. cases/reference/deep_row (periodic, so a shift across the slope changes
   nothing but where the cells fall under the net) with the whole structure moved across
   the slope by k / n of a cell, at 0.1, 0.05 and 0.025 m cells. The spread over the shifts
   is the alignment's part of the error, the shift-mean's distance from the converged value
   the bias.
2. The contact front. The same row with a sag of 0.02 m instead of 0.3 m: the snow meets
   the whole net in the first steps instead of creeping into its bulge over the day.
3. Coverage. The same row with 0.3 m contact sections (wider than the 0.21 m mesh, so the
   sections overlap and cover the net): no gaps between sections, no snow through the mesh.
4. The finest cell. cases/reference/symmetric's largest anchor force from 0.05 m down to
   the finest cell condition (47) allows (the RVE radius, about 0.0096 m there).
5. The contact set. How many of deep_row's cells stand on the net at the end of the run,
   rebuilt from the result (the snow's displacement against the node holding each cell).

Writes Markdown to stdout (`make bench-bias` writes bench/bias.md), with the date, the
machine's load and the solver's version.

usage: bias.py BINARY
"""
import json
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))
import estimate  # noqa: E402  (its run(): one design, simulation keys overridden)

DEEP = "cases/reference/deep_row.json"
SYMMETRIC = "cases/reference/symmetric.json"
FIGS = [("structure_force_n", "F"), ("max_wire_tension_n", "T"), ("max_anchor_force_n", "A"),
        ("max_pole_force_n", "P")]


def solve(binary, design, cell):
    """The whole result of the design at draft's knobs and the given cell size."""
    r = estimate.run(binary, design, {"accuracy": "draft", "cell_m": cell,
                                      "error_estimate": False})
    if r.get("status") != "ok":
        raise SystemExit(f"{cell} m: status {r.get('status')}: {r.get('messages')}")
    return r


def run(binary, design, cell):
    return solve(binary, design, cell)["summary"]


def shifted(design, dx):
    d = json.loads(json.dumps(design))
    for p in d["structure"]["poles"]:
        p["x2_m"] += dx
    return d


def fmt(x):
    return f"{x:,.0f}".replace(",", " ")


def alignment(binary, deep):
    print("## 1. Alignment against bias (deep_row, structure moved across the slope)\n")
    print("| cell | shifts | T min / mean / max (N) | spread | A min / mean / max (N) | spread "
          "| F mean (N) |")
    print("|---|---|---|---|---|---|---|")
    means = []
    for cell, n in ((0.1, 5), (0.05, 4), (0.025, 2)):
        rs = [run(binary, shifted(deep, cell * k / n), cell) for k in range(n)]
        t = [r["max_wire_tension_n"] for r in rs]
        a = [r["max_anchor_force_n"] for r in rs]
        f = sum(r["structure_force_n"] for r in rs) / n
        tm, am = sum(t) / n, sum(a) / n
        means.append((cell, tm, am, f))
        print(f"| {cell} m | {n} | {fmt(min(t))} / {fmt(tm)} / {fmt(max(t))} | "
              f"{(max(t) - min(t)) / tm:.2%} | {fmt(min(a))} / {fmt(am)} / {fmt(max(a))} | "
              f"{(max(a) - min(a)) / am:.2%} | {fmt(f)} |")
    (_, t1, a1, _), (_, t2, a2, _), (_, t3, a3, _) = means
    print(f"\nShift-mean steps from 0.1 to 0.05 to 0.025 m: T {fmt(t2 - t1)} then "
          f"{fmt(t3 - t2)} N, A {fmt(a2 - a1)} then {fmt(a3 - a2)} N.\n")


def variants(binary, deep):
    print("## 2, 3. The contact front and the coverage (deep_row)\n")
    print("| scene | cell | F (N) | T (N) | A (N) | P (N) |")
    print("|---|---|---|---|---|---|")
    sag = json.loads(json.dumps(deep))
    sag["structure"]["net"]["sag_m"] = 0.02
    wide = json.loads(json.dumps(deep))
    wide["structure"]["net"]["contact_size_m"] = 0.3
    for name, d in (("as given (sag 0.3 m, sections 0.1 m)", deep), ("sag 0.02 m", sag),
                    ("sections 0.3 m", wide)):
        for cell in (0.1, 0.05, 0.025):
            s = run(binary, d, cell)
            print(f"| {name} | {cell} m | " + " | ".join(fmt(s[k]) for k, _ in FIGS) + " |")
    print()


def touching(result, design):
    """Cells whose front stands on the free node whose section holds their centre (gap
    under 1e-6 m), rebuilt from the result: the snow's displacement and the net's nodes."""
    length = design["snowpack"]["length_m"]
    half = 0.5 * design["structure"]["net"]["contact_size_m"]
    net, snow = result["net"], result["snow"]
    nodes, fixed, period = net["nodes_m"], set(net["fixed"]), net.get("period_m") or 0.0
    x2s, x3s, u = snow["x2_m"], snow["x3_m"], snow["displacement_m"]
    w = x2s[1] - x2s[0] if len(x2s) > 1 else design["snowpack"]["width_m"]
    count, area = 0, 0.0
    for i, x2 in enumerate(x2s):
        for k, x3 in enumerate(x3s):
            best = None
            for j, p in enumerate(nodes):
                dx = p[1] - x2
                if period:
                    dx -= period * round(dx / period)
                if abs(dx) <= half + 1e-9 and abs(p[2] - x3) <= half + 1e-9:
                    dd = dx * dx + (p[2] - x3) ** 2
                    if best is None or dd < best[0]:
                        best = (dd, j)
            if best is None or best[1] in fixed:
                continue
            if abs(nodes[best[1]][0] - (length + u[i][k])) < 1e-6:
                k1 = k + 1 if k + 1 < len(x3s) else k - 1
                count += 1
                area += w * abs(x3s[k1] - x3)
    return count, area


def contact(binary, deep):
    print("## 5. Where the snow stands on the net (deep_row, at the end of the run)\n")
    print("Cells whose front stands on a free node (gap under 1e-6 m), rebuilt from the "
          "result; every other cell under a section is still upstream of its node.\n")
    print("| cell | nodes in the snow (their sections) | cells in contact | their area (m2) "
          "| T (N) |")
    print("|---|---|---|---|---|")
    half = 0.5 * deep["structure"]["net"]["contact_size_m"]
    depth = sum(layer["thickness_m"] for layer in deep["snowpack"]["layers"])
    for cell in (0.1, 0.05, 0.025):
        r = solve(binary, deep, cell)
        under = sum(1 for p in r["net"]["nodes_m"] if 0.0 <= p[2] <= depth)
        n, a = touching(r, deep)
        print(f"| {cell} m | {under} ({under * (2 * half) ** 2:.2f} m2) | {n} | {a:.3f} | "
              f"{fmt(r['summary']['max_wire_tension_n'])} |")
    print()


def finest(binary, sym):
    print("## 4. Down to the finest cell condition (47) allows (symmetric)\n")
    print("| cell | A (N) | P (N) | F (N) |")
    print("|---|---|---|---|")
    for cell in (0.05, 0.04, 0.03, 0.025, 0.02, 0.016, 0.0125, 0.01):
        s = run(binary, sym, cell)
        print(f"| {cell} m | {s['max_anchor_force_n']:.1f} | {s['max_pole_force_n']:.1f} | "
              f"{s['structure_force_n']:.1f} |")
    print()


def main(argv):
    binary = argv[1]
    version = subprocess.run([binary, "version"], capture_output=True, text=True).stdout.strip()
    load = os.getloadavg()
    t0 = time.time()
    print("# Net forces: alignment, bias and the finest cell\n")
    print(f"Generated by `make bench-bias` (bench/bias.py) on {time.strftime('%Y-%m-%d')}, "
          f"{version}, load average {load[0]:.2f} at the start. Every run at draft's knobs "
          "(3600 s, quadrature and tolerance of draft) but the cell size; T largest wire "
          "tension, A largest anchor force, F structure force, P largest pole force. "
          "docs/accuracy.md reads the figures.\n")
    deep = json.load(open(DEEP))
    alignment(binary, deep)
    variants(binary, deep)
    finest(binary, json.load(open(SYMMETRIC)))
    contact(binary, deep)
    print(f"({time.time() - t0:.0f} s.)")


if __name__ == "__main__":
    main(sys.argv)
