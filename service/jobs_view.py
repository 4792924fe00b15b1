"""Turning job rows into API bodies."""

from __future__ import annotations

import json
from datetime import UTC, datetime
from typing import Any

from jobs.db import Job
from service.schemas import AcceptanceOut, JobOptions, JobOut, MotionOut, Progress, ResultSummary


def iso(t: float | None) -> str | None:
    """ISO 8601 UTC of Unix seconds."""
    return None if t is None else datetime.fromtimestamp(t, UTC).isoformat().replace("+00:00", "Z")


def job_out(job: Job) -> JobOut:
    result = None
    r: dict[str, Any] = json.loads(job.result_json) if job.result_json else {}
    if r.get("design"):
        result = ResultSummary(
            design=r["design"],
            cost=r.get("cost"),
            gap=r.get("gap"),
            status=r.get("status", ""),
            message=r.get("message", ""),
            first_found_s=r.get("first_found_s"),
            proven_optimal=bool(r.get("proven_optimal")),
            motion=MotionOut.model_validate(r["motion"]) if r.get("motion") else None,
            acceptance=AcceptanceOut.model_validate(r["acceptance"])
            if r.get("acceptance")
            else None,
        )
    base = f"/v1/jobs/{job.id}"
    links = {"self": base, "events": f"{base}/events", "cancel": f"{base}/cancel"}
    if job.status == "succeeded":
        links |= {"design": f"{base}/design", "package": f"{base}/package"}
    return JobOut(
        id=job.id,
        status=job.status,  # type: ignore[arg-type]
        task_name=job.task_name,
        catalog=job.catalog,
        options=JobOptions.model_validate(json.loads(job.options_json)),
        created_at=iso(job.created_at) or "",
        started_at=iso(job.started_at),
        finished_at=iso(job.finished_at),
        attempts=job.attempts,
        cancel_requested=job.cancel_requested,
        progress=Progress.model_validate(json.loads(job.progress_json))
        if job.progress_json
        else None,
        result=result,
        error=job.error,
        verdict=r.get("verdict"),
        ended_by=r.get("ended_by"),
        links=links,
    )


def etag(job: Job) -> str:
    return f'W/"{job.id[:8]}-{job.version}"'
