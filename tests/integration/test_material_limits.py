"""POST /api/v1/material is answered inside an HTTP thread, so the service bounds it tighter
than `avanet material` (api.c): 10^4 steps (the size of the answer) and steps x n_theta x
n_mu <= 2e6 (the work); past either, 422 at /path/steps with the limit in the message. While
requests of the largest size run, health is still answered promptly."""
import copy
import json
import subprocess
import threading
import time

from avanet_daemon import BIN, REPO, assert_error

BASE = json.loads((REPO / "cases" / "material" / "example_rve.json").read_text())
STEPS_MAX = 10000
WORK_MAX = 2e6


def rve(steps, quadrature):
    r = copy.deepcopy(BASE)
    r["quadrature"] = quadrature
    r["path"]["steps"] = steps
    return r


def largest():
    """The largest request the service takes: the most steps, and 200 directions so that
    the work is at its limit too."""
    return rve(STEPS_MAX, [20, 10])


def test_over_the_limits_is_422_naming_the_field_and_the_limit(serve):
    d = serve()
    for steps, quadrature, limit in ((STEPS_MAX + 1, [1, 1], "at most 10000 steps"),
                                     (STEPS_MAX, [17, 12], "<= 2e+06"),
                                     (7813, [16, 16], "<= 2e+06"),
                                     (10**6, [16, 12], "at most 10000 steps")):
        r = d.post("/api/v1/material", rve(steps, quadrature))
        err = assert_error(r, 422, "invalid_request")
        assert err["path"] == "/path/steps", err
        assert f"is {steps};" in err["message"] and limit in err["message"], err
        assert "POST /api/v1/material" in err["message"], err


def test_at_the_limits_is_answered_in_full(serve):
    d = serve()
    for body in (rve(STEPS_MAX, [1, 1]), largest()):
        r = d.post("/api/v1/material", body)
        assert r.status == 200, r.body[:300]
        out = r.json()
        n = body["path"]["steps"] + 1
        for key in ("time_s", "sigma12_pa", "sigma13_pa", "bond_fraction"):
            assert len(out[key]) == n, key
        # the path's end points: t from 0 to 3600 s, bonds intact at the start
        assert out["time_s"][0] == 0 and out["time_s"][-1] == 3600
        assert out["bond_fraction"][0] == 1


def test_the_cli_keeps_the_format_limits(tmp_path):
    path = tmp_path / "rve.json"
    path.write_text(json.dumps(rve(2 * STEPS_MAX, [1, 1])))
    p = subprocess.run([BIN, "material", str(path)], capture_output=True, timeout=120)
    assert p.returncode == 0, p.stdout[:300]
    assert len(json.loads(p.stdout)["time_s"]) == 2 * STEPS_MAX + 1
    path.write_text(json.dumps(rve(10**6 + 1, [1, 1])))
    p = subprocess.run([BIN, "material", str(path)], capture_output=True, timeout=120)
    assert p.returncode == 2
    assert json.loads(p.stdout)["error"]["path"] == "/path/steps"


def test_health_is_answered_while_largest_requests_run(serve):
    d = serve()
    body = largest()
    t0 = time.monotonic()
    assert d.post("/api/v1/material", body).status == 200
    single = time.monotonic() - t0  # for scale: sanitizer builds are many times slower
    stop = threading.Event()
    statuses = []

    def client():
        while not stop.is_set():
            statuses.append(d.post("/api/v1/material", body, timeout=120).status)

    clients = [threading.Thread(target=client) for _ in range(4)]
    for c in clients:
        c.start()
    waits = []
    try:
        time.sleep(single)  # every client has a request running
        for _ in range(10):
            t0 = time.monotonic()
            assert d.get("/api/v1/health").status == 200
            waits.append(time.monotonic() - t0)
            time.sleep(0.05)
    finally:
        stop.set()
        for c in clients:
            c.join()
    assert statuses and set(statuses) == {200}, statuses
    # A health request waits only for the requests ahead of it on its HTTP thread (four
    # clients on the pool's two to four threads, sharing the cores): a few times one
    # request, 0.35 s at most on 2 cores. Before the limits it was 12 s.
    assert max(waits) < max(1.0, 8 * single), (waits, single)
