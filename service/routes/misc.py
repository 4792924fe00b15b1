"""/v1/evaluations, /v1/schemas/task, /healthz, /readyz."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from fastapi import APIRouter
from fastapi.responses import JSONResponse
from sqlalchemy import text
from sqlalchemy.exc import SQLAlchemyError

from core.design import Design
from core.errors import FieldProblem
from core.evaluator import evaluate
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


@router.get("/readyz", tags=["health"])
def readyz(engine: EngineDep, settings: SettingsDep) -> dict[str, str]:
    """The database answers and the data directory is writable."""
    try:
        with engine.connect() as conn:
            conn.execute(text("SELECT 1 FROM jobs LIMIT 1"))
    except SQLAlchemyError as exc:
        raise Problem(503, "Not ready", f"database: {exc}") from None
    if not os.access(Path(settings.data_dir), os.W_OK):
        raise Problem(503, "Not ready", "the data directory is not writable")
    return {"status": "ready"}
