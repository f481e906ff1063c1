"""Crash and shutdown: kill -9 while jobs run, restart, every job finishes and the database is
intact; SIGTERM puts a running job back in the queue and exits 0; a result solved before a
restart is answered from the cache after it; once SIGTERM is taken, open connections are
answered 503 or closed and new ones are not accepted."""
import http.client
import json
import signal
import socket
import sqlite3
import time

from avanet_daemon import REPO, load_design, long_design, variant

FAST = load_design("column")
NET = load_design("two_span")
# long enough to be caught running, short enough for four of them in a test
MEDIUM = variant(NET, duration_s=NET["simulation"]["duration_s"] * 400, name="medium")


def integrity(db):
    con = sqlite3.connect(db)
    try:
        return con.execute("PRAGMA integrity_check").fetchone()[0]
    finally:
        con.close()


def test_kill_9_while_jobs_run_then_restart(serve, tmp_path):
    d = serve("--workers", "1")
    ids = [d.submit(variant(MEDIUM, density=250 + 10 * i)).json()["job"] for i in range(4)]
    assert d.wait(ids[0], states=("running", "done"))["status"] == "running"
    d.kill()  # SIGKILL: no cleanup at all
    again = serve("--workers", "2")  # same temporary directory, so the same database
    assert "queued from an earlier run" in again.log_text()
    for i in ids:
        assert again.wait(i)["status"] == "done", i
        assert again.get(f"/api/v1/jobs/{i}/result").status == 200
    assert again.stop() == 0
    assert integrity(tmp_path / "avanet.db") == "ok"


def test_sigterm_requeues_running_job_and_exits_0(serve, tmp_path):
    d = serve("--workers", "1")
    slow = long_design("slow")
    job = d.submit(slow).json()["job"]
    assert d.wait(job, states=("running", "done"))["status"] == "running"
    assert d.stop(signal.SIGTERM) == 0
    con = sqlite3.connect(tmp_path / "avanet.db")
    state = con.execute("SELECT state FROM jobs WHERE id = ?", (job,)).fetchone()[0]
    version = con.execute("PRAGMA user_version").fetchone()[0]
    con.close()
    assert state == "queued"
    assert version >= 1
    wal = tmp_path / "avanet.db-wal"
    assert not wal.exists() or wal.stat().st_size == 0
    assert integrity(tmp_path / "avanet.db") == "ok"
    # Started again, the job is taken up (and can be cancelled).
    again = serve("--workers", "1")
    assert again.wait(job, states=("running", "done"))["status"] in ("running", "done")
    again.request("DELETE", f"/api/v1/jobs/{job}")
    assert again.wait(job)["status"] in ("cancelled", "done")
    assert again.stop(signal.SIGINT) == 0


def test_result_solved_before_a_restart_is_cached_after_it(serve):
    d = serve("--workers", "1")
    first = d.submit(FAST).json()
    assert first["cached"] is False
    assert d.wait(first["job"])["status"] == "done"
    before = d.get(f"/api/v1/jobs/{first['job']}/result").body
    assert d.stop() == 0
    again = serve("--workers", "1")
    r = again.submit(FAST)
    assert r.status == 200, r.body
    sub = r.json()
    assert sub["cached"] is True and sub["status"] == "done" and sub["key"] == first["key"]
    assert again.get(f"/api/v1/jobs/{sub['job']}/result").body == before
    assert again.metric("avanet_solve_seconds_count") == 0  # nothing was solved again
    assert again.metric("avanet_cache_hits_total") == 1


def connect_and_ask(port):
    """A new connection asking for health: "refused", "closed" (accepted, then closed with no
    answer), "silent" (no answer within 1 s), or the status of the answer."""
    try:
        s = socket.create_connection(("127.0.0.1", port), timeout=1)
    except ConnectionRefusedError:
        return "refused"
    try:
        s.sendall(b"GET /api/v1/health HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
        data = s.recv(4096)
    except (ConnectionResetError, BrokenPipeError):
        return "closed"
    except socket.timeout:
        return "silent"
    finally:
        s.close()
    return int(data.split(b" ")[1]) if data else "closed"


def test_sigterm_answers_open_connections_503_or_closes_them_and_refuses_new_ones(serve):
    # A solve stops within one Newton iteration, so the shutdown is over in well under a
    # millisecond and the 503 window cannot be held open from here: test_request.c checks
    # that every route answers 503 while stopping. Here: on a kept-alive connection, once
    # the signal is taken no request is served any more (200 never follows a 503, and the
    # connection ends closed); new connections are refused; the daemon exits 0.
    example = json.loads((REPO / "cases" / "example.json").read_text())
    d = serve("--workers", "1")
    job = d.submit(example).json()["job"]
    assert d.wait(job, states=("running", "done"))["status"] == "running"
    conn = http.client.HTTPConnection("127.0.0.1", d.port, timeout=30)
    conn.request("GET", "/api/v1/health")
    first = conn.getresponse()
    first.read()
    assert first.status == 200
    d.proc.send_signal(signal.SIGTERM)
    answers = []
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        try:
            conn.request("GET", f"/api/v1/jobs/{job}")
            r = conn.getresponse()
        except (http.client.RemoteDisconnected, ConnectionError):
            break
        body = json.loads(r.read())
        answers.append(r.status)
        if r.status == 503:
            assert body["error"]["code"] == "shutting_down", body
        time.sleep(0.001)
    conn.close()
    assert set(answers) <= {200, 503}, answers
    if 503 in answers:
        assert 200 not in answers[answers.index(503) :], answers
    assert d.stop(wait_s=60) == 0
    assert connect_and_ask(d.port) in ("refused", "closed", "silent")
