"""``python -m bench.service``: the service under load, on a real server on loopback.

Liveness while 50 synchronous evaluations arrive at once (p50/p99 of /healthz probes,
the answers' statuses), the server's memory with 100 open event streams, and the queue's
latency (submit to running) with one idle worker, as a Markdown table.
"""

from __future__ import annotations

import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from bench.postgres import free_port

ROOT = Path(__file__).resolve().parent.parent
KIT = json.loads((ROOT / "parts_catalog" / "hebi-x" / "kits" / "A-2085-04.json").read_text())
WINDOW = json.loads((ROOT / "examples" / "window-seal.json").read_text())
ARC = json.loads((ROOT / "examples" / "arc-1dof.json").read_text())


def call(url: str, method: str = "GET", body: Any = None) -> tuple[int, Any]:
    """One JSON request: (status, the decoded answer, or None for an error)."""
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(
        url, data=data, method=method, headers={"Content-Type": "application/json"}
    )
    try:
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as err:
        return err.code, None


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def start_server(
    data: Path, workers: int, database_url: str | None = None, env: dict[str, str] | None = None
) -> tuple[subprocess.Popen[bytes], str]:
    """``armsynth serve`` on a free loopback port (the request rate unlimited: the
    benchmarks send bursts on purpose), once /readyz answers; the process and its URL."""
    port = free_port()
    limits = {"ARMSYNTH_RATE_PER_S": "100000", "ARMSYNTH_RATE_BURST": "100000"}
    database = [] if database_url is None else ["--database-url", database_url]
    server = subprocess.Popen(
        [sys.executable, "-m", "service.cli", "serve", "--port", str(port), "--workers",
         str(workers), "--data-dir", str(data), *database],
        cwd=ROOT, env={**os.environ, **limits, **(env or {})},
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    url = f"http://127.0.0.1:{port}"
    for _ in range(300):
        try:
            if call(f"{url}/readyz")[0] == 200:
                return server, url
        except (urllib.error.URLError, ConnectionError):
            pass
        time.sleep(0.2)
    server.kill()
    raise RuntimeError("the server did not start")


def liveness(url: str) -> dict[str, Any]:
    body = {"design": {"parts": KIT["parts"]}, "task": {**WINDOW, "obstacles": []}}
    probes: list[float] = []
    with ThreadPoolExecutor(max_workers=50) as pool:
        answers = [pool.submit(call, f"{url}/v1/evaluations", "POST", body) for _ in range(50)]
        while not all(a.done() for a in answers):
            started = time.perf_counter()
            call(f"{url}/healthz")
            probes.append(time.perf_counter() - started)
            time.sleep(0.02)
    statuses = [a.result()[0] for a in answers]
    q = statistics.quantiles(probes, n=100)
    return {
        "probes": len(probes),
        "p50_ms": 1e3 * statistics.median(probes),
        "p99_ms": 1e3 * q[98],
        "evaluated": statuses.count(200),
        "busy_503": statuses.count(503),
        "server_errors": sum(1 for s in statuses if s >= 500 and s != 503),
    }


def streams(url: str, pid: int, count: int = 100) -> dict[str, Any]:
    _, job = call(f"{url}/v1/jobs", "POST", {"task": WINDOW})
    host, port = url.removeprefix("http://").split(":")
    before = _rss_mb(pid)
    sockets = []
    for _ in range(count):
        sock = socket.create_connection((host, int(port)), timeout=10)
        sock.sendall(f"GET /v1/jobs/{job['id']}/events HTTP/1.1\r\nHost: {host}\r\n\r\n".encode())
        sock.recv(1024)
        sockets.append(sock)
    time.sleep(5)
    after = _rss_mb(pid)
    for sock in sockets:
        sock.close()
    call(f"{url}/v1/jobs/{job['id']}/cancel", "POST")  # frees the worker for what follows
    time.sleep(2)
    return {"streams": count, "rss_before_mb": before, "rss_after_mb": after}


def latency(url: str, runs: int = 5) -> dict[str, Any]:
    waits = []
    for _ in range(runs):
        _, job = call(f"{url}/v1/jobs", "POST", {"task": ARC})
        started = time.perf_counter()
        while True:
            _, now = call(f"{url}/v1/jobs/{job['id']}")
            if now["status"] != "queued":
                break
            time.sleep(0.01)
        waits.append(time.perf_counter() - started)
        while call(f"{url}/v1/jobs/{job['id']}")[1]["status"] == "running":
            time.sleep(0.05)
    return {"median_ms": 1e3 * statistics.median(waits), "max_ms": 1e3 * max(waits)}


def service_benchmark() -> dict[str, Any]:
    """Liveness under 50 concurrent evaluations, memory with 100 open event streams and
    the queue's latency, on a real server; ``text``: the table."""
    with tempfile.TemporaryDirectory() as tmp:
        server, url = start_server(Path(tmp) / "data", workers=1)
        try:
            live = liveness(url)
            held = streams(url, server.pid)
            queue = latency(url)
        finally:
            server.terminate()
            server.wait(timeout=60)
    lines = [
        "| figure | value |",
        "|---|---|",
        f"| /healthz probes during 50 concurrent evaluations | {live['probes']} |",
        f"| /healthz p50 / p99 | {live['p50_ms']:.1f} / {live['p99_ms']:.1f} ms |",
        f"| evaluations answered 200 / 503 busy / other 5xx | {live['evaluated']} / "
        f"{live['busy_503']} / {live['server_errors']} |",
        f"| server memory, then with {held['streams']} open event streams (5 s) | "
        f"{held['rss_before_mb']:.0f} MB → {held['rss_after_mb']:.0f} MB |",
        f"| queue latency, submit to running, one idle worker (median, max of 5) | "
        f"{queue['median_ms']:.0f} / {queue['max_ms']:.0f} ms |",
    ]
    return {"liveness": live, "streams": held, "latency": queue, "text": "\n".join(lines)}


def main() -> int:
    print(service_benchmark()["text"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
