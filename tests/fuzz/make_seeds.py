"""Write the seed corpora of the fuzz targets from the example designs of cases/.

Usage (from the repository root): python3 tests/fuzz/make_seeds.py
tests/fuzz/corpus/design/ gets each design as it is (and the invalid designs of the unit
tests); tests/fuzz/corpus/http/ gets requests
on the wire (request line, headers, body) for every route, the designs as POST bodies.
Regression inputs (crash-*) already in the corpora are left alone.
"""
import json
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
CORPUS = REPO / "tests" / "fuzz" / "corpus"
TOKEN = "fuzz-token"  # the bearer token of fuzz_http.c


def request(method, target, body=b"", content_type="application/json", token=True):
    head = [f"{method} {target} HTTP/1.1", "Host: 127.0.0.1"]
    if token:
        head.append(f"Authorization: Bearer {TOKEN}")
    if body or method == "POST":
        head.append(f"Content-Type: {content_type}")
        head.append(f"Content-Length: {len(body)}")
    return ("\r\n".join(head) + "\r\n\r\n").encode() + body


def main():
    designs = sorted((REPO / "cases").glob("*.json")) + sorted(
        (REPO / "cases" / "reference").glob("*.json"))
    materials = sorted((REPO / "cases" / "material").glob("*.json"))
    (CORPUS / "design").mkdir(parents=True, exist_ok=True)
    (CORPUS / "http").mkdir(parents=True, exist_ok=True)
    for p in designs:
        (CORPUS / "design" / f"seed-{p.stem}.json").write_bytes(p.read_bytes())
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
    for name, data in http.items():
        (CORPUS / "http" / f"seed-{name}.http").write_bytes(data)


if __name__ == "__main__":
    main()
