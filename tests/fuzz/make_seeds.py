"""Write the seed corpora of the fuzz targets from the designs of cases/ and the bad
requests of the integration tests.

Usage (from the repository root): python3 tests/fuzz/make_seeds.py
tests/fuzz/corpus/design/ gets each design of cases/, cases/reference/ and cases/hard/ as
it is, and the invalid designs of the unit tests (seed-test-*); tests/fuzz/corpus/http/
gets requests on the wire (request line, headers, empty line, body) for every route, the
designs as POST bodies, and every request of tests/integration/data/bad_requests.jsonl
(seed-bad-*) whose bytes fit the fuzzer's -max_len (scripts/fuzz.sh).
Every seed-* input is written again (stale ones removed); the regression inputs
(regress-*) in the corpora are left alone.
"""
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "integration"))
from bad_requests import CASES, request_of  # noqa: E402

CORPUS = REPO / "tests" / "fuzz" / "corpus"
TOKEN = "fuzz-token"  # the bearer token of fuzz_http.c
MAX_LEN = 65536  # -max_len of scripts/fuzz.sh: a longer seed would be cut


def wire(method, target, headers, body=b"", token=True):
    """A request as fuzz_http.c reads it: request line, Host, the harness's bearer token
    (unless token is False), headers, the body's Content-Length (unless headers give one),
    an empty line and the body. target and body are bytes."""
    h = {"Host": "127.0.0.1"}
    if token:
        h["Authorization"] = f"Bearer {TOKEN}"
    h.update(headers)
    if (body or method == "POST") and not any(k.lower() == "content-length" for k in h):
        h["Content-Length"] = str(len(body))
    head = method.encode() + b" " + target + b" HTTP/1.1\r\n"
    return head + b"".join(f"{k}: {v}\r\n".encode() for k, v in h.items()) + b"\r\n" + body


def request(method, target, body=b"", content_type="application/json", token=True):
    headers = {"Content-Type": content_type} if body or method == "POST" else {}
    return wire(method, target.encode(), headers, body, token)


def main():
    designs = sorted((REPO / "cases").glob("*.json")) + sorted(
        (REPO / "cases" / "reference").glob("*.json"))
    # the hard cases (cases/hard/expected.json is their expected outcome, not a design)
    hard = [p for p in sorted((REPO / "cases" / "hard").glob("*.json"))
            if p.name != "expected.json"]
    materials = sorted((REPO / "cases" / "material").glob("*.json"))
    for target in ("design", "http"):
        (CORPUS / target).mkdir(parents=True, exist_ok=True)
        for old in (CORPUS / target).glob("seed-*"):
            old.unlink()
    for p in designs:
        (CORPUS / "design" / f"seed-{p.stem}.json").write_bytes(p.read_bytes())
    for p in hard:
        (CORPUS / "design" / f"seed-hard-{p.stem}.json").write_bytes(p.read_bytes())
    # The invalid designs of the unit tests reach the validator's error paths at once.
    for p in sorted((REPO / "tests" / "data" / "design").glob("*.json")):
        (CORPUS / "design" / f"seed-test-{p.stem}.json").write_bytes(p.read_bytes())
    http = {}
    for p in designs:
        compact = json.dumps(json.loads(p.read_text()), separators=(",", ":")).encode()
        http[f"designs-{p.stem}"] = request("POST", "/api/v1/designs", compact)
        http[f"validate-{p.stem}"] = request("POST", "/api/v1/validate", compact)
    for p in materials:
        http[f"material-{p.stem}"] = request("POST", "/api/v1/material", p.read_bytes())
    gets = {
        "health": "/api/v1/health", "metrics": "/metrics", "jobs": "/api/v1/jobs?limit=5",
        "job": "/api/v1/jobs/1", "result": "/api/v1/jobs/1/result",
        "result-csv": "/api/v1/jobs/1/result?format=csv",
        "result-vtk": "/api/v1/jobs/1/result?format=vtk", "examples": "/api/v1/examples",
        "openapi": "/api/v1/openapi.json", "index": "/", "static": "/app.js",
        "traversal": "/%2e%2e/%2e%2e/etc/passwd",
    }
    for name, target in gets.items():
        http[f"get-{name}"] = request("GET", target, token=False)
    http["delete-job"] = request("DELETE", "/api/v1/jobs/2")
    http["head-health"] = request("HEAD", "/api/v1/health", token=False)
    for case in CASES:
        data = wire(*request_of(case))
        if len(data) <= MAX_LEN:
            http[f"bad-{case['id']}"] = data
    for name, data in http.items():
        (CORPUS / "http" / f"seed-{name}.http").write_bytes(data)


if __name__ == "__main__":
    main()
