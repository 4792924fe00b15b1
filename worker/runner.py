"""Running one claimed job: search under a heartbeat, make the package, record the end
(the package goes into the database with it)."""

from __future__ import annotations

import errno
import logging
import math
import tempfile
import threading
import time
import uuid
from pathlib import Path
from typing import Any

from sqlalchemy.exc import SQLAlchemyError

from core.errors import ArmsynthError
from core.export.package import design_document, package_name, write_package, zip_package
from core.export.urdf import partial_urdf
from core.kinematics.prepared import prepare
from core.model.serial import to_json
from core.model.task import parse_task
from core.search import SearchProgress, search
from core.search.result import SearchStatus
from jobs.contract import Closest, JobResult, JobStatus
from jobs.queue import Claimed, Queue

log = logging.getLogger(__name__)

# The package is written after the search, inside the job's time limit: the search is
# given the limit less the time spent preparing the task and this estimate of the
# package's writing (s), measured on this machine: 0.4-1.4 s for tasks of primitives and
# up to 918 frames (the plots are most of it), about 2 s more for a 30,000-triangle mesh
# obstacle (the MJCF writes a prism per triangle)
PACKAGE_BASE_S = 1.0
PACKAGE_PER_TRIANGLE_S = 1e-4
LEAST_SEARCH_S = 0.1  # a search always gets this much, however long preparing took
DISK_FULL = frozenset({errno.ENOSPC, errno.EDQUOT})  # the errors a job waits out
DISK_FULL_OUTCOME = "handed_back_disk_full"


def package_reserve_s(task_triangles: int) -> float:
    """The time kept from the search for the package of a task whose obstacle meshes
    have ``task_triangles`` triangles in all (s)."""
    return PACKAGE_BASE_S + PACKAGE_PER_TRIANGLE_S * task_triangles


class Heartbeat(threading.Thread):
    """Renews a job's lease every ``interval_s``, carrying the latest progress.

    ``cancelled`` is set when the job's cancel flag is seen; ``lost`` when the lease
    is gone (another worker took the job): the search must then stop and write nothing.
    """

    def __init__(self, queue: Queue, job_id: str, worker: str, interval_s: float) -> None:
        super().__init__(name=f"heartbeat-{job_id[:8]}", daemon=True)
        self.queue, self.job_id, self.worker, self.interval_s = queue, job_id, worker, interval_s
        self.cancelled = threading.Event()
        self.lost = threading.Event()
        self.done = threading.Event()
        self.progress: dict[str, Any] | None = None
        self._sent: dict[str, Any] | None = None

    def beat(self) -> None:
        progress = self.progress if self.progress is not self._sent else None
        try:
            flag = self.queue.heartbeat(self.job_id, self.worker, progress)
        except SQLAlchemyError:
            log.warning("heartbeat failed", exc_info=True, extra={"action": "heartbeat_error"})
            return
        self._sent = self.progress if progress is not None else self._sent
        if flag is None:
            self.lost.set()
        elif flag:
            self.cancelled.set()

    def run(self) -> None:
        while not self.done.wait(self.interval_s):
            self.beat()
            if self.lost.is_set():
                return


def run_job(
    claimed: Claimed,
    queue: Queue,
    worker: str,
    stop: threading.Event,
    heartbeat_s: float = 1.0,
) -> str:
    """Run a claimed job to its end; returns what happened (a status, 'handed_back',
    `DISK_FULL_OUTCOME` or 'lost')."""
    beat = Heartbeat(queue, claimed.id, worker, heartbeat_s)
    beat.start()
    try:
        return _run(claimed, queue, worker, stop, beat)
    except OSError as exc:
        if exc.errno not in DISK_FULL:
            return _failed(claimed, queue, worker)
        # the disk fills and empties again: the job goes back to the queue, its attempt
        # not counted, to run once there is room (the worker waits before its next claim)
        log.warning(
            "job %s: the disk is full (%s); handed back",
            claimed.id,
            exc,
            extra={"action": "disk_full", "job": claimed.id},
        )
        if queue.hand_back(claimed.id, worker):
            return DISK_FULL_OUTCOME
        # not handed back: its cancel was accepted (it ends cancelled), or the lease lost
        return (
            JobStatus.CANCELLED if queue.finish(claimed.id, worker, JobStatus.CANCELLED) else "lost"
        )
    except Exception:
        return _failed(claimed, queue, worker)
    finally:
        beat.done.set()


def _failed(claimed: Claimed, queue: Queue, worker: str) -> str:
    """The one last resort (call it while the exception is handled): a bug must end the
    job, not the worker."""
    # the client gets a reference; what went wrong is in the worker's log under it
    reference = uuid.uuid4().hex[:12]
    log.exception(
        "job failed (reference %s)",
        reference,
        extra={"action": "job_error", "job": claimed.id},
    )
    error = f"internal error (reference {reference} in the worker's log)"
    queue.finish(claimed.id, worker, JobStatus.FAILED, error=error)
    return JobStatus.FAILED


def _run(
    claimed: Claimed,
    queue: Queue,
    worker: str,
    stop: threading.Event,
    beat: Heartbeat,
) -> str:
    started = time.perf_counter()  # the job's time limit counts from its claim
    try:
        catalog = queue.catalogs.resolve(
            claimed.tenant, claimed.catalog, claimed.catalog_version
        ).load()
        task = parse_task(claimed.task)
        prepared = prepare(task, catalog)
        reserve = package_reserve_s(prepared.mesh_triangles)
        left_s = claimed.options.time_limit - (time.perf_counter() - started) - reserve
        options = claimed.options.search_options(max(LEAST_SEARCH_S, left_s))
    except ArmsynthError as exc:
        queue.finish(claimed.id, worker, JobStatus.FAILED, error=str(exc))
        return JobStatus.FAILED

    def on_progress(progress: SearchProgress) -> bool:
        beat.progress = to_json(progress)
        return beat.cancelled.is_set() or beat.lost.is_set() or stop.is_set()

    result = search(prepared, catalog, options, on_progress)
    progress = to_json(result.progress)
    beat.progress = progress
    if beat.lost.is_set():
        return "lost"
    if (
        result.status == SearchStatus.CANCELLED
        and not beat.cancelled.is_set()
        and queue.hand_back(claimed.id, worker)  # a warm stop of this worker
    ):
        return "handed_back"
    if beat.cancelled.is_set():
        cancelled = JobResult.of(result)
        queue.finish(claimed.id, worker, JobStatus.CANCELLED, result=cancelled, progress=progress)
        return JobStatus.CANCELLED
    if result.design is None or result.evaluation is None:
        closest = None
        if result.closest is not None and result.evaluation is not None:
            closest = Closest(
                result.closest.one_line(catalog),
                result.evaluation,
                partial_urdf(result.closest, catalog, task.base.to_pose().matrix()),
            )
        queue.finish(
            claimed.id,
            worker,
            JobStatus.FAILED,
            result=JobResult.of(result, closest=closest),
            error=result.message,
            progress=progress,
        )
        return JobStatus.FAILED
    doc = design_document(result.design, catalog, task, result.placement)
    outcome = JobResult.of(
        result,
        design=result.design.one_line(catalog),
        gap=None if not math.isfinite(result.progress.gap) else result.progress.gap,
        ok=result.evaluation.ok,
    )
    with tempfile.TemporaryDirectory(prefix="armsynth-package-") as tmp:
        directory = write_package(
            Path(tmp) / package_name(task),
            result.design,
            catalog,
            task,
            result.evaluation,
            to_json(result.summary()),
            result.placement,
        )
        package = zip_package(directory, Path(tmp) / "package.zip")
        if queue.finish(
            claimed.id,
            worker,
            JobStatus.SUCCEEDED,
            result=outcome,
            design=doc,
            package=package,
            progress=progress,
        ):
            return JobStatus.SUCCEEDED
    return "lost"  # the lease was lost: another worker owns the job
