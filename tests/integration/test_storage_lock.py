"""A SQLite file serves one daemon (API.md "Additions, second round", Storage): a second
`avanet serve` on the same file refuses to start, exit 4, with a message that says why, and
the first keeps its jobs; once the first has stopped the file can be served again. Daemons
on different files run side by side, each saying "storage": "sqlite" and its identity."""
import subprocess

from avanet_daemon import BIN, Daemon, load_design

EXIT_DB_IN_USE = 4


def test_second_daemon_on_one_sqlite_file_refuses(serve, tmp_path):
    first = serve()
    r = first.submit(load_design())
    assert r.status in (200, 202), r.body
    job = r.json()["job"]
    p = subprocess.run([BIN, "serve", "--port", "0", "--db", str(first.db)], capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == EXIT_DB_IN_USE, p.stderr
    assert "in use by another avanet serve" in p.stderr
    assert str(first.db) in p.stderr
    assert first.wait(job)["status"] == "done"
    assert first.stop() == 0
    again = serve(db=first.db)
    assert again.job(job)["status"] == "done"


def test_other_files_serve_side_by_side(serve, tmp_path):
    a = serve()
    b = Daemon(tmp_path, db=tmp_path / "other.db").start()
    try:
        ha, hb = a.get("/api/v1/health").json(), b.get("/api/v1/health").json()
        assert ha["storage"] == hb["storage"] == "sqlite"
        assert ha["daemon"] != hb["daemon"]
        assert f'avanet_storage_info{{storage="sqlite",daemon="{ha["daemon"]}"}} 1' in \
            a.get("/metrics").body.decode()
    finally:
        assert b.stop() == 0
