"""Turning job rows into API bodies."""

from __future__ import annotations

import json
from datetime import UTC, datetime

from core.model.serial import from_json
from core.search.result import SearchProgress
from jobs.contract import JobOptions, JobResult, JobStatus
from jobs.db import Job
from service.schemas import JobOut


def iso(t: float | None) -> str | None:
    """ISO 8601 UTC of Unix seconds."""
    return None if t is None else datetime.fromtimestamp(t, UTC).isoformat().replace("+00:00", "Z")


def job_out(job: Job) -> JobOut:
    recorded = JobResult.model_validate_json(job.result_json) if job.result_json else None
    base = f"/v1/jobs/{job.id}"
    links = {"self": base, "events": f"{base}/events", "cancel": f"{base}/cancel"}
    if job.status == "succeeded":
        links |= {"design": f"{base}/design", "package": f"{base}/package"}
    return JobOut(
        id=job.id,
        status=JobStatus(job.status),
        task_name=job.task_name,
        catalog=job.catalog,
        catalog_version=job.catalog_version,
        options=JobOptions.model_validate(json.loads(job.options_json)),
        created_at=iso(job.created_at) or "",
        started_at=iso(job.started_at),
        finished_at=iso(job.finished_at),
        attempts=job.attempts,
        cancel_requested=job.cancel_requested,
        progress=from_json(SearchProgress, json.loads(job.progress_json))
        if job.progress_json
        else None,
        result=recorded if recorded is not None and recorded.design else None,
        error=job.error,
        verdict=recorded.verdict if recorded else None,
        ended_by=recorded.ended_by if recorded else None,
        links=links,
    )


def etag(job: Job) -> str:
    return f'W/"{job.id[:8]}-{job.version}"'
