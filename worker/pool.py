"""Worker processes kept alive: a pool starts them (spawned: each loads the engine in its
own process, `worker.main`), replaces one that dies, gives up on a crash loop, and stops
them warm, then cold. Light to import: `armsynth serve` and `armsynth worker` supervise
with it without loading the engine themselves."""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
import signal
import threading
import time
from dataclasses import dataclass
from types import FrameType

from core.defaults import DEFAULT_LEASE_S

log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class WorkerOptions:
    """``lease_s``: how long a claim holds without a heartbeat (s); ``heartbeat_s``: how
        often it is renewed; ``poll_s``: wait between claims when the queue is empty (on
    SQLite; on PostgreSQL a new job wakes the worker at once);
        ``burst``: stop when the queue is empty (for tests and batch runs)."""

    lease_s: float = DEFAULT_LEASE_S
    heartbeat_s: float = 1.0
    poll_s: float = 0.05
    burst: bool = False


ORPHAN_POLL_S = 0.2  # how often a loading worker looks whether its pool is still there


def _worker_process(database_url: str, index: int, options: WorkerOptions) -> None:
    """A worker process's entry point (`worker.main.worker_process`), imported here, in
    the child, so that the pool's own process does not load the engine. The database is
    opened first: one the process cannot open ends it within a second, before the engine
    loads (seconds), so that a crash loop is found as fast. While the engine loads, a
    pool that is gone ends the process at once: it holds no job yet."""
    loaded = threading.Event()
    parent = mp.parent_process()
    if parent is not None and parent.pid is not None:
        watch = threading.Thread(
            target=_orphaned_while_loading, args=(parent.pid, loaded), daemon=True
        )
        watch.start()
    from jobs.db import make_engine

    database = make_engine(database_url)
    from worker.main import worker_process

    loaded.set()
    worker_process(database, index, options)


def _orphaned_while_loading(parent: int, loaded: threading.Event) -> None:
    while not loaded.wait(ORPHAN_POLL_S):
        if os.getppid() != parent:
            os._exit(1)


class WorkerPool:
    """``size`` worker processes kept alive: one that dies is replaced (the job it held
    goes back to the queue when its lease runs out). A crash loop (``max_deaths`` deaths
    within ``window_s``) makes the pool give up, with `failed` set."""

    def __init__(
        self,
        database_url: str,
        size: int,
        options: WorkerOptions,
        max_deaths: int = 5,
        window_s: float = 60.0,
    ) -> None:
        self.database_url, self.size, self.options = database_url, size, options
        self.max_deaths, self.window_s = max_deaths, window_s
        self.context = mp.get_context("spawn")
        self.processes: list[mp.process.BaseProcess | None] = [None] * size
        self.deaths: list[float] = []
        self.stopping = False
        self.failed = False
        self.respawned = 0

    def _start(self, index: int) -> None:
        p = self.context.Process(
            target=_worker_process,
            args=(self.database_url, index, self.options),
            name=f"armsynth-worker-{index}",
        )
        p.start()
        self.processes[index] = p

    def start(self) -> None:
        for index in range(self.size):
            self._start(index)

    def alive(self) -> list[mp.process.BaseProcess]:
        return [p for p in self.processes if p is not None and p.is_alive()]

    def check(self) -> None:
        """Replace the processes that died (unless stopping or given up); one that ended
        by itself (exit 0: a burst run's empty queue) is not replaced."""
        for index, p in enumerate(self.processes):
            if p is None or p.is_alive() or p.exitcode == 0 or self.stopping or self.failed:
                continue
            now = time.monotonic()
            self.deaths = [t for t in self.deaths if now - t < self.window_s] + [now]
            log.warning(
                "worker process %s died (exit %s)",
                p.pid,
                p.exitcode,
                extra={"action": "worker_died", "exit": p.exitcode},
            )
            if len(self.deaths) >= self.max_deaths:
                self.failed = True
                log.error(
                    "workers keep dying: %d deaths in %.0f s, giving up",
                    len(self.deaths),
                    self.window_s,
                    extra={"action": "pool_failed"},
                )
                self.stop(cold=True)
                return
            self._start(index)
            self.respawned += 1

    def stop(self, cold: bool = False) -> None:
        """SIGTERM every worker (a warm stop: jobs handed back), or SIGKILL (cold)."""
        self.stopping = True
        for p in self.alive():
            if p.pid is not None:
                os.kill(p.pid, signal.SIGKILL if cold else signal.SIGTERM)

    def join(self, timeout_s: float = 30.0) -> None:
        deadline = time.monotonic() + timeout_s
        for p in self.processes:
            if p is not None:
                p.join(timeout=max(0.0, deadline - time.monotonic()))
                if p.is_alive():
                    p.kill()
                    p.join(timeout=5)


def run_workers(
    database_url: str, concurrency: int, options: WorkerOptions, stop: threading.Event | None = None
) -> bool:
    """Run a pool of ``concurrency`` worker processes until stopped (the first SIGTERM or
    SIGINT: a warm stop; the second: cold). True when stopped as asked, False when the
    pool gave up (its processes kept dying)."""
    pool = WorkerPool(database_url, concurrency, options)
    pool.start()
    stop = stop or threading.Event()
    signals = 0

    def handler(signum: int, _frame: FrameType | None) -> None:
        nonlocal signals
        signals += 1
        pool.stop(cold=signals > 1)
        stop.set()

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, handler)
        signal.signal(signal.SIGINT, handler)
    try:
        while True:
            if stop.is_set() and not pool.stopping:
                pool.stop()
            pool.check()
            if pool.failed or not pool.alive():
                break
            time.sleep(0.2)
    finally:
        pool.join()
    return not pool.failed
