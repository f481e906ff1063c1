#!/usr/bin/python3
"""What accuracy costs in time: convergence sweeps, measured presets and a cost model.

Usage: bench/accuracy.py BUILD/avanet [--out bench] [--web web/accuracy.json]
                         [--header src/io/preset_errors.h] [CASE.json ...]

For every scene (default: cases/reference/*.json) the bench sweeps one numerical knob at a
time around a fixed base (cell size, time step, quadrature [n_theta, n_mu], equilibrium
tolerance), runs the three presets, and writes:
  bench/accuracy.md   tables: each run's error on each headline figure and its time,
                      the converged references, observed orders, presets, cost model,
                      performance (cost exponent, time per effect, profile shares);
  bench/accuracy.svg  error against time (one core), log-log, one panel per scene, one curve per
                      knob, the presets marked;
  bench/accuracy.json every run, for re-analysis;
  web/accuracy.json   the per-preset measured error (per figure) and time, for the web page;
  src/io/preset_errors.h  each preset's measured error per headline figure, the numbers
                      numerics.expected_error reports (src/io/design.c's k_presets).

Errors. Each knob k has its own reference R_k: its finest level, replaced by the Richardson
extrapolation of its three finest levels where the observed order is clean (two successive
estimates agree). The error of a sweep run is |f - R_k| / |R|: what that knob alone costs
in accuracy. The converged reference of a scene is the base run corrected by every knob,
R = f_base + sum_k (R_k - f_base) (errors of independent knobs add at first order), and a
preset's error is |f - R| / |R|, all knobs together. A figure that is zero in the converged
reference (no net, no pole, ...) has no relative error and is left out.

Time. The machine is shared, so wall clock swings by 2x under other people's load; the bench
measures each run's CPU time (user + system of the avanet process, one core: the solver is
single-threaded, so on an idle machine it is the wall time) and uses it for the plot, the
cost fit and the exponents. The solver's own wall clock (numerics.wall_s) is kept too.
Standard library only; the runs are sequential so that their times do not disturb each
other.
"""
import glob
import json
import math
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time

# Headline figures: (key, label, unit), the first five in the order of av_headline_names
# (numerics.expected_error). max_pole_force_n and max_snow_displacement_m are computed here
# from the result's poles[] and snow fields.
FIGURES = [
    ("structure_force_n", "structure force", "N"),
    ("max_wire_tension_n", "largest wire tension", "N"),
    ("max_anchor_force_n", "largest anchor force", "N"),
    ("max_pole_force_n", "largest pole force", "N"),
    ("max_deflection_m", "largest deflection", "m"),
    ("min_bond_fraction", "smallest bond fraction", "-"),
    ("max_snow_displacement_m", "largest snow displacement", "m"),
]
SHORT = {
    "structure_force_n": "F",
    "max_wire_tension_n": "T",
    "max_anchor_force_n": "A",
    "max_pole_force_n": "P",
    "max_deflection_m": "d",
    "min_bond_fraction": "b",
    "max_snow_displacement_m": "u",
}

# The base every sweep varies one knob from, and the levels of each knob, coarse to fine.
BASE = {"cell_m": 0.1, "time_step_s": 1800.0, "quadrature": [12, 8], "tolerance": 1e-6}
KNOBS = {
    "cell_m": [0.4, 0.2, 0.1, 0.05, 0.025, 0.0125],
    "time_step_s": [7200.0, 3600.0, 1800.0, 900.0, 450.0],
    "quadrature": [[4, 3], [8, 6], [12, 8], [16, 12], [24, 16], [36, 24], [54, 36]],
    "tolerance": [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8],
}
KNOB_LABEL = {
    "cell_m": "cell size",
    "time_step_s": "time step",
    "quadrature": "quadrature",
    "tolerance": "tolerance",
}
KNOB_COLOUR = {
    "cell_m": "#1f77b4",
    "time_step_s": "#d62728",
    "quadrature": "#2ca02c",
    "tolerance": "#9467bd",
}
# Orders a knob has at least by construction, used where the observed one is not clean
# (the estimate is then conservative): forces converge at order 2 in the cell size (faces to
# poles and walls sit on their sides, layer interfaces are two half cells in series), but
# the largest snow displacement is read at cell centres, half a cell below the surface
# (order 1), and a pole's width is rounded to whole columns; the time integration is
# backward Euler of the slow mode once dt >> eta/K (order 1). tests/integration/
# test_accuracy.py checks these orders on a tiny scene.
ASSUMED_ORDER = {"cell_m": 1.0, "time_step_s": 1.0}
PRESETS = ["draft", "standard", "fine"]
TARGETS = {"draft": 0.05, "standard": 0.01, "fine": 0.002}

# A sweep stops refining once the next level, extrapolated from the growth of the last two,
# would take longer than this; a run that still takes longer than 3x this is stopped and the
# sweep ends there (the bench then stays under about 40 minutes; the 0.0125 m cells of the
# loaded-net scenes take 2-3 minutes each).
MAX_RUN_S = float(os.environ.get("AVANET_BENCH_MAX_RUN_S", "240"))
# Relative changes below this are equilibrium-tolerance noise, not convergence.
NOISE = 1e-6


def knob_h(knob, value):
    """The knob's 'step size': smaller is finer."""
    if knob == "quadrature":
        return 1.0 / value[0]
    return float(value)


def fmt_value(knob, value):
    if knob == "quadrature":
        return "[%d, %d]" % tuple(value)
    if knob == "tolerance":
        return "%.0e" % value
    return "%g" % value


def figures_of(result):
    s = result["summary"]
    f = {k: float(s[k]) for k in ("structure_force_n", "max_wire_tension_n", "max_anchor_force_n",
                                  "max_deflection_m", "min_bond_fraction")}
    f["max_pole_force_n"] = max([p["force_n"] for p in result.get("poles") or []] or [0.0])
    disp = (result.get("snow") or {}).get("displacement_m") or []
    f["max_snow_displacement_m"] = max([abs(v) for col in disp for v in col] or [0.0])
    return f


def periodic_structure(design):
    """1 when the scene has periodic sides and a structure: its equilibrium couples the
    first and last columns, and the cost grows faster with the cells (see the cost model)."""
    return int(design["snowpack"].get("sides") == "periodic" and bool(design.get("structure")))


def run(binary, design, sim, timeout=None):
    """Run one design with the simulation keys of sim overriding it. Returns a record, or
    None when the run took longer than timeout seconds (it is then stopped)."""
    d = json.loads(json.dumps(design))
    # the solver alone: no companion solve for an error estimate (on by default at standard)
    d.setdefault("simulation", {}).setdefault("error_estimate", False)
    d["simulation"].update(sim)
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as fh:
        json.dump(d, fh)
        path = fh.name
    try:
        t0 = time.monotonic()
        c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        try:
            out = subprocess.run([binary, "run", path, "--quiet"], capture_output=True,
                                 text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return None
        process_s = time.monotonic() - t0
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu_s = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
        # the shipped cost model's estimate (the one the daemon's budget is held against)
        est = subprocess.run([binary, "validate", path], capture_output=True, text=True)
        predicted_s = json.loads(est.stdout).get("estimated_cost_s") if est.returncode == 0 \
            else None
    finally:
        os.unlink(path)
    if out.returncode not in (0, 1):
        raise RuntimeError("exit %d: %s %s" % (out.returncode, out.stdout[:400], out.stderr[:400]))
    r = json.loads(out.stdout)
    n = r["numerics"]
    return {
        "sim": sim,
        "status": r["status"],
        "figures": figures_of(r),
        "wall_s": float(n["wall_s"]),
        "process_s": process_s,
        "cpu_s": cpu_s,
        "predicted_s": predicted_s,
        "periodic_structure": periodic_structure(d),
        "cells": n["cells"],
        "n_cells": n["cells"][0] * n["cells"][1],
        "net_nodes": len((r.get("net") or {}).get("nodes_m") or []),
        "steps": n["steps"],
        "iterations": n["iterations"],
        "time_step_s": n["time_step_s"],
        "quadrature": n["quadrature"],
        "tolerance": float(n.get("tolerance") or sim.get("tolerance") or "nan"),
        "cell_m": n.get("cell_m", sim.get("cell_m")),
        # the single number: expected_error_worst since the second round of API.md
        "expected_error": n.get("expected_error_worst", n.get("expected_error")),
        "effects": r.get("effects") or [],
    }


def observed_order(f, h):
    """Order of convergence from three levels (coarse to fine) with a constant refinement
    ratio: p = log(|f1 - f0| / |f2 - f1|) / log(h0 / h1). None when the differences change
    sign or the finer one is at noise level."""
    d1, d2 = f[1] - f[0], f[2] - f[1]
    scale = max(abs(f[2]), 1e-300)
    if abs(d2) <= NOISE * scale or abs(d1) <= NOISE * scale or d1 * d2 <= 0:
        return None
    return math.log(abs(d1) / abs(d2)) / math.log(h[0] / h[1])


def knob_reference(f, h, assumed_order=None):
    """Reference of one figure along one knob from its levels (coarse to fine).
    Returns (value, method, order): Richardson where the two finest order estimates agree
    ("Richardson"); else, when the knob has a known order (assumed_order), Richardson at
    that order from the two finest levels ("assumed"), so that the finest run still gets an
    error estimate; else the finest level ("finest")."""
    n = len(f)
    if n >= 2 and abs(f[-1] - f[-2]) <= NOISE * max(abs(f[-1]), 1e-300):
        return f[-1], "flat", None
    pa = observed_order(f[-4:-1], h[-4:-1]) if n >= 4 else None
    pb = observed_order(f[-3:], h[-3:]) if n >= 3 else None
    ratio = h[-2] / h[-1]
    if pa is not None and pb is not None and 0.5 <= pb <= 4.0 and abs(pa - pb) <= 0.25:
        return f[-1] + (f[-1] - f[-2]) / (ratio**pb - 1.0), "Richardson", pb
    if assumed_order:
        return f[-1] + (f[-1] - f[-2]) / (ratio**assumed_order - 1.0), "assumed", pb
    return f[-1], "finest", pb


def rel_err(value, ref):
    return abs(value - ref) / abs(ref)


def sweep_scene(binary, design, knobs=KNOBS, base=BASE, max_run_s=MAX_RUN_S, log=None):
    """Every knob's sweep on one scene. Returns {knob: [record, ...]} (coarse to fine; the
    base run appears in every sweep) and the converged reference {figure: value}."""
    base_rec = run(binary, design, dict(base))
    sweeps = {}
    for knob, levels in knobs.items():
        recs = []
        for v in levels:
            if v == base[knob]:
                rec = base_rec
            else:
                if len(recs) >= 2 and knob_h(knob, v) < knob_h(knob, base[knob]):
                    # the next level's time, extrapolated from the growth of the last two
                    grow = max(recs[-1]["cpu_s"] / max(recs[-2]["cpu_s"], 1e-4), 2.0)
                    if recs[-1]["cpu_s"] * grow > max_run_s:
                        break  # finer than the base and too long: the sweep stops here
                sim = dict(base)
                sim[knob] = v
                rec = run(binary, design, sim, timeout=3.0 * max_run_s)
                if rec is None:
                    if recs:
                        recs[-1]["next_stopped"] = v
                    if log:
                        log("  %-11s %-9s stopped after %.0f s" % (knob, fmt_value(knob, v),
                                                                 3.0 * max_run_s))
                    break
            rec = dict(rec, knob=knob, value=v)
            recs.append(rec)
            if log:
                log("  %-11s %-9s %-8s cells %5d  %8.3f s" % (knob, fmt_value(knob, v), rec[
                    "status"], rec["n_cells"], rec["cpu_s"]))
        sweeps[knob] = recs
    return base_rec, sweeps


def references(base_rec, sweeps):
    """Per-knob references and the converged reference of one scene (see the module
    docstring). Returns (knob_refs {knob: {fig: (value, method, order)}}, converged)."""
    knob_refs = {}
    converged = dict(base_rec["figures"])
    for knob, recs in sweeps.items():
        h = [knob_h(knob, r["value"]) for r in recs]
        knob_refs[knob] = {}
        for fig, _, _ in FIGURES:
            vals = [r["figures"][fig] for r in recs]
            ref = knob_reference(vals, h, ASSUMED_ORDER.get(knob))
            knob_refs[knob][fig] = ref
            converged[fig] += ref[0] - base_rec["figures"][fig]
    return knob_refs, converged


def applicable(converged):
    return [fig for fig, _, _ in FIGURES if abs(converged[fig]) > 1e-12]


def knob_errors(rec, knob_refs, knob, converged):
    """{figure: error} of a sweep run against its knob's reference, scaled by R."""
    return {fig: abs(rec["figures"][fig] - knob_refs[knob][fig][0]) / abs(converged[fig])
            for fig in applicable(converged)}


def total_errors(rec, converged):
    return {fig: rel_err(rec["figures"][fig], converged[fig]) for fig in applicable(converged)}


# ---------------------------------------------------------------------------------------
# Cost model: wall = c * N^p * steps^s * (-log10 tol)^q with N = cells + net nodes, fitted
# by least squares in logs.

def cost_features(rec):
    n = rec["n_cells"] + rec["net_nodes"]
    return [1.0, math.log(n), math.log(max(rec["steps"], 1)),
            math.log(max(-math.log10(rec["tolerance"]), 1.0)),
            rec["periodic_structure"] * math.log(n)]


def solve_normal(rows, ys):
    m = len(rows[0])
    a = [[sum(r[i] * r[j] for r in rows) for j in range(m)] for i in range(m)]
    b = [sum(r[i] * y for r, y in zip(rows, ys)) for i in range(m)]
    for i in range(m):  # Gauss-Jordan with partial pivoting
        piv = max(range(i, m), key=lambda k: abs(a[k][i]))
        a[i], a[piv], b[i], b[piv] = a[piv], a[i], b[piv], b[i]
        for k in range(m):
            if k != i and a[i][i] != 0:
                t = a[k][i] / a[i][i]
                a[k] = [x - t * y for x, y in zip(a[k], a[i])]
                b[k] -= t * b[i]
    return [b[i] / a[i][i] for i in range(m)]


def process_floor(records):
    """CPU time of a run that does almost nothing (start, read, write): the median over runs
    whose solver clock is below 2 ms."""
    tiny = sorted(r["cpu_s"] for r in records if r["wall_s"] < 2e-3)
    return tiny[len(tiny) // 2] if tiny else 0.0


def fit_cost(records, min_s=0.02):
    """Least-squares fit of the solver's own time (numerics.wall_s: no process start or JSON)
    on the runs of at least min_s; below that a run is mostly set-up, not a power law."""
    floor = process_floor(records)
    pts = [r for r in records if r["status"] == "ok" and r["wall_s"] >= min_s]
    rows = [cost_features(r) for r in pts]
    ys = [math.log(r["wall_s"]) for r in pts]
    coef = solve_normal(rows, ys)
    res = [y - sum(c * x for c, x in zip(coef, row)) for row, y in zip(rows, ys)]
    rms = math.sqrt(sum(e * e for e in res) / len(res))
    return {"c": math.exp(coef[0]), "p_size": coef[1], "p_steps": coef[2], "p_tol": coef[3],
            "p_periodic": coef[4], "rms_log": rms, "points": len(pts), "floor_s": floor,
            "max_ratio": math.exp(max(abs(e) for e in res))}


# Work of every step, per cell or node (include/avanet/design.h, AV_COST_STEP_S): the
# bench's runs are too short to fit it, long runs are dominated by it.
COST_STEP_S = 4.8e-7


def predict_cost(fit, rec):
    x = cost_features(rec)
    per_step = COST_STEP_S * (rec["n_cells"] + rec["net_nodes"]) * max(rec["steps"], 1)
    return fit["c"] * math.exp(fit["p_size"] * x[1] + fit["p_steps"] * x[2] + fit["p_tol"] * x[3] +
                               fit["p_periodic"] * x[4]) + per_step


def fit_power(xs, ys):
    """Least-squares exponent of y = a x^p."""
    lx, ly = [math.log(x) for x in xs], [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    sxx = sum((x - mx)**2 for x in lx)
    p = sum((x - mx) * (y - my) for x, y in zip(lx, ly)) / sxx
    return p, math.exp(my - p * mx)


# ---------------------------------------------------------------------------------------
# Presets from the data

def choose_preset(target, knob_err, cost_of):
    """Cheapest combination of knob levels whose summed per-knob errors stay within target.
    knob_err: {knob: [(value, max error over scenes or None), ...]}; cost_of(sim) -> s."""
    best = None
    names = list(knob_err)

    def rec(i, sim, err):
        nonlocal best
        if err > target:
            return
        if i == len(names):
            c = cost_of(sim)
            if best is None or c < best[0]:
                best = (c, dict(sim), err)
            return
        for v, e in knob_err[names[i]]:
            if e is None:
                continue
            sim[names[i]] = v
            rec(i + 1, sim, err + e)
        sim.pop(names[i], None)

    rec(0, {}, 0.0)
    return best


# ---------------------------------------------------------------------------------------
# Profile: where the time goes (perf, when it is installed and allowed)

PROFILE_GROUPS = [
    ("material law", ("law.c", "law_viscous.c", "law_failure.c", "quadrature.c", "rve.c",
                      "e_exp.c", "w_exp.c", "s_expm1-fma.c", "e_pow.c", "w_pow.c")),
    ("snow grid", ("snow.c", "grid.c", "friction.c", "poles.c", "cells.c")),
    ("net and contact", ("net.c", "net_mesh.c", "contact.c")),
    ("equilibrium iteration", ("relax.c", "newton.c", "dof.c", "quasistatic.c", "solve.c", "dynamic.c",
                               "scene.c")),
]


def profile_shares(binary, design, sim):
    if not shutil.which("perf"):
        return None
    d = json.loads(json.dumps(design))
    d["simulation"].update(sim)
    tmp = tempfile.mkdtemp()
    try:
        path = os.path.join(tmp, "d.json")
        json.dump(d, open(path, "w"))
        data = os.path.join(tmp, "perf.data")
        rec = subprocess.run(["perf", "record", "-q", "-o", data, "--", binary, "run", path,
                              "--quiet", "-o", os.path.join(tmp, "r.json")],
                             capture_output=True, text=True)
        if rec.returncode != 0:
            return None
        rep = subprocess.run(["perf", "report", "-i", data, "--no-children", "--sort",
                              "dso,srcfile", "--stdio", "-g", "none"], capture_output=True,
                             text=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    factor = "banded factorisation and solves (GSL, its CBLAS)"
    other = "other (kernel, libc, start-up, JSON)"
    shares = {g: 0.0 for g, _ in PROFILE_GROUPS}
    shares[factor] = 0.0
    shares[other] = 0.0
    for line in rep.stdout.splitlines():
        parts = line.split()
        if not parts or not parts[0].endswith("%") or line.lstrip().startswith("#"):
            continue
        pct = float(parts[0][:-1])
        dso = parts[1] if len(parts) > 1 else ""
        src = parts[2] if len(parts) > 2 else ""
        if dso.startswith("libgsl"):
            shares[factor] += pct
            continue
        for g, files in PROFILE_GROUPS:
            if src in files:
                shares[g] += pct
                break
        else:
            shares[other] += pct
    return shares


# ---------------------------------------------------------------------------------------
# SVG, written by hand

def svg_panel(out, x0, y0, w, h, title, curves, marks):
    """One log-log panel. curves: [(label, colour, [(x, y), ...])]; marks: [(label, x, y)]."""
    pts = [p for _, _, c in curves for p in c] + [(x, y) for _, x, y in marks]
    if not pts:
        return
    lx = [math.log10(p[0]) for p in pts]
    ly = [math.log10(p[1]) for p in pts]
    xa, xb = math.floor(min(lx)), math.ceil(max(lx))
    ya, yb = math.floor(min(ly)), math.ceil(max(ly))
    if xb == xa:
        xb += 1
    if yb == ya:
        yb += 1
    ml, mb, mt, mr = 48, 30, 22, 8
    pw, ph = w - ml - mr, h - mt - mb

    def px(x):
        return x0 + ml + (math.log10(x) - xa) / (xb - xa) * pw

    def py(y):
        return y0 + mt + (yb - math.log10(y)) / (yb - ya) * ph

    out.append('<text x="%.1f" y="%.1f" font-size="12" font-weight="bold">%s</text>' %
               (x0 + ml, y0 + 14, title))
    out.append('<rect x="%.1f" y="%.1f" width="%.1f" height="%.1f" fill="none" stroke="#444"/>'
               % (x0 + ml, y0 + mt, pw, ph))
    for e in range(xa, xb + 1):
        x = x0 + ml + (e - xa) / (xb - xa) * pw
        out.append('<line x1="%.1f" y1="%.1f" x2="%.1f" y2="%.1f" stroke="#ddd"/>' %
                   (x, y0 + mt, x, y0 + mt + ph))
        out.append('<text x="%.1f" y="%.1f" font-size="9" text-anchor="middle">1e%d</text>' %
                   (x, y0 + mt + ph + 11, e))
    for e in range(ya, yb + 1):
        y = y0 + mt + (yb - e) / (yb - ya) * ph
        out.append('<line x1="%.1f" y1="%.1f" x2="%.1f" y2="%.1f" stroke="#ddd"/>' %
                   (x0 + ml, y, x0 + ml + pw, y))
        out.append('<text x="%.1f" y="%.1f" font-size="9" text-anchor="end">1e%d</text>' %
                   (x0 + ml - 3, y + 3, e))
    out.append('<text x="%.1f" y="%.1f" font-size="9" text-anchor="middle">time, one core (s)</text>'
               % (x0 + ml + pw / 2, y0 + h - 4))
    out.append('<text x="%.1f" y="%.1f" font-size="9" transform="rotate(-90 %.1f %.1f)" '
               'text-anchor="middle">relative error</text>' %
               (x0 + 10, y0 + mt + ph / 2, x0 + 10, y0 + mt + ph / 2))
    for e in (-2, math.log10(0.002), math.log10(0.05)):  # the preset targets
        if ya <= e <= yb:
            y = y0 + mt + (yb - e) / (yb - ya) * ph
            out.append('<line x1="%.1f" y1="%.1f" x2="%.1f" y2="%.1f" stroke="#999" '
                       'stroke-dasharray="3,3"/>' % (x0 + ml, y, x0 + ml + pw, y))
    for label, colour, c in curves:
        if not c:
            continue
        path = " ".join("%.1f,%.1f" % (px(x), py(y)) for x, y in c)
        out.append('<polyline points="%s" fill="none" stroke="%s" stroke-width="1.5"/>' %
                   (path, colour))
        for x, y in c:
            out.append('<circle cx="%.1f" cy="%.1f" r="2.5" fill="%s"/>' % (px(x), py(y), colour))
    for label, x, y in marks:
        out.append('<rect x="%.1f" y="%.1f" width="7" height="7" fill="black"/>' %
                   (px(x) - 3.5, py(y) - 3.5))
        out.append('<text x="%.1f" y="%.1f" font-size="10">%s</text>' % (px(x) + 5, py(y) - 4,
                                                                         label))


def write_svg(path, scenes, floor=1e-9):
    panels = [s for s in scenes if s["converged"] is not None and applicable(s["converged"])]
    cols, pw, ph = 2, 420, 280
    rows = (len(panels) + cols - 1) // cols
    out = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" '
           'font-family="sans-serif">' % (cols * pw, rows * ph + 40),
           '<rect width="100%" height="100%" fill="white"/>']
    for i, s in enumerate(panels):
        curves = []
        for knob, recs in s["sweeps"].items():
            c = [(r["cpu_s"], max(max(r["knob_err"].values()), floor)) for r in recs
                 if r["status"] == "ok"]
            curves.append((KNOB_LABEL[knob], KNOB_COLOUR[knob], c))  # coarse to fine
        marks = [(p[0].upper(), s["presets"][p]["cpu_s"], max(s["presets"][p]["error"], floor))
                 for p in PRESETS if s["presets"].get(p) and s["presets"][p]["error"] is not None]
        svg_panel(out, (i % cols) * pw, (i // cols) * ph, pw, ph, s["name"], curves, marks)
    y = rows * ph + 20
    x = 50
    for knob in KNOBS:
        out.append('<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="%s" stroke-width="2"/>' %
                   (x, y, x + 20, y, KNOB_COLOUR[knob]))
        out.append('<text x="%d" y="%d" font-size="11">%s</text>' % (x + 24, y + 4,
                                                                  KNOB_LABEL[knob]))
        x += 120
    out.append('<rect x="%d" y="%d" width="7" height="7"/><text x="%d" y="%d" font-size="11">'
               'presets D/S/F (all knobs)</text>' % (x, y - 4, x + 11, y + 4))
    out.append('<text x="%d" y="%d" font-size="10" fill="#555">dashed: 5 %%, 1 %%, 0.2 %%; '
               'knob curves: error of that knob alone, largest over the figures</text>' %
               (50, y + 16))
    out.append("</svg>")
    with open(path, "w") as fh:
        fh.write("\n".join(out) + "\n")


# ---------------------------------------------------------------------------------------

def fmt_err(e):
    if e is None:
        return "—"
    if e < 1e-7:
        return "<1e-7"
    return "%.2g%%" % (100 * e) if e >= 1e-4 else "%.1e" % e


def study(binary, cases, log):
    scenes = []
    for case in cases:
        name = os.path.basename(case)[:-5]
        design = json.load(open(case))
        log("%s" % name)
        base_rec, sweeps = sweep_scene(binary, design, log=log)
        s = {"name": name, "case": case, "design": design, "base": base_rec, "sweeps": sweeps}
        if base_rec["status"] != "ok":
            s["converged"] = None
            s["statuses"] = sorted({r["status"] for rs in sweeps.values() for r in rs})
        else:
            knob_refs, conv = references(base_rec, sweeps)
            s["knob_refs"], s["converged"] = knob_refs, conv
            for knob, recs in sweeps.items():
                for r in recs:
                    r["knob_err"] = knob_errors(r, knob_refs, knob, conv)
                    r["total_err"] = total_errors(r, conv)
        scenes.append(s)
    return scenes


def run_presets(binary, scenes, log, explicit=None):
    """Each preset by name (explicit=None) or by the given knobs {preset: sim}."""
    for s in scenes:
        s.setdefault("presets", {})
        for p in PRESETS:
            sim = {"accuracy": p, "cell_m": None, "time_step_s": None, "quadrature": None,
                   "tolerance": None}
            if explicit:
                sim.update(explicit[p])
            rec = run(binary, s["design"], sim)
            err = None
            if s["converged"] is not None and rec["status"] == "ok":
                errs = total_errors(rec, s["converged"])
                rec["errors"] = errs
                err = max(errs.values()) if errs else 0.0
            rec["error"] = err
            rec["status_ok"] = s["converged"] is not None or rec["status"] == s["base"]["status"]
            s["presets"][p] = rec
            log("  preset %-8s %-8s err %-8s %8.3f s" % (p, rec["status"], fmt_err(err),
                                                         rec["cpu_s"]))


def main(argv):
    args = argv[1:]
    out_dir, web_path, header_path = "bench", "web/accuracy.json", "src/io/preset_errors.h"
    cases = []
    binary = None
    while args:
        a = args.pop(0)
        if a == "--out":
            out_dir = args.pop(0)
        elif a == "--web":
            web_path = args.pop(0)
        elif a == "--header":
            header_path = args.pop(0)
        elif binary is None:
            binary = a
        else:
            cases.append(a)
    if binary is None:
        print(__doc__)
        return 2
    cases = cases or sorted(glob.glob("cases/reference/*.json"))
    t_start = time.monotonic()

    def log(msg):
        print(msg, file=sys.stderr, flush=True)

    scenes = study(binary, cases, log)
    all_runs = [r for s in scenes for rs in s["sweeps"].values() for r in rs]

    # cost model from the sweeps
    fit = fit_cost(all_runs)

    # the per-knob errors: largest over scenes and figures, at each level
    stable = [s for s in scenes if s["converged"] is not None]
    knob_err = {}
    for knob, levels in KNOBS.items():
        rows = []
        for v in levels:
            worst = 0.0
            for s in stable:
                rec = next((r for r in s["sweeps"][knob] if r["value"] == v), None)
                if rec is None:
                    worst = None
                    break
                if rec["knob_err"]:
                    worst = max(worst, max(rec["knob_err"].values()))
            rows.append((v, worst))
        knob_err[knob] = rows

    def cost_of(sim):
        total = 0.0
        for s in stable:
            ref = next(r for r in s["sweeps"]["cell_m"] if r["value"] == sim["cell_m"])
            steps = math.ceil(s["design"]["simulation"]["duration_s"] / sim["time_step_s"] -
                              1e-9)
            rec = {"n_cells": ref["n_cells"], "net_nodes": ref["net_nodes"], "steps": steps,
                   "tolerance": sim["tolerance"], "periodic_structure": ref["periodic_structure"]}
            total += predict_cost(fit, rec)
        return total

    chosen = {}
    for p in PRESETS:
        # a margin: the knobs' errors are measured on these scenes only
        best = choose_preset(0.8 * TARGETS[p], knob_err, cost_of)
        chosen[p] = best

    run_presets(binary, scenes, log)

    # performance: cost against cells (cell sweep of the largest scene with a net)
    perf = []
    for s in stable:
        recs = [r for r in s["sweeps"]["cell_m"] if r["status"] == "ok"]
        if len(recs) >= 3:
            xs = [r["n_cells"] for r in recs]
            p, _ = fit_power(xs, [max(r["wall_s"], 1e-5) for r in recs])
            perf.append((s["name"], min(xs), max(xs), p, recs[-1].get("next_stopped")))
    profile_scene = next((s for s in stable if s["name"] == "two_span"), stable[-1] if stable
                         else None)
    shares = None
    if profile_scene:
        shares = profile_shares(binary, profile_scene["design"],
                                {"accuracy": "fine", "cell_m": None, "time_step_s": None,
                                 "quadrature": None, "tolerance": None})

    os.makedirs(out_dir, exist_ok=True)
    write_markdown(os.path.join(out_dir, "accuracy.md"), scenes, knob_err, chosen, fit, perf,
                   shares, time.monotonic() - t_start)
    write_svg(os.path.join(out_dir, "accuracy.svg"), scenes)
    dump = {"base": BASE, "knobs": KNOBS, "cost_fit": fit, "chosen": chosen,
            "scenes": [{k: v for k, v in s.items() if k != "design"} for s in scenes]}
    with open(os.path.join(out_dir, "accuracy.json"), "w") as fh:
        json.dump(dump, fh, indent=1, default=str)
    if web_path:
        write_web(web_path, scenes)
    if header_path:
        write_header(header_path, scenes)
    log("bench-accuracy: %.0f s" % (time.monotonic() - t_start))
    return 0


HEADLINES = [f for f, _, _ in FIGURES[:5]]  # numerics.expected_error's keys, in order


def seen(s, fig):
    """Whether scene s can tell the error of a figure: it is not zero in the converged
    reference and some knob moves it (a figure flat under every knob has no error to
    measure there)."""
    return (s["converged"] is not None and fig in applicable(s["converged"]) and
            any(s["knob_refs"][k][fig][1] != "flat" for k in s["knob_refs"]))


def preset_figure_errors(scenes):
    """{preset: {figure: largest error over the scenes that can tell it, or None}} for every
    figure, and {preset: worst over every figure and scene} (the old single number)."""
    per, worst = {}, {}
    for p in PRESETS:
        per[p], worst[p] = {}, 0.0
        for fig, _, _ in FIGURES:
            errs = [s["presets"][p]["errors"][fig] for s in scenes if seen(s, fig) and
                    fig in (s["presets"][p].get("errors") or {})]
            per[p][fig] = max(errs) if errs else None
        for s in scenes:
            if s["presets"][p]["error"] is not None:
                worst[p] = max(worst[p], s["presets"][p]["error"])
    return per, worst


def round_up(x, digits=2):
    """x rounded up to `digits` significant digits (a promised error is not understated)."""
    if x <= 0:
        return 0.0
    e = math.floor(math.log10(x)) - digits + 1
    v = math.ceil(x / 10.0**e - 1e-9) * 10.0**e
    return float("%.*g" % (digits, v))


def c_number(x):
    return "NAN" if x is None else "%.2g" % round_up(x)


def write_header(path, scenes):
    """src/io/preset_errors.h: k_presets' measured errors (src/io/design.c includes it)."""
    per, worst = preset_figure_errors(scenes)
    text = ("preset_errors.h — measured errors of the accuracy presets "
            "(numerics.expected_error). Generated by bench/accuracy.py (make bench-accuracy) "
            "from its study, the numbers of bench/accuracy.json: do not edit. Each is the "
            "preset's largest relative error over the reference scenes (cases/reference/: %s) "
            "against their converged references, rounded up to two significant digits. NAN: "
            "no reference scene moves the figure under any knob, so the study cannot tell its "
            "error (unmeasured, written as null). Each macro: the worst over every figure "
            "(snow displacement and bond fraction too), then structure force, largest wire "
            "tension, largest anchor force, largest pole force, largest deflection (the order "
            "of av_headline_names)." % ", ".join(s["name"] for s in scenes))
    L = ["/*"] + [" * " + line for line in textwrap.wrap(text, 92)] + [
          " */",
          "#ifndef AVANET_PRESET_ERRORS_H",
          "#define AVANET_PRESET_ERRORS_H",
          "",
          "#include <math.h>",
          "",
          "/* One line per preset, as design.c's k_presets reads them. */",
          "/* clang-format off */"]
    for p in PRESETS:
        L.append("#define AV_PRESET_ERRORS_%s %s, {%s}" % (
            p.upper(), c_number(worst[p]), ", ".join(c_number(per[p][f]) for f in HEADLINES)))
    L += ["/* clang-format on */", "", "#endif", ""]
    with open(path, "w") as fh:
        fh.write("\n".join(L))


def write_web(path, scenes):
    """Per-preset measured error and wall time, for the page (docs/accuracy.md)."""
    doc = {"schema": "avanet.accuracy/1",
           "source": "make bench-accuracy (bench/accuracy.md)",
           "targets": TARGETS, "presets": {}}
    figs, worst = preset_figure_errors(scenes)
    for p in PRESETS:
        per = []
        for s in scenes:
            rec = s["presets"][p]
            errs = rec.get("errors") or {}
            per.append({"scene": s["name"], "status": rec["status"], "error": rec["error"],
                        "errors": {f: errs[f] if seen(s, f) else None for f, _, _ in FIGURES
                                   if f in errs} if rec["error"] is not None else None,
                        "cpu_s": round(rec["cpu_s"], 4), "wall_s": round(rec["wall_s"], 4),
                        "cells": rec["cells"], "steps": rec["steps"]})
        any_rec = next(s["presets"][p] for s in scenes)
        doc["presets"][p] = {"cell_m": any_rec["cell_m"], "time_step_s": any_rec["time_step_s"],
                             "quadrature": any_rec["quadrature"],
                             "tolerance": any_rec["tolerance"], "expected_error": worst[p],
                             "expected_errors": {f: figs[p][f] for f in HEADLINES},
                             "scenes": per}
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    with open(path, "w") as fh:
        json.dump(doc, fh, indent=1)
        fh.write("\n")


def write_markdown(path, scenes, knob_err, chosen, fit, perf, shares, bench_s):
    L = []
    w = L.append
    w("# What accuracy costs in time")
    w("")
    w("Generated by `make bench-accuracy` (bench/accuracy.py; %.0f s on this machine). "
      "Time: CPU seconds of the run on one core (the solver is single-threaded; wall clock on "
      "this shared machine swings 2x with others' load; `wall_s` is the solver's own clock). "
      "Errors are relative to the "
      "converged reference of each scene; see the docstring of bench/accuracy.py for how it "
      "is built. Figures: F structure force, T largest wire tension, A largest anchor force, "
      "P largest pole force, d largest deflection, b smallest bond fraction, u largest snow displacement; a "
      "figure that is zero in the scene is left out (—)." % bench_s)
    w("")
    w("Base of every sweep: cell %g m, time step %g s, quadrature [%d, %d], tolerance %.0e." %
      (BASE["cell_m"], BASE["time_step_s"], BASE["quadrature"][0], BASE["quadrature"][1],
       BASE["tolerance"]))
    w("")
    w("![error against time](accuracy.svg)")
    w("")
    w("## Presets")
    w("")
    w("Each preset as the code ships it, run by name; error: the largest over the figures "
      "against the converged reference.")
    w("")
    head = ["preset"] + [s["name"] for s in scenes]
    w("| " + " | ".join(head) + " | worst |")
    w("|" + "---|" * (len(head) + 1))
    for p in PRESETS:
        cells, worst = [], 0.0
        for s in scenes:
            rec = s["presets"][p]
            if rec["error"] is None:
                cells.append("%s, %.3g s" % (rec["status"], rec["cpu_s"]))
            else:
                worst = max(worst, rec["error"])
                cells.append("%s, %.3g s" % (fmt_err(rec["error"]), rec["cpu_s"]))
        w("| %s (target %g %%) | %s | %s |" % (p, 100 * TARGETS[p], " | ".join(cells),
                                               fmt_err(worst)))
    w("")
    figs, worst = preset_figure_errors(scenes)
    w("Per headline figure: each preset's largest error over the scenes that can tell it "
      "(a scene where the figure is zero or flat under every knob cannot), rounded up to two "
      "digits: the numbers of `numerics.expected_error` (src/io/preset_errors.h); "
      "unmeasured: no scene moves the figure. Marked ✗ where the preset's target is missed.")
    w("")
    w("| preset | target | " + " | ".join(SHORT[f] for f in HEADLINES) + " | worst (all figures) |")
    w("|---|---|" + "---|" * (len(HEADLINES) + 1))
    for p in PRESETS:
        cells = []
        for f in HEADLINES:
            e = figs[p][f]
            cells.append("unmeasured" if e is None else "%s%s" % (
                fmt_err(round_up(e)), " ✗" if e > TARGETS[p] else ""))
        w("| %s | %g %% | %s | %s%s |" % (p, 100 * TARGETS[p], " | ".join(cells),
                                           fmt_err(round_up(worst[p])),
                                           " ✗" if worst[p] > TARGETS[p] else ""))
    w("")
    w("Each preset's error per scene and figure (— the figure is zero there, flat: no knob "
      "moves it, so the scene cannot tell its error):")
    w("")
    w("| scene | preset | " + " | ".join(SHORT[f] for f, _, _ in FIGURES) + " |")
    w("|---|---|" + "---|" * len(FIGURES))
    for s in scenes:
        if s["converged"] is None:
            continue
        for p in PRESETS:
            errs = s["presets"][p].get("errors") or {}
            cells = []
            for f, _, _ in FIGURES:
                if f not in errs:
                    cells.append("—" if s["presets"][p]["error"] is not None else
                                 s["presets"][p]["status"])
                elif not seen(s, f):
                    cells.append("flat")
                else:
                    cells.append(fmt_err(errs[f]))
            w("| %s | %s | %s |" % (s["name"], p, " | ".join(cells)))
    w("")
    w("Cheapest knob levels whose summed per-knob errors (largest over scenes and figures) "
      "stay within 0.8 x the target, cost from the fitted model below:")
    w("")
    w("| preset | cell_m | time_step_s | quadrature | tolerance | predicted error | "
      "predicted time, all scenes |")
    w("|---|---|---|---|---|---|---|")
    for p in PRESETS:
        b = chosen[p]
        if b is None:
            w("| %s | no combination of the measured levels reaches it | | | | | |" % p)
            continue
        c, sim, err = b
        w("| %s | %g | %g | [%d, %d] | %.0e | %s | %.3g s |" %
          (p, sim["cell_m"], sim["time_step_s"], sim["quadrature"][0], sim["quadrature"][1],
           sim["tolerance"], fmt_err(err), c))
    w("")
    w("Per-knob error at each level (largest over the scenes and figures; — where a level "
      "was not run on every scene):")
    w("")
    for knob, rows in knob_err.items():
        w("- %s: %s" % (KNOB_LABEL[knob], ", ".join("%s → %s" % (fmt_value(knob, v),
                                                                    fmt_err(e)) for v, e in rows)))
    w("")
    w("## Observed orders")
    w("")
    w("Order of each knob from its three finest levels (p in error ∝ h^p; h = cell size, "
      "time step, 1/n_theta, tolerance); flat: the figure does not move at this knob's "
      "levels (changes below %g); reference: R = Richardson at the observed order (two "
      "successive estimates agree within 0.25), R1 = not clean, Richardson at the knob's "
      "order by construction (1 for cell size and time step) from the two finest levels, "
      "finest = the finest run. ? = the differences change sign (no order)." % NOISE)
    w("")
    w("| scene | knob | " + " | ".join(SHORT[f] for f, _, _ in FIGURES) + " |")
    w("|---|---|" + "---|" * len(FIGURES))
    for s in scenes:
        if s["converged"] is None:
            w("| %s | all | status %s at every level |%s" % (s["name"], "/".join(s["statuses"]),
                                                             " |" * (len(FIGURES) - 1)))
            continue
        app = applicable(s["converged"])
        for knob in KNOBS:
            cells = []
            for f, _, _ in FIGURES:
                if f not in app:
                    cells.append("—")
                    continue
                v, method, p = s["knob_refs"][knob][f]
                if method == "flat":
                    cells.append("flat")
                else:
                    cells.append("%s (%s)" % ("%.2f" % p if p is not None else "?",
                                              {"Richardson": "R", "assumed": "R1"}.get(
                                                  method, "finest")))
            w("| %s | %s | %s |" % (s["name"], KNOB_LABEL[knob], " | ".join(cells)))
    w("")
    w("## Converged references")
    w("")
    w("| scene | " + " | ".join("%s (%s)" % (SHORT[f], u) for f, _, u in FIGURES) + " |")
    w("|---|" + "---|" * len(FIGURES))
    for s in scenes:
        if s["converged"] is None:
            continue
        w("| %s | %s |" % (s["name"], " | ".join("%.6g" % s["converged"][f] for f, _, _ in
                                                 FIGURES)))
    w("")
    w("## Sweeps")
    w("")
    w("Error of each figure due to the swept knob alone (against that knob's reference), "
      "time (CPU s), the solver's wall clock, grid, steps and equilibrium iterations.")
    for s in scenes:
        w("")
        w("### %s" % s["name"])
        w("")
        w("| knob | value | status | cells | steps | iterations | cpu_s | wall_s | " +
          " | ".join(SHORT[f] for f, _, _ in FIGURES) + " |")
        w("|---|---|---|---|---|---|---|---|" + "---|" * len(FIGURES))
        for knob, recs in s["sweeps"].items():
            for r in recs:
                errs = r.get("knob_err") or {}
                w("| %s | %s | %s | %dx%d | %d | %d | %.4g | %.4g | %s |" %
                  (KNOB_LABEL[knob], fmt_value(knob, r["value"]), r["status"], r["cells"][0],
                   r["cells"][1], r["steps"], r["iterations"], r["cpu_s"], r["wall_s"],
                   " | ".join(fmt_err(errs.get(f)) for f, _, _ in FIGURES)))
    w("")
    w("## Cost model")
    w("")
    w("`av_design_cost_s()` (src/io/design.c, constants in include/avanet/design.h) is what "
      "the daemon holds against its budget and what `avanet validate` and `/api/v1/validate` "
      "report as `estimated_cost_s`: floor + c N^a + steps x (work of a step), N = cells + "
      "net nodes; a quasi-static step costs K N (1 + net factor + failure factor) + a share "
      "per net node + a share per face and direction where bonds can fail or are non-linear; "
      "the dynamic integrator counts its explicit steps (design.h says how). Bonds that can "
      "fail are charged as failing (whether they do is not known before the run), which is "
      "why poles_only, whose 2e5 Pa bonds never break, comes out 2-5 times dear. Its estimate "
      "against the measured CPU time of every preset run and of the finest cell levels of "
      "each scene:")
    w("")
    w("| scene | run | cells | net nodes | steps | measured CPU s | predicted s | ratio |")
    w("|---|---|---|---|---|---|---|---|")
    ratios = []
    for s in scenes:
        rows = [(p, s["presets"][p]) for p in PRESETS]
        rows += [("cell %g m" % r["value"], r) for r in s["sweeps"]["cell_m"][-2:]]
        for label, r in rows:
            if r["status"] != "ok" or not r.get("predicted_s"):
                continue
            ratio = r["predicted_s"] / max(r["cpu_s"], 1e-6)
            ratios.append(ratio)
            w("| %s | %s | %d | %d | %d | %.4g | %.4g | %.2f |" %
              (s["name"], label, r["n_cells"], r["net_nodes"], r["steps"], r["cpu_s"],
               r["predicted_s"], ratio))
    if ratios:
        w("")
        w("Predicted over measured: from %.2f to %.2f over %d runs." %
          (min(ratios), max(ratios), len(ratios)))
    w("")
    w("The bench prices combinations of knob levels it did not run (to choose presets) with "
      "its own least-squares fit over the %d sweep runs of at least 0.02 s of solving: time = "
      "c N^a steps^b max(1, -log10 tol)^g N^(e P) + %.1e N steps, c = %.4g s, a = %.3f, "
      "b = %.3f, g = %.3f, e = %.3f; rms error of log(time) %.2f (a factor %.2f), worst run "
      "off by a factor %.2f." %
      (fit["points"], COST_STEP_S, fit["c"], fit["p_size"], fit["p_steps"], fit["p_tol"],
       fit["p_periodic"], fit["rms_log"], math.exp(fit["rms_log"]), fit["max_ratio"]))
    w("")
    w("## Performance")
    w("")
    w("Cost against the number of cells (cell sweep, fixed steps and tolerance): exponent of "
      "the solver's own time (`wall_s`) ∝ cells^p, least squares over the levels that "
      "finished; a level stopped after %.0f s is listed." % (3 * MAX_RUN_S))
    w("")
    w("| scene | cells from | to | range | p | next level |")
    w("|---|---|---|---|---|---|")
    for name, a, b, p, stop in perf:
        w("| %s | %d | %d | %.0fx | %.2f | %s |" % (name, a, b, b / a, p,
                                                  "cell %g m stopped after %.0f s" %
                                                  (stop, 3 * MAX_RUN_S) if stop else ""))
    w("")
    w("Time per effect (`effects[].time_s`), standard preset:")
    w("")
    names = []
    for s in scenes:
        for e in s["presets"]["standard"]["effects"]:
            if e["name"] not in names:
                names.append(e["name"])
    w("| scene | wall_s | " + " | ".join(names) + " |")
    w("|---|---|" + "---|" * len(names))
    for s in scenes:
        r = s["presets"]["standard"]
        t = {e["name"]: e["time_s"] for e in r["effects"]}
        w("| %s | %.4g | %s |" % (s["name"], r["wall_s"],
                                  " | ".join("%.3g" % t[n] if n in t else "—" for n in names)))
    w("")
    if shares:
        w("Where the time goes (perf samples by source file, two_span at fine; at standard "
          "the run is too short for start-up not to dominate):")
        w("")
        w("| part | share |")
        w("|---|---|")
        for g, v in shares.items():
            w("| %s | %.0f %% |" % (g, v))
    else:
        w("(perf is not available here: no profile shares.)")
    w("")
    with open(path, "w") as fh:
        fh.write("\n".join(L))


if __name__ == "__main__":
    sys.exit(main(sys.argv))
