"""Liveness under a slow database: a real server, its database locked by another client."""

from __future__ import annotations

import base64
import json
import sqlite3
import struct
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from jobs.db import make_engine
from jobs.keys import KeyStore
from tests.helpers import ROOT
from tests.test_e2e import Service

pytestmark = [pytest.mark.slow, pytest.mark.serial]  # latency bounds: run alone


def test_healthz_answers_at_once_while_every_worker_thread_waits_on_the_database(
    tmp_path: Path,
) -> None:
    """The database write-locked and 64 clients asking /readyz (each waits 0.5 s on the
    lock, in the server's worker threads, 40 of them): /healthz still answers within
    0.25 s every time, 20 times in 4 s."""
    service = Service(tmp_path / "data")
    database = sqlite3.connect(service.data_dir / "armsynth.db", isolation_level=None)
    stop = threading.Event()

    def ask_ready() -> None:
        while not stop.is_set():
            try:
                with urllib.request.urlopen(f"{service.url}/readyz", timeout=10):
                    pass
            except (urllib.error.URLError, ConnectionError, TimeoutError):
                pass

    clients = [threading.Thread(target=ask_ready, daemon=True) for _ in range(64)]
    waits: list[float] = []
    try:
        database.execute("BEGIN IMMEDIATE")  # the write lock /readyz needs
        for c in clients:
            c.start()
        time.sleep(1.0)  # the worker threads are all waiting by now
        for _ in range(20):
            started = time.perf_counter()
            with urllib.request.urlopen(f"{service.url}/healthz", timeout=10) as r:
                assert r.status == 200
            waits.append(time.perf_counter() - started)
            time.sleep(0.2)
    finally:
        stop.set()
        database.execute("ROLLBACK")
        database.close()
        for c in clients:
            c.join(timeout=15)
        service.stop()
    assert max(waits) < 0.25


def _mesh_task(megabytes: float) -> bytes:
    """A job body of about ``megabytes`` MB: the weld seam with binary STL obstacles."""
    triangles = int(megabytes * 1e6 / 2 / 67)  # 50 bytes a triangle, base64: 4/3
    records = np.zeros(triangles, dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    records["v"] = np.random.default_rng(0).random((triangles, 3, 3))
    stl = bytes(80) + struct.pack("<I", triangles) + records.tobytes()
    task = json.loads((ROOT / "examples" / "weld-seam.json").read_text())
    mesh = {"stl_base64": base64.b64encode(stl).decode()}
    task["obstacles"] = [
        *task.get("obstacles", []),
        *({"name": f"m{k}", "mesh": mesh} for k in range(2)),
    ]
    return json.dumps({"task": task}).encode()


def _liveness_under_flood(
    service: Service, body: bytes, headers: dict[str, str], clients: int
) -> tuple[list[int], list[float]]:
    """``clients`` threads post ``body`` to /v1/jobs over and over while /healthz is asked
    30 times, 0.1 s apart: the posts' statuses (0: the connection failed) and the
    probes' waits (s). Stops the service."""
    statuses: list[int] = []
    stop = threading.Event()

    def post() -> None:
        while not stop.is_set():
            request = urllib.request.Request(
                f"{service.url}/v1/jobs",
                data=body,
                headers={"Content-Type": "application/json", **headers},
            )
            try:
                with urllib.request.urlopen(request, timeout=60) as r:
                    statuses.append(r.status)
            except urllib.error.HTTPError as err:
                statuses.append(err.code)
            except (urllib.error.URLError, ConnectionError, TimeoutError):
                statuses.append(0)

    threads = [threading.Thread(target=post, daemon=True) for _ in range(clients)]
    waits: list[float] = []
    try:
        for t in threads:
            t.start()
        time.sleep(1.0)
        for _ in range(30):
            started = time.perf_counter()
            with urllib.request.urlopen(f"{service.url}/healthz", timeout=10) as r:
                assert r.status == 200
            waits.append(time.perf_counter() - started)
            time.sleep(0.1)
    finally:
        stop.set()
        for t in threads:
            t.join(timeout=60)
        service.stop()
    return statuses, waits


def test_unauthenticated_bodies_are_refused_unread_while_liveness_answers(
    tmp_path: Path,
) -> None:
    """A server with API keys; 20 clients send 7.8 MB job bodies without a key, over
    and over: each is a 401 before its body is read, and /healthz answers within
    1 s every time, of 30 (it took seconds while the bodies were parsed; now 0.01-0.2 s,
    the rest of the margin for a machine the flood itself keeps busy)."""
    service = Service(tmp_path / "data")
    KeyStore(make_engine(service.database_url)).create("cells")
    statuses, waits = _liveness_under_flood(service, _mesh_task(7.8), {}, 20)
    assert statuses and set(statuses) <= {401, 0} and statuses.count(401) >= 20
    assert max(waits) < 1.0


def test_authenticated_mesh_jobs_are_parsed_off_the_event_loop(tmp_path: Path) -> None:
    """10 clients with a key submit jobs with 3.9 MB of meshes, over and over: the
    bodies are decoded and validated in worker threads, and /healthz answers within
    1 s every time, of 30 (the event loop parsed them: 8.3 s at worst; now 0.01-0.21 s,
    the rest of the margin for a machine the flood itself keeps busy)."""
    service = Service(tmp_path / "data", env={"ARMSYNTH_MAX_QUEUED_PER_TENANT": "100000"})
    key = KeyStore(make_engine(service.database_url)).create("cells")
    headers = {"Authorization": f"Bearer {key}"}
    statuses, waits = _liveness_under_flood(service, _mesh_task(3.9), headers, 10)
    assert statuses and set(statuses) == {202}
    assert max(waits) < 1.0
