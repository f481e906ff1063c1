"""The README's quick start, run as written: its shell blocks (```sh) go through bash -eu in
a directory that looks like the source tree (cases/ and build/avanet), against a daemon on
a free loopback port instead of `make run`'s 127.0.0.1:8080. What the prose says of their
outcome is checked: result.json is ok, the HTTP result is the CLI's but for measured times,
tables.csv holds the wire, fixed-point and pole tables, and the second job ends cancelled."""
import json
import re
import subprocess
from pathlib import Path

from avanet_daemon import BIN, REPO, without_wall_time

README = REPO / "README.md"
MAKE_RUN_ADDRESS = "127.0.0.1:8080"


def quick_start_blocks():
    """The ```sh blocks of the README's "Quick start" section, in order."""
    text = README.read_text()
    section = re.search(r"^## Quick start\n(.*?)^## ", text, re.S | re.M).group(1)
    return re.findall(r"^```sh\n(.*?)^```$", section, re.S | re.M)


def test_the_readme_is_short_and_its_address_is_make_runs():
    assert len(README.read_text().splitlines()) <= 200
    run = re.search(r"^run:.*?\n((?:\t.*\n)+)", (REPO / "Makefile").read_text(), re.M).group(1)
    host, port = MAKE_RUN_ADDRESS.split(":")
    assert f"--listen {host} --port {port}" in run
    blocks = quick_start_blocks()
    assert len(blocks) >= 3 and MAKE_RUN_ADDRESS in blocks[1] and "curl" not in blocks[0]


def test_quick_start_runs_as_written(serve, tmp_path):
    d = serve("--workers", "1", web=REPO / "web")
    tree = tmp_path / "tree"
    (tree / "build").mkdir(parents=True)
    (tree / "cases").symlink_to(REPO / "cases")
    (tree / "build" / "avanet").symlink_to(BIN)
    script = "\n".join(quick_start_blocks()).replace(MAKE_RUN_ADDRESS, f"127.0.0.1:{d.port}")
    p = subprocess.run(["bash", "-euo", "pipefail", "-c", script], cwd=tree,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr

    cli = json.loads((tree / "result.json").read_text())
    assert cli["status"] == "ok"
    assert '"structure_force_n"' in p.stdout
    http = json.loads((tree / "result-http.json").read_text())
    assert without_wall_time(http) == without_wall_time(cli)
    csv = (tree / "tables.csv").read_text()
    sections = re.findall(r"^# (\w+)\n([^\n]*)", csv, re.M)
    assert [name for name, _ in sections] == ["wires", "fixed_points", "poles"]
    assert sections[0][1].startswith("index,a,b,kind,tension_n")
    assert csv.count("\n") > len(cli["net"]["wires"])

    jobs = [int(n) for n in re.findall(r"^job (\d+)$", p.stdout, re.M)]
    assert len(jobs) == 1
    cancel = json.loads(p.stdout.strip().splitlines()[-1])
    assert cancel["job"] == jobs[0] + 1
    assert d.wait(cancel["job"])["status"] == "cancelled"
