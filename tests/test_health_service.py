"""Liveness under a slow database: a real server, its database locked by another client."""

from __future__ import annotations

import sqlite3
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from tests.test_e2e import Service

pytestmark = pytest.mark.slow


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
