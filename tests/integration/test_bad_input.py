"""Malformed and hostile requests from the table data/bad_requests.jsonl, each sent to one
running daemon: it must answer with the listed 4xx and a JSON error naming the field, and
then still answer the next request (a health check after every case)."""
import json
import re
import socket
import time

import pytest

from avanet_daemon import REPO, Daemon
from bad_requests import BASES, CASES, body_of, request_of
from http_raw import send

@pytest.fixture(scope="module")
def daemon(tmp_path_factory):
    # A budget no design meets: a valid design is refused as too expensive (by /validate as by
    # submission), never queued; it is read and validated whole to get there.
    d = Daemon(tmp_path_factory.mktemp("bad"), "--workers", "1", "--budget-s", "1e-9",
               web=REPO / "web").start()
    yield d
    assert d.stop() == 0


def test_the_table_is_large_and_unique():
    ids = [c["id"] for c in CASES]
    assert len(ids) >= 100
    assert len(set(ids)) == len(ids)


@pytest.mark.parametrize("case", CASES, ids=[c["id"] for c in CASES])
def test_bad_request(daemon, case):
    method, target, headers, body = request_of(case)
    status, code, ptr = case["expect"]
    r = send(daemon.port, method, target, headers, body, slow=case.get("slow"))
    where = f"line {case['line']} {case['id']}"
    assert r is not None, f"{where}: connection closed without an answer"
    assert r.status == status, (where, r.status, r.body[:300])
    if status >= 400:
        assert r.header("content-type") == "application/json", where
        err = r.json()["error"]
        assert set(err) >= {"code", "message", "path"}, where
        assert isinstance(err["message"], str) and err["message"], where
        assert err["path"] == "" or err["path"].startswith("/"), where
        if code is not None:
            assert err["code"] == code, (where, err)
        if ptr is not None and ptr.endswith("*"):
            assert err["path"].startswith(ptr[:-1]), (where, err)
        elif ptr is not None:
            assert err["path"] == ptr, (where, err)
        if "msg" in case:
            assert case["msg"] in err["message"], (where, err)
        if status == 405:
            assert r.header("allow"), where
        if status == 422 and r.json().get("errors"):
            assert err["path"] == r.json()["errors"][0]["path"], where
    assert b"root:" not in r.body and b"BUILD" not in r.body, where  # nothing from outside web/
    # ... and the daemon answers the next request.
    h = send(daemon.port, "GET", "/api/v1/health")
    assert h is not None and h.status == 200 and h.json()["status"] == "ok", where


def header_limit(name):
    """The value of a #define of include/avanet/design.h."""
    text = (REPO / "include" / "avanet" / "design.h").read_text()
    return int(re.search(rf"#define {name} (\d+)", text).group(1))


def test_the_cell_limit_case_exceeds_the_cell_limit(daemon):
    """enormous-cells is refused by the cell count, not by condition (47): its cells are
    more than AV_MAX_CELLS, the message says so and names the limit."""
    limit = header_limit("AV_MAX_CELLS")
    case = next(c for c in CASES if c["id"] == "enormous-cells")
    r = send(daemon.port, "POST", "/api/v1/validate", {"Content-Type": "application/json"},
             body_of(case))
    assert r.status == 422
    errors = r.json()["errors"]
    assert [e["path"] for e in errors] == ["/simulation/cell_m"], errors  # (47) holds
    m = re.search(r"gives (\d+) x (\d+) = (\d+) snow cells; the limit is (\d+)",
                  errors[0]["message"])
    assert m, errors
    n2, n3, cells, stated = map(int, m.groups())
    assert n2 * n3 == cells > limit and stated == limit


def test_stalled_connections_do_not_block_others(daemon):
    """Slow-loris: clients that send half a request and stall hold a connection each; the
    daemon keeps answering everybody else meanwhile."""
    stalled = []
    try:
        for i in range(40):
            s = socket.create_connection(("127.0.0.1", daemon.port), timeout=10)
            if i % 2:
                s.sendall(b"POST /api/v1/validate HTTP/1.1\r\nHost: x\r\n"
                          b"Content-Type: application/json\r\nContent-Length: 5000\r\n\r\n{\"na")
            else:
                s.sendall(b"GET /api/v1/hea")  # not even a whole request line
            stalled.append(s)
        t0 = time.monotonic()
        for _ in range(20):
            r = send(daemon.port, "GET", "/api/v1/health", timeout=10)
            assert r is not None and r.status == 200
        r = send(daemon.port, "POST", "/api/v1/validate", {"Content-Type": "application/json"},
                 json.dumps(BASES["column"]).encode())
        assert r.status == 422 and r.json()["error"]["code"] == "too_expensive"
        assert time.monotonic() - t0 < 10  # a bound on waiting, not a measurement
    finally:
        for s in stalled:
            s.close()
