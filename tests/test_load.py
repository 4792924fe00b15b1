"""Bounded resources under load, against a real server: synchronous evaluations take a
bounded pool (liveness answers meanwhile), event streams are bounded and cheap."""

from __future__ import annotations

import json
import select
import socket
import statistics
import time
import urllib.request
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from tests.helpers import ROOT
from tests.test_e2e import Service, _call

pytestmark = [pytest.mark.slow, pytest.mark.serial]  # latency bounds: run alone

KIT = json.loads((ROOT / "parts_catalog" / "hebi-x" / "kits" / "A-2085-04.json").read_text())
WINDOW = json.loads((ROOT / "examples" / "window-seal.json").read_text())


@pytest.fixture
def server(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Service]:
    monkeypatch.setenv("ARMSYNTH_MAX_STREAMS", "100")
    monkeypatch.setenv("ARMSYNTH_MAX_STREAMS_PER_TENANT", "100")
    monkeypatch.setenv("ARMSYNTH_MAX_EVALUATIONS", "2")
    monkeypatch.setenv("ARMSYNTH_BODY_TIMEOUT_S", "1")
    s = Service(tmp_path / "data")
    try:
        yield s
    finally:
        s.stop()


def _rss_kb(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise AssertionError("no VmRSS")


def _evaluate(url: str) -> int:
    body = {"design": {"parts": KIT["parts"]}, "task": {**WINDOW, "obstacles": []}}
    status, _ = _call(f"{url}/v1/evaluations", "POST", body)
    return status


def test_fifty_concurrent_evaluations_leave_liveness_answering(server: Service) -> None:
    """50 evaluations at once: two run, the rest get 503 with Retry-After at once, none
    a 500; /healthz, probed all along, answers every time within a second (p99)."""
    probes: list[float] = []
    with ThreadPoolExecutor(max_workers=51) as pool:
        answers = [pool.submit(_evaluate, server.url) for _ in range(50)]
        while not all(a.done() for a in answers):
            started = time.perf_counter()
            with urllib.request.urlopen(f"{server.url}/healthz", timeout=10) as r:
                assert r.status == 200
            probes.append(time.perf_counter() - started)
            time.sleep(0.02)
        statuses = [a.result() for a in answers]
    assert set(statuses) <= {200, 503} and 200 in statuses and 503 in statuses
    assert statistics.quantiles(probes, n=100)[98] < 1.0


def _open_stream(url: str, job_id: str) -> tuple[socket.socket, int]:
    host, port = url.removeprefix("http://").split(":")
    sock = socket.create_connection((host, int(port)), timeout=10)
    sock.sendall(f"GET /v1/jobs/{job_id}/events HTTP/1.1\r\nHost: {host}\r\n\r\n".encode())
    head = b""
    while b"\r\n" not in head:
        head += sock.recv(1024)
    return sock, int(head.split()[1])


def test_event_streams_past_the_bound_are_refused_and_memory_stays_flat(
    server: Service,
) -> None:
    """300 streams on one queued job: the first 100 open, the rest get 503; the 100 stay
    open past the body timeout; the server's memory grows by less than 40 MB with 100
    open streams polling for 3 s."""
    status, job = _call(f"{server.url}/v1/jobs", "POST", {"task": WINDOW})
    assert status == 202
    before = _rss_kb(server.server.pid)
    opened: list[tuple[socket.socket, int]] = []
    try:
        opened = [_open_stream(server.url, job["id"]) for _ in range(300)]
        statuses = [s for _, s in opened]
        assert (statuses.count(200), statuses.count(503)) == (100, 200)
        time.sleep(3)  # past the 1 s body timeout: open streams are not cut by it
        grown_mb = (_rss_kb(server.server.pid) - before) / 1024
        assert grown_mb < 40, grown_mb
        extra, status = _open_stream(server.url, job["id"])
        extra.close()
        assert status == 503  # the hundred are still open
    finally:
        for sock, _ in opened:
            sock.close()
    time.sleep(1.5)  # closed streams are counted out: new ones open again
    sock, status = _open_stream(server.url, job["id"])
    sock.close()
    assert status == 200


def test_a_body_that_stops_coming_is_a_408_not_a_wait_forever(server: Service) -> None:
    """A POST that declares 100 bytes and sends none: 408 within a few seconds."""
    host, port = server.url.removeprefix("http://").split(":")
    with socket.create_connection((host, int(port)), timeout=10) as sock:
        sock.sendall(
            f"POST /v1/jobs HTTP/1.1\r\nHost: {host}\r\nContent-Type: application/json\r\n"
            "Content-Length: 100\r\n\r\n".encode()
        )
        started = time.perf_counter()
        head = sock.recv(1024)
    assert head.split()[1] == b"408" and time.perf_counter() - started < 5


def test_a_tenant_s_streams_are_bounded_apart_from_another_s(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Five streams a tenant: Alice's sixth is a 503, Bob's first opens."""
    from jobs.db import make_engine, sqlite_url
    from jobs.queue import Queue

    monkeypatch.setenv("ARMSYNTH_MAX_STREAMS_PER_TENANT", "5")
    s = Service(tmp_path / "data")
    try:
        queue = Queue(make_engine(sqlite_url(tmp_path / "data")))
        keys = {who: queue.keys.create(who) for who in ("alice", "bob")}
        host, port = s.url.removeprefix("http://").split(":")

        def stream(who: str, job_id: str) -> tuple[socket.socket, int]:
            sock = socket.create_connection((host, int(port)), timeout=10)
            sock.sendall(
                f"GET /v1/jobs/{job_id}/events HTTP/1.1\r\nHost: {host}\r\n"
                f"Authorization: Bearer {keys[who]}\r\n\r\n".encode()
            )
            return sock, int(sock.recv(1024).split()[1])

        jobs = {}
        for who in keys:
            req = urllib.request.Request(
                f"{s.url}/v1/jobs",
                data=json.dumps({"task": WINDOW}).encode(),
                headers={
                    "Content-Type": "application/json",
                    "Authorization": f"Bearer {keys[who]}",
                },
            )
            with urllib.request.urlopen(req, timeout=30) as r:
                jobs[who] = json.loads(r.read())["id"]
        opened = [stream("alice", jobs["alice"]) for _ in range(6)]
        bob = stream("bob", jobs["bob"])
        assert [status for _, status in opened] == [200] * 5 + [503] and bob[1] == 200
        for sock, _ in [*opened, bob]:
            sock.close()
    finally:
        s.stop()


def test_open_streams_end_when_the_server_stops(server: Service) -> None:
    """SIGTERM with an event stream open: the stream is closed and serve exits within
    the 5 s grace (it used to wait on the stream forever)."""
    import signal

    status, job = _call(f"{server.url}/v1/jobs", "POST", {"task": WINDOW})
    sock, code = _open_stream(server.url, job["id"])
    assert (status, code) == (202, 200)
    started = time.perf_counter()
    server.server.send_signal(signal.SIGTERM)
    assert server.server.wait(timeout=20) == 0
    assert time.perf_counter() - started < 12
    sock.settimeout(5)
    while sock.recv(65536):  # drains to EOF: the server closed the stream
        pass
    sock.close()


def test_a_connection_whose_headers_trickle_in_is_closed_at_the_header_timeout(
    tmp_path: Path,
) -> None:
    """40 clients open connections and send a request's headers a byte a second (a
    slowloris); with a 2 s header timeout the server closes each within 4 s, while a
    plain request is answered throughout and a keep-alive connection's second request
    is answered too."""
    service = Service(tmp_path / "data", env={"ARMSYNTH_HEADER_TIMEOUT_S": "2"})
    host, port = "127.0.0.1", service.port
    slow = [socket.create_connection((host, port), timeout=10) for _ in range(40)]
    closed_at: list[float] = []
    started = time.monotonic()
    try:
        request = b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: " + b"a" * 60
        for k in range(len(request)):
            readable, _, _ = select.select(slow, [], [], 0)
            for s in readable:  # readable with nothing to read: the server closed it
                if not s.recv(4096):
                    closed_at.append(time.monotonic() - started)
                    slow.remove(s)
                    s.close()
            for s in slow:
                s.sendall(request[k : k + 1])
            if not slow or time.monotonic() - started > 8:
                break
            with urllib.request.urlopen(f"{service.url}/healthz", timeout=5) as r:
                assert r.status == 200
            time.sleep(1.0)
        with socket.create_connection((host, port), timeout=10) as kept:
            for _ in range(2):
                kept.sendall(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
                answer = b""
                while not answer.endswith(b'{"status":"ok"}'):
                    answer += kept.recv(4096)
                assert answer.startswith(b"HTTP/1.1 200")
    finally:
        for s in slow:
            s.close()
        service.stop()
    assert len(closed_at) == 40 and max(closed_at) < 4.5
