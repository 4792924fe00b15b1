"""Request and response bodies of the API (separate models, frozen, strict)."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, Field

from core.defaults import DEFAULT_CATALOG
from core.model.schema_types import Strict
from core.model.task import Task
from core.search.result import EndCause, SearchProgress
from jobs.contract import JobOptions, JobResult, JobStatus

VERSION_PATTERN = r"^[0-9a-f]{16}$"  # a catalog's content version


class CatalogRef(Strict):
    """A catalog at a version: a shipped one's must be the version it ships at."""

    name: str = Field(min_length=1, max_length=200)
    version: str | None = Field(
        default=None, pattern=VERSION_PATTERN, description="16 hex digits; none: the newest"
    )


CatalogField = Field(
    default=DEFAULT_CATALOG,
    description="a shipped catalog's name or one of yours (its newest version), or "
    '{"name", "version"}',
)


class JobCreate(Strict):
    task: Task
    catalog: Annotated[str, Field(min_length=1, max_length=200)] | CatalogRef = CatalogField
    options: JobOptions = JobOptions()


class JobOut(BaseModel):
    id: str
    status: JobStatus
    task_name: str
    catalog: str
    catalog_version: str | None = Field(
        default=None, description="the version of the catalog the job runs on"
    )
    options: JobOptions
    created_at: str
    started_at: str | None
    finished_at: str | None
    attempts: int
    cancel_requested: bool
    progress: SearchProgress | None
    result: JobResult | None = Field(description="when a design was found")
    error: str | None
    verdict: str | None = Field(
        default=None,
        description=(
            "when the search has ended: 'proven optimal', 'not proven (gap N)' or 'no design', "
            "and why it ended"
        ),
    )
    ended_by: EndCause | None = Field(default=None, description="why the search ended")
    links: dict[str, str]


class JobPage(BaseModel):
    items: list[JobOut]
    next_cursor: str | None


class PartOut(BaseModel):
    id: str
    name: str
    kind: str
    label: str
    price: float
    mass_kg: float
    actuator: dict[str, Any] | None
    tool_xyz_m: list[float] | None
    input: dict[str, Any] | None
    output: dict[str, Any] | None
    output_in_part: dict[str, list[float]] | None = Field(
        default=None,
        description="the output interface in the part frame (xyz_m, quat_xyzw), an "
        "actuator's at joint zero (its output pose is given in the joint frame)",
    )
    geometry: list[dict[str, Any]] = Field(
        default_factory=list,
        description="collision shapes in the part frame: box (size_m), cylinder "
        "(radius_m, length_m, about z), sphere (radius_m) or mesh (url of its STL, scale), "
        "each with xyz_m and quat_xyzw",
    )
    cut_to_length: dict[str, Any] | None = Field(
        default=None,
        description="a link cut to any length: extension_range_m, price_per_m, mass_per_m; "
        "the entry is its shortest cut, and '<id>@<mm>mm' is the link cut to that extension",
    )
    cut_to_m: float | None = Field(
        default=None, description="a link cut from one cut to length: its extension (m)"
    )


class CatalogOut(BaseModel):
    name: str
    description: str
    currency: str
    part_count: int
    version: str = Field(description="the content version (16 hex digits)")
    source: Literal["shipped", "tenant"] = Field(description="shipped, or one of yours")
    extends: str | None = Field(default=None, description="the shipped catalog it extends")
    created_at: str | None = Field(default=None, description="when this version was pushed")
    size_bytes: int | None = Field(default=None, description="the size of its zip")
    versions: int = Field(default=1, description="how many versions the catalog has")


class CatalogDetail(CatalogOut):
    parts: list[PartOut]


class KitOut(BaseModel):
    """A kit of the catalog (a design its maker sells assembled)."""

    name: str
    design: str
    parts: list[dict[str, Any]]


class EvaluationRequest(Strict):
    design: dict[str, Any] = Field(description='{"parts": [{"part": id}, ...]}')
    task: Task
    catalog: Annotated[str, Field(min_length=1, max_length=200)] | CatalogRef = CatalogField
