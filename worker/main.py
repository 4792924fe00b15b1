"""The worker loop and its processes: claim, run, record; warm then cold stops."""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
import signal
import socket
import threading
import time
from dataclasses import dataclass
from types import FrameType

from sqlalchemy.exc import SQLAlchemyError

from worker.db import make_engine
from worker.logs import setup_logging
from worker.queue import Queue
from worker.runner import run_job

log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class WorkerOptions:
    """``lease_s``: how long a claim holds without a heartbeat (s); ``heartbeat_s``: how
    often it is renewed; ``poll_s``: wait between claims when the queue is empty;
    ``burst``: stop when the queue is empty (for tests and batch runs)."""

    lease_s: float = 15.0
    heartbeat_s: float = 1.0
    poll_s: float = 0.5
    burst: bool = False


def work(data_dir: str, name: str, stop: threading.Event, options: WorkerOptions) -> int:
    """Claim and run jobs until ``stop`` is set (or the queue is empty, in burst mode).

    Returns the number of jobs run."""
    queue = Queue(make_engine(data_dir), options.lease_s)
    done = 0
    log.info("worker %s started", name, extra={"action": "worker_start", "worker": name})
    while not stop.is_set():
        try:
            claimed = queue.claim(name)
        except SQLAlchemyError:
            log.warning("claim failed", exc_info=True, extra={"action": "claim_error"})
            stop.wait(options.poll_s)
            continue
        if claimed is None:
            if options.burst:
                break
            stop.wait(options.poll_s)
            continue
        outcome = run_job(claimed, queue, data_dir, name, stop, options.heartbeat_s)
        log.info(  # the one end-of-job line, whatever the outcome
            "job %s: %s",
            claimed.id,
            outcome,
            extra={
                "action": "job_end",
                "job": claimed.id,
                "worker": name,
                "attempt": claimed.attempt,
                "outcome": outcome,
            },
        )
        done += 1
    log.info("worker %s stopped", name, extra={"action": "worker_stop", "worker": name})
    return done


def _install_stops(stop: threading.Event) -> None:
    """First SIGTERM/SIGINT: a warm stop (the job is handed back); second: exit now."""

    def handler(signum: int, _frame: FrameType | None) -> None:
        if stop.is_set():
            os._exit(128 + signum)
        stop.set()

    signal.signal(signal.SIGTERM, handler)
    signal.signal(signal.SIGINT, handler)


def worker_process(data_dir: str, index: int, options: WorkerOptions) -> None:
    """The body of one worker process."""
    setup_logging(logging.INFO)
    stop = threading.Event()
    _install_stops(stop)
    work(data_dir, f"{socket.gethostname()}:{os.getpid()}:{index}", stop, options)


def run_workers(
    data_dir: str, concurrency: int, options: WorkerOptions, stop: threading.Event | None = None
) -> None:
    """Run ``concurrency`` worker processes until stopped; forwards stops to them."""
    context = mp.get_context("spawn")
    processes = [
        context.Process(
            target=worker_process, args=(data_dir, i, options), name=f"armsynth-worker-{i}"
        )
        for i in range(concurrency)
    ]
    for p in processes:
        p.start()
    stop = stop or threading.Event()
    signals = 0

    def handler(signum: int, _frame: FrameType | None) -> None:
        nonlocal signals
        signals += 1
        for p in processes:
            if p.pid is not None and p.is_alive():
                os.kill(p.pid, signal.SIGTERM if signals == 1 else signal.SIGKILL)
        stop.set()

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, handler)
        signal.signal(signal.SIGINT, handler)
    try:
        while any(p.is_alive() for p in processes):
            if stop.is_set() and signals == 0:
                handler(signal.SIGTERM, None)
            time.sleep(0.2)
    finally:
        for p in processes:
            p.join(timeout=5)
            if p.is_alive():
                p.kill()
