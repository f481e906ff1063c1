"""Crash safety: 20 jobs, the daemon killed with SIGKILL at random moments over 10 rounds
(every other one while a job is seen running) and started again each time. Afterwards no
acknowledged job is lost, every job is done, every stored result carries the hash of its
own design (recomputed by `avanet run` from the stored design text) and is the result
`avanet run` gives for that text in every field but the timings (so a truncated or partial
result is caught), and SQLite finds the file intact."""
import json
import random
import sqlite3
import subprocess
import time

from avanet_daemon import BIN, REPO, Daemon

BASE = json.loads((REPO / "cases" / "reference" / "column_one_layer.json").read_text())
ROUNDS = 10
JOBS = 20


def design(i):
    """Small fast designs whose keys all differ: name, density and duration vary."""
    d = json.loads(json.dumps(BASE))
    d["name"] = f"crash {i}"
    d["snowpack"]["layers"][0]["density_kg_m3"] = 250 + 5 * i
    d["simulation"]["duration_s"] = 3.6e6 * (1 + i % 4)  # long enough to be caught running
    d["simulation"]["output_every_s"] = 36000
    return d


def cli_result(text, tmp_path):
    """The result of the design text as the CLI computes it, independently of the daemon."""
    path = tmp_path / "check.json"
    path.write_text(text)
    p = subprocess.run([BIN, "run", str(path), "--quiet"], capture_output=True, timeout=300)
    assert p.returncode in (0, 1), p.stderr
    return json.loads(p.stdout)


def without_timings(result):
    """A result without what differs from run to run of the same design: the solver's wall
    time and each effect's time. The solve itself is deterministic (one thread per job)."""
    r = json.loads(json.dumps(result))
    del r["numerics"]["wall_s"]
    for effect in r["effects"]:
        del effect["time_s"]
    return r


def test_kill_9_at_random_moments_loses_nothing(tmp_path):
    seed = random.randrange(1 << 30)
    rng = random.Random(seed)
    d = Daemon(tmp_path, "--workers", "2")
    acknowledged = {}  # job id -> key, for every 202/200 the daemon sent
    per_round = JOBS // ROUNDS
    for r in range(ROUNDS):
        d.start()
        for i in range(r * per_round, (r + 1) * per_round):
            resp = d.submit(design(i))
            assert resp.status in (200, 202), (seed, resp.status, resp.body)
            acknowledged[resp.json()["job"]] = resp.json()["key"]
        if r % 2:  # at a random moment: mid-solve, mid-write, or right after the start
            time.sleep(rng.uniform(0.0, 0.25))
        else:  # surely mid-solve: as soon as one of this round's jobs is seen running
            d.wait(max(acknowledged), states=("running", "done"), wait_s=60)
        d.kill()
    d.start()
    try:
        assert len(acknowledged) == JOBS
        for job, key in acknowledged.items():
            j = d.wait(job)
            assert j["status"] == "done", (seed, j)
            assert j["key"] == key, seed
            res = d.get(f"/api/v1/jobs/{job}/result")
            assert res.status == 200, (seed, job)
            assert res.json()["design_sha256"] == key, (seed, job)
    finally:
        assert d.stop() == 0

    con = sqlite3.connect(tmp_path / "avanet.db")
    try:
        assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        assert con.execute("PRAGMA foreign_key_check").fetchall() == []
        rows = con.execute("SELECT j.id, j.key, j.state, d.design, r.key, r.result FROM jobs j"
                           " LEFT JOIN designs d ON d.key = j.key"
                           " LEFT JOIN results r ON r.key = j.result_key").fetchall()
    finally:
        con.close()
    assert sorted(r[0] for r in rows) == sorted(acknowledged), seed  # none lost, none extra
    for job, key, state, text, rkey, result in rows:
        assert state == "done" and rkey == key, (seed, job, state)
        stored = json.loads(result)
        assert stored["design_sha256"] == key, (seed, job)
        cli = cli_result(text, tmp_path)
        assert cli["design_sha256"] == key, (seed, job)
        assert without_timings(stored) == without_timings(cli), (seed, job)
