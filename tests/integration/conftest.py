"""Fixtures: a running daemon per test, stopped (SIGTERM) at the end, which must exit 0."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from avanet_daemon import Daemon  # noqa: E402


@pytest.fixture
def serve(tmp_path):
    """serve(*args) starts a daemon with extra options; all are stopped after the test."""
    started = []

    def start(*args, **kw):
        d = Daemon(tmp_path, *args, **kw).start()
        started.append(d)
        return d

    yield start
    for d in started:
        if d.proc and d.proc.poll() is None:
            rc = d.stop()
            # A clean shutdown, every time (under sanitizers this also catches leaks).
            assert rc == 0, f"avanet serve exited {rc}:\n" + d.log_text()[-4000:]
