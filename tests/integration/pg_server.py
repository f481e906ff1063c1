"""A real PostgreSQL server of the tests' own, in a temporary directory (STACK.md, "PostgreSQL
in tests"): initdb, pg_ctl start on a loopback port and a Unix socket in that directory,
one fresh database per test, pg_ctl stop at the end. The server refuses to run as root, so
as root it runs as the `postgres` user the Debian package creates (or `avanet-pg`, created
here when that is absent); otherwise as the calling user."""
import glob
import os
import pwd
import shutil
import socket
import subprocess
import tempfile
from pathlib import Path


def pg_bin_dir():
    """The directory of initdb and pg_ctl, or None when PostgreSQL is not installed."""
    for d in sorted(glob.glob("/usr/lib/postgresql/*/bin"), reverse=True):
        if os.access(os.path.join(d, "initdb"), os.X_OK):
            return d
    found = shutil.which("initdb")
    return os.path.dirname(found) if found else None


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _server_user():
    """(user, uid, gid) to run the server as: None when not root."""
    if os.geteuid() != 0:
        return None
    for name in ("postgres", "avanet-pg"):
        try:
            pw = pwd.getpwnam(name)
            return name, pw.pw_uid, pw.pw_gid
        except KeyError:
            pass
    subprocess.run(["useradd", "--system", "--no-create-home", "avanet-pg"], check=True)
    pw = pwd.getpwnam("avanet-pg")
    return "avanet-pg", pw.pw_uid, pw.pw_gid


class PgServer:
    def __init__(self, bin_dir):
        self.bin = Path(bin_dir)
        self.dir = Path(tempfile.mkdtemp(prefix="avanet-pg-"))
        self.data = self.dir / "data"
        self.port = _free_port()
        self.user = _server_user()
        self.databases = 0
        if self.user:
            os.chown(self.dir, self.user[1], self.user[2])

    def _run(self, *cmd):
        """Run a PostgreSQL program as the server's user; raises with its output on failure."""
        def drop():
            os.setgid(self.user[2])
            os.setuid(self.user[1])
        p = subprocess.run([str(self.bin / cmd[0]), *cmd[1:]], capture_output=True, text=True,
                           cwd=str(self.dir), preexec_fn=drop if self.user else None, timeout=120)
        if p.returncode != 0:
            raise RuntimeError(f"{cmd[0]} exited {p.returncode}:\n{p.stdout}\n{p.stderr}")
        return p.stdout

    def start(self):
        self._run("initdb", "-D", str(self.data), "-A", "trust", "-U", "postgres", "-E", "UTF8")
        opts = f"-p {self.port} -k {self.dir} -h 127.0.0.1 -c fsync=off"
        self._run("pg_ctl", "-D", str(self.data), "-o", opts, "-l", str(self.dir / "server.log"),
                  "-w", "start")
        return self

    def restart(self):
        """Stop and start the server: every connection to it is cut."""
        self._run("pg_ctl", "-D", str(self.data), "-l", str(self.dir / "server.log"), "-m",
                  "fast", "-w", "restart")

    def new_database(self):
        """A fresh, empty database; its libpq URI."""
        self.databases += 1
        name = f"avanet{self.databases}"
        self._run("createdb", "-h", "127.0.0.1", "-p", str(self.port), "-U", "postgres", name)
        return f"postgresql://postgres@127.0.0.1:{self.port}/{name}"

    def stop(self):
        try:
            self._run("pg_ctl", "-D", str(self.data), "-m", "fast", "-w", "stop")
        finally:
            shutil.rmtree(self.dir, ignore_errors=True)
