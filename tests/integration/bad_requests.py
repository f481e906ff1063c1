"""The table of malformed and hostile requests, data/bad_requests.jsonl (its header says
the fields): each case read and made into the request it stands for. Used by
test_bad_input.py, which sends them to a daemon, and by tests/fuzz/make_seeds.py, which
writes them as seeds of the HTTP fuzz target. Standard library only."""
import copy
import json
import re
from pathlib import Path

from avanet_daemon import REPO, load_design

TABLE = Path(__file__).resolve().parent / "data" / "bad_requests.jsonl"
BASES = {
    "column": load_design("column"),
    "two_span": json.loads((REPO / "cases" / "reference" / "two_span.json").read_text()),
    "material": json.loads((REPO / "cases" / "material" / "example_rve.json").read_text()),
}


def load_table():
    cases = []
    for n, line in enumerate(TABLE.read_text().splitlines(), 1):
        if line.strip() and not line.startswith("#"):
            c = json.loads(line)
            c["line"] = n
            cases.append(c)
    return cases


CASES = load_table()

MACRO = re.compile(rb"@(nest|onest|str|digits|hex|rep)\(([^)]*)\)")


def expand(text):
    """The bytes of a table text with its macros expanded (see the table's header)."""
    def one(m):
        name, arg = m.group(1).decode(), m.group(2)
        if name == "hex":
            return bytes.fromhex(arg.decode())
        if name == "rep":
            n, _, what = arg.partition(b",")
            return what.replace(b"\\,", b",") * int(n)
        n = int(arg)
        return {"nest": b"[" * n + b"]" * n, "onest": b'{"a":' * n + b"1" + b"}" * n,
                "str": b"x" * n, "digits": b"1" * n}[name]
    return MACRO.sub(one, text.encode("utf-8"))


def pointer_parts(ptr):
    return [p.replace("~1", "/").replace("~0", "~") for p in ptr.split("/")[1:]]


def locate(doc, ptr):
    """(container, key) of a JSON Pointer inside doc; list indices become ints."""
    parts = pointer_parts(ptr)
    node = doc
    for p in parts[:-1]:
        node = node[int(p)] if isinstance(node, list) else node[p]
    last = parts[-1]
    return node, int(last) if isinstance(node, list) else last


def body_of(case):
    if "body" in case:
        return expand(case["body"])
    base = case.get("base", "column")
    if base == "none":
        return b""
    doc = copy.deepcopy(BASES[base])
    for ptr, value in case.get("set", {}).items():
        node, key = locate(doc, ptr)
        node[key] = expand(value).decode() if isinstance(value, str) else value
    for ptr in case.get("del", []):
        node, key = locate(doc, ptr)
        del node[key]
    raws = {}
    for i, (ptr, text) in enumerate(case.get("raw", {}).items()):
        mark = f"@@raw{i}@@"
        raws[mark] = expand(text)
        if ptr:
            node, key = locate(doc, ptr)
            node[key] = mark
    out = json.dumps(doc).encode()
    for mark, data in raws.items():
        if f'"{mark}"'.encode() in out:
            out = out.replace(f'"{mark}"'.encode(), data)
        else:
            out += data  # pointer "": after the document
    return out


def request_of(case):
    """(method, target bytes, headers dict, body bytes) of a case; Content-Length is left to
    the sender unless the case sets it."""
    method = case.get("m", "POST")
    target = expand(case.get("p", "/api/v1/validate"))
    body = body_of(case)
    headers = {}
    if body or method == "POST":
        headers["Content-Type"] = "application/json"
    for k, v in case.get("h", {}).items():
        if v is None:
            headers.pop(k, None)
        else:
            headers[k] = v
    return method, target, headers, body
