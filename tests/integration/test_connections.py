"""Connection limits of the transport: the idle timeout (--timeout-s) and the total of 256
connections at once (libmicrohttpd queues the ones past it in the listen backlog)."""
import socket
import time

HEALTH = b"GET /api/v1/health HTTP/1.1\r\nHost: x\r\n\r\n"
TOTAL = 256  # cmd_serve.c conn_limit
PER_ADDRESS = 64  # cmd_serve.c per_ip_limit


def read_or_closed(s):
    """What s receives next: bytes, b"" when closed (or reset), None on the socket timeout."""
    try:
        return s.recv(4096)
    except ConnectionResetError:
        return b""
    except socket.timeout:
        return None


def test_idle_connection_is_closed_after_the_timeout(serve):
    d = serve("--timeout-s", "2")
    # Silent from the start, and idle after one answer on a keep-alive connection.
    for first in (b"", HEALTH):
        s = socket.create_connection(("127.0.0.1", d.port), timeout=30)
        try:
            if first:
                s.sendall(first)
                assert s.recv(4096).startswith(b"HTTP/1.1 200")
            t0 = time.monotonic()
            assert read_or_closed(s) == b""
            waited = time.monotonic() - t0
        finally:
            s.close()
        # Generous on the late side (a loaded machine, sanitizers); never before the timeout.
        assert 1.5 < waited < 12, (first, waited)


def test_a_connection_with_traffic_is_kept_open(serve):
    d = serve("--timeout-s", "2")
    s = socket.create_connection(("127.0.0.1", d.port), timeout=30)
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 5:  # well past the timeout, a request every 0.5 s
            s.sendall(HEALTH)
            assert s.recv(4096).startswith(b"HTTP/1.1 200")
            time.sleep(0.5)
    finally:
        s.close()


def test_connections_past_the_total_limit_wait_for_a_free_one(serve):
    d = serve()
    # From eight loopback addresses, each well under the per-address limit.
    sources = [f"127.0.0.{i}" for i in range(2, 10)]
    assert TOTAL // len(sources) < PER_ADDRESS

    def connect(src):
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.settimeout(30)
        s.bind((src, 0))
        s.connect(("127.0.0.1", d.port))
        return s

    held = [connect(sources[i % len(sources)]) for i in range(TOTAL)]
    extra = None
    try:
        # The pool's threads accept in parallel: only a connection that has been answered is
        # surely counted, so each held one is answered once (and kept alive) first.
        for s in held:
            s.sendall(HEALTH)
        for s in held:
            assert s.recv(4096).startswith(b"HTTP/1.1 200")
        extra = connect("127.0.0.10")  # the kernel completes the handshake: the backlog
        extra.sendall(HEALTH)
        extra.settimeout(1.0)
        assert read_or_closed(extra) is None  # neither answered nor closed: waiting
        held.pop().close()
        extra.settimeout(30)
        answer = read_or_closed(extra)
        assert answer and answer.startswith(b"HTTP/1.1 200"), answer
    finally:
        for s in held:
            s.close()
        if extra:
            extra.close()
