"""Start the real `avanet serve` on a free port with a temporary database, and talk to it.

Standard library only. The binary comes from $AVANET_BIN (tests/run.sh sets it) or
build/avanet. The daemon's stderr (start line and access log) goes to a file so that a full
pipe can never block it.
"""
import copy
import http.client
import itertools
import json
import os
import re
import signal
import subprocess
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
BIN = os.environ.get("AVANET_BIN", str(REPO / "build" / "avanet"))
DESIGNS = REPO / "tests" / "data" / "designs"

_log_numbers = itertools.count(1)

# Generous safety limits on waiting, not measurements.
START_WAIT_S = 20
JOB_WAIT_S = 300


def load_design(name="column"):
    return json.loads((DESIGNS / f"{name}.json").read_text())


def variant(design, density=None, duration_s=None, name=None):
    """A copy of design with the first layer's density and/or the duration changed."""
    d = copy.deepcopy(design)
    if density is not None:
        d["snowpack"]["layers"][0]["density_kg_m3"] = density
    if duration_s is not None:
        d["simulation"]["duration_s"] = duration_s
    if name is not None:
        d["name"] = name
    return d


def long_design(name="long two spans"):
    """The two-span net at the standard preset over 2 000 times its duration (8 000 h, within
    the one-year limit): minutes of solving, so a test surely sees it running and cancels,
    signals or kills it long before it would end."""
    net = load_design("two_span")
    d = variant(net, duration_s=net["simulation"]["duration_s"] * 2000, name=name)
    d["simulation"]["accuracy"] = "standard"
    return d


def reordered(value):
    """The same JSON value with every object's keys in reverse order."""
    if isinstance(value, dict):
        return {k: reordered(value[k]) for k in reversed(list(value))}
    if isinstance(value, list):
        return [reordered(v) for v in value]
    return value


class Response:
    def __init__(self, status, headers, body):
        self.status = status
        self.headers = headers
        self.body = body

    def json(self):
        return json.loads(self.body)

    def header(self, name):
        for k, v in self.headers:
            if k.lower() == name.lower():
                return v
        return None


class Daemon:
    def __init__(self, tmp_path, *args, db=None, web=None, cases=None):
        self.tmp = Path(tmp_path)
        # A file, or a PostgreSQL URI (kept as text).
        self.db = db if isinstance(db, str) and "://" in db else (
            Path(db) if db else self.tmp / "avanet.db")
        self.web = web
        self.cases = cases if cases is not None else REPO / "cases"
        self.args = list(args)
        self.proc = None
        self.port = None
        self.log_path = None
        self.starts = 0

    # -- life cycle ------------------------------------------------------------------
    def start(self):
        self.starts += 1
        self.log_path = self.tmp / f"serve-{next(_log_numbers)}.log"
        cmd = [BIN, "serve", "--listen", "127.0.0.1", "--port", "0", "--db", str(self.db),
               "--cases", str(self.cases)]
        cmd += ["--web", str(self.web) if self.web else str(self.tmp / "no-web")]
        cmd += self.args
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=self.log,
                                     cwd=str(REPO))
        deadline = time.monotonic() + START_WAIT_S
        while time.monotonic() < deadline:
            m = re.search(r"listening on http://[^:]+:(\d+)", self.log_path.read_text())
            if m:
                self.port = int(m.group(1))
                return self
            if self.proc.poll() is not None:
                raise RuntimeError(f"avanet serve exited {self.proc.returncode}:\n"
                                   + self.log_path.read_text())
            time.sleep(0.02)
        raise RuntimeError("avanet serve did not start:\n" + self.log_path.read_text())

    def stop(self, sig=signal.SIGTERM, wait_s=60):
        """Send sig and wait; returns the exit code."""
        if not self.proc or self.proc.poll() is not None:
            return self.proc.returncode if self.proc else None
        self.proc.send_signal(sig)
        try:
            return self.proc.wait(timeout=wait_s)
        except subprocess.TimeoutExpired:
            self.proc.kill()  # never leave a daemon behind
            self.proc.wait()
            raise
        finally:
            self.log.close()

    def kill(self):
        self.proc.kill()
        self.proc.wait()
        self.log.close()

    def log_text(self):
        return self.log_path.read_text()

    # -- HTTP --------------------------------------------------------------------------
    def request(self, method, path, body=None, headers=None, timeout=30):
        h = dict(headers or {})
        if isinstance(body, (dict, list)):
            body = json.dumps(body).encode()
            h.setdefault("Content-Type", "application/json")
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=timeout)
        try:
            conn.request(method, path, body=body, headers=h)
            r = conn.getresponse()
            return Response(r.status, r.getheaders(), r.read())
        finally:
            conn.close()

    def get(self, path, **kw):
        return self.request("GET", path, **kw)

    def post(self, path, body, **kw):
        return self.request("POST", path, body=body, **kw)

    def submit(self, design, **kw):
        return self.post("/api/v1/designs", design, **kw)

    def job(self, job_id):
        r = self.get(f"/api/v1/jobs/{job_id}")
        assert r.status == 200, r.body
        return r.json()

    def wait(self, job_id, states=("done", "failed", "cancelled"), wait_s=JOB_WAIT_S):
        """Poll a job until its status is one of states; returns the job object."""
        deadline = time.monotonic() + wait_s
        while True:
            j = self.job(job_id)
            if j["status"] in states:
                return j
            if time.monotonic() > deadline:
                raise AssertionError(f"job {job_id} still {j['status']} after {wait_s} s")
            time.sleep(0.05)

    def metric(self, name):
        """Value of one sample of /metrics, e.g. 'avanet_solve_seconds_count'."""
        text = self.get("/metrics").body.decode()
        for line in text.splitlines():
            if line.startswith(name + " "):
                return float(line.split()[-1])
        raise KeyError(name)


def cli_run(design, tmp_path):
    """`avanet run` on design: (exit code, result object or None)."""
    path = Path(tmp_path) / f"cli-{time.monotonic_ns()}.json"
    path.write_text(json.dumps(design))
    p = subprocess.run([BIN, "run", str(path), "--quiet"], capture_output=True, timeout=JOB_WAIT_S)
    return p.returncode, (json.loads(p.stdout) if p.stdout.strip() else None)


def without_wall_time(result):
    """A result without the fields that are measured times (numerics.wall_s, the error
    estimate's companion_s and the time spent in each effect), the only ones that differ
    between two runs of one design."""
    r = copy.deepcopy(result)
    r.get("numerics", {}).pop("wall_s", None)
    (r.get("numerics", {}).get("error_estimate") or {}).pop("companion_s", None)
    for effect in r.get("effects", []):
        effect.pop("time_s", None)
    return r


def assert_error(resp, status, code=None):
    """resp is an API error of the documented shape."""
    assert resp.status == status, (resp.status, resp.body)
    body = resp.json()
    err = body["error"]
    assert set(err) >= {"code", "message", "path"}, body
    assert isinstance(err["message"], str) and err["message"], body
    assert err["path"] == "" or err["path"].startswith("/"), body
    if code:
        assert err["code"] == code, body
    return err
