"""The command line helps (API.md "Command line"): every way of asking for help prints the
same usage, with every option the man page documents, and exits 0; the version forms exit
0; a usage error is one line on stderr that says where the help is, exit 2, and happens
before anything is created. The man page names this version. A caller's CFLAGS and
CPPFLAGS keep the build working. `make install` lays out a tree whose `avanet serve`, run
away from the source tree, finds its page and its examples."""
import os
import re
import signal
import subprocess
import time
import urllib.request
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
BIN = os.environ.get("AVANET_BIN", str(REPO / "build" / "avanet"))
COMMANDS = ["run", "validate", "material", "serve", "sweep", "version", "help"]


def avanet(*args, cwd=None, binary=BIN):
    return subprocess.run([binary, *map(str, args)], capture_output=True, text=True,
                          timeout=60, cwd=cwd)


def help_options(text):
    """The option flags a help text lists, with their descriptions."""
    opts = {}
    for line in text.splitlines():
        m = re.match(r"  (-[-\w]+)(?:, (-[-\w]+))?(?: [A-Z][\w.]*)?\s{2,}(\S.*)$", line)
        if m:
            opts[m.group(2) or m.group(1)] = m.group(3)
    return opts


def man_options():
    """Per command, the options docs/avanet.1 describes (its .TP entries under .SS)."""
    out, cmd = {}, None
    lines = (REPO / "docs" / "avanet.1").read_text().splitlines()
    for i, line in enumerate(lines):
        m = re.match(r"\.SS avanet (\w+)", line)
        if m:
            cmd = m.group(1)
            out[cmd] = set()
        elif line.startswith(".SH"):
            cmd = None
        elif cmd and line == ".TP":
            flag = re.match(r"\.B[I]? (\\-[\\\w-]+)", lines[i + 1])
            out[cmd].add(flag.group(1).replace("\\-", "-"))
    return out


def test_every_form_of_help_prints_the_same_usage_and_exits_0():
    for cmd in COMMANDS:
        forms = [("help", cmd)] + ([] if cmd == "help" else [(cmd, "--help"), (cmd, "-h")])
        outs = [avanet(*f) for f in forms]
        for f, p in zip(forms, outs):
            assert p.returncode == 0, (f, p.stderr)
            assert p.stdout.startswith(f"usage: avanet {cmd}"), (f, p.stdout)
            assert p.stderr == "", f
        assert len({p.stdout for p in outs}) == 1, cmd


def test_help_describes_every_option_of_the_man_page():
    man = man_options()
    assert set(man) == set(COMMANDS)
    assert {"--listen", "--port", "--db", "--web", "--cases", "--workers", "--queue",
            "--budget-s", "--token-file", "--timeout-s"} <= man["serve"]
    for cmd in COMMANDS:
        opts = help_options(avanet("help", cmd).stdout)
        assert set(opts) - {"--help"} == man[cmd], cmd
        assert all(len(d) > 10 for d in opts.values()), (cmd, opts)


def test_top_level_help_holds_every_command_help():
    p = avanet("--help")
    assert p.returncode == 0 and p.stdout.startswith("usage: avanet COMMAND")
    assert avanet("-h").stdout == p.stdout and avanet("help").stdout == p.stdout
    for cmd in COMMANDS:
        assert avanet("help", cmd).stdout in p.stdout, cmd


def test_version_forms():
    outs = [avanet(*f) for f in (["--version"], ["-V"], ["version"])]
    for p in outs:
        assert p.returncode == 0
        assert re.fullmatch(r"avanet \d+\.\d+\.\d+\n", p.stdout), p.stdout
    assert len({p.stdout for p in outs}) == 1


def test_man_page_names_this_version():
    version = avanet("--version").stdout.strip()
    th = (REPO / "docs" / "avanet.1").read_text().splitlines()[0]
    assert f'"{version}"' in th, (th, version)


def test_callers_cflags_and_cppflags_keep_the_build_working(tmp_path):
    """`make CFLAGS="-O2 -g"` replaces the Makefile's CFLAGS; the include path and feature
    macros must survive it, and a caller's CPPFLAGS must reach the compiler."""
    obj = tmp_path / "src" / "app" / "main.o"
    p = subprocess.run(["make", "--no-print-directory", "-C", REPO, f"BUILD={tmp_path}",
                        "CFLAGS=-O2 -g", "CPPFLAGS=-DAV_CALLER_FLAG=1", str(obj)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    assert obj.is_file()
    assert "-DAV_CALLER_FLAG=1" in p.stdout and "-Iinclude" in p.stdout and "-O2 -g" in p.stdout


def test_usage_errors_are_one_line_with_a_hint_and_exit_2(tmp_path):
    cases = [
        ([], "avanet --help"),
        (["frobnicate"], "avanet --help"),
        (["run"], "avanet help run"),
        (["run", "a.json", "b.json"], "avanet help run"),
        (["run", "a.json", "--frob"], "avanet help run"),
        (["run", "a.json", "-o"], "avanet help run"),
        (["validate"], "avanet help validate"),
        (["validate", "a.json", "b.json"], "avanet help validate"),
        (["material"], "avanet help material"),
        (["version", "extra"], "avanet help version"),
        (["help", "frobnicate"], "avanet help help"),
        (["serve", "--frob", "1"], "avanet help serve"),
        (["serve", "--port"], "avanet help serve"),
        (["serve", "--port", "65536"], "avanet help serve"),
        (["serve", "--workers", "0"], "avanet help serve"),
        (["serve", "--listen", "0.0.0.0.0"], "avanet help serve"),
        (["serve", "--listen", "localhost"], "avanet help serve"),
        (["serve", "--token-file", tmp_path / "no-token"], "avanet help serve"),
    ]
    for args, hint in cases:
        p = avanet(*args, cwd=tmp_path)
        assert p.returncode == 2, (args, p.stderr)
        assert p.stdout == "", args
        lines = p.stderr.splitlines()
        assert len(lines) == 1 and f"'{hint}'" in lines[0], (args, p.stderr)
    # The bad address is refused before the default database is created.
    assert not list(tmp_path.iterdir())


def serve_installed(binary, cwd):
    """Start an installed avanet serve on a free port in cwd; (process, port)."""
    log = cwd / "serve.log"
    with open(log, "w") as err:
        proc = subprocess.Popen([binary, "serve", "--port", "0", "--db", cwd / "t.db"],
                                stdout=subprocess.DEVNULL, stderr=err, cwd=cwd)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        m = re.search(r"listening on http://[^:]+:(\d+)", log.read_text())
        if m:
            return proc, int(m.group(1))
        assert proc.poll() is None, log.read_text()
        time.sleep(0.02)
    proc.kill()
    raise AssertionError("installed avanet serve did not start: " + log.read_text())


def test_make_install_lays_out_a_tree_that_serves_its_page(tmp_path):
    build = os.path.relpath(Path(BIN).parent, REPO)
    stage = tmp_path / "stage"
    # -o: install the binary under test as it is, never rebuild it (a sanitizer build's
    # objects would be remade without its flags)
    p = subprocess.run(["make", "--no-print-directory", "-C", REPO, "install", "-o",
                        f"{build}/avanet", f"BUILD={build}", "PREFIX=/usr/local",
                        f"DESTDIR={stage}"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    root = stage / "usr" / "local"
    binary = root / "bin" / "avanet"
    assert os.access(binary, os.X_OK)
    assert (root / "share" / "man" / "man1" / "avanet.1").read_text() == \
        (REPO / "docs" / "avanet.1").read_text()
    share = root / "share" / "avanet"
    for f in (REPO / "web").rglob("*"):
        if f.is_file():
            assert (share / f.relative_to(REPO)).read_bytes() == f.read_bytes(), f
    assert (share / "cases" / "example.json").is_file()
    assert (share / "cases" / "reference" / "two_span.json").is_file()
    # Run far from the source tree: the page and the examples come from the install.
    away = tmp_path / "elsewhere"
    away.mkdir()
    proc, port = serve_installed(binary, away)
    try:
        base = f"http://127.0.0.1:{port}"
        page = urllib.request.urlopen(base + "/", timeout=10).read()
        assert page == (REPO / "web" / "index.html").read_bytes()
        examples = urllib.request.urlopen(base + "/api/v1/examples", timeout=10).read()
        assert b"example" in examples and b"two_span" in examples
    finally:
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=60) == 0
    p = subprocess.run(["make", "--no-print-directory", "-C", REPO, "uninstall",
                        "PREFIX=/usr/local", f"DESTDIR={stage}"], capture_output=True, text=True)
    assert p.returncode == 0 and not binary.exists() and not share.exists()
