"""/v1/jobs: submit, read, list, follow (SSE), cancel, download."""

from __future__ import annotations

import asyncio
import base64
import binascii
import hashlib
import json
import math
import re
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Annotated

from fastapi import APIRouter, Depends, Header, Query, Request, Response
from fastapi.responses import FileResponse, JSONResponse, StreamingResponse

from core.errors import FieldProblem
from core.kinematics.prepared import check_task
from jobs.catalogs import CatalogStore, ResolvedCatalog, UnknownTenantCatalog
from jobs.db import TERMINAL, Job, JobStatus
from jobs.packages import PackageFiles, read_package
from jobs.queue import IdempotencyConflict, NewJob, Position
from service.auth import Principal, PrincipalDep
from service.bodies import parsed_body, request_body
from service.deps import QueueDep, SettingsDep
from service.jobs_view import etag, job_out
from service.problems import Problem
from service.schemas import CatalogRef, JobCreate, JobOut, JobPage

router = APIRouter(prefix="/v1/jobs", tags=["jobs"])


def api_catalog(request: Request, tenant: str, named: str | CatalogRef) -> ResolvedCatalog:
    """The catalog a body names (a shipped one, or one of ``tenant``'s: `jobs.catalogs`),
    else a 422 naming ``catalog``; the API never opens a path it is given."""
    name, version = (named, None) if isinstance(named, str) else (named.name, named.version)
    store: CatalogStore = request.app.state.catalogs
    try:
        return store.resolve(tenant, name, version)
    except UnknownTenantCatalog as exc:
        field = "catalog" if isinstance(named, str) else "catalog.version"
        if not isinstance(named, str) and named.version is None:
            field = "catalog.name"
        problem = FieldProblem(field, str(exc))
        raise Problem(422, "Invalid request", str(problem), [problem]) from None


def total_frames(body: JobCreate) -> int:
    return sum(t.samples or len(t.frames) for t in body.task.trajectories)


def check_job(
    body: JobCreate, catalog: ResolvedCatalog, max_frames: int, max_time_limit_s: float
) -> None:
    """What a job's body must pass beyond its schema (each problem a 422 naming its
    field): the frame and time limits, and the task against its catalog."""
    problems = []
    frames = total_frames(body)
    if frames > max_frames:
        problems.append(
            FieldProblem(
                "task.trajectories",
                f"{frames} frames in all (after resampling); the limit is {max_frames}",
            )
        )
    if body.options.time_limit > max_time_limit_s:
        problems.append(
            FieldProblem(
                "options.time_limit",
                f"{body.options.time_limit:g} s is above the limit of {max_time_limit_s:g} s",
            )
        )
    if problems:
        raise Problem(422, "Invalid request", "; ".join(map(str, problems)), problems)
    check_task(body.task, catalog.load())  # unknown end effector: 422


def _load(queue: QueueDep, job_id: str, who: Principal) -> Job:
    job = queue.get(job_id, who.scope)
    if job is None:
        raise Problem(404, "Not found", f"no job {job_id}")
    return job


@router.post(
    "",
    status_code=202,
    response_model=JobOut,
    responses={202: {"description": "accepted"}, 422: {"description": "invalid"}},
    openapi_extra=request_body(JobCreate),
)
def create_job(
    body: Annotated[JobCreate, Depends(parsed_body(JobCreate))],
    queue: QueueDep,
    who: PrincipalDep,
    settings: SettingsDep,
    request: Request,
    response: Response,
    idempotency_key: Annotated[str | None, Header(max_length=200)] = None,
) -> JobOut:
    """Submit a design job; it is queued and a worker takes it up."""
    if idempotency_key is not None and not idempotency_key.strip():
        raise Problem(
            422,
            "Invalid request",
            "Idempotency-Key: empty",
            [FieldProblem("Idempotency-Key", "empty: give a key, or no header")],
        )
    canonical = json.dumps(body.model_dump(mode="json"), sort_keys=True)
    digest = hashlib.sha256(canonical.encode()).hexdigest()
    catalog = api_catalog(request, who.tenant, body.catalog)
    if idempotency_key is None or queue.get_by_key(idempotency_key, who.tenant) is None:
        check_job(body, catalog, settings.max_job_frames, settings.max_time_limit_s)
        waiting = queue.queued_count(who.tenant)
        if waiting >= settings.max_queued_per_tenant:
            raise Problem(
                429,
                "Too many queued jobs",
                f"{waiting} of your jobs are queued, the most at once; retry when some "
                "have started",
                headers={"Retry-After": "30"},
            )
    new = NewJob(
        catalog=catalog.name,
        catalog_version=catalog.version,
        task_json=json.dumps(body.task.model_dump(mode="json", exclude_none=True)),
        options_json=json.dumps(body.options.model_dump(mode="json")),
        task_name=body.task.name,
        idempotency_key=idempotency_key,
        request_hash=digest,
        max_attempts=settings.max_attempts,
        tenant=who.tenant,
    )
    try:
        job, replayed = queue.enqueue(new)
    except IdempotencyConflict:
        raise Problem(
            422,
            "Idempotency key reused",
            "this Idempotency-Key was used with a different request body",
            [FieldProblem("Idempotency-Key", "used before with another body")],
        ) from None
    response.headers["Location"] = f"/v1/jobs/{job.id}"
    if replayed:
        response.headers["Idempotent-Replayed"] = "true"
    return job_out(job)


@router.get("", response_model=JobPage)
def list_jobs(
    queue: QueueDep,
    who: PrincipalDep,
    status: Annotated[JobStatus | None, Query()] = None,
    limit: Annotated[int, Query(ge=1, le=100)] = 20,
    cursor: Annotated[str | None, Query(max_length=200)] = None,
) -> JobPage:
    """Jobs, newest first; ``next_cursor`` fetches the following page."""
    after = None
    if cursor is not None:
        try:
            created_s, job_id = base64.urlsafe_b64decode(cursor.encode()).decode().split("|")
            after = Position(float(created_s), job_id)
            if not math.isfinite(after.created_at):
                raise ValueError("not finite")
        except (ValueError, binascii.Error, UnicodeDecodeError):
            raise Problem(
                422,
                "Invalid request",
                "cursor: not a cursor from this API",
                [FieldProblem("cursor", "not a cursor from this API")],
            ) from None
    page = queue.page(status, limit, after, who.scope)
    next_cursor = None
    if page.after is not None:
        position = f"{page.after.created_at!r}|{page.after.id}"
        next_cursor = base64.urlsafe_b64encode(position.encode()).decode()
    return JobPage(items=[job_out(j) for j in page.jobs], next_cursor=next_cursor)


@router.get(
    "/{job_id}",
    response_model=JobOut,
    responses={304: {"description": "not modified"}, 404: {"description": "no job"}},
)
def get_job(
    job_id: str,
    queue: QueueDep,
    who: PrincipalDep,
    if_none_match: Annotated[str | None, Header()] = None,
) -> Response:
    """A job's status, progress and result; ``If-None-Match`` gives 304 when unchanged."""
    job = _load(queue, job_id, who)
    tag = etag(job)
    if if_none_match is not None and tag in [t.strip() for t in if_none_match.split(",")]:
        return Response(status_code=304, headers={"ETag": tag})
    return JSONResponse(job_out(job).model_dump(mode="json"), headers={"ETag": tag})


@router.post(
    "/{job_id}/cancel",
    status_code=202,
    response_model=JobOut,
    responses={409: {"description": "the job has ended"}},
)
def cancel_job(job_id: str, queue: QueueDep, who: PrincipalDep) -> JobOut:
    """Cancel: a queued job at once, a running one within a second or two."""
    _load(queue, job_id, who)
    accepted = queue.cancel(job_id) is not None
    job = _load(queue, job_id, who)  # as it is after the cancel, not before: it may have
    if not accepted and job.status in TERMINAL:  # ended in between (then no 202)
        raise Problem(409, "Job has ended", f"job {job_id} is {job.status}")
    return job_out(job)


def _finished(queue: QueueDep, job_id: str, who: Principal) -> Job:
    job = _load(queue, job_id, who)
    if job.status not in TERMINAL:
        raise Problem(409, "Job not finished", f"job {job_id} is {job.status}")
    if job.status != "succeeded":
        raise Problem(404, "No design", f"job {job_id} ended {job.status} without a design")
    return job


@router.get("/{job_id}/design", responses={409: {"description": "not finished"}})
def job_design(job_id: str, queue: QueueDep, who: PrincipalDep) -> JSONResponse:
    """The design document (parts, connections, bill of materials, cost)."""
    job = _finished(queue, job_id, who)
    return JSONResponse(json.loads(job.design_json or "{}"))


@router.get(
    "/{job_id}/package",
    response_class=StreamingResponse,
    responses={200: {"content": {"application/zip": {}}}, 409: {"description": "not finished"}},
)
def job_package(job_id: str, queue: QueueDep, who: PrincipalDep) -> Response:
    """The URDF package, zipped, streamed from the database (a job that an earlier
    release ran: from its file)."""
    job = _finished(queue, job_id, who)
    if job.package_bytes is not None:
        return StreamingResponse(
            read_package(queue.engine, job.id),
            media_type="application/zip",
            headers={
                "Content-Length": str(job.package_bytes),
                "Content-Disposition": f'attachment; filename="{download_name(job)}"',
            },
        )
    path = Path(job.package_path or "")
    if not path.is_file():
        raise Problem(404, "Package missing", f"the package of job {job_id} is not stored")
    return FileResponse(path, media_type="application/zip", filename=download_name(job))


PACKAGE_FILES = PackageFiles()
MEDIA_TYPES = {
    ".urdf": "application/xml",
    ".hrdf": "application/xml",
    ".xml": "application/xml",
    ".stl": "model/stl",
    ".csv": "text/csv; charset=utf-8",
    ".json": "application/json",
    ".md": "text/markdown; charset=utf-8",
    ".png": "image/png",
    ".py": "text/x-python; charset=utf-8",
    ".txt": "text/plain; charset=utf-8",
}


def _package_path(path: str) -> str:
    """A file's path inside a package, or a 422 for one that would leave it."""
    parts = path.split("/")
    if (
        not path
        or path.startswith("/")
        or "\\" in path
        or "\x00" in path
        or any(p in ("", ".", "..") for p in parts)
    ):
        raise Problem(
            422,
            "Invalid path",
            "a package file's path is relative, with no empty, '.' or '..' part",
            errors=[FieldProblem("path", f"{path!r} is not a path inside the package")],
        )
    return path


@router.get(
    "/{job_id}/package/files",
    responses={409: {"description": "not finished"}},
)
def job_package_files(job_id: str, queue: QueueDep, who: PrincipalDep) -> dict[str, list[str]]:
    """The paths of the package's files (relative to its top folder)."""
    job = _finished(queue, job_id, who)
    return {"files": PACKAGE_FILES.names(queue.engine, job.id, job.package_path)}


@router.get(
    "/{job_id}/package/files/{path:path}",
    response_class=Response,
    responses={
        200: {"content": {"application/octet-stream": {}}},
        409: {"description": "not finished"},
    },
)
def job_package_file(job_id: str, path: str, queue: QueueDep, who: PrincipalDep) -> Response:
    """One file of the package by its path relative to the package's top folder
    (``urdf/NAME.urdf``, ``meshes/…``, ``motion.csv``); a path outside the package is a
    422, one the package does not have a 404. Files never change: cached for a day."""
    job = _finished(queue, job_id, who)
    inside = _package_path(path)
    try:
        data = PACKAGE_FILES.read(queue.engine, job.id, job.package_path, inside)
    except KeyError:
        raise Problem(404, "Not found", f"the package of job {job_id} has no {inside}") from None
    media = MEDIA_TYPES.get(Path(inside).suffix.lower(), "application/octet-stream")
    return Response(data, media_type=media, headers={"Cache-Control": "private, max-age=86400"})


@router.get("/{job_id}/task", responses={404: {"description": "no such job"}})
def job_task(job_id: str, queue: QueueDep, who: PrincipalDep) -> JSONResponse:
    """The task as submitted."""
    return JSONResponse(json.loads(_load(queue, job_id, who).task_json))


@router.get("/{job_id}/report", responses={409: {"description": "not finished"}})
def job_report(job_id: str, queue: QueueDep, who: PrincipalDep) -> JSONResponse:
    """The search's full report of an ended job: figures, the best cost over time
    (``history``), and for a job without a design the closest partial design and its
    evaluation (``closest``: which frames it misses and why)."""
    job = _load(queue, job_id, who)
    if job.status not in TERMINAL:
        raise Problem(409, "Job not finished", f"job {job_id} is {job.status}")
    return JSONResponse(json.loads(job.result_json or "{}"))


def download_name(job: Job) -> str:
    """The package's file name for Content-Disposition (RFC 6266): the task name reduced
    to letters, digits, dot, dash and underscore (no path, no quote), then the job's id."""
    stem = re.sub(r"[^A-Za-z0-9._-]+", "_", job.task_name or "").strip("._-")[:60] or "arm"
    return f"{stem}-{job.id[:8]}.zip"


@router.get(
    "/{job_id}/events",
    response_class=StreamingResponse,
    responses={200: {"content": {"text/event-stream": {}}}},
)
async def job_events(
    job_id: str, request: Request, queue: QueueDep, settings: SettingsDep, who: PrincipalDep
) -> StreamingResponse:
    """Server-Sent Events: the job at each change, then ``end`` when it has ended. A
    stream watches the job's version (a light read) and loads the job only when it
    changed; at most ``max_streams`` are open at once (then 503 with Retry-After)."""
    _load(queue, job_id, who)
    streams: StreamCount = request.app.state.streams
    mine = streams.of.get(who.tenant, 0)
    if streams.open >= settings.max_streams or mine >= settings.max_streams_per_tenant:
        raise Problem(
            503,
            "Too many event streams",
            f"{streams.open} event streams are open ({mine} of yours), the most this server keeps",
            headers={"Retry-After": "5"},
        )
    streams.open += 1
    streams.of[who.tenant] = mine + 1

    async def stream() -> AsyncIterator[str]:
        seen = -1
        quiet = 0.0
        try:
            while True:
                now = await asyncio.to_thread(queue.version, job_id)
                if now is None:
                    return
                version, status = now
                if version != seen:
                    job = await asyncio.to_thread(_load, queue, job_id, who)
                    seen = job.version
                    data = json.dumps(job_out(job).model_dump(mode="json"))
                    yield f"id: {job.version}\nevent: job\ndata: {data}\n\n"
                    quiet = 0.0
                    status = JobStatus(job.status)
                if status.terminal:
                    yield f"event: end\ndata: {json.dumps({'status': str(status)})}\n\n"
                    return
                if await request.is_disconnected():
                    return
                await asyncio.sleep(settings.events_poll_s)
                quiet += settings.events_poll_s
                if quiet >= 15:
                    yield ": keep-alive\n\n"
                    quiet = 0.0
        finally:
            streams.open -= 1
            streams.of[who.tenant] -= 1

    return StreamingResponse(
        stream(), media_type="text/event-stream", headers={"Cache-Control": "no-cache"}
    )


class StreamCount:
    """How many event streams are open, in all and per tenant (the app's, touched only on
    its event loop)."""

    def __init__(self) -> None:
        self.open = 0
        self.of: dict[str, int] = {}
