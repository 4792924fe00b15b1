"""/v1/tasks/validate: a dry run of a job's submission, so that a form can place the
server's own 422s beside its inputs before anything is queued."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, Request
from pydantic import BaseModel, Field

from service.auth import PrincipalDep
from service.bodies import parsed_body, request_body
from service.deps import SettingsDep
from service.routes.jobs import api_catalog, check_job, total_frames
from service.schemas import JobCreate

router = APIRouter(prefix="/v1/tasks", tags=["tasks"])


class TaskCheck(BaseModel):
    """A body that would be accepted as a job: its catalog, trajectories and frames."""

    valid: bool = Field(default=True, description="always true: an invalid body is a 422")
    catalog: str
    catalog_version: str
    trajectories: int
    frames: int = Field(description="frames in all, after resampling")


@router.post(
    "/validate",
    response_model=TaskCheck,
    responses={422: {"description": "invalid: each problem names its field"}},
    openapi_extra=request_body(JobCreate),
)
def validate_task(
    body: Annotated[JobCreate, Depends(parsed_body(JobCreate))],
    who: PrincipalDep,
    settings: SettingsDep,
    request: Request,
) -> TaskCheck:
    """Check a job's body (task, catalog, options) as POST /v1/jobs would, and queue
    nothing: 200 when it would be accepted, else the same 422 problem."""
    catalog = api_catalog(request, who.tenant, body.catalog)
    check_job(body, catalog, settings.max_job_frames, settings.max_time_limit_s)
    return TaskCheck(
        catalog=catalog.name,
        catalog_version=catalog.version,
        trajectories=len(body.task.trajectories),
        frames=total_frames(body),
    )
