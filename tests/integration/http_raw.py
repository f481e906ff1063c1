"""A minimal HTTP/1.1 client on a raw socket, for requests http.client will not send: any
method, byte-exact targets and bodies, a declared Content-Length that differs from the
body, bodies sent slowly in pieces. One request per connection (Connection: close)."""
import json
import socket
import time


class RawResponse:
    def __init__(self, status, headers, body):
        self.status = status
        self.headers = headers  # lower-case name -> value
        self.body = body

    def json(self):
        return json.loads(self.body)

    def header(self, name):
        return self.headers.get(name.lower())


def receive(s, read_all=True):
    """What the server sends on socket s until it closes (or its first piece only)."""
    chunks = []
    while True:
        try:
            c = s.recv(65536)
        except ConnectionResetError:
            break
        if not c:
            break
        chunks.append(c)
        if not read_all:
            break
    return b"".join(chunks)


def send(port, method, target, headers=None, body=b"", slow=None, timeout=30):
    """Send one request; headers is a dict (Content-Length is added unless given). slow:
    send the body in pieces of this many bytes, 20 ms apart. Returns a RawResponse, or
    None when the server closed the connection without an answer."""
    h = {"Host": "127.0.0.1", "Connection": "close"}
    h.update(headers or {})
    if body and not any(k.lower() == "content-length" for k in h):
        h["Content-Length"] = str(len(body))
    head = f"{method} ".encode() + (target if isinstance(target, bytes) else target.encode())
    head += b" HTTP/1.1\r\n"
    head += b"".join(f"{k}: {v}\r\n".encode() for k, v in h.items()) + b"\r\n"
    s = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    try:
        try:
            if slow:
                s.sendall(head)
                for i in range(0, len(body), slow):
                    time.sleep(0.02)
                    s.sendall(body[i:i + slow])
            else:
                s.sendall(head + body)
        except (BrokenPipeError, ConnectionResetError):
            pass  # answered and closed before the body was through: read the answer
        data = receive(s)
    finally:
        s.close()
    if not data:
        return None
    top, _, rest = data.partition(b"\r\n\r\n")
    lines = top.decode("latin-1").split("\r\n")
    status = int(lines[0].split(" ")[1])
    hdrs = {}
    for line in lines[1:]:
        k, _, v = line.partition(":")
        hdrs[k.strip().lower()] = v.strip()
    n = hdrs.get("content-length")
    return RawResponse(status, hdrs, rest[:int(n)] if n is not None else rest)
