"""Several daemons share one PostgreSQL database (docs/storage.md), on a real server of the
tests' own (conftest.py pg_server): a job submitted to one is solved once and seen alike
from all; sixty jobs sent round robin to three daemons are each solved once; one design submitted to two daemons at once is solved once; a daemon killed with
-9 mid-solve has its job finished by another once its lease expires; a cancel sent to one
daemon stops the solve another runs; a restart of the database server cuts every connection
and the daemons carry on. Skipped only when PostgreSQL is not installed."""
import time

from avanet_daemon import JOB_WAIT_S, assert_error, load_design, variant, without_wall_time

LEASE = ["--lease-s", "2"]


def solves(d):
    return d.metric("avanet_solve_seconds_count")


def no_store_errors(*daemons):
    """No statement failed (a listener may say it is connecting again)."""
    for d in daemons:
        assert "avanet serve: postgresql:" not in d.log_text(), d.log_text()[-4000:]


def medium_design(name):
    """Seconds of solving (300 times the two-span net's duration, about 3 s with its error
    estimate on one core): long enough to be seen running over more than one 2 s lease,
    killed and taken over, short enough to finish within a test."""
    net = load_design("two_span")
    d = variant(net, duration_s=net["simulation"]["duration_s"] * 300, name=name)
    d["simulation"]["accuracy"] = "standard"
    return d


def wait_for(predicate, what, wait_s=JOB_WAIT_S):
    deadline = time.monotonic() + wait_s
    while not predicate():
        assert time.monotonic() < deadline, what
        time.sleep(0.05)


def test_two_daemons_one_database_solve_once_seen_alike(serve, pg_url):
    a = serve("--workers", "1", db=pg_url)
    b = serve("--workers", "1", db=pg_url)
    ha, hb = a.get("/api/v1/health").json(), b.get("/api/v1/health").json()
    assert ha["storage"] == hb["storage"] == "postgresql"
    assert ha["daemon"] != hb["daemon"]
    assert f'storage="postgresql",daemon="{ha["daemon"]}"' in a.get("/metrics").body.decode()

    r = a.submit(load_design())
    assert r.status == 202, r.body
    job = r.json()["job"]
    assert b.wait(job)["status"] == "done"  # seen from the daemon that was not asked
    ra, rb = a.get(f"/api/v1/jobs/{job}/result"), b.get(f"/api/v1/jobs/{job}/result")
    assert ra.status == rb.status == 200 and ra.body == rb.body
    again = b.submit(load_design())
    assert again.status == 200 and again.json()["cached"] is True

    # One new design at both daemons while it is being solved: two jobs, one solve.
    fresh = medium_design("both at once")
    ra = a.submit(fresh)
    a.wait(ra.json()["job"], states=("running",))
    rb = b.submit(fresh)
    assert ra.status == rb.status == 202, rb.body  # neither answered from the cache
    ja, jb = ra.json()["job"], rb.json()["job"]
    done_a, done_b = a.wait(ja), a.wait(jb)
    assert done_a["status"] == done_b["status"] == "done"
    assert done_a["cached"] is False and done_b["cached"] is True  # ended at its claim
    assert solves(a) + solves(b) == 2  # the column, and the fresh design once
    assert without_wall_time(a.get(f"/api/v1/jobs/{ja}/result").json()) == \
        without_wall_time(b.get(f"/api/v1/jobs/{jb}/result").json())
    no_store_errors(a, b)


def test_three_daemons_sixty_jobs_each_solved_once(serve, pg_url):
    daemons = [serve("--workers", "1", "--rate-per-min", "1000", db=pg_url) for _ in range(3)]
    base = load_design()
    jobs = []
    for i in range(60):  # round robin, every design a new one
        d = daemons[i % 3]
        r = d.submit(variant(base, density=200 + i, name=f"cluster {i}"))
        assert r.status == 202, r.body
        jobs.append(r.json()["job"])
    assert len(set(jobs)) == 60
    for job in jobs:
        assert daemons[(job * 7) % 3].wait(job)["status"] == "done"
    assert sum(solves(d) for d in daemons) == 60  # each exactly once
    assert all(solves(d) > 0 for d in daemons)  # and the work was shared
    for job in jobs:
        bodies = {d.get(f"/api/v1/jobs/{job}/result").body for d in daemons}
        assert len(bodies) == 1
    no_store_errors(*daemons)


def test_killed_daemon_job_taken_over_after_lease(serve, pg_url):
    a = serve("--workers", "1", *LEASE, db=pg_url)
    job = a.submit(medium_design("taken over")).json()["job"]
    a.wait(job, states=("running",))
    b = serve("--workers", "1", *LEASE, db=pg_url)
    # Progress is stored in the row at each lease renewal: the other daemon sees it move.
    wait_for(lambda: b.job(job)["progress"] > 0, "no progress seen from the other daemon")
    a.kill()
    end = b.wait(job)
    assert end["status"] == "done", end
    assert f"job {job} started" in b.log_text()
    assert b.get(f"/api/v1/jobs/{job}/result").json()["status"] == "ok"
    assert solves(b) == 1
    no_store_errors(b)


def test_cancel_reaches_the_daemon_that_runs_the_job(serve, pg_url):
    a = serve("--workers", "1", *LEASE, db=pg_url)
    b = serve("--workers", "1", *LEASE, db=pg_url)
    job = a.submit(medium_design("cancelled elsewhere")).json()["job"]
    a.wait(job, states=("running",))
    started = f"job {job} started"
    wait_for(lambda: started in a.log_text() + b.log_text(), "no daemon says it started")
    runner, other = (a, b) if started in a.log_text() else (b, a)
    r = other.request("DELETE", f"/api/v1/jobs/{job}")
    assert r.status == 202, r.body
    assert other.job(job)["status"] == "cancelled"
    wait_for(lambda: "cancelled or taken over elsewhere" in runner.log_text(),
             "the running daemon did not stop the solve")
    assert runner.job(job)["status"] == "cancelled"
    assert solves(a) + solves(b) == 0
    no_store_errors(a, b)


def test_daemons_survive_a_database_restart(serve, pg_server, pg_url):
    a = serve("--workers", "1", db=pg_url)
    assert a.wait(a.submit(load_design()).json()["job"])["status"] == "done"
    pg_server.restart()  # every daemon connection is cut
    r = a.submit(variant(load_design(), density=260, name="after the restart"))
    assert r.status == 202, r.body
    assert a.wait(r.json()["job"])["status"] == "done"
    assert a.get("/api/v1/health").json()["storage"] == "postgresql"
    no_store_errors(a)  # the cut connections were opened again, their statements run again


def test_parameter_studies_answer_501_on_postgresql(serve, pg_url):
    a = serve(db=pg_url)
    body = {"name": "snow height", "base": load_design("two_span"),
            "vary": [{"path": "/snowpack/layers/0/thickness_m", "values": [0.6, 0.8]}]}
    for r in (a.post("/api/v1/sweeps", body), a.get("/api/v1/sweeps"),
              a.get("/api/v1/sweeps/1"), a.request("DELETE", "/api/v1/sweeps/1")):
        assert_error(r, 501, "not_implemented")
        assert "SQLite" in r.json()["error"]["message"]
    assert a.get("/api/v1/jobs").json()["jobs"] == []  # nothing was stored
