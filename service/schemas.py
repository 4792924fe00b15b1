"""Request and response bodies of the API (separate models, frozen, strict)."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, Field

from core.model.catalog import DEFAULT_CATALOG
from core.model.schema_types import Strict
from core.model.task import Task
from core.search.result import EndCause
from jobs.contract import JobOptions, JobStatus


class JobCreate(Strict):
    task: Task
    catalog: str = Field(default=DEFAULT_CATALOG, min_length=1, max_length=200)
    options: JobOptions = JobOptions()


class Progress(BaseModel):
    expanded: int = 0
    generated: int = 0
    evaluations: int = 0
    lower_bound: float | None = None
    best_cost: float | None = None
    gap: float | None = None
    elapsed_s: float = 0.0
    best_design: str = ""


class JointDynamicsOut(BaseModel):
    """One joint along the timed motion (N·m, s, rad/s)."""

    joint: int
    part: str
    peak_torque_nm: float
    peak_time_s: float
    envelope_at_peak_nm: float
    rms_torque_nm: float
    continuous_torque_nm: float
    max_speed_rad_s: float
    no_load_speed_rad_s: float
    within_envelope: bool
    within_rating: bool


class SimulationOut(BaseModel):
    """The simulated run's tcp errors against the task frames (m, rad)."""

    max_position_error_m: float
    rms_position_error_m: float
    max_orientation_error_rad: float
    within_tolerance: bool


class MotionOut(BaseModel):
    """The design's timed motion: cycle time (s), the joint that limits it, each joint's
    figures and the simulated run."""

    cycle_time_s: float
    limiting_joint: int | None
    joints: list[JointDynamicsOut]
    simulation: SimulationOut | None


class QuickScoreOut(BaseModel):
    frame_stride: int
    max_frames: int | None = Field(
        default=None, description="of a trajectory, on long paths (the binding ones and evenly)"
    )
    starts: int


class ThoroughScoreOut(BaseModel):
    starts: int
    screen_starts: int
    branches: int
    max_joint_step_rad: float
    recovery_substeps: int
    relaxed_screen_starts: int | None = None  # with link lengths relaxed
    member_screen_starts: int | None = None


class GoalEvaluationOut(BaseModel):
    frame_stride: int
    starts: int
    branches: int
    recovery_substeps: int
    collisions: bool
    max_joint_step_rad: float
    in_contact_again_from: dict[str, int] | None = Field(
        default=None,
        description="an evaluation whose branches all end in contact is run again from "
        "these starts, following up to these branches",
    )


class AcceptanceOut(BaseModel):
    """The acceptance test a result's design passed, and "optimal" is proven under."""

    quick_score: QuickScoreOut
    thorough_score: ThoroughScoreOut | None
    goal_evaluation: GoalEvaluationOut
    variants_ranked: int
    dynamics: bool
    link_lengths: Literal["relaxed", "each"] = "each"


class ResultSummary(BaseModel):
    design: str
    cost: float | None
    gap: float | None
    status: str
    message: str
    proven_optimal: bool = Field(
        default=False, description="no design the search admits is cheaper (within ε)"
    )
    first_found_s: float | None = None
    motion: MotionOut | None = None
    acceptance: AcceptanceOut | None = None


class JobOut(BaseModel):
    id: str
    status: JobStatus
    task_name: str
    catalog: str
    options: JobOptions
    created_at: str
    started_at: str | None
    finished_at: str | None
    attempts: int
    cancel_requested: bool
    progress: Progress | None
    result: ResultSummary | None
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
    catalog: str = Field(default=DEFAULT_CATALOG, min_length=1, max_length=200)
