"""Supervised processes: worker pools that keep their size, stop warm on one Ctrl-C,
leave nothing behind on SIGTERM, fail loudly, and outlive a long database lock."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from tests.helpers import ROOT, serve_command
from tests.test_e2e import LEASE_S, Service, _free_port

pytestmark = pytest.mark.slow


def _workers_of(parent: int) -> list[int]:
    """The pids of ``parent``'s worker processes (multiprocessing's spawned children)."""
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        if ppid == parent and b"spawn_main" in cmdline:
            out.append(int(entry.name))
    return sorted(out)


def _until(test: Callable[[], bool], timeout_s: float = 60.0) -> None:
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        if test():
            return
        time.sleep(0.1)
    raise AssertionError("timed out")


def _gone(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return True
    return state == "Z"


def _worker_cli(data_dir: Path, *extra: str, **popen: object) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [sys.executable, "-m", "service.cli", "worker", "--data-dir", str(data_dir), *extra],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        **popen,  # type: ignore[arg-type]
    )


def test_a_worker_process_killed_is_replaced(tmp_path: Path) -> None:
    """kill -9 one of two worker processes: the pool starts another; SIGTERM then stops
    it with exit 0 and no process left."""
    pool = _worker_cli(tmp_path / "data", "--concurrency", "2")
    try:
        _until(lambda: len(_workers_of(pool.pid)) == 2)
        first = _workers_of(pool.pid)
        os.kill(first[0], signal.SIGKILL)
        _until(lambda: len(_workers_of(pool.pid)) == 2 and _workers_of(pool.pid) != first)
        now = _workers_of(pool.pid)
        assert first[1] in now and first[0] not in now
        pool.send_signal(signal.SIGTERM)
        assert pool.wait(timeout=30) == 0
        assert all(_gone(pid) for pid in now)
    finally:
        pool.kill()


def test_sigterm_to_serve_stops_its_workers(tmp_path: Path) -> None:
    """serve --workers 2, then SIGTERM: serve exits and both workers are gone."""
    port = _free_port()
    serve = subprocess.Popen(
        serve_command(tmp_path / "data", port, 2),
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        _until(lambda: len(_workers_of(serve.pid)) == 2)
        workers = _workers_of(serve.pid)
        time.sleep(1.0)  # the server is up
        serve.send_signal(signal.SIGTERM)
        assert serve.wait(timeout=40) == 0
        _until(lambda: all(_gone(pid) for pid in workers), 20)
    finally:
        serve.kill()


def test_a_worker_pool_that_cannot_work_exits_non_zero(tmp_path: Path) -> None:
    """A data directory that is a file: every worker process dies at start; the pool
    gives up and `armsynth worker` exits 1."""
    not_a_directory = tmp_path / "file"
    not_a_directory.write_text("")
    pool = _worker_cli(not_a_directory)
    try:
        assert pool.wait(timeout=120) == 1
    finally:
        pool.kill()


def test_one_ctrl_c_is_one_warm_stop(service: Service) -> None:
    """Ctrl-C (SIGINT to the pool's whole process group) while a job runs: the job is
    handed back to the queue, not killed with its worker."""
    job_id = service.submit("pick-place", time_limit=60)
    pool = _worker_cli(service.data_dir, "--lease", LEASE_S, start_new_session=True)
    try:
        service.wait(job_id, lambda j: j["status"] == "running")
        os.killpg(pool.pid, signal.SIGINT)
        assert pool.wait(timeout=60) == 0
        assert service.job(job_id)["status"] == "queued"
        assert [a for j, a, _ in service.events() if j == job_id] == ["claim", "hand_back"]
    finally:
        pool.kill()


def test_a_worker_outlives_a_30_s_database_lock_at_its_job_s_end(service: Service) -> None:
    """The database locked for 30 s while a job runs and ends: the worker retries its
    end until the lock goes, the job succeeds, and the same worker process goes on."""
    job_id = service.submit("weld-seam", time_limit=20)
    locked = threading.Event()

    def lock_while_running() -> None:
        database = sqlite3.connect(service.data_dir / "armsynth.db", isolation_level=None)
        query = "SELECT status FROM jobs WHERE id = ?"
        _until(lambda: database.execute(query, (job_id,)).fetchone()[0] == "running")
        database.execute("BEGIN EXCLUSIVE")
        locked.set()
        time.sleep(30)
        database.execute("COMMIT")
        database.close()

    holder = threading.Thread(target=lock_while_running)
    holder.start()
    pool = service.start_workers(1)
    _until(lambda: len(_workers_of(pool.pid)) == 1)
    worker = _workers_of(pool.pid)
    holder.join()
    assert locked.is_set()
    job = service.wait(job_id, lambda j: j["status"] != "running", timeout_s=120)
    assert job["status"] == "succeeded"
    assert _workers_of(pool.pid) == worker


def test_serve_whose_workers_keep_dying_is_unready_then_starts_new_ones(tmp_path: Path) -> None:
    """serve --workers 1, its worker killed 5 times in a row: the pool gives up, /readyz
    says 503 with Retry-After, and within the first restart's wait (5 s) and a few
    seconds more a new worker runs and /readyz says 200 again."""
    import urllib.error
    import urllib.request

    port = _free_port()
    serve = subprocess.Popen(
        serve_command(tmp_path / "data", port, 1),
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )

    def ready() -> tuple[int, str | None]:
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/readyz", timeout=5) as r:
                return r.status, None
        except urllib.error.HTTPError as err:
            return err.code, err.headers.get("Retry-After")
        except (urllib.error.URLError, ConnectionError):
            return 0, None

    try:
        _until(lambda: ready()[0] == 200)
        for _ in range(5):
            _until(lambda: len(_workers_of(serve.pid)) == 1)
            (pid,) = _workers_of(serve.pid)
            os.kill(pid, signal.SIGKILL)
            _until(lambda p=pid: _gone(p) and p not in _workers_of(serve.pid), 20)
        _until(lambda: ready()[0] == 503, 10)
        unready = ready()
        _until(lambda: ready()[0] == 200 and len(_workers_of(serve.pid)) == 1, 20)
    finally:
        serve.send_signal(signal.SIGTERM)
        serve.wait(timeout=40)
    assert unready == (503, "5")


def test_workers_end_with_a_serve_killed_by_sigkill(tmp_path: Path) -> None:
    """kill -9 serve --workers 2: its two worker processes end too (within 5 s)."""
    port = _free_port()
    serve = subprocess.Popen(
        serve_command(tmp_path / "data", port, 2),
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    _until(lambda: len(_workers_of(serve.pid)) == 2)
    workers = _workers_of(serve.pid)
    time.sleep(3.0)  # the workers warmed up and polling
    serve.kill()
    serve.wait(timeout=10)
    _until(lambda: all(_gone(pid) for pid in workers), 5)
