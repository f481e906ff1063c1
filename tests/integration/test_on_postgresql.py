"""The service's job tests again with the daemons on PostgreSQL (docs/storage.md): the same
API over the other store. The tests that read the SQLite file itself stay SQLite's; the
whole suite runs on PostgreSQL with AVANET_TEST_STORE=postgresql (conftest.py)."""
from test_crash_safety import *  # noqa: F401,F403
from test_errors import *  # noqa: F401,F403
from test_jobs import *  # noqa: F401,F403
from test_restart import test_kill_9_while_jobs_run_then_restart  # noqa: F401

STORE = "postgresql"
