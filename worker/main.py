"""The worker loop, in a worker process: warm up, then claim, run and record jobs until
stopped (warm, then cold); `worker.pool` starts and replaces these processes."""

from __future__ import annotations

import atexit
import gc
import logging
import multiprocessing as mp
import os
import signal
import socket
import threading
import time
from types import FrameType

import numpy as np
from sqlalchemy import Engine
from sqlalchemy.exc import SQLAlchemyError

from core.defaults import DEFAULT_CATALOG
from core.evaluation.solve import evaluate
from core.kinematics import gap_kernel, lm_kernel, reach
from core.kinematics.arm import ArmContext, build_arm, tcp_pose
from core.kinematics.prepared import prepare
from core.model.catalog import get_catalog
from core.model.design import Design
from core.model.task import parse_task
from core.model.transforms import Pose
from jobs.queue import Queue
from jobs.wakeup import Wakeups
from worker.logs import setup_logging
from worker.pool import ORPHAN_POLL_S, WorkerOptions
from worker.runner import DISK_FULL_OUTCOME, run_job

log = logging.getLogger(__name__)
DISK_FULL_FIRST_S = 5.0  # a worker whose job met a full disk waits this long, doubling
DISK_FULL_MOST_S = 60.0


def work(database: Engine, name: str, stop: threading.Event, options: WorkerOptions) -> int:
    """Claim and run jobs from ``database`` (`jobs.db.make_engine`) until ``stop`` is set
    (or the queue is empty, in burst mode).

    Returns the number of jobs run."""
    queue = Queue(database, options.lease_s)
    wakeups = Wakeups(queue.engine, options.poll_s)
    wakeups.listen()
    done = 0
    log.info("worker %s started", name, extra={"action": "worker_start", "worker": name})
    backoff = options.poll_s
    full_wait = DISK_FULL_FIRST_S
    while not stop.is_set():
        try:
            claimed = queue.claim(name)
        except SQLAlchemyError:
            # the database is locked or away: wait longer each time (to 30 s), never die
            log.warning(
                "claim failed; retrying in %.1f s",
                backoff,
                exc_info=True,
                extra={"action": "claim_error"},
            )
            stop.wait(backoff)
            backoff = min(backoff * 2, 30.0)
            continue
        backoff = options.poll_s
        if claimed is None:
            if options.burst:
                break
            wakeups.wait(stop)
            continue
        outcome = run_job(claimed, queue, name, stop, options.heartbeat_s)
        if outcome == DISK_FULL_OUTCOME:  # wait for room: 5 s, doubling to a minute
            stop.wait(full_wait)
            full_wait = min(full_wait * 2, DISK_FULL_MOST_S)
        else:
            full_wait = DISK_FULL_FIRST_S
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
    wakeups.close()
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


ORPHAN_GRACE_S = 10.0  # a warm stop's time to hand a job back once the parent is gone


def _end_with_parent(parent: int, stop: threading.Event) -> None:
    """A worker process outlives no parent (a pool killed with SIGKILL cannot stop it):
    once its parent is gone, a warm stop (the job handed back), then exit."""
    while not stop.wait(ORPHAN_POLL_S):
        if os.getppid() != parent:
            log.warning(
                "the worker pool's process is gone: stopping",
                extra={"action": "orphaned"},
            )
            stop.set()
            time.sleep(ORPHAN_GRACE_S)
            os._exit(1)


def warm_up() -> float:
    """Compile (or load from numba's cache) the IK kernels, then evaluate a one-joint
    design on a two-frame task, dynamics and simulated run included, so that the
    libraries' first-call costs (about 0.4 s of imports inside TOPP-RA, SciPy and
    MuJoCo; the kernels' compilation, seconds, where no cache has them yet) are paid
    before a job's clock starts; then collects and freezes the process's objects (below).
    Returns the time it took (s)."""
    started = time.perf_counter()
    lm_kernel.compile_kernels()
    gap_kernel.compile_kernels()
    reach.compile_kernels()
    catalog = get_catalog(DEFAULT_CATALOG)
    design = Design.of(["base-plate", "X5-1", "flange"])
    arm = build_arm(list(zip(design.parts(catalog), design.chain, strict=True)), ArmContext())
    frames = []
    for q in (0.0, 0.3):
        pose = Pose.from_matrix(tcp_pose(arm, np.array([q])))
        frames.append({"xyz": list(pose.xyz_m), "quat_xyzw": list(pose.quat_xyzw)})
    task = parse_task(
        {"end_effector": "flange", "trajectories": [{"frames": frames, "samples": 4}]}
    )
    evaluate(design, prepare(task, catalog))
    # what the process has made so far (modules, catalogs, kernels: some 350,000
    # objects) lives as long as it does: collected once and frozen, it is skipped by the
    # collector's full passes during a search (0.2 to 0.5 s of a 7 s proof); thawed at
    # exit, for the bindings that count what is left at shutdown (nanobind's, in OMPL)
    gc.collect()
    gc.freeze()
    atexit.register(gc.unfreeze)
    return time.perf_counter() - started


def worker_process(database: Engine, index: int, options: WorkerOptions) -> None:
    """The body of one worker process of a pool: SIGTERM stops it (warm, then cold);
    SIGINT is ignored, because a terminal's Ctrl-C reaches the whole process group and
    the pool forwards it once. The engine is warmed up (`warm_up`) before the first
    claim."""
    setup_logging(logging.INFO)
    stop = threading.Event()
    _install_stops(stop)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = mp.parent_process()  # (its pid as spawn gave it, though it died since)
    if parent is not None and parent.pid is not None:
        watch = threading.Thread(
            target=_end_with_parent, args=(parent.pid, stop), name="parent-watch", daemon=True
        )
        watch.start()
    warm_up()
    work(database, f"{socket.gethostname()}:{os.getpid()}:{index}", stop, options)
