"""200 keep-alive clients at once (from four loopback addresses, under the per-address
limit) mixing cached results, health, validation and new submissions for a few seconds:
every request is answered, none with a 5xx. With libmicrohttpd's epoll mode some
connections were left with a request unread until the idle timeout closed them."""
import argparse
import sys
from pathlib import Path

from avanet_daemon import DESIGNS, Daemon, load_design

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "load"))
import load  # noqa: E402


def test_200_connections_all_answered(tmp_path):
    d = Daemon(tmp_path, "--workers", "1").start()
    try:
        job = d.submit(load_design("column")).json()["job"]
        assert d.wait(job)["status"] == "done"
        args = argparse.Namespace(port=d.port, job=job, design=str(DESIGNS / "column.json"),
                                  connections=200, seconds=6, sources=4, timeout=10)
        out = load.run(args)
        assert out["failures"] == 0, out["failed"]
        assert out["5xx"] == 0, out["status"]
        assert out["requests"] > 200
        assert d.get("/api/v1/health").status == 200
    finally:
        assert d.stop() == 0
