"""The coupled scene against figures the solver did not produce (issue 21).

- Poles: the steady linear creep past poles (one and several, periodic, free and blocked
  sides, one and two layers, poles through the pack and lower than it, a sticking and a
  slipping base) against antiplane_ref.py, an independent SciPy solve of the same continuum
  problem with its own (vertex-centred) discretisation, Richardson-extrapolated.
- Closed forms: a structure across the whole width takes the whole driving force; a rigid
  (elastic) pack sliding on its base and held by a net takes W sin psi less the Coulomb
  friction tan(phi) cos psi of the columns whose base slides, plus the net's own weight; a
  column on either side of the Coulomb limit.
- Nets the snow loads (utilisation 0.1 to 0.6): every free node in balance between its
  wires, its weight (steel of half of each wire's initial length) and the snow, which can
  only push along k1; a stated share of the structure force through the free nodes; and
  for one of them the largest tension and anchor force against the converged value of three
  grids.

Tolerances are stated where they are used, each with its reason. AVANET_HARD_REFINE=0 (the
sanitizer runs, scripts/sanitize.sh) skips the two costly runs, the 1.25 cm refinement and
the ten days of the flat net: the same code as the others, which the plain run checks.
"""
import copy
import json
import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import antiplane_ref as ref

REPO = Path(__file__).resolve().parents[2]
BIN = os.environ.get("AVANET_BIN", str(REPO / "build" / "avanet"))
G = 9.81
STEEL = 7850.0


COSTLY = pytest.mark.skipif(os.environ.get("AVANET_HARD_REFINE") == "0",
                            reason="AVANET_HARD_REFINE=0: the plain run checks it")


def avanet_run(design, tmp_path, cell=None):
    d = copy.deepcopy(design)
    if cell is not None:
        d["simulation"]["cell_m"] = cell
    path = tmp_path / "design.json"
    path.write_text(json.dumps(d))
    p = subprocess.run([BIN, "run", str(path), "--quiet"], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    r = json.loads(p.stdout)
    assert r["status"] == "ok", r["messages"]
    assert r["balance"]["relative_error"] < 1e-6
    return r


def layer(thickness, density, coordination, viscosity=1e11, young=9e9):
    return {"thickness_m": thickness, "density_kg_m3": density, "coordination": coordination,
            "grain_diameter_m": 0.002,
            "ice": {"young_pa": young, "viscosity_pa_s": viscosity, "exponent": 1.0,
                    "failure_stress_pa": None},
            "fabric": {"phi_density": "uniform"}}


def scene(angle, friction, width, sides, layers, poles=(), length=2.0, duration=7200.0):
    return {"name": "coupled reference", "slope": {"angle_deg": angle,
                                                   "ground_friction_deg": friction,
                                                   "ground_class": "III"},
            "snowpack": {"length_m": length, "width_m": width, "sides": sides,
                         "layers": layers},
            "structure": {"poles": [{"x2_m": x, "width_m": w, "height_m": h}
                                    for x, w, h in poles]},
            "simulation": {"duration_s": duration, "accuracy": "standard",
                           "integrator": "quasi-static", "stencil": "compact",
                           "time_step_s": 3600.0, "output_every_s": 3600.0}}


def weight(design):
    p = design["snowpack"]
    return p["length_m"] * p["width_m"] * G * sum(ly["density_kg_m3"] * ly["thickness_m"]
                                                  for ly in p["layers"])


# The time step (3600 s) is 3e4 Maxwell times (eta / K = 11 s): every step is the steady
# viscous flow, so the reference's steady problem is the solver's, from the first step on.
POLE_SCENES = {
    "one pole, periodic, base slides between poles":
        scene(40, 25, 2.0, "periodic", [layer(0.5, 300, 3.5)], [(1.0, 0.2, 1.5)]),
    "two poles, free sides, base sticks":
        scene(30, 35, 3.0, "free", [layer(0.6, 300, 3.5)], [(1.0, 0.2, 1.5), (2.0, 0.2, 1.5)]),
    "two layers, blocked sides, pole lower than the pack":
        scene(35, 30, 1.5, "blocked", [layer(0.3, 250, 3.0), layer(0.3, 350, 3.5)],
              [(0.75, 0.3, 0.4)]),
    "two layers, periodic, pole off centre":
        scene(38, 25, 2.0, "periodic", [layer(0.2, 200, 3.0), layer(0.4, 350, 3.5)],
              [(0.8, 0.2, 1.5)]),
    "two layers, free sides, a tall and a low pole":
        scene(38, 25, 2.0, "free", [layer(0.2, 200, 3.0), layer(0.4, 350, 3.5)],
              [(0.5, 0.2, 1.5), (1.4, 0.2, 0.3)]),
}

# The reference's finest grid (6.25 mm) must lie within 0.2 % of its Richardson limit (it
# does to 0.04 % where the pole's top corner lowers the order to 1.4, 0.001 % elsewhere).
REF_CONVERGED = 2e-3
# The solver on 2.5 cm cells against the reference: measured 0.23 % where a pole ends inside
# the pack (the corner's singularity; 1.6, 0.59, 0.23 % on 10, 5, 2.5 cm cells, the order of
# the reference), below 0.08 % elsewhere. 0.4 % stays above that and below the drifts of
# the errors the suite must catch (1.4 % and more for a pole's faces losing their wall
# distance, tens of % for a pole blocking a column too many).
POLE_TOL = 4e-3
POLE_CELL = 0.025


@pytest.mark.parametrize("name", sorted(POLE_SCENES))
def test_pole_forces_against_independent_solve(name, tmp_path):
    d = POLE_SCENES[name]
    value, order, dist, fine = ref.converged(d, 0.025, levels=3)
    assert dist < REF_CONVERGED, (value, order, dist)
    per_pole = [value * p / sum(fine["poles"]) for p in fine["poles"]]
    r = avanet_run(d, tmp_path, POLE_CELL)
    got = [p["force_n"] for p in r["poles"]]
    assert len(got) == len(per_pole)
    for g, want in zip(got, per_pole):
        assert abs(g - want) <= POLE_TOL * want, (name, got, per_pole)
    assert abs(r["summary"]["structure_force_n"] - value) <= POLE_TOL * value
    # the rest goes to the ground (and the walls): the base friction, to the same share of
    # the driving force
    friction = r["history"]["base_friction_n"][-1]
    assert abs(friction - fine["friction"]) <= POLE_TOL * fine["driving"], (friction, fine)


def test_reference_scenes_cover_slip_and_stick():
    """The pole scenes include a base that slides (the Coulomb branch of the reference) and
    bases that stick, so both branches of the solver's return mapping are compared."""
    slide = ref.solve(POLE_SCENES["one pole, periodic, base slides between poles"], 0.05)
    stick = ref.solve(POLE_SCENES["two poles, free sides, base sticks"], 0.05)
    assert slide["slipping"] > 0.5 and stick["slipping"] == 0.0


def test_full_width_structure_takes_the_whole_driving_force(tmp_path):
    """A pole across the whole width and above the snow holds every cell: it takes the
    whole driving force W sin psi and the ground nothing (to the global balance, 1e-6)."""
    for sides in ("free", "periodic", "blocked"):
        d = scene(35, 28, 1.0, sides, [layer(0.3, 250, 3.0), layer(0.3, 350, 3.5)],
                  [(0.5, 1.0, 1.0)])
        r = avanet_run(d, tmp_path, 0.05)
        want = weight(d) * math.sin(math.radians(35))
        assert abs(r["summary"]["structure_force_n"] - want) <= 1e-6 * want, sides
        assert abs(r["history"]["base_friction_n"][-1]) <= 1e-6 * want


def net_node_balance(r, design):
    """Per free node: wires + weight + snow = 0, the snow along +k1 only. Returns (snow force
    on each free node along k1, largest x2/x3 imbalance, the net's weight)."""
    n = r["net"]
    x, x0 = np.array(n["nodes_m"]), np.array(n["initial_nodes_m"])
    period = n.get("period_m", 0.0)
    wrap = n.get("wire_wrap") or [0] * len(n["wires"])
    psi = math.radians(design["slope"]["angle_deg"])
    props = design["structure"]["net"]
    force, mass = np.zeros_like(x), np.zeros(len(x))
    for (a, b), t, kind, k in zip(n["wires"], n["tension_n"], n["wire_kind"], wrap):
        xb, x0b = x[b].copy(), x0[b].copy()
        xb[1] += k * period
        x0b[1] += k * period
        d = xb - x[a]
        length = np.linalg.norm(d)
        if length > 0.0:
            force[a] += t * d / length
            force[b] -= t * d / length
        half = 0.5 * STEEL * props["perimeter" if kind == "perimeter" else "wire"]["area_m2"] * np.linalg.norm(x0b - x0[a])
        mass[a] += half
        mass[b] += half
    force += np.outer(mass, [G * math.sin(psi), 0.0, -G * math.cos(psi)])
    free = [i for i in range(len(x)) if i not in set(n["fixed"])]
    return -force[free, 0], np.abs(force[free, 1:]).max(), mass.sum() * G


def largest_cell_weight(design, cell):
    psi = math.radians(design["slope"]["angle_deg"])
    return max(ly["density_kg_m3"] * ly["thickness_m"] / max(1, round(ly["thickness_m"] / cell))
               for ly in design["snowpack"]["layers"]) * cell * design["snowpack"]["length_m"] \
        * G * math.sin(psi)


def block_held_by_net(angle, friction):
    """cases/hard/glide_held_by_net with elastic bonds (no creep: the pack is a rigid block
    once it has slid onto the net) and the slope and friction given."""
    d = json.loads((REPO / "cases/hard/glide_held_by_net.json").read_text())
    d["slope"]["angle_deg"], d["slope"]["ground_friction_deg"] = angle, friction
    d["snowpack"]["layers"][0]["ice"]["viscosity_pa_s"] = None
    return d


@pytest.mark.parametrize("angle,friction", [(50.0, 20.0), (40.0, 20.0)])
def test_block_held_by_net_takes_the_coulomb_remainder(angle, friction, tmp_path):
    """The elastic pack slides until the net and its anchors hold it; every column whose base
    is not under an anchor slides at the Coulomb limit. So the structure takes
    W sin psi + (net weight) sin psi - tan(phi) cos psi W_slid, W_slid the weight of the
    columns whose base cell's centre is outside the anchors' contact sections (worked out
    from the design here: anchors at x2 = 0 = 1 m on the ground, sections 0.25 m wide, on
    0.1 m cells the columns centred at 0.05 and 0.95 m). Tolerance 1e-6 of W sin psi: the
    global balance's. (Nearer the limit, 31 deg on 30, the columns beside the anchors stick,
    held by the block's elastic shear, and the closed form is a bound only.)"""
    d = block_held_by_net(angle, friction)
    cell = 0.1
    r = avanet_run(d, tmp_path, cell)
    W = weight(d)
    psi, phi = math.radians(angle), math.radians(friction)
    net = d["structure"]["net"]
    n2 = round(d["snowpack"]["width_m"] / cell)
    anchors = {v[0] % d["snowpack"]["width_m"] for p in net["panels"] for v in p["vertices"]
               if v[1] == 0}
    width = d["snowpack"]["width_m"]

    def under_anchor(j):
        x = (j + 0.5) * cell
        return any(min(abs(x - a), width - abs(x - a)) <= 0.5 * net["contact_size_m"]
                   for a in anchors)

    slid = sum(not under_anchor(j) for j in range(n2)) / n2
    assert 0.0 < slid < 1.0
    _, _, net_weight = net_node_balance(r, d)
    want = (W + net_weight) * math.sin(psi) - math.tan(phi) * math.cos(psi) * W * slid
    assert abs(r["summary"]["structure_force_n"] - want) <= 1e-6 * W * math.sin(psi), \
        (r["summary"]["structure_force_n"], want)
    friction_n = r["history"]["base_friction_n"][-1]
    assert abs(friction_n - math.tan(phi) * math.cos(psi) * W * slid) <= 1e-6 * W


@pytest.mark.parametrize("angle", [29.0, 31.0])
def test_column_on_the_coulomb_limit(angle, tmp_path):
    """One free column on 30 deg of ground friction. At 29 deg it sticks: the ground takes
    the whole driving force W sin psi (below its capacity W cos psi tan phi). At 31 deg the
    capacity is short by W (sin psi - cos psi tan phi) and nothing holds the pack: glide."""
    d = scene(angle, 30.0, 1.0, "periodic", [layer(0.5, 300, 3.5)])
    path = tmp_path / "column.json"
    path.write_text(json.dumps(d))
    p = subprocess.run([BIN, "run", str(path), "--quiet"], capture_output=True, text=True,
                       timeout=60)
    r = json.loads(p.stdout)
    W, psi = weight(d), math.radians(angle)
    if angle < 30.0:
        assert p.returncode == 0 and r["status"] == "ok"
        assert abs(r["history"]["base_friction_n"][-1] - W * math.sin(psi)) <= 1e-6 * W
        assert r["summary"]["structure_force_n"] == 0.0
    else:
        assert p.returncode == 1 and r["status"] == "unstable"
        assert any("glide" in m for m in r["messages"])


LIGHT_ROPE = {"young_pa": 1.6e11, "area_m2": 1.4e-5, "breaking_load_n": 21000.0}
LIGHT_MESH = {"young_pa": 1.6e11, "area_m2": 5e-6, "breaking_load_n": 7500.0}


def loaded_nets():
    """Three scenes whose net the snow loads: cases/hard/slack_net_sag_1m with a lighter
    perimeter rope, and cases/reference/two_span's row with soft snow (5 GPa s) creeping for
    a day into a 0.1 m bulge, with light wires, on a base that sticks and on one that slides
    (40 deg on 25 deg of friction)."""
    slack = json.loads((REPO / "cases/hard/slack_net_sag_1m.json").read_text())
    slack["structure"]["net"]["perimeter"] = dict(LIGHT_ROPE)
    slack["simulation"]["cell_m"] = 0.05
    row = json.loads((REPO / "cases/reference/two_span.json").read_text())
    row["snowpack"]["layers"][0]["ice"]["viscosity_pa_s"] = 5e9
    row["structure"]["net"].update(sag_m=0.1, perimeter=dict(LIGHT_ROPE), wire=dict(LIGHT_MESH))
    row["simulation"].update(duration_s=86400, time_step_s=3600, cell_m=0.05)
    glide = copy.deepcopy(row)
    glide["slope"].update(angle_deg=40, ground_friction_deg=25)
    return {"slack periodic row": slack, "two spans, free sides": row,
            "two spans, free sides, base slides": glide}


LOADED = loaded_nets()
# Share of the structure force that the snow puts on the net's free nodes (measured 0.19,
# 0.20 and 0.24; largest utilisation 0.10, 0.22, 0.27): the snow loads the net, not only its
# own weight (the net of cases/hard/taut_flat_net sags away from the snow under its weight
# and takes none).
NET_SHARE = 0.15


@pytest.mark.parametrize("name", sorted(LOADED))
def test_loaded_net_nodes_balance(name, tmp_path):
    """Every free node balances its wires (tension along the deformed chord), its weight and
    the snow, and the snow only pushes along +k1. Imbalance across the slope and normal to
    it within the equilibrium tolerance times the largest cell weight (the solver's
    stopping rule: 0.013 to 0.019 N here; measured at most 0.004 N), along k1 no node pulled upslope by more than
    that."""
    d = LOADED[name]
    r = avanet_run(d, tmp_path)
    util = r["summary"]["max_utilisation"]
    assert 0.1 <= util <= 0.6, util
    snow, imbalance, _ = net_node_balance(r, d)
    bound = r["numerics"]["tolerance"] * largest_cell_weight(d, r["numerics"]["cell_m"])
    assert imbalance <= bound, (imbalance, bound)
    assert snow.min() >= -bound, snow.min()
    assert snow.sum() >= NET_SHARE * r["summary"]["structure_force_n"], snow.sum()


def parts_of_section(design, r, dx=0.001):
    """Area of each free node's part of the snow's cross-section, by brute force on points dx
    apart (DESIGN.md section 5): a point inside a pole or a fixed node's section is held by
    the structure; else it belongs to the nearest free node whose square section holds it
    (on periodic sides, at the node's image nearest to it)."""
    from scipy.spatial import cKDTree
    n = r["net"]
    x = np.array(n["nodes_m"])[:, 1:]
    fixed = np.zeros(len(x), dtype=bool)
    fixed[n["fixed"]] = True
    pack = design["snowpack"]
    W, H = pack["width_m"], sum(ly["thickness_m"] for ly in pack["layers"])
    half = 0.5 * design["structure"]["net"]["contact_size_m"]
    g2, g3 = np.meshgrid(np.arange(dx / 2, W, dx), np.arange(dx / 2, H, dx), indexing="ij")
    pts = np.c_[g2.ravel(), g3.ravel()]
    held = np.zeros(len(pts), dtype=bool)
    for p in design["structure"].get("poles", []):
        held |= (np.abs(pts[:, 0] - p["x2_m"]) <= 0.5 * p["width_m"]) & (pts[:, 1] < p["height_m"])
    images = [x] + ([x + [W, 0.0], x - [W, 0.0]] if pack["sides"] == "periodic" else [])
    where, node = np.vstack(images), np.tile(np.arange(len(x)), len(images))
    _, near = cKDTree(where).query(pts, k=16)  # nearest first
    owner = -np.ones(len(pts), dtype=int)
    for k in range(near.shape[1]):
        j, q = node[near[:, k]], where[near[:, k]]
        inside = (np.abs(pts[:, 0] - q[:, 0]) <= half) & (np.abs(pts[:, 1] - q[:, 1]) <= half)
        held |= inside & fixed[j]
        take = inside & ~fixed[j] & (owner < 0)
        owner[take] = j[take]
    owner[held] = -1
    return np.bincount(owner[owner >= 0], minlength=len(x)) * dx * dx


@COSTLY
def test_flat_net_under_uniform_load(tmp_path):
    """A flat net (no bulge) across the whole section of a periodic pack (cases/hard/
    stiff_net_5cm_mesh with light wires, 5 cm mesh and sections, for ten days): once the snow
    rests on the net, its creep has stopped and its viscous stress relaxed, so each node
    carries the weight along the slope of its own part of the section, rho g sin psi L A_j,
    a uniform load. The structure takes the whole driving force (2e-5: the last creep left;
    daily steps are long against the snow's settling onto the net, and the creep rate each
    step extrapolates from the last (src/core/law.c) damps such a fast mode by about
    (2 dt / T)^(-1/2) a step where an evenly spread increment did by T / dt: 1.1e-5 left
    after ten days, 9e-8 after twenty);
    the free nodes together take their parts' weight to 0.2 % (measured 0.02 %), and each
    node away from poles, anchors, ground and surface to 3 % (measured at most 2.1 %, median
    0.5 %: the cells' shares are their areas in the section to 1 % on 2.5 cm cells
    (test_scene), and a cell is whole on either side of a section's edge). On the case's own
    two days the snow is still creeping into the 1 cm bulge and the nodes carry 7 % less."""
    d = json.loads((REPO / "cases/hard/stiff_net_5cm_mesh.json").read_text())
    net = d["structure"]["net"]
    net.update(sag_m=0.0, wire={"young_pa": 1.6e11, "area_m2": 2e-6, "breaking_load_n": 3000.0},
               perimeter={"young_pa": 1.6e11, "area_m2": 5e-6, "breaking_load_n": 7500.0})
    d["simulation"].update(duration_s=10 * 86400.0, time_step_s=86400.0)
    r = avanet_run(d, tmp_path)
    assert 0.1 <= r["summary"]["max_utilisation"] <= 0.6
    assert abs(r["summary"]["structure_force_n"] - r["balance"]["driving_n"]) <= \
        2e-5 * r["balance"]["driving_n"]
    snow, _, _ = net_node_balance(r, d)
    area = parts_of_section(d, r)
    n = r["net"]
    free = [i for i in range(len(n["nodes_m"])) if i not in set(n["fixed"])]
    layer0 = d["snowpack"]["layers"][0]
    pressure = layer0["density_kg_m3"] * G * math.sin(math.radians(d["slope"]["angle_deg"])) \
        * d["snowpack"]["length_m"]
    want = pressure * area[free]
    assert abs(snow.sum() - want.sum()) <= 2e-3 * want.sum(), (snow.sum(), want.sum())
    half = 0.5 * net["contact_size_m"]
    H, W = layer0["thickness_m"], d["snowpack"]["width_m"]
    x = np.array(n["nodes_m"])[free]
    anchors = np.array(n["nodes_m"])[n["fixed"]]
    inner = (x[:, 2] > 3 * half) & (x[:, 2] < H - 3 * half)
    for p in d["structure"]["poles"]:
        gap = np.abs((x[:, 1] - p["x2_m"] + W / 2) % W - W / 2)
        inner &= gap > 0.5 * p["width_m"] + 3 * half
    for a in anchors:
        gap2 = np.abs((x[:, 1] - a[1] + W / 2) % W - W / 2)
        inner &= np.maximum(gap2, np.abs(x[:, 2] - a[2])) > 3 * half
    assert inner.sum() >= 50
    err = np.abs(snow[inner] - want[inner]) / want[inner]
    assert err.max() <= 0.03, (err.max(), np.median(err))


def headline(r):
    anchor = max(math.hypot(*f["force_n"]) for f in r["fixed_points"])
    return r["summary"]["max_wire_tension_n"], anchor


@COSTLY
def test_loaded_net_converges_to_its_limit(tmp_path):
    """The slack row (perimeter utilisation 0.1) on 5, 2.5 and 1.25 cm cells: the largest
    tension and the largest anchor force converge (each halving moves them less than the one
    before), the 1.25 cm run is the converged reference (2.5 to 1.25 cm moves them 0.19 and
    0.20 %, against 1.8 and 2.0 % from 5 to 2.5 cm), and the 2.5 cm figures must lie within
    0.5 % of it: the standard preset's 1 % target halved, as 2.5 cm is half its cell.
    (10 cm: 2076 N and 3536 N, 4.5 % off; 5 cm 2130 and 3622 N; 2.5 cm 2169 and 3695 N;
    1.25 cm 2173 and 3702 N.)"""
    d = LOADED["slack periodic row"]
    runs = [headline(avanet_run(d, tmp_path, c)) for c in (0.05, 0.025, 0.0125)]
    for k in range(2):
        vals = [run[k] for run in runs]
        assert abs(vals[1] - vals[2]) < abs(vals[0] - vals[1]), vals
        assert abs(vals[1] - vals[2]) <= 5e-3 * vals[2], vals
