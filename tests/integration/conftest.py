"""Fixtures: a running daemon per test, stopped (SIGTERM) at the end, which must exit 0; a
PostgreSQL server of the tests' own (pg_server.py) for the tests of a shared store."""
import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from avanet_daemon import Daemon  # noqa: E402
from pg_server import PgServer, pg_bin_dir  # noqa: E402


@pytest.fixture(scope="session")
def pg_server():
    """One PostgreSQL server for the session, started on first use and stopped at the end."""
    bin_dir = pg_bin_dir()
    if not bin_dir:
        pytest.skip("PostgreSQL server binaries (initdb, pg_ctl) not found: "
                    "install the Debian package postgresql (scripts/deps.sh)")
    server = PgServer(bin_dir).start()
    yield server
    server.stop()


@pytest.fixture
def pg_url(pg_server):
    """The libpq URI of a fresh database on the session's server."""
    return pg_server.new_database()


@pytest.fixture
def serve(tmp_path, request):
    """serve(*args) starts a daemon with extra options; all are stopped after the test.
    In a module that sets STORE = "postgresql", or with AVANET_TEST_STORE=postgresql in the
    environment, the daemons of a test share a fresh PostgreSQL database instead of a SQLite
    file (unless the test names its db)."""
    started = []
    pg = "postgresql" in (os.environ.get("AVANET_TEST_STORE"), getattr(request.module, "STORE",
                                                                        None))

    def start(*args, **kw):
        if pg and kw.get("db") is None:
            kw["db"] = request.getfixturevalue("pg_url")
        d = Daemon(tmp_path, *args, **kw).start()
        started.append(d)
        return d

    yield start
    for d in started:
        if d.proc and d.proc.poll() is None:
            rc = d.stop()
            # A clean shutdown, every time (under sanitizers this also catches leaks).
            assert rc == 0, f"avanet serve exited {rc}:\n" + d.log_text()[-4000:]
