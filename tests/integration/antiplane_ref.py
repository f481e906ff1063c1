"""An independent reference for the snow's steady linear creep past poles (SciPy).

The continuum problem (DESIGN.md sections 2-3): in the cross-section (x2 across the slope,
x3 normal to it) the snow's velocity v(x2, x3) along the slope k1 obeys

    d/dx2 (mu dv/dx2) + d/dx3 (mu dv/dx3) + rho g sin psi = 0,

with the shear viscosity of a layer of intact linear bonds mu = beta0^2 eta / 15,
beta0 = coordination rho / rho_ice (DESIGN.md section 2; for dt much longer than the Maxwell
time eta / K the bonds' elastic memory is gone and the step's stress is viscous). Boundaries:
a free surface (no traction) on top; the ground at x3 = 0 with Coulomb friction, v = 0 where
|tau| < tan(phi) sigma_n and tau = tan(phi) sigma_n against the motion where the base slips
(sigma_n the weight of the column above, g cos psi); a pole holds v = 0 on its cross-section
(|x2 - x2_pole| <= w / 2, x3 <= height); blocked sides hold v = 0, free sides carry no
traction, periodic sides wrap. A pole's force per metre of the bars' length is the snow's
weight inside its section plus the shear on its faces; times the length L it is the force
the solver reports.

This module shares no code with the solver (src/core/). Its discretisation is another one:
vertex-centred (linear triangles on a structured grid, the right-angled split, whose
stiffness is the five-point stencil with each edge's conductance the mean of the elements on
its two sides), unknowns on the nodes so the ground, the poles' sides and tops and the layer
boundaries lie on grid lines; the solver's cells are cell-centred with their faces between
centres. The Coulomb ground is solved by an active set (a node sticks while its reaction is
below its cap, and slips with the cap as its load while it moves downslope). Poles' reactions
are the residuals of their held nodes. Richardson extrapolation of three grids gives the
converged value and the observed order; converged() says how far the finest grid is from it.
"""
import math

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

RHO_ICE = 915.0  # kg/m3, as the design document's rho_ice
G = 9.81


def shear_viscosity(layer):
    beta0 = layer["coordination"] * layer["density_kg_m3"] / RHO_ICE
    return beta0 * beta0 * layer["ice"]["viscosity_pa_s"] / 15.0


def _on_grid(x, h):
    n = round(x / h)
    if abs(n * h - x) > 1e-9 * max(1.0, abs(x)):
        raise ValueError(f"{x} m is not on the {h} m grid")
    return n


def solve(design, h):
    """Steady creep of design's cross-section on an h grid. Returns a dict: pole forces
    (N, per pole), base friction (N), driving force (N), and the ground's slipping share."""
    slope = design["slope"]
    pack = design["snowpack"]
    psi = math.radians(slope["angle_deg"])
    mu_g = math.tan(math.radians(slope["ground_friction_deg"]))
    W, L, sides = pack["width_m"], pack["length_m"], pack["sides"]
    layers = pack["layers"]
    poles = design.get("structure", {}).get("poles", [])
    nx = _on_grid(W, h)
    nzs = [_on_grid(ly["thickness_m"], h) for ly in layers]
    nz = sum(nzs)
    # element properties by row of elements
    eta_row = np.concatenate([[shear_viscosity(ly)] * n for ly, n in zip(layers, nzs)])
    rho_row = np.concatenate([[ly["density_kg_m3"]] * n for ly, n in zip(layers, nzs)])
    periodic = sides == "periodic"
    ncol = nx if periodic else nx + 1  # distinct node columns
    n = ncol * (nz + 1)

    def idx(i, k):
        return (i % ncol if periodic else i) * (nz + 1) + k

    rows, cols, vals = [], [], []
    f = np.zeros(n)
    I, K = np.meshgrid(np.arange(nx), np.arange(nz), indexing="ij")
    I, K = I.ravel(), K.ravel()
    eta = eta_row[K]
    ch = eta * 0.5  # hx = hz: both conductances are eta / 2 per element edge

    def couple(a, b, c):
        rows.extend([a, b, a, b])
        cols.extend([a, b, b, a])
        vals.extend([c, c, -c, -c])

    n00, n10, n01, n11 = idx(I, K), idx(I + 1, K), idx(I, K + 1), idx(I + 1, K + 1)
    for a, b in ((n00, n10), (n01, n11), (n00, n01), (n10, n11)):
        couple(a, b, ch)
    rows = np.concatenate(rows)
    cols = np.concatenate(cols)
    vals = np.concatenate(vals)
    A = sp.csr_matrix((vals, (rows, cols)), shape=(n, n))
    load = rho_row[K] * G * math.sin(psi) * h * h / 4.0
    for c in (n00, n10, n01, n11):
        np.add.at(f, c, load)
    # nodes held by poles, by walls; the ground's nodes
    held_by = -np.ones(n, dtype=int)
    for p, pole in enumerate(poles):
        i0 = _on_grid(pole["x2_m"] - 0.5 * pole["width_m"], h)
        i1 = _on_grid(pole["x2_m"] + 0.5 * pole["width_m"], h)
        ktop = min(nz, _on_grid(pole["height_m"], h)) if pole["height_m"] < nz * h else nz
        for i in range(i0, i1 + 1):
            for k in range(ktop + 1):
                held_by[idx(i, k)] = p
    wall = np.zeros(n, dtype=bool)
    if sides == "blocked":
        for k in range(nz + 1):
            wall[idx(0, k)] = wall[idx(nx, k)] = True
    ground = np.array([idx(i, 0) for i in range(ncol)])
    width = np.full(ncol, h)
    if not periodic:
        width[0] = width[-1] = 0.5 * h
    sigma_n = sum(ly["density_kg_m3"] * ly["thickness_m"] for ly in layers) * G * math.cos(psi)
    cap = mu_g * sigma_n * width
    free_ground = (held_by[ground] < 0) & ~wall[ground]
    slip = np.zeros(ncol, dtype=bool)
    for _ in range(200):
        fixed = (held_by >= 0) | wall
        fixed[ground[~slip]] = True
        rhs = f.copy()
        rhs[ground[slip]] -= cap[slip]
        free = ~fixed
        v = np.zeros(n)
        v[free] = spla.spsolve(A[free][:, free].tocsc(), rhs[free])
        react = rhs - A @ v  # the force the supports add to hold each node
        rg = react[ground]
        new = free_ground & ((~slip & (rg > cap * (1 + 1e-12))) | (slip & (v[ground] > 0.0)))
        if np.array_equal(new, slip):
            break
        slip = new
    else:
        raise RuntimeError("active set of the Coulomb ground did not settle")
    pole_force = [L * react[held_by == p].sum() for p in range(len(poles))]
    friction = L * (react[ground[free_ground & ~slip]].sum() + cap[slip].sum())
    driving = L * W * sum(ly["density_kg_m3"] * ly["thickness_m"] for ly in layers) * G * math.sin(psi)
    return {"poles": pole_force, "friction": friction, "driving": driving,
            "walls": L * react[wall & (held_by < 0)].sum(),
            "slipping": float(slip[free_ground].mean()) if free_ground.any() else 0.0}


def richardson(values, ratio=2.0):
    """Converged value and observed order from three grids h, h / r, h / r^2 (coarse first)."""
    a, b, c = values
    d1, d2 = b - a, c - b
    if d2 == 0.0:
        return c, math.inf
    q = d1 / d2
    if q <= 1.0:  # not in the asymptotic range: no extrapolation, the finest value
        return c, 0.0
    p = math.log(q) / math.log(ratio)
    return c + d2 / (ratio**p - 1.0), p


def converged(design, h0, levels=3, key=lambda r: sum(r["poles"])):
    """The converged figure key(result) from grids h0, h0/2, h0/4: (value, order, the
    finest grid's relative distance from it, the finest result)."""
    res = [solve(design, h0 / 2**k) for k in range(levels)]
    vals = [key(r) for r in res]
    value, order = richardson(vals[-3:])
    return value, order, abs(vals[-1] - value) / abs(value), res[-1]
