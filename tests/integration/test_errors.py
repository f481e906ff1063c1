"""Every documented error status provoked against the real daemon, with the error shape
{"error": {"code", "message", "path"}}."""
import http.client
import json
import socket
import time

from avanet_daemon import assert_error, load_design, long_design, variant
from http_raw import receive

FAST = load_design("column")
LIMIT = 1024 * 1024


def test_400_malformed_json(serve):
    d = serve()
    for body in (b"{", b"", b"[1, 2", b'{"a": 1} trailing', b'{"a": NaN}'):
        r = d.post("/api/v1/designs", body, headers={"Content-Type": "application/json"})
        assert_error(r, 400, "malformed_json")
    r = d.post("/api/v1/validate", b"{nope", headers={"Content-Type": "application/json"})
    assert_error(r, 400, "malformed_json")


def test_401_without_or_with_a_wrong_token(serve, tmp_path):
    token = tmp_path / "token"
    token.write_text("s3cret-token\n")
    d = serve("--token-file", str(token))
    err = assert_error(d.submit(FAST), 401, "unauthorized")
    assert "Bearer" in err["message"]
    r = d.submit(FAST, headers={"Authorization": "Bearer wrong"})
    assert_error(r, 401)
    assert r.header("WWW-Authenticate").startswith("Bearer")
    assert_error(d.request("DELETE", "/api/v1/jobs/1"), 401)
    # Reading needs no token; the right token gets through.
    assert d.get("/api/v1/health").status == 200
    ok = d.post("/api/v1/validate", FAST, headers={"Authorization": "Bearer s3cret-token"})
    assert ok.status == 200, ok.body
    assert ok.json()["valid"] is True


def test_404_unknown_paths_and_jobs(serve):
    d = serve()
    assert_error(d.get("/api/v1/jobs/999"), 404, "not_found")
    assert_error(d.get("/api/v1/jobs/999/result"), 404, "not_found")
    assert_error(d.request("DELETE", "/api/v1/jobs/999"), 404, "not_found")
    assert_error(d.get("/api/v1/nothing"), 404, "not_found")
    assert_error(d.get("/api/v1/jobs/abc"), 404, "not_found")
    assert_error(d.get("/index.html"), 404)  # no web directory in this daemon


def test_405_wrong_method(serve):
    d = serve()
    r = d.get("/api/v1/designs")
    assert_error(r, 405, "method_not_allowed")
    assert r.header("Allow") == "POST"
    r = d.request("PUT", "/api/v1/jobs/1", body=b"{}", headers={"Content-Type": "application/json"})
    assert_error(r, 405)
    assert "DELETE" in r.header("Allow")
    assert_error(d.post("/metrics", {}), 405)


def test_409_result_before_done(serve):
    d = serve("--workers", "1")
    slow = long_design("slow")
    job = d.submit(slow).json()["job"]
    err = assert_error(d.get(f"/api/v1/jobs/{job}/result"), 409, "not_done")
    assert str(job) in err["message"]
    d.request("DELETE", f"/api/v1/jobs/{job}")
    d.wait(job)
    assert_error(d.request("DELETE", f"/api/v1/jobs/{job}"), 409, "conflict")


def raw(port, data, read_all=True):
    """Send raw bytes, return the status line and the whole answer."""
    s = socket.create_connection(("127.0.0.1", port), timeout=30)
    try:
        try:
            s.sendall(data)
        except (BrokenPipeError, ConnectionResetError):
            pass  # the server may answer and close before the body is through
        return receive(s, read_all)
    finally:
        s.close()


def error_of(answer):
    head, _, body = answer.partition(b"\r\n\r\n")
    status = int(head.split(b" ")[1])
    return status, json.loads(body)["error"]


def test_413_declared_length_refused_before_the_body(serve):
    d = serve()
    head = (f"POST /api/v1/designs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
            f"Content-Length: {LIMIT + 1}\r\nConnection: close\r\n\r\n").encode()
    status, err = error_of(raw(d.port, head))  # no body sent at all
    assert status == 413 and err["code"] == "body_too_large"
    # Sent in full, the same.
    status, err = error_of(raw(d.port, head + b" " * (LIMIT + 1)))
    assert status == 413
    # Exactly at the limit is read (and is then not JSON).
    body = b" " * (LIMIT - 2) + b"{}"
    r = d.post("/api/v1/validate", body, headers={"Content-Type": "application/json"})
    assert r.status == 422, r.status


def test_413_chunked_body_over_the_limit(serve):
    d = serve()
    chunk = b" " * 65536

    def chunks(n):
        for _ in range(n):
            yield chunk

    conn = http.client.HTTPConnection("127.0.0.1", d.port, timeout=30)
    conn.request("POST", "/api/v1/designs", body=chunks(LIMIT // len(chunk) + 2),
                 headers={"Content-Type": "application/json", "Transfer-Encoding": "chunked"},
                 encode_chunked=True)
    r = conn.getresponse()
    assert r.status == 413
    assert json.loads(r.read())["error"]["code"] == "body_too_large"
    conn.close()
    # A chunked body under the limit is read in full.
    conn = http.client.HTTPConnection("127.0.0.1", d.port, timeout=30)
    text = json.dumps(FAST).encode()
    conn.request("POST", "/api/v1/validate", body=iter([text[:100], text[100:]]),
                 headers={"Content-Type": "application/json", "Transfer-Encoding": "chunked"},
                 encode_chunked=True)
    r = conn.getresponse()
    assert r.status == 200, r.read()
    conn.close()


def test_415_not_json(serve):
    d = serve()
    body = json.dumps(FAST).encode()
    for ct in ("text/plain", "application/x-www-form-urlencoded", "application/jsonx"):
        r = d.post("/api/v1/designs", body, headers={"Content-Type": ct})
        assert_error(r, 415, "unsupported_media_type")
    r = d.post("/api/v1/designs", body)  # no Content-Type at all
    assert_error(r, 415)
    r = d.post("/api/v1/validate", body, headers={"Content-Type": "application/json; charset=utf-8"})
    assert r.status == 200


def test_422_invalid_design_names_the_field(serve):
    d = serve()
    bad = variant(FAST, density=-5)
    err = assert_error(d.submit(bad), 422, "invalid_design")
    assert err["path"] == "/snowpack/layers/0/density_kg_m3"
    r = d.post("/api/v1/validate", bad)
    assert_error(r, 422, "invalid_design")
    assert any(e["path"] == "/snowpack/layers/0/density_kg_m3" for e in r.json()["errors"])
    typo = dict(FAST, slpoe={})
    err = assert_error(d.submit(typo), 422)
    assert err["path"] == "/slpoe"


def test_422_cost_over_budget(serve):
    d = serve("--budget-s", "1e-9")
    # /validate applies the submission's budget, and both answers carry the estimate
    r = d.post("/api/v1/validate", FAST)
    assert_error(r, 422, "too_expensive")
    est = r.json()["estimated_cost_s"]
    assert est > 1e-9 and r.json()["budget_s"] == 1e-9
    s = d.submit(FAST)
    err = assert_error(s, 422, "too_expensive")
    assert "budget" in err["message"] and "1e-09" in err["message"]
    assert f"{est:.3g}" in err["message"] and s.json()["estimated_cost_s"] == est


def test_connections_beyond_the_per_address_limit_are_closed(serve):
    d = serve()
    held = [socket.create_connection(("127.0.0.1", d.port), timeout=10) for _ in range(64)]
    try:
        # The pool's threads accept in parallel: only a connection that has been answered is
        # surely counted, so each held one is answered once (and kept alive) before the extra.
        for s in held:
            s.sendall(b"GET /api/v1/health HTTP/1.1\r\nHost: x\r\n\r\n")
        for s in held:
            assert s.recv(4096).startswith(b"HTTP/1.1 200")
        extra = socket.create_connection(("127.0.0.1", d.port), timeout=10)
        try:
            extra.sendall(b"GET /api/v1/health HTTP/1.1\r\nHost: x\r\n\r\n")
            try:
                answer = extra.recv(4096)
            except ConnectionResetError:
                answer = b""
            assert answer == b"", answer[:100]
        finally:
            extra.close()
    finally:
        for s in held:
            s.close()
    # Once the server has seen those close, the address may connect again.
    deadline = time.monotonic() + 20
    while True:
        try:
            assert d.get("/api/v1/health").status == 200
            break
        except (ConnectionError, http.client.RemoteDisconnected):
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)
