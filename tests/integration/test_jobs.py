"""Job lifecycle against the real daemon: submit, poll, result, cache, cancel, concurrency."""
import concurrent.futures
import json
import time

from avanet_daemon import (REPO, assert_error, cli_run, load_design, long_design, reordered,
                           variant, without_wall_time)

# A design that solves in a blink, a small net (under a second), and that net over a long
# enough time to be caught running (it is always cancelled).
FAST = load_design("column")
NET = load_design("two_span")
SLOW = long_design()


def test_submit_poll_result_equals_cli(serve, tmp_path):
    d = serve("--workers", "1")
    r = d.submit(FAST)
    assert r.status == 202, r.body
    sub = r.json()
    assert sub["status"] == "queued" and sub["cached"] is False
    assert r.header("Location") == f"/api/v1/jobs/{sub['job']}"
    job = d.wait(sub["job"])
    assert job["status"] == "done", job
    assert job["progress"] == 1
    res = d.get(f"/api/v1/jobs/{sub['job']}/result")
    assert res.status == 200
    assert res.header("Content-Type").startswith("application/json")
    served = res.json()
    assert served["design_sha256"] == sub["key"]
    rc, cli = cli_run(FAST, tmp_path)
    assert rc in (0, 1), rc
    assert without_wall_time(served) == without_wall_time(cli)


def test_resubmit_reordered_is_cached_without_a_solve(serve):
    d = serve("--workers", "1")
    first = d.submit(FAST).json()
    assert d.wait(first["job"])["status"] == "done"
    solves = d.metric("avanet_solve_seconds_count")
    hits = d.metric("avanet_cache_hits_total")

    text = json.dumps(reordered(FAST), indent=3)
    assert text != json.dumps(FAST, indent=3)
    r = d.post("/api/v1/designs", text.encode(), headers={"Content-Type": "application/json"})
    assert r.status == 200, r.body
    again = r.json()
    assert again["cached"] is True and again["status"] == "done"
    assert again["key"] == first["key"] and again["job"] != first["job"]
    # Answered in that same request: the job is done before anyone polls it.
    assert d.job(again["job"])["status"] == "done"
    assert d.metric("avanet_solve_seconds_count") == solves
    assert d.metric("avanet_cache_hits_total") == hits + 1
    a = d.get(f"/api/v1/jobs/{first['job']}/result").json()
    b = d.get(f"/api/v1/jobs/{again['job']}/result").json()
    assert a == b


def test_cancel_running_job_frees_the_worker(serve):
    d = serve("--workers", "1")
    slow = d.submit(SLOW).json()
    job = d.wait(slow["job"], states=("running", "done", "failed"))
    assert job["status"] == "running", job
    # The solver reports progress and an ETA through its hook.
    deadline = time.monotonic() + 60
    while job["progress"] == 0 and time.monotonic() < deadline:
        time.sleep(0.05)
        job = d.job(slow["job"])
    assert 0 < job["progress"] < 1 and job["eta_s"] is not None and job["eta_s"] >= 0, job
    r = d.request("DELETE", f"/api/v1/jobs/{slow['job']}")
    assert r.status == 202, r.body
    job = d.wait(slow["job"])
    assert job["status"] == "cancelled", job
    assert d.get(f"/api/v1/jobs/{slow['job']}/result").status == 409
    # The single worker takes the next job.
    nxt = d.submit(variant(FAST, density=310)).json()
    assert d.wait(nxt["job"])["status"] == "done"
    assert d.metric("avanet_workers_busy") == 0
    # Cancelling a finished job is a conflict.
    assert_error(d.request("DELETE", f"/api/v1/jobs/{nxt['job']}"), 409, "conflict")


def test_queue_full_then_cancel_queued(serve):
    d = serve("--workers", "1", "--queue", "1")
    running = d.submit(SLOW).json()
    assert d.wait(running["job"], states=("running", "done"))["status"] == "running"
    queued = d.submit(variant(SLOW, density=320)).json()
    assert d.job(queued["job"])["status"] == "queued"
    full = d.submit(variant(SLOW, density=330))
    err = assert_error(full, 429, "queue_full")
    assert "1" in err["message"]
    # The refused design left no job behind.
    ids = [j["job"] for j in d.get("/api/v1/jobs?limit=10").json()["jobs"]]
    assert sorted(ids) == sorted([running["job"], queued["job"]])
    # A queued job is cancelled at once.
    r = d.request("DELETE", f"/api/v1/jobs/{queued['job']}")
    assert r.status == 200 and r.json()["status"] == "cancelled", r.body
    assert d.request("DELETE", f"/api/v1/jobs/{running['job']}").status == 202
    assert d.wait(running["job"])["status"] == "cancelled"


def test_twenty_concurrent_submissions(serve, tmp_path):
    d = serve("--workers", "2", "--queue", "64")
    designs = [variant(FAST, density=200 + 10 * i, name=f"column {i}") for i in range(20)]
    with concurrent.futures.ThreadPoolExecutor(max_workers=20) as pool:
        subs = list(pool.map(d.submit, designs))
    assert [s.status for s in subs] == [202] * 20, [s.body for s in subs]
    jobs = [s.json() for s in subs]
    assert len({j["job"] for j in jobs}) == 20
    assert len({j["key"] for j in jobs}) == 20
    for j in jobs:
        assert d.wait(j["job"])["status"] == "done"
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        cli = list(pool.map(lambda x: cli_run(x, tmp_path), designs))
    for j, (rc, expect) in zip(jobs, cli):
        got = d.get(f"/api/v1/jobs/{j['job']}/result").json()
        assert got["design_sha256"] == j["key"]
        assert without_wall_time(got) == without_wall_time(expect)


def test_job_listing_and_exports(serve):
    d = serve("--workers", "1")
    sub = d.submit(NET).json()
    assert d.wait(sub["job"])["status"] == "done"
    jobs = d.get("/api/v1/jobs?limit=5").json()["jobs"]
    assert jobs[0]["job"] == sub["job"] and jobs[0]["name"] == NET["name"]
    assert_error(d.get("/api/v1/jobs?limit=0"), 400, "bad_query")
    csv = d.get(f"/api/v1/jobs/{sub['job']}/result?format=csv")
    assert csv.status == 200 and csv.header("Content-Type").startswith("text/csv")
    vtk = d.get(f"/api/v1/jobs/{sub['job']}/result?format=vtk")
    assert vtk.status == 200 and vtk.body.startswith(b"# vtk DataFile")
    assert_error(d.get(f"/api/v1/jobs/{sub['job']}/result?format=xml"), 400, "bad_query")


def test_unstable_design_is_a_done_job_with_an_unstable_result(serve, tmp_path):
    d = serve("--workers", "1")
    design = json.loads((REPO / "cases" / "reference" / "glide_unstable.json").read_text())
    sub = d.submit(design).json()
    assert d.wait(sub["job"])["status"] == "done"
    got = d.get(f"/api/v1/jobs/{sub['job']}/result").json()
    assert got["status"] == "unstable" and got["messages"]
    rc, cli = cli_run(design, tmp_path)
    assert rc == 1
    assert without_wall_time(got) == without_wall_time(cli)
