"""Static files (MIME types, no way out of web/), examples, OpenAPI, health, metrics and the
access log."""
import json
import os
import re
import socket

from avanet_daemon import REPO, load_design
from http_raw import send

SECRET = "top-secret-content-1234"


def make_web(tmp_path):
    web = tmp_path / "web"
    (web / "js").mkdir(parents=True)
    (web / "index.html").write_text("<!doctype html><title>avanet</title>")
    (web / "js" / "app.js").write_text("export const x = 1;\n")
    (web / "style.css").write_text("body{}")
    (web / ".hidden").write_text(SECRET)
    (tmp_path / "secret.txt").write_text(SECRET)
    os.symlink(tmp_path / "secret.txt", web / "escape.txt")
    os.symlink(tmp_path, web / "up")
    # Links that stay inside web/ are served like the files they name.
    os.symlink(web / "js" / "app.js", web / "app-link.js")
    os.symlink("js", web / "scripts")
    return web


def raw_get(port, target):
    s = socket.create_connection(("127.0.0.1", port), timeout=30)
    try:
        s.sendall(f"GET {target} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n".encode())
        out = b""
        while True:
            c = s.recv(65536)
            if not c:
                return out
            out += c
    finally:
        s.close()


def test_static_files_and_mime_types(serve, tmp_path):
    d = serve(web=make_web(tmp_path))
    r = d.get("/")
    assert r.status == 200 and r.header("Content-Type").startswith("text/html")
    assert b"<title>avanet" in r.body
    r = d.get("/js/app.js")
    assert r.status == 200 and r.header("Content-Type").startswith("text/javascript")
    assert d.get("/style.css").header("Content-Type").startswith("text/css")
    assert d.request("HEAD", "/js/app.js").status == 200


def test_symlinks_inside_web_are_served(serve, tmp_path):
    d = serve(web=make_web(tmp_path))
    for target in ("/app-link.js", "/scripts/app.js"):
        r = d.get(target)
        assert r.status == 200, (target, r.body)
        assert r.body == b"export const x = 1;\n", target
        assert r.header("Content-Type").startswith("text/javascript"), target


def test_absolute_form_target_is_the_path_of_the_url(serve, tmp_path):
    # RFC 9112 3.2.2: a server accepts the absolute form; its path is the resource.
    d = serve(web=make_web(tmp_path))
    for target in ("http://x/js/app.js", "HTTP://127.0.0.1:1/js/app.js"):
        r = send(d.port, "GET", target)
        assert r.status == 200 and r.body == b"export const x = 1;\n", (target, r.status)
    assert send(d.port, "GET", "http://x/api/v1/health").json()["status"] == "ok"


def test_path_traversal_is_404_and_leaks_nothing(serve, tmp_path):
    d = serve(web=make_web(tmp_path))
    targets = [
        "/../secret.txt", "/js/../../secret.txt", "/%2e%2e/secret.txt", "/%2E%2E/secret.txt",
        "/js/%2e%2e/%2e%2e/secret.txt", "/..%2fsecret.txt", "/%2e%2e%2fsecret.txt",
        "/%252e%252e/secret.txt", "/escape.txt", "/up/secret.txt", "/.hidden",
        "/js/..%5c..%5csecret.txt", "//" + str(tmp_path / "secret.txt"),
        "/" + str(tmp_path / "secret.txt"), "/%00/../secret.txt", "/js/./app.js",
        "/" + "../" * 20 + "etc/passwd",
        # absolute form (RFC 9112 3.2.2): the path after the authority is checked the same
        "http://x/../secret.txt", "http://x/js/../../secret.txt", "http://x/%2e%2e/secret.txt",
        "HTTP://x/../secret.txt", "http://x/escape.txt", "http://x/up/secret.txt",
        "http://x/..", "http://../secret.txt",
    ]
    for t in targets:
        answer = raw_get(d.port, t)
        status = int(answer.split(b" ")[1])
        assert status == 404, (t, answer[:200])
        assert SECRET.encode() not in answer, t
        assert b"root:" not in answer, t
        body = answer.partition(b"\r\n\r\n")[2]
        assert json.loads(body)["error"]["code"] == "not_found", t


def test_examples_list_cases(serve):
    d = serve()
    ex = d.get("/api/v1/examples").json()["examples"]
    cases = sorted(p for p in (REPO / "cases").glob("*.json")) + sorted(
        p for p in (REPO / "cases" / "reference").glob("*.json"))
    assert len(ex) == len(cases)
    for item in ex:
        assert set(item) == {"name", "description", "design"}
        assert isinstance(item["design"], dict)
        assert item["description"]


def test_examples_from_a_given_directory(serve, tmp_path):
    cases = tmp_path / "cases"
    (cases / "reference").mkdir(parents=True)
    design = load_design("column")
    (cases / "a.json").write_text(json.dumps(design))
    (cases / "reference" / "b.json").write_text(json.dumps(dict(design, name="Second")))
    (cases / "broken.json").write_text("{")
    d = serve(cases=cases)
    ex = d.get("/api/v1/examples").json()["examples"]
    assert [(e["name"], e["description"]) for e in ex] == [
        ("a", design["name"]), ("reference/b", "Second")]
    assert ex[0]["design"] == design


def test_openapi_is_the_repository_document_and_every_path_is_routed(serve):
    d = serve("--workers", "1")
    r = d.get("/api/v1/openapi.json")
    assert r.status == 200
    doc = r.json()
    assert doc == json.loads((REPO / "docs" / "openapi.json").read_text())
    job = d.submit(load_design("column")).json()["job"]
    d.wait(job)
    for path, item in doc["paths"].items():
        concrete = path.replace("{id}", str(job)).replace("{file}", "index.html")
        for method in item:
            if method not in ("get", "post", "delete"):
                continue
            if method == "delete":
                concrete_del = concrete
                r = d.request("DELETE", concrete_del)
            elif method == "post":
                r = d.post(concrete, {})
            else:
                r = d.get(concrete)
            # Routed: whatever the answer, it is not "no such route".
            assert r.status != 405, (method, path)
            if r.status == 404:
                assert r.json()["error"]["message"] != "not found" or path in ("/", "/{file}"), (
                    method, path)


def test_health_metrics_and_access_log(serve):
    d = serve("--workers", "2", "--queue", "7")
    h = d.get("/api/v1/health").json()
    assert h["status"] == "ok" and h["version"] and h["queue"] == 0 and h["workers"] == 2
    m = d.get("/metrics")
    assert m.status == 200 and m.header("Content-Type").startswith("text/plain")
    text = m.body.decode()
    for needle in ('avanet_jobs{status="queued"} 0', "avanet_queue_depth 0",
                   "avanet_queue_limit 7", "avanet_solve_seconds_count 0",
                   "avanet_cache_hits_total 0", "# TYPE avanet_jobs gauge"):
        assert needle in text, needle
    d.get("/api/v1/nothing")
    d.stop()
    log = d.log_text().splitlines()
    line = re.compile(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z 127\.0\.0\.1 (\S+) (\S+) "
                      r"(\d{3}) (\d+) B \d+\.\d ms$")
    seen = [m.groups()[:3] for m in map(line.match, log) if m]
    assert ("GET", "/api/v1/health", "200") in seen, log
    assert ("GET", "/api/v1/nothing", "404") in seen, log
