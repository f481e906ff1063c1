#!/usr/bin/env python3
"""Throughput of the job queue through one and two daemons sharing one PostgreSQL database,
against one daemon on SQLite, and the claim latency (docs/storage.md, "Figures").

Usage: bench/cluster.py BUILD/avanet [--jobs N]. Starts a PostgreSQL server of its own
(tests/integration/pg_server.py), sends N small new designs (the column with N densities)
round robin to the daemons, each with one worker, and reports jobs per second from the first
submission to the last job done. Claim latency: with every daemon idle, the time from one
submission's answer until the job is seen running or done (polled every 1 ms), median of 20.
"""
import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "integration"))

import avanet_daemon  # noqa: E402
from avanet_daemon import Daemon, load_design, variant  # noqa: E402
from pg_server import PgServer, pg_bin_dir  # noqa: E402


def throughput(daemons, designs):
    t0 = time.monotonic()
    jobs = [(daemons[i % len(daemons)], daemons[i % len(daemons)].submit(d).json()["job"])
            for i, d in enumerate(designs)]
    for d, job in jobs:
        d.wait(job)
    return len(designs) / (time.monotonic() - t0)


def claim_latency(daemon, base, n=20):
    out = []
    for i in range(n):
        job = daemon.submit(variant(base, density=300 + i)).json()["job"]
        t0 = time.monotonic()
        while daemon.job(job)["status"] == "queued":
            time.sleep(0.001)
        out.append(time.monotonic() - t0)
        daemon.wait(job)
    return statistics.median(out)


def run(label, dbs, tmp, base, n):
    daemons = [Daemon(tmp, "--workers", "1", "--rate-per-min", "100000", "--queue", "100000",
                      db=db).start() for db in dbs]
    try:
        designs = [variant(base, density=150 + i / 10) for i in range(n)]
        rate = throughput(daemons, designs)
        lat = claim_latency(daemons[0], base)
        print(f"| {label} | {len(daemons)} | {n} | {rate:.1f} | {lat * 1000:.1f} |")
    finally:
        for d in daemons:
            d.stop()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bin")
    ap.add_argument("--jobs", type=int, default=200)
    a = ap.parse_args()
    avanet_daemon.BIN = a.bin
    if not pg_bin_dir():
        sys.exit("bench/cluster.py: PostgreSQL is not installed (scripts/deps.sh)")
    base = load_design()
    pg = PgServer(pg_bin_dir()).start()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            print("| store | daemons | jobs | jobs/s | claim latency, ms |")
            print("|---|---|---|---|---|")
            run("sqlite", [Path(tmp) / "bench.db"], tmp, base, a.jobs)
            run("postgresql", [pg.new_database()], tmp, base, a.jobs)
            url = pg.new_database()
            run("postgresql", [url, url], tmp, base, a.jobs)
    finally:
        pg.stop()


if __name__ == "__main__":
    main()
