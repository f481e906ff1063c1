"""The accuracy study's own logic (bench/accuracy.py) on tiny scenes.

The scene: a pole 0.2 m wide between two walls 1 m apart in a snowpack of two layers,
a soft purely elastic bottom layer (ice Young 9 MPa, no viscosity) under a stiff viscous top
layer (9 GPa, 1e11 Pa s: Maxwell time tau = eta / K = 11 s). The top layer creeps and loads the
elastic layer, so the pole force has a transient over hours, where the time step matters.

Theoretical order of the time step (DESIGN.md section 2): the linear law is advanced by the
exponential integrator for a strain increment spread evenly over the step,
sig+ = e^(-dt/tau) sig + K tau (1 - e^(-dt/tau)) deps/dt. At dt >= 450 s >> tau the first
term is below e^-40 and the update is sig+ = eta deps/dt: backward Euler of the viscous
flow. The slow mode (viscous top layer against the elastic bottom one) is then integrated
by backward Euler, whose order is 1. (It would be 2 for dt << tau.) Pole and cell grids are
chosen so that every grid resolves the pole's width exactly (2, 4, 8, 16 columns) and every
layer's rows halve with the cell.
"""
import copy
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))

import accuracy as A  # noqa: E402

BIN = os.environ.get("AVANET_BIN", str(ROOT / "build" / "avanet"))


def layer(thickness, density, coordination, young, viscosity):
    return {"thickness_m": thickness, "density_kg_m3": density, "coordination": coordination,
            "grain_diameter_m": 0.002,
            "ice": {"young_pa": young, "viscosity_pa_s": viscosity, "exponent": 1.0,
                    "failure_stress_pa": None},
            "fabric": {"phi_density": "uniform"}}


TINY = {
    "name": "tiny transient: creeping layer on an elastic one, a row of poles",
    "slope": {"angle_deg": 30.0, "ground_friction_deg": 35.0, "ground_class": "III"},
    "snowpack": {"length_m": 5.0, "width_m": 1.0, "sides": "blocked",
                 "layers": [layer(0.4, 250, 3.0, 9.0e6, None),
                            layer(0.6, 350, 3.5, 9.0e9, 1.0e11)]},
    "structure": {"poles": [{"x2_m": 0.5, "width_m": 0.2, "height_m": 1.5}]},
    "simulation": {"duration_s": 14400, "accuracy": "standard", "integrator": "quasi-static",
                   "stencil": "compact", "output_every_s": 3600},
}
BASE = {"cell_m": 0.05, "time_step_s": 900.0, "quadrature": [8, 6], "tolerance": 1e-8}
KNOBS = {
    "cell_m": [0.1, 0.05, 0.025, 0.0125],
    "time_step_s": [3600.0, 1800.0, 900.0, 450.0],
    "quadrature": [[4, 3], [8, 6], [16, 12]],
    "tolerance": [1e-3, 1e-4, 1e-5, 1e-10],
}


@pytest.fixture(scope="module")
def study():
    if not Path(BIN).exists():
        pytest.skip("no avanet binary")
    base, sweeps = A.sweep_scene(BIN, TINY, knobs=KNOBS, base=BASE, max_run_s=600.0)
    refs, conv = A.references(base, sweeps)
    return base, sweeps, refs, conv


def errors(sweeps, refs, conv, knob, fig):
    return [A.knob_errors(r, refs, knob, conv)[fig] for r in sweeps[knob]]


def test_every_level_ran(study):
    base, sweeps, _, conv = study
    assert base["status"] == "ok"
    for knob, levels in KNOBS.items():
        assert [r["value"] for r in sweeps[knob]] == levels
        assert all(r["status"] == "ok" for r in sweeps[knob])
    # the pole takes a load, and figures without a structure part are left out
    assert conv["max_pole_force_n"] > 1000.0
    assert "max_wire_tension_n" not in A.applicable(conv)


@pytest.mark.parametrize("knob", ["cell_m", "time_step_s"])
def test_errors_shrink_as_each_knob_is_refined(study, knob):
    _, sweeps, refs, conv = study
    for fig in ("max_pole_force_n", "max_snow_displacement_m"):
        e = errors(sweeps, refs, conv, knob, fig)[:3]  # three levels before the reference
        assert e[0] > e[1] > e[2] > 0, (knob, fig, e)


def test_tolerance_errors_shrink_and_stay_below_the_tolerance(study):
    # the equilibrium stops once the out-of-balance force is below tol x the largest cell
    # weight, so no figure may be off by much more than tol; a Newton solve of this linear
    # scene is exact after one solve, so coarser levels may tie but never do worse
    _, sweeps, refs, conv = study
    for fig in A.applicable(conv):
        e = errors(sweeps, refs, conv, "tolerance", fig)[:3]
        assert e[0] >= e[1] >= e[2], (fig, e)
        for err, tol in zip(e, KNOBS["tolerance"]):
            assert err <= 10 * tol, (fig, err, tol)


def test_orders_of_cell_size_and_time_step(study):
    _, sweeps, refs, _ = study
    # time step: the slow mode's creep rate extrapolated from the last step (BDF2 in the
    # viscous limit, src/core/law.c), order 2
    v, method, p = refs["time_step_s"]["max_pole_force_n"]
    assert method == "Richardson" and abs(p - 2.0) < 0.2, (method, p)
    # cell size: faces to the pole take the distance to its side and layer interfaces the
    # two half cells in series (DESIGN.md section 3), so the pole force converges at order 2
    v, method, p = refs["cell_m"]["max_pole_force_n"]
    assert p is not None and 1.5 < p < 2.5, (method, p)
    # the largest displacement is read at a top cell's centre, half a cell below the free
    # surface: order 1 at most
    p_u = refs["cell_m"]["max_snow_displacement_m"][2]
    assert p_u is not None and 0.7 < p_u < 1.6, p_u


def test_observed_order_of_the_time_step_matches_bdf2(study):
    _, sweeps, _, _ = study
    recs = sweeps["time_step_s"]
    h = [r["value"] for r in recs]
    for fig in ("max_pole_force_n", "max_snow_displacement_m"):
        f = [r["figures"][fig] for r in recs]
        p = A.observed_order(f[-3:], h[-3:])
        print(fig, [round(x, 9) for x in f], p)
        # order 2, and not the evenly spread increment's order 1 in the viscous limit
        assert p is not None and abs(p - 2.0) < 0.2, (fig, p)


def test_quadrature_is_exact_while_no_bond_fails(study):
    # DESIGN.md section 2: the theta midpoints and Gauss-Legendre in mu integrate the intact
    # linear law exactly, so the quadrature knob must not move any figure
    _, sweeps, refs, conv = study
    for fig in A.applicable(conv):
        assert max(errors(sweeps, refs, conv, "quadrature", fig)) < 1e-9
        assert refs["quadrature"][fig][1] == "flat"


def test_steady_creep_is_exact_in_time():
    # one viscous layer, no structure: the stress is fixed by the weight above, the strain rate
    # is constant and the exponential integrator is exact, whatever the step
    if not Path(BIN).exists():
        pytest.skip("no avanet binary")
    d = copy.deepcopy(TINY)
    d["snowpack"]["layers"] = [layer(1.0, 300, 3.5, 9.0e9, 1.0e11)]
    d["structure"] = None
    sim = {"cell_m": 0.1, "quadrature": [8, 6], "tolerance": 1e-10}
    u = [A.run(BIN, d, dict(sim, time_step_s=dt))["figures"]["max_snow_displacement_m"]
         for dt in (14400.0, 3600.0, 900.0)]
    assert u[0] > 0
    assert max(abs(x - u[-1]) for x in u) < 1e-7 * u[-1]


def test_richardson_and_orders_on_closed_forms():
    # f(h) = 3 + 2 h^2: order 2, Richardson recovers 3 exactly
    h = [0.4, 0.2, 0.1, 0.05]
    f = [3 + 2 * x * x for x in h]
    assert abs(A.observed_order(f[-3:], h[-3:]) - 2.0) < 1e-9
    v, method, p = A.knob_reference(f, h)
    assert method == "Richardson" and abs(v - 3.0) < 1e-12 and abs(p - 2) < 1e-9
    # an oscillating sequence has no clean order: the finest run is the reference
    g = [1.0, 1.2, 1.1, 1.15]
    assert A.knob_reference(g, h)[1] == "finest"
    # the cheapest combination within the target
    knob_err = {"a": [(1, 0.03), (2, 0.001)], "b": [(1, 0.02), (2, 0.0)]}
    best = A.choose_preset(0.025, knob_err, lambda s: s["a"] * 10 + s["b"])
    assert best[1] == {"a": 2, "b": 1}


def test_presets_report_the_studys_errors():
    # numerics.expected_error is src/io/preset_errors.h, which make bench-accuracy writes from
    # the same study as web/accuracy.json: each figure is the study's largest measured error,
    # rounded up to two significant digits, null where the study cannot tell it
    if not Path(BIN).exists():
        pytest.skip("no avanet binary")
    doc = json.loads((ROOT / "web" / "accuracy.json").read_text())
    design = json.loads((ROOT / "cases" / "reference" / "column_one_layer.json").read_text())
    for preset in A.PRESETS:
        design["simulation"].update(accuracy=preset, error_estimate=False)
        out = subprocess.run([BIN, "run", "-", "--quiet"], input=json.dumps(design),
                             capture_output=True, text=True, check=True)
        n = json.loads(out.stdout)["numerics"]
        study = doc["presets"][preset]
        assert set(n["expected_error"]) == set(A.HEADLINES)
        for fig in A.HEADLINES:
            want, got = study["expected_errors"][fig], n["expected_error"][fig]
            if want is None:
                assert got is None, (preset, fig, got)
            else:
                assert want <= got <= 1.1 * want, (preset, fig, want, got)
        want = study["expected_error"]
        assert want <= n["expected_error_worst"] <= 1.1 * want, (preset, want)
