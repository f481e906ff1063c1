"""`avanet validate` and `avanet run` as a user calls them: exit codes, the error document,
the result's shape against API.md, the closed-form driving force and the Swiss guideline
figure, the cache key's independence of key order, and the CSV / VTK files."""
import csv
import json
import math
import os
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
BIN = os.environ.get("AVANET_BIN", str(REPO / "build" / "avanet"))
CASES = REPO / "cases"
BAD = REPO / "tests" / "data" / "design"


def avanet(*args):
    return subprocess.run([BIN, *map(str, args)], capture_output=True, text=True, timeout=300)


def test_validate_every_case():
    for path in [CASES / "example.json", *sorted((CASES / "reference").glob("*.json"))]:
        p = avanet("validate", path)
        assert p.returncode == 0, (path, p.stdout)
        out = json.loads(p.stdout)
        assert out["valid"] is True and set(out) == {"valid", "estimated_cost_s"}
        assert 0 < out["estimated_cost_s"] < 3600


def test_validate_bad_designs_name_the_field():
    table = [line.split("\t") for line in (BAD / "expected.txt").read_text().splitlines()
             if line and not line.startswith("#")]
    assert len(table) >= 25
    for name, pointer in table:
        p = avanet("validate", BAD / name)
        assert p.returncode == 2, name
        doc = json.loads(p.stdout)
        code = "malformed_json" if name in ("bad_malformed_json.json",) else "invalid_design"
        assert doc["error"]["code"] == code, name
        assert doc["error"]["path"] == pointer, name
        assert doc["error"]["message"]
        assert doc["errors"][0]["path"] == pointer


def test_usage_and_io_errors(tmp_path):
    assert avanet("run").returncode == 2
    assert avanet("run", CASES / "example.json", "--bogus").returncode == 2
    assert avanet("validate").returncode == 2
    assert avanet("validate", tmp_path / "missing.json").returncode == 3
    assert avanet("run", tmp_path / "missing.json").returncode == 3


API_KEYS = {"schema", "solver", "design_sha256", "status", "messages", "effects", "numerics",
            "summary", "net", "fixed_points", "poles", "snow", "history", "balance"}


def run_json(path, *extra):
    p = avanet("run", path, "--quiet", *extra)
    return p, (json.loads(p.stdout) if p.stdout.strip() else None)


def assert_balanced(r):
    """A scene that ran to status ok holds its driving weight along k1 to 1e-6."""
    assert r["status"] == "ok"
    assert r["balance"]["relative_error"] < 1e-6, r["balance"]


def test_column_driving_force_is_the_weight_down_the_slope():
    p, r = run_json(CASES / "reference" / "column_one_layer.json")
    assert p.returncode == 0, p.stderr
    assert p.stderr == ""  # --quiet
    assert set(r) == API_KEYS
    assert r["schema"] == "avanet.result/1" and r["status"] == "ok"
    assert len(r["design_sha256"]) == 64
    # rho g sin(psi) H w L = 300 x 9.81 x sin 30 x 1.0 x 1.0 x 5.0
    assert math.isclose(r["balance"]["driving_n"], 300 * 9.81 * 0.5 * 5.0, rel_tol=1e-9)
    assert_balanced(r)
    # draft: 0.1 m cells; linear bonds: [16, 12] directions
    assert r["numerics"]["cells"][1] == 10 and r["numerics"]["quadrature"] == [16, 12]
    assert "mass_scaling" not in r["numerics"]
    # the guideline for H = 1 m at 300 kg/m^3 on 30 degrees, class III, by hand:
    # H_v^2 = 1 / cos^2 30 = 4/3, K = 0.76 sin 60, N = 2.0
    classic = r["summary"]["classic"]
    expect = 300 * 9.81 * (4 / 3) / 2 * 0.76 * math.sin(math.radians(60)) * 2.0
    assert math.isclose(classic["force_per_metre_n_m"], expect, rel_tol=1e-12)
    assert classic["glide_factor_n"] == 2.0


def test_glide_is_unstable_with_exit_1():
    p, r = run_json(CASES / "reference" / "glide_unstable.json")
    assert p.returncode == 1
    assert r["status"] == "unstable"
    assert any("glide" in m for m in r["messages"])


def test_same_key_for_reordered_design(tmp_path):
    design = json.loads((CASES / "reference" / "column_one_layer.json").read_text())
    shuffled = {k: design[k] for k in reversed(list(design))}
    shuffled["simulation"] = {k: v for k, v in reversed(list(design["simulation"].items()))
                              if v is not None}
    shuffled["snowpack"]["length_m"] = 5e0
    path = tmp_path / "shuffled.json"
    path.write_text(json.dumps(shuffled))
    _, a = run_json(CASES / "reference" / "column_one_layer.json")
    _, b = run_json(path)
    assert a["design_sha256"] == b["design_sha256"]
    assert_balanced(a)
    assert_balanced(b)


def test_exports_match_the_result(tmp_path):
    out = tmp_path / "result.json"
    p = avanet("run", CASES / "reference" / "two_span.json", "-o", out,
               "--csv", tmp_path / "csv", "--vtk", tmp_path / "vtk")
    assert p.returncode == 0, p.stderr
    assert p.stdout == ""  # the result went to -o
    assert "100% done" in p.stderr  # progress
    r = json.loads(out.read_text())
    assert_balanced(r)
    net = r["net"]
    with open(tmp_path / "csv" / "wires.csv") as f:
        wires = list(csv.DictReader(f))
    assert len(wires) == len(net["wires"]) > 0
    for row, (a, b), t in zip(wires, net["wires"], net["tension_n"]):
        assert (int(row["a"]), int(row["b"])) == (a, b)
        # cJSON prints 15 significant digits where they read back within its tolerance
        assert math.isclose(float(row["tension_n"]), t, rel_tol=1e-14)
    with open(tmp_path / "csv" / "fixed_points.csv") as f:
        fixed = list(csv.DictReader(f))
    assert [int(x["node"]) for x in fixed] == [fp["node"] for fp in r["fixed_points"]]
    with open(tmp_path / "csv" / "poles.csv") as f:
        poles = list(csv.DictReader(f))
    assert len(poles) == sum(max(1, len(p["profile_n"])) for p in r["poles"])
    vtk = (tmp_path / "vtk" / "net.vtk").read_text().split("\n")
    assert vtk[0] == "# vtk DataFile Version 3.0" and vtk[3] == "DATASET POLYDATA"
    assert vtk[4] == f"POINTS {len(net['nodes_m'])} double"
    snow = (tmp_path / "vtk" / "snow.vtk").read_text().split("\n")
    n2, n3 = len(r["snow"]["x2_m"]), len(r["snow"]["x3_m"])
    assert snow[4] == f"DIMENSIONS 1 {n2} {n3}"
    assert (n2, n3) == tuple(r["numerics"]["cells"])
