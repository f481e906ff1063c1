"""Parameter studies against the real daemon and the CLI: a study over snow thickness whose
force grows with it, the table in CSV and JSON, cached and shared variants, every refusal
before anything is stored, cancellation, and `avanet sweep` locally and through --emit /
--collect giving the daemon's table."""
import copy
import csv
import io
import json
import sqlite3
import subprocess
import time

from avanet_daemon import BIN, JOB_WAIT_S, assert_error, load_design, long_design

NET = load_design("two_span")  # a small net: a few hundredths of a second per variant
THICKNESS = "/snowpack/layers/0/thickness_m"
FIGURES = ["structure_force_n", "force_per_metre_n_m", "classic_force_per_metre_n_m",
           "classic_ratio", "max_wire_tension_n", "max_utilisation", "max_anchor_force_n",
           "max_pole_force_n", "max_deflection_m", "min_bond_fraction"]


def study(values, path=THICKNESS, base=NET, **extra):
    return {"name": "snow height", "base": copy.deepcopy(base),
            "vary": [{"path": path, "values": values}], **extra}


def wait_sweep(d, sid, wait_s=JOB_WAIT_S):
    deadline = time.monotonic() + wait_s
    while True:
        r = d.get(f"/api/v1/sweeps/{sid}")
        assert r.status == 200, r.body
        s = r.json()
        if s["status"] in ("done", "cancelled"):
            return s
        assert time.monotonic() < deadline, s
        time.sleep(0.05)


def csv_rows(text):
    return list(csv.reader(io.StringIO(text)))


def test_force_grows_with_snow_height_table_and_jobs(serve):
    d = serve("--workers", "2")
    r = d.post("/api/v1/sweeps", study([0.6, 0.8, 1.0, 1.2]))
    assert r.status == 202, r.body
    sub = r.json()
    assert sub["variants"] == 4 and len(sub["jobs"]) == 4 and len(set(sub["jobs"])) == 4
    assert sub["queued"] == 4 and sub["cached"] == 0
    assert r.header("Location") == f"/api/v1/sweeps/{sub['sweep']}"
    s = wait_sweep(d, sub["sweep"])
    assert s["status"] == "done" and s["progress"] == 1, s
    assert s["counts"]["done"] == 4
    assert [v["values"] for v in s["variants"]] == [{THICKNESS: h} for h in (0.6, 0.8, 1.0, 1.2)]
    forces = [v["summary"]["structure_force_n"] for v in s["variants"]]
    assert all(a < b for a, b in zip(forces, forces[1:])), forces
    # Each variant is an ordinary job with an ordinary result.
    for v, job in zip(s["variants"], sub["jobs"]):
        assert v["job"] == job and v["status"] == "done" and v["result_status"] == "ok"
        res = d.get(f"/api/v1/jobs/{job}/result").json()
        assert res["summary"] == v["summary"]
        assert res["status"] == "ok"

    t = d.get(f"/api/v1/sweeps/{sub['sweep']}/table?format=csv")
    assert t.status == 200 and t.header("Content-Type").startswith("text/csv")
    assert "attachment" in t.header("Content-Disposition")
    rows = csv_rows(t.body.decode())
    assert rows[0] == ["index", THICKNESS, "job", "status"] + FIGURES
    assert [r[:4] for r in rows[1:]] == [[str(i), h, str(j), "ok"] for i, (h, j) in
                                         enumerate(zip(("0.6", "0.8", "1", "1.2"), sub["jobs"]))]
    assert [float(r[4]) for r in rows[1:]] == forces

    j = d.get(f"/api/v1/sweeps/{sub['sweep']}/table").json()
    names = [c["name"] for c in j["columns"]]
    assert names == rows[0]
    units = {c["name"]: c["unit"] for c in j["columns"]}
    assert units[THICKNESS] == "m" and units["structure_force_n"] == "N"
    assert units["force_per_metre_n_m"] == "N/m" and units["max_deflection_m"] == "m"
    assert [row[4] for row in j["rows"]] == forces

    listed = d.get("/api/v1/sweeps?limit=5").json()["sweeps"]
    assert [x["sweep"] for x in listed] == [sub["sweep"]]
    assert listed[0]["status"] == "done" and listed[0]["variants"] == 4
    assert d.get("/api/v1/sweeps?limit=0").status == 400
    assert d.get(f"/api/v1/sweeps/{sub['sweep']}/table?format=vtk").status == 400
    assert_error(d.get("/api/v1/sweeps/999"), 404, "not_found")


def test_cached_and_shared_variants(serve):
    d = serve("--workers", "1")
    first = d.post("/api/v1/sweeps", study([0.8, 1.0])).json()
    wait_sweep(d, first["sweep"])
    solves = d.metric("avanet_solve_seconds_count")
    # All of it solved before: every variant is answered from the cache, no solve.
    again = d.post("/api/v1/sweeps", study([0.8, 1.0]))
    assert again.status == 202, again.body
    a = again.json()
    assert a["cached"] == 2 and a["queued"] == 0 and a["status"] == "done"
    assert set(a["jobs"]).isdisjoint(first["jobs"])
    s = d.get(f"/api/v1/sweeps/{a['sweep']}").json()
    assert s["status"] == "done" and all(v["status"] == "done" for v in s["variants"])
    # Partly new, with a value given twice: the two equal variants share one job.
    part = d.post("/api/v1/sweeps", study([1.0, 1.4, 1.4])).json()
    assert part["cached"] == 1 and part["queued"] == 1
    assert part["jobs"][1] == part["jobs"][2] != part["jobs"][0]
    wait_sweep(d, part["sweep"])
    assert d.metric("avanet_solve_seconds_count") == solves + 1
    # A variant and the same design submitted alone share the cache key.
    alone = copy.deepcopy(NET)
    alone["snowpack"]["layers"][0]["thickness_m"] = 1.4
    r = d.submit(alone)
    assert r.status == 200 and r.json()["cached"] is True, r.body


def test_refusals_store_nothing(serve):
    d = serve("--workers", "1", "--budget-s", "1")
    bad = study([0.8, -0.5, 1.0])
    err = assert_error(d.post("/api/v1/sweeps", bad), 422, "invalid_variant")
    assert err["variant"] == 1 and err["path"] == THICKNESS
    assert "variant 1" in err["message"] and "-0.5" in err["message"]
    err = assert_error(d.post("/api/v1/sweeps", study(["thick"])), 422, "invalid_variant")
    assert err["variant"] == 0 and err["path"] == THICKNESS
    # A pointer into a missing array element is an error, not a silent no-op.
    err = assert_error(d.post("/api/v1/sweeps", study([0.5], path="/snowpack/layers/1/thickness_m")),
                       422, "invalid_sweep")
    assert err["path"] == "/vary/0/path" and "no element 1" in err["message"]
    many = {"base": NET, "vary": [{"path": THICKNESS, "values": [0.5 + i / 100 for i in range(40)]},
                                  {"path": "/slope/angle_deg", "values": list(range(26, 52))}]}
    err = assert_error(d.post("/api/v1/sweeps", many), 422, "invalid_sweep")
    assert "1040 variants; at most 1000" in err["message"]
    zipped = study([0.8, 1.0], combine="zip")
    zipped["vary"].append({"path": "/slope/angle_deg", "values": [30]})
    assert_error(d.post("/api/v1/sweeps", zipped), 422, "invalid_sweep")
    # The budget holds for the study as a whole: 40 small variants are over 1 s together.
    err = assert_error(d.post("/api/v1/sweeps", study([0.5 + i / 100 for i in range(40)])), 422,
                       "too_expensive")
    assert "budget" in err["message"]
    assert_error(d.post("/api/v1/sweeps", b"{not json", headers={"Content-Type": "application/json"}),
                 400, "malformed_json")
    assert d.get("/api/v1/sweeps").json()["sweeps"] == []
    assert d.get("/api/v1/jobs").json()["jobs"] == []


def test_cancel_stops_what_has_not_run(serve):
    d = serve("--workers", "1")
    slow = d.submit(long_design()).json()  # holds the only worker
    assert d.wait(slow["job"], states=("running",))["status"] == "running"
    sub = d.post("/api/v1/sweeps", study([0.7, 0.9, 1.1])).json()
    assert d.get(f"/api/v1/sweeps/{sub['sweep']}").json()["status"] == "queued"
    r = d.request("DELETE", f"/api/v1/sweeps/{sub['sweep']}")
    assert r.status == 200, r.body
    s = r.json()
    assert s["cancelled"] == 3 and s["status"] == "cancelled", s
    assert [v["status"] for v in s["variants"]] == ["cancelled"] * 3
    for job in sub["jobs"]:
        assert d.job(job)["status"] == "cancelled"
    assert_error(d.request("DELETE", f"/api/v1/sweeps/{sub['sweep']}"), 409, "conflict")
    table = csv_rows(d.get(f"/api/v1/sweeps/{sub['sweep']}/table?format=csv").body.decode())
    assert [row[3] for row in table[1:]] == ["cancelled"] * 3
    assert all(x == "" for row in table[1:] for x in row[4:])
    assert d.request("DELETE", f"/api/v1/jobs/{slow['job']}").status == 202
    assert d.wait(slow["job"])["status"] == "cancelled"


def run_cli(*args, cwd):
    return subprocess.run([BIN, "sweep", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=JOB_WAIT_S)


def test_cli_local_emit_collect_and_daemon_agree(serve, tmp_path):
    spec = study([0.6, 1.0], combine="product")
    spec["vary"].append({"path": "/structure/net/sag_m", "values": [0.1, 0.3]})
    (tmp_path / "s.json").write_text(json.dumps(spec))
    p = run_cli("s.json", "-o", "local.csv", "--threads", "2", "--quiet", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    local = (tmp_path / "local.csv").read_text()
    assert len(csv_rows(local)) == 5

    p = run_cli("s.json", "--emit", "v", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    designs = sorted((tmp_path / "v").glob("variant-????.json"))
    assert len(designs) == 4
    p = run_cli("--collect", "v", "-o", "c.csv", cwd=tmp_path)
    assert p.returncode == 3 and "no result" in p.stderr  # nothing has run yet
    for f in designs:
        out = f.with_name(f.stem + ".result.json")
        r = subprocess.run([BIN, "run", str(f), "-o", str(out), "--quiet"], timeout=JOB_WAIT_S)
        assert r.returncode == 0
    p = run_cli("--collect", "v", "-o", "c.csv", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "c.csv").read_text() == local

    # The daemon's table is the same, with the job column.
    d = serve("--workers", "2")
    sid = d.post("/api/v1/sweeps", spec).json()["sweep"]
    wait_sweep(d, sid)
    served = csv_rows(d.get(f"/api/v1/sweeps/{sid}/table?format=csv").body.decode())
    assert [row[:3] + row[4:] for row in served] == csv_rows(local)

    # A result of another design is refused as stale, not tabled.
    first = designs[0].with_name(designs[0].stem + ".result.json")
    res = json.loads(first.read_text())
    res["design_sha256"] = "0" * 64
    first.write_text(json.dumps(res))
    p = run_cli("--collect", "v", cwd=tmp_path)
    assert p.returncode == 3 and "stale" in p.stdout.splitlines()[1]

    bad = study([0.8, 0.0])
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    p = run_cli("bad.json", cwd=tmp_path)
    assert p.returncode == 2
    err = json.loads(p.stdout)["error"]
    assert err["variant"] == 1 and err["path"] == THICKNESS
    assert run_cli("--help", cwd=tmp_path).returncode == 0
    assert run_cli(cwd=tmp_path).returncode == 2


def test_study_survives_restart_and_pruned_jobs(serve, tmp_path):
    d = serve("--workers", "1")
    slow = d.submit(long_design()).json()  # holds the only worker past the shutdown
    assert d.wait(slow["job"], states=("running",))["status"] == "running"
    sub = d.post("/api/v1/sweeps", study([0.7, 0.9])).json()
    assert d.stop() == 0
    # Started again on the same database, the study's queued variants run as any job.
    again = serve("--workers", "1")
    assert again.get(f"/api/v1/sweeps/{sub['sweep']}").json()["status"] in ("queued", "running")
    again.request("DELETE", f"/api/v1/jobs/{slow['job']}")
    s = wait_sweep(again, sub["sweep"])
    assert s["status"] == "done" and s["counts"]["done"] == 2, s
    table = again.get(f"/api/v1/sweeps/{sub['sweep']}/table?format=csv").body.decode()
    assert again.stop() == 0
    # Jobs pruned away (as a retention policy may): the study keeps the figures it read.
    con = sqlite3.connect(tmp_path / "avanet.db")
    with con:
        con.execute(f"DELETE FROM jobs WHERE id IN ({','.join('?' * len(sub['jobs']))})", sub["jobs"])
    con.close()
    third = serve("--workers", "1")
    s = third.get(f"/api/v1/sweeps/{sub['sweep']}").json()
    assert [v["status"] for v in s["variants"]] == ["done", "done"]
    assert s["counts"]["missing"] == 2 and s["status"] == "done"
    assert third.get(f"/api/v1/sweeps/{sub['sweep']}/table?format=csv").body.decode() == table
