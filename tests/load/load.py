"""Load on a running avanet serve: N keep-alive connections for a fixed time, mixing reads
of a cached result, health checks, validations and new submissions.

Usage: python3 tests/load/load.py PORT JOB_ID DESIGN.json [--connections 200]
       [--seconds 60] [--sources 4] [--timeout 10]
The connections come from --sources loopback addresses (127.0.0.1, .2, ...): the daemon
allows 64 connections per client address, so 200 from one address would be refused in
part. Prints one JSON object: requests, throughput, p50/p99 per kind and overall, status
counts, failures (no answer, or none within --timeout). Standard library only.
"""
import argparse
import asyncio
import json
import random
import time

MIX = [("result", 40), ("health", 30), ("validate", 25), ("submit", 5)]


def percentile(xs, q):
    if not xs:
        return None
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))]


class Stats:
    def __init__(self):
        self.lat = {k: [] for k, _ in MIX}
        self.status = {}
        self.failures = 0
        self.failed = []
        self.counter = 0


def request_bytes(kind, job, design, n):
    if kind == "result":
        return f"GET /api/v1/jobs/{job}/result HTTP/1.1\r\nHost: x\r\n\r\n".encode()
    if kind == "health":
        return b"GET /api/v1/health HTTP/1.1\r\nHost: x\r\n\r\n"
    d = dict(design)
    path = "/api/v1/validate"
    if kind == "submit":  # a name of its own gives a key of its own: a new job
        d = json.loads(json.dumps(design))
        d["name"] = f"load {n}"
        path = "/api/v1/designs"
    body = json.dumps(d).encode()
    return (f"POST {path} HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
            f"Content-Length: {len(body)}\r\n\r\n").encode() + body


async def read_response(reader):
    head = await reader.readuntil(b"\r\n\r\n")
    status = int(head.split(b" ", 2)[1])
    length = 0
    for line in head.split(b"\r\n")[1:]:
        k, _, v = line.partition(b":")
        if k.strip().lower() == b"content-length":
            length = int(v)
    await reader.readexactly(length)
    return status


async def client(i, args, design, stats, stop_at):
    rng = random.Random(i)
    kinds = [k for k, w in MIX for _ in range(w)]
    src = f"127.0.0.{1 + i % args.sources}"
    reader = writer = None
    kind, t0 = "connect", time.perf_counter()
    while time.monotonic() < stop_at:
        try:
            if writer is None:
                reader, writer = await asyncio.open_connection(
                    "127.0.0.1", args.port, local_addr=(src, 0))
            kind = rng.choice(kinds)
            t0 = time.perf_counter()
            stats.counter += 1
            data = request_bytes(kind, args.job, design, f"{i}-{stats.counter}")
            t0 = time.perf_counter()
            writer.write(data)
            await writer.drain()
            status = await asyncio.wait_for(read_response(reader), args.timeout)
            stats.lat[kind].append(time.perf_counter() - t0)
            stats.status[status] = stats.status.get(status, 0) + 1
        except (OSError, asyncio.IncompleteReadError, asyncio.TimeoutError, ValueError) as e:
            stats.failures += 1
            stats.failed.append((kind if writer else "connect", round(time.perf_counter() - t0, 3),
                                 f"{type(e).__name__}: {e}"[:80]))
            if writer is not None:
                writer.close()
            reader = writer = None
            await asyncio.sleep(0.01)
    if writer is not None:
        writer.close()


async def main_async(args):
    design = json.loads(open(args.design).read())
    stats = Stats()
    t0 = time.monotonic()
    stop_at = t0 + args.seconds
    await asyncio.gather(*(client(i, args, design, stats, stop_at)
                           for i in range(args.connections)))
    wall = time.monotonic() - t0
    allx = [x for v in stats.lat.values() for x in v]
    ms = lambda x: None if x is None else round(1e3 * x, 2)  # noqa: E731
    return {
        "connections": args.connections, "seconds": round(wall, 1), "requests": len(allx),
        "throughput_rps": round(len(allx) / wall, 1),
        "p50_ms": ms(percentile(allx, 0.5)), "p99_ms": ms(percentile(allx, 0.99)),
        "by_kind": {k: {"n": len(v), "p50_ms": ms(percentile(v, 0.5)),
                        "p99_ms": ms(percentile(v, 0.99))} for k, v in stats.lat.items()},
        "status": {str(k): v for k, v in sorted(stats.status.items())},
        "5xx": sum(v for k, v in stats.status.items() if k >= 500),
        "failures": stats.failures, "failed": stats.failed[:20],
    }


def main():
    p = argparse.ArgumentParser()
    p.add_argument("port", type=int)
    p.add_argument("job", type=int)
    p.add_argument("design")
    p.add_argument("--connections", type=int, default=200)
    p.add_argument("--seconds", type=float, default=60)
    p.add_argument("--sources", type=int, default=4)
    p.add_argument("--timeout", type=float, default=10, help="longest wait for one answer, s")
    args = p.parse_args()
    print(json.dumps(run(args), indent=1))


def run(args):
    """The figures of one load run (args as from the command line)."""
    return asyncio.run(main_async(args))


if __name__ == "__main__":
    main()
