"""/v1/evaluations, /v1/schemas/task, /healthz, /readyz."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Any

from fastapi import APIRouter
from fastapi.responses import JSONResponse
from sqlalchemy.exc import SQLAlchemyError

from core.design import Design
from core.errors import FieldProblem
from core.evaluation.solve import evaluate
from core.prepared import prepare
from core.task import task_json_schema
from service.deps import EngineDep, SettingsDep
from service.problems import Problem
from service.routes.jobs import api_catalog
from service.schemas import EvaluationRequest

router = APIRouter()


@router.post("/v1/evaluations", tags=["evaluations"])
def create_evaluation(body: EvaluationRequest, settings: SettingsDep) -> dict[str, Any]:
    """Evaluate a design made by hand on a task, synchronously (bounded in frames)."""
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
    catalog = api_catalog(body.catalog)
    parts = body.design.get("parts")
    if isinstance(parts, list) and len(parts) > 40:
        raise Problem(
            422,
            "Invalid request",
            "design.parts: at most 40 parts",
            [FieldProblem("design.parts", "at most 40 parts")],
        )
    design = Design.from_json(body.design, catalog)
    return evaluate(design, prepare(body.task, catalog)).to_json()


@router.get("/v1/schemas/task", tags=["schemas"])
def task_schema() -> JSONResponse:
    """The JSON Schema of tasks."""
    return JSONResponse(task_json_schema(), media_type="application/schema+json")


@router.get("/healthz", tags=["health"])
def healthz() -> dict[str, str]:
    """The process is up."""
    return {"status": "ok"}


@router.get(
    "/readyz",
    tags=["health"],
    responses={503: {"description": "not ready: the problem says what, Retry-After when"}},
)
def readyz(engine: EngineDep, settings: SettingsDep) -> dict[str, str]:
    """Ready to take jobs: the database file is there and takes a write (within half a
    second), the package storage takes a file, and the free disk is above the floor."""
    retry = {"Retry-After": "5"}
    database = Path(settings.data_dir) / "armsynth.db"
    if not database.is_file():
        raise Problem(503, "Not ready", f"the database {database} is missing")
    try:
        with engine.connect() as conn:
            conn.exec_driver_sql("PRAGMA busy_timeout=500")
            try:
                conn.exec_driver_sql("BEGIN IMMEDIATE")  # takes the write lock, writes nothing
                conn.exec_driver_sql("ROLLBACK")
            finally:
                conn.exec_driver_sql("PRAGMA busy_timeout=10000")
    except SQLAlchemyError as exc:
        raise Problem(
            503, "Not ready", f"the database takes no write: {exc}", headers=retry
        ) from None
    packages = Path(settings.data_dir) / "packages"
    try:
        packages.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=packages, prefix=".ready-"):
            pass
    except OSError as exc:
        raise Problem(503, "Not ready", f"the package storage takes no file: {exc}") from None
    free = shutil.disk_usage(settings.data_dir).free
    if free < settings.min_free_disk_bytes:
        raise Problem(
            503,
            "Not ready",
            f"{free} bytes free on the data disk, below the floor of "
            f"{settings.min_free_disk_bytes}",
            headers=retry,
        )
    return {"status": "ready"}
