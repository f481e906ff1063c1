"""The service run for months next to other software (issue 20): a bounded store (designs kept
once by key, retention, a size limit, a per-client rate), static files that cannot block the
HTTP threads, an access log no request can forge, HTTP caching and gzip, failed results
served, framing errors refused, and the /metrics families a Prometheus server expects."""
import gzip
import json
import os
import re
import sqlite3
import time

from avanet_daemon import REPO, assert_error, load_design, variant
from http_raw import send

FAST = load_design("column")
DIVERGES = json.loads((REPO / "cases" / "hard" / "paper_stencil_diverges.json").read_text())


def store_bytes(d):
    """Bytes of the database file and its WAL."""
    return sum(os.path.getsize(p) for p in (d.db, f"{d.db}-wal") if os.path.exists(p))


def padded(design, size):
    """design as JSON text padded with white space to size bytes (the same design)."""
    text = json.dumps(design)
    return (text[:-1] + " " * (size - len(text)) + "}").encode()


def test_padded_copies_of_one_design_are_stored_once(serve):
    d = serve("--workers", "1", "--rate-per-min", "1000")
    first = d.submit(FAST)
    assert first.status == 202
    d.wait(first.json()["job"])
    before = store_bytes(d)
    body = padded(FAST, 1000 * 1000)
    for _ in range(40):
        r = d.post("/api/v1/designs", body, headers={"Content-Type": "application/json"})
        assert r.status == 200 and r.json()["cached"] is True, r.body[:200]
    grown = store_bytes(d) - before
    assert grown < 5e6, grown  # 40 MB of bodies; before, each was stored whole
    con = sqlite3.connect(d.db)
    try:
        assert con.execute("SELECT count(*) FROM designs").fetchone()[0] == 1
        assert con.execute("SELECT max(length(design)) FROM designs").fetchone()[0] < 10000
    finally:
        con.close()


def test_retention_keeps_the_newest_jobs(serve):
    d = serve("--workers", "1", "--keep-jobs", "5", "--rate-per-min", "1000")
    ids = []
    for i in range(40):  # the retention runs every 32 submissions
        ids.append(d.submit(variant(FAST, density=200 + i if i < 2 else 200)).json()["job"])
    for job in ids[-5:]:
        d.wait(job)
    d.stop()
    d.start()  # and at start
    listed = [j["job"] for j in d.get("/api/v1/jobs?limit=100").json()["jobs"]]
    assert listed == ids[::-1][:5], listed
    assert d.get(f"/api/v1/jobs/{ids[0]}").status == 404


def test_a_full_store_refuses_new_solves_with_507(serve):
    d = serve("--workers", "1", "--max-db-mb", "0.001")
    r = d.submit(FAST)
    err = assert_error(r, 507, "storage_full")
    assert "--max-db-mb" in err["message"] and int(r.header("Retry-After")) > 0


def test_submissions_per_client_are_limited(serve):
    d = serve("--workers", "1", "--rate-per-min", "2", "--queue", "100")
    assert d.submit(FAST).status == 202
    assert d.submit(FAST).status in (200, 202)
    r = d.submit(FAST)
    err = assert_error(r, 429, "rate_limited")
    assert 1 <= int(r.header("Retry-After")) <= 30, r.header("Retry-After")
    assert "--rate-per-min" in err["message"]


def test_a_refused_submission_writes_no_row(serve):
    slow = variant(load_design("two_span"), duration_s=load_design("two_span")["simulation"]
                   ["duration_s"] * 2000)
    d = serve("--workers", "1", "--queue", "1", "--rate-per-min", "1000")
    first = d.submit(variant(slow, name="a")).json()["job"]
    d.wait(first, states=("running",))
    assert d.submit(variant(slow, name="b")).status == 202
    for i in range(5):
        r = d.submit(variant(slow, name=f"c{i}"))
        assert_error(r, 429, "queue_full")
        assert int(r.header("Retry-After")) > 0
    last = d.submit(variant(FAST, density=333))
    con = sqlite3.connect(d.db)
    try:
        seq = con.execute("SELECT seq FROM sqlite_sequence WHERE name = 'jobs'").fetchone()[0]
    finally:
        con.close()
    assert seq == first + 1, seq  # the 429s took no id
    assert last.status == 429
    d.request("DELETE", f"/api/v1/jobs/{first}")


def test_a_fifo_in_the_web_directory_blocks_nothing(serve, tmp_path):
    web = tmp_path / "web"
    web.mkdir()
    (web / "index.html").write_text("<html></html>")
    os.mkfifo(web / "pipe.js")
    d = serve(web=web)
    r = d.get("/pipe.js", timeout=5)
    assert_error(r, 404, "not_found")
    assert d.get("/api/v1/health", timeout=5).status == 200
    assert d.get("/", timeout=5).status == 200


def test_the_access_log_escapes_and_logs_jobs(serve):
    d = serve("--workers", "1")
    r = d.get("/x%0aPOST%20/api/v1/designs%20202%200.1%20ms?a=1%0d")
    assert r.status == 404
    job = d.submit(FAST).json()["job"]
    d.wait(job)
    failed = d.submit(DIVERGES).json()["job"]
    d.wait(failed)
    d.stop()
    lines = d.log_text().splitlines()
    stamp = r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z"
    access = re.compile(stamp + r" 127\.0\.0\.1 (\S+) (\S+) (\d{3}) (\d+) B \d+\.\d ms$")
    forged = [l for l in lines if l.startswith("POST") or "202 0.1 ms" in l]
    assert not forged, forged
    got = [m.groups() for m in map(access.match, lines) if m]
    assert ("GET", "/x%0aPOST%20/api/v1/designs%20202%200.1%20ms?a=1%0d", "404") in \
        [g[:3] for g in got], lines
    posts = [g for g in got if g[0] == "POST"]
    assert posts and all(int(g[3]) > 0 for g in posts)  # the answer's size
    assert any(re.fullmatch(stamp + f" job {job} started", l) for l in lines), lines
    assert any(re.fullmatch(stamp + rf" job {job} done \d+\.\d s", l) for l in lines), lines
    assert any(re.match(stamp + f" job {failed} failed after .*: the equilibrium", l)
               for l in lines), lines


def test_results_are_immutable_and_revalidated(serve):
    d = serve("--workers", "1")
    sub = d.submit(FAST).json()
    d.wait(sub["job"])
    url = f"/api/v1/jobs/{sub['job']}/result"
    r = d.get(url)
    assert r.status == 200
    assert r.header("ETag") == f'"{sub["key"]}"'
    assert r.header("Cache-Control") == "private, max-age=31536000, immutable"
    again = d.get(url, headers={"If-None-Match": r.header("ETag")})
    assert again.status == 304 and again.body == b""
    assert again.header("ETag") == r.header("ETag")
    csv = d.get(url + "?format=csv")
    assert csv.header("ETag") != r.header("ETag")
    assert d.get(url + "?format=csv", headers={"If-None-Match": r.header("ETag")}).status == 200
    assert d.get(f"/api/v1/jobs/{sub['job']}").header("Cache-Control") == "no-store"


def test_gzip_when_accepted(serve):
    d = serve("--workers", "1", web=REPO / "web")
    sub = d.submit(load_design("two_span")).json()
    d.wait(sub["job"])
    url = f"/api/v1/jobs/{sub['job']}/result"
    plain = d.get(url)
    z = d.get(url, headers={"Accept-Encoding": "gzip"})
    assert z.status == 200 and z.header("Content-Encoding") == "gzip"
    assert "Accept-Encoding" in z.header("Vary") and "Accept-Encoding" in plain.header("Vary")
    assert plain.header("Content-Encoding") is None
    assert gzip.decompress(z.body) == plain.body
    assert len(z.body) < len(plain.body) / 2
    assert z.header("ETag") != plain.header("ETag")  # another representation
    nm = d.get(url, headers={"Accept-Encoding": "gzip", "If-None-Match": z.header("ETag")})
    assert nm.status == 304 and nm.header("ETag") == z.header("ETag")
    for fmt in ("csv", "vtk"):
        r = d.get(f"{url}?format={fmt}", headers={"Accept-Encoding": "gzip"})
        assert r.header("Content-Encoding") == "gzip", fmt
        assert gzip.decompress(r.body) == d.get(f"{url}?format={fmt}").body
    small = d.get("/api/v1/health", headers={"Accept-Encoding": "gzip"})
    assert small.header("Content-Encoding") is None  # under 1 KB
    assert d.get("/api/v1/jobs/1/result", headers={"Accept-Encoding": "gzip;q=0"}) \
        .header("Content-Encoding") is None


def test_static_files_carry_validators(serve):
    d = serve(web=REPO / "web")
    r = d.get("/")
    assert r.status == 200 and r.header("ETag") and r.header("Last-Modified")
    assert r.header("Cache-Control") == "no-cache"
    assert d.get("/", headers={"If-None-Match": r.header("ETag")}).status == 304
    assert d.get("/", headers={"If-Modified-Since": r.header("Last-Modified")}).status == 304
    assert d.get("/", headers={"If-None-Match": '"other"'}).status == 200
    js = [p for p in (REPO / "web").rglob("*.js") if p.stat().st_size > 1024][0]
    path = "/" + str(js.relative_to(REPO / "web"))
    for _ in range(2):  # compressed, then from the server's cache of gzip bodies
        z = d.get(path, headers={"Accept-Encoding": "gzip"})
        assert z.status == 200 and z.header("Content-Encoding") == "gzip"
        assert gzip.decompress(z.body) == js.read_bytes()


def test_a_failed_result_is_served_and_cached(serve):
    d = serve("--workers", "1")
    sub = d.submit(DIVERGES).json()
    job = d.wait(sub["job"])
    assert job["status"] == "failed"
    assert "diverged" in job["message"] and "compact stencil" in job["message"], job
    r = d.get(f"/api/v1/jobs/{sub['job']}/result")
    assert r.status == 200, r.body
    result = r.json()
    assert result["status"] == "failed" and len(result["messages"]) == 2
    again = d.submit(DIVERGES)
    assert again.status == 200 and again.json()["cached"] is True
    assert again.json()["status"] == "failed"
    cached = d.job(again.json()["job"])
    assert cached["status"] == "failed" and cached["message"] == job["message"]
    assert d.get(f"/api/v1/jobs/{again.json()['job']}/result").json()["status"] == "failed"
    assert d.metric("avanet_solve_seconds_count") == 1


def test_framing_errors_are_json(serve):
    d = serve()
    json_type = {"Content-Type": "application/json"}
    t0 = time.monotonic()
    r = send(d.port, "POST", "/api/v1/validate", {**json_type, "Transfer-Encoding": "gzip"})
    assert r is not None and r.status == 501, r and r.body
    assert r.json()["error"]["code"] == "not_implemented"
    assert time.monotonic() - t0 < 5  # answered at once, not at the idle timeout
    r = send(d.port, "POST", "/api/v1/validate",
             {**json_type, "Content-Length": "2", "content-length": "3"}, b"{}")
    assert r.status == 400 and r.json()["error"]["code"] == "bad_request"
    r = send(d.port, "GET", "/" + "a" * 9000)
    assert r.status == 414 and r.header("content-type") == "application/json"
    assert r.json()["error"]["code"] == "uri_too_long"
    r = send(d.port, "GET", "/", {f"X-{i}": "v" * 1000 for i in range(20)})
    assert r.status == 431 and r.json()["error"]["code"] == "headers_too_large"


def test_metrics_families(serve):
    d = serve("--workers", "1")
    d.wait(d.submit(FAST).json()["job"])
    d.get("/nothing")
    text = d.get("/metrics").body.decode()
    assert "# TYPE avanet_solve_seconds histogram" in text
    assert 'avanet_solve_seconds_bucket{le="+Inf"} 1' in text
    start = float(re.search(r"^process_start_time_seconds (\S+)$", text, re.M).group(1))
    assert abs(start - time.time()) < 600
    assert re.search(r'^avanet_build_info\{version="[0-9.]+"\} 1$', text, re.M)
    assert re.search(r'^avanet_http_responses_total\{code="404"\} 1$', text, re.M)
    assert re.search(r'^avanet_http_responses_total\{code="202"\} 1$', text, re.M)


def test_progress_follows_the_work(serve):
    """cases/example.json spends most of its time in its first step (the instantaneous
    response): the solver's fraction of the duration said 0 % for 5.8 s of a 7.1 s run.
    At half the run's time the progress is now within 0.2..0.8, it never goes back, and
    the ETA is known as soon as the progress is above 0. The service first learns how
    long its solves take against their cost estimates (one run of the same design under
    another name), as it does from every solve."""
    d = serve("--workers", "1")
    example = json.loads((REPO / "cases" / "example.json").read_text())
    d.wait(d.submit(variant(example, name="calibration")).json()["job"])
    job = d.submit(example).json()["job"]
    seen = []  # (monotonic time, progress, eta_s) while running
    while True:
        j = d.job(job)
        if j["status"] == "running":
            seen.append((time.monotonic(), j["progress"], j["eta_s"]))
        elif j["status"] != "queued":
            end = time.monotonic()
            break
        time.sleep(0.05)
    assert j["status"] == "done" and len(seen) > 10, (j, len(seen))
    start = seen[0][0]
    mid = min(seen, key=lambda s: abs(s[0] - (start + end) / 2))
    assert 0.2 <= mid[1] <= 0.8, (mid[1], end - start)
    assert all(b[1] >= a[1] for a, b in zip(seen, seen[1:])), seen
    assert all(s[2] is not None for s in seen if s[1] > 0), seen
