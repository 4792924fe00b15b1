"""/v1/evaluations, /v1/schemas/task, /healthz, /readyz."""

from __future__ import annotations

import asyncio
import logging
import multiprocessing as mp
import shutil
import threading
import uuid
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Request
from fastapi.responses import JSONResponse
from sqlalchemy import Engine
from sqlalchemy.exc import SQLAlchemyError

from core.budget import Budget, OutOfBudget
from core.errors import FieldProblem
from core.evaluation.result import Evaluation
from core.kinematics.prepared import check_task, prepare
from core.model.catalog import get_catalog
from core.model.design import Design
from core.model.serial import to_json
from core.model.task import parse_task, task_json_schema
from jobs.db import sqlite_path
from jobs.keys import KeyStore
from service.auth import PrincipalDep
from service.bodies import parsed_body, request_body
from service.deps import EngineDep, SettingsDep
from service.problems import Problem
from service.routes.jobs import api_catalog
from service.schemas import EvaluationRequest
from service.settings import Settings

log = logging.getLogger(__name__)
router = APIRouter()


@router.post(
    "/v1/evaluations",
    tags=["evaluations"],
    response_model=Evaluation,
    openapi_extra=request_body(EvaluationRequest),
)
def create_evaluation(
    body: Annotated[EvaluationRequest, Depends(parsed_body(EvaluationRequest))],
    settings: SettingsDep,
    request: Request,
    who: PrincipalDep,
) -> dict[str, Any]:
    """Evaluate a design made by hand on a task, synchronously (bounded in frames, and
    in how many run at once: past ``max_evaluations``, 503 with Retry-After)."""
    frames = sum(t.samples or len(t.frames) for t in body.task.trajectories)
    if frames > settings.max_evaluation_frames:
        detail = (
            f"{frames} frames in all; a synchronous evaluation takes at most "
            f"{settings.max_evaluation_frames} (submit a job for more)"
        )
        raise Problem(
            422,
            "Invalid request",
            f"task.trajectories: {detail}",
            [FieldProblem("task.trajectories", detail)],
        )
    resolved = api_catalog(request, who.tenant, body.catalog)
    catalog = resolved.load()
    parts = body.design.get("parts")
    if isinstance(parts, list) and len(parts) > 40:
        raise Problem(
            422,
            "Invalid request",
            "design.parts: at most 40 parts",
            [FieldProblem("design.parts", "at most 40 parts")],
        )
    Design.from_json(body.design, catalog)  # a bad design: a 422 here, not in the pool
    check_task(body.task, catalog)
    pool: EvaluationPool = request.app.state.evaluations
    task = body.task.model_dump(mode="json", exclude_none=True)
    try:
        result = pool.run(task, dict(body.design), resolved.key)
    except BrokenProcessPool:
        raise Problem(
            503,
            "Evaluation lost",
            "the evaluation's process ended before it answered; a new one is started: retry",
            headers={"Retry-After": "1"},
        ) from None
    if result is None:
        raise Problem(
            503,
            "Evaluations busy",
            f"{settings.max_evaluations} evaluations are running, the most at once; "
            "retry shortly or submit a job",
            headers={"Retry-After": "2"},
        )
    if result.get(OVER_TIME):
        detail = (
            f"the evaluation takes over {settings.max_evaluation_s:g} s, the most a "
            "synchronous one may: use fewer frames or a coarser mesh, or submit a job"
        )
        raise Problem(422, "Invalid request", f"task: {detail}", [FieldProblem("task", detail)])
    return result


OVER_TIME = "over_time"  # what a pool process answers for an evaluation past its bound


def _evaluate(
    task: dict[str, Any], design: dict[str, Any], catalog: str, limit_s: float
) -> dict[str, Any]:
    """One evaluation, in a pool process: JSON in, JSON out (``{OVER_TIME: true}`` when
    it would take over ``limit_s``)."""
    # the evaluator (TOPP-RA, MuJoCo) loads in the pool's processes, not in the API's
    from core.evaluation.solve import evaluate

    budget = Budget.after(limit_s)
    chosen = get_catalog(catalog)
    prepared = prepare(parse_task(task), chosen)
    try:
        evaluation: dict[str, Any] = to_json(
            evaluate(Design.from_json(design, chosen), prepared, budget=budget)
        )
        return evaluation
    except OutOfBudget:
        return {OVER_TIME: True}


class EvaluationPool:
    """At most ``size`` evaluations at once, each in a process of its own pool (so the
    event loop never waits on them for the interpreter lock), each bounded to
    ``limit_s``; started on first use, and started again when one of its processes died
    (the evaluation it held answers `BrokenProcessPool`)."""

    def __init__(self, size: int, limit_s: float = 20.0) -> None:
        self.size = size
        self.limit_s = limit_s
        self.slots = threading.BoundedSemaphore(size)
        self.lock = threading.Lock()
        self.pool: ProcessPoolExecutor | None = None

    def run(
        self, task: dict[str, Any], design: dict[str, Any], catalog: str
    ) -> dict[str, Any] | None:
        """The evaluation's JSON, or None when ``size`` are running already."""
        if not self.slots.acquire(blocking=False):
            return None
        try:
            with self.lock:
                if self.pool is None:
                    self.pool = ProcessPoolExecutor(self.size, mp.get_context("spawn"))
                pool = self.pool
            try:
                result: dict[str, Any] = pool.submit(
                    _evaluate, task, design, catalog, self.limit_s
                ).result()
            except BrokenProcessPool:
                with self.lock:
                    if self.pool is pool:  # (another evaluation may have replaced it)
                        self.pool = None
                pool.shutdown(wait=False, cancel_futures=True)
                raise
            return result
        finally:
            self.slots.release()

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(cancel_futures=True)


@router.get(
    "/v1/schemas/task",
    tags=["schemas"],
    response_class=JSONResponse,
    responses={200: {"content": {"application/schema+json": {"schema": {"type": "object"}}}}},
)
def task_schema() -> JSONResponse:
    """The JSON Schema of tasks."""
    return JSONResponse(task_json_schema(), media_type="application/schema+json")


@router.get("/healthz", tags=["health"])
async def healthz() -> dict[str, str]:
    """The process is up: answered on the event loop, so no database wait and no busy
    worker thread delays it (a liveness probe must not fail for a slow database)."""
    return {"status": "ok"}


READY_BUDGET_S = 1.0  # the longest /readyz waits for the database's answer
RETRY = {"Retry-After": "5"}


class ReadinessProbe:
    """The database half of /readyz, run in a thread of its own so that a database that
    does not answer (a frozen server, a pool whose connections hang) costs a probe its
    budget, not a timeout; while one check hangs, the next probes answer at once."""

    def __init__(self) -> None:
        self._pending: Future[None] | None = None

    async def check(self, engine: Engine, settings: Settings, keys: KeyStore | None) -> None:
        """Return when ready; else raise the `Problem` that says why (``keys``: the key
        store that must hold a key, on a server answering beyond loopback)."""
        if self._pending is not None and not self._pending.done():
            raise Problem(
                503, "Not ready", "the database has not answered the last check", headers=RETRY
            )
        pending: Future[None] = Future()

        def run() -> None:  # a daemon thread: one stuck on a frozen database ends with us
            try:
                _database_ready(engine, settings, keys)
                pending.set_result(None)
            except BaseException as exc:  # a Problem, or a bug: the probe's answer
                pending.set_exception(exc)

        pending.set_running_or_notify_cancel()  # a timed-out wait cannot cancel it
        self._pending = pending
        threading.Thread(target=run, name="readyz", daemon=True).start()
        try:
            await asyncio.wait_for(asyncio.wrap_future(pending), READY_BUDGET_S)
        except TimeoutError:
            raise Problem(
                503,
                "Not ready",
                f"the database did not answer within {READY_BUDGET_S:g} s",
                headers=RETRY,
            ) from None


@router.get(
    "/readyz",
    tags=["health"],
    responses={503: {"description": "not ready: the problem says what, Retry-After when"}},
)
async def readyz(request: Request, engine: EngineDep, settings: SettingsDep) -> dict[str, str]:
    """Ready to take jobs: the database takes a write within half a second (SQLite: its
    file is there and its write lock is free; PostgreSQL: it answers a transaction
    that takes a row lock on the jobs table), answered within a second however the
    database fails; on SQLite, the free disk of the data directory is above the floor;
    `armsynth serve`'s local workers have not given up (they are started again after a
    wait); and, on a server answering beyond loopback, an API key exists."""
    if request.app.state.not_ready:
        raise Problem(503, "Not ready", request.app.state.not_ready, headers=RETRY)
    probe: ReadinessProbe = request.app.state.readiness
    keys = None if request.app.state.open_without_keys else request.app.state.queue.keys
    await probe.check(engine, settings, keys)
    return {"status": "ready"}


def _database_ready(engine: Engine, settings: Settings, keys: KeyStore | None) -> None:
    """The database, key and disk checks of `readyz` (blocking; a `Problem` when not
    ready)."""
    database = sqlite_path(engine)
    if database is not None and not database.is_file():
        raise Problem(503, "Not ready", f"the database {database} is missing")
    try:
        with engine.connect() as conn:
            if database is not None:
                conn.exec_driver_sql("PRAGMA busy_timeout=500")
                try:
                    conn.exec_driver_sql("BEGIN IMMEDIATE")  # the write lock, writes nothing
                    conn.exec_driver_sql("ROLLBACK")
                finally:
                    conn.exec_driver_sql("PRAGMA busy_timeout=10000")
            else:
                with conn.begin():
                    conn.exec_driver_sql("SET LOCAL statement_timeout = 500")
                    conn.exec_driver_sql("SELECT id FROM jobs LIMIT 1 FOR UPDATE SKIP LOCKED")
    except SQLAlchemyError:
        reference = uuid.uuid4().hex[:12]
        log.warning(
            "readyz: the database takes no write (reference %s)",
            reference,
            exc_info=True,
            extra={"action": "not_ready"},
        )
        raise Problem(
            503,
            "Not ready",
            f"the database takes no write (reference {reference} in the server's log)",
            headers=RETRY,
        ) from None
    if keys is not None and not keys.any():
        raise Problem(
            503,
            "Not ready",
            "this server answers beyond loopback and has no API key "
            "(armsynth keys create --tenant NAME)",
            headers=RETRY,
        )
    if database is None:
        return
    free = shutil.disk_usage(database.parent).free
    if free < settings.min_free_disk_bytes:
        raise Problem(
            503,
            "Not ready",
            f"{free} bytes free on the data disk, below the floor of "
            f"{settings.min_free_disk_bytes}",
            headers=RETRY,
        )
