"""The task format (JSON; lengths in m, angles in rad, times in s) and its validation.

`parse_task` turns JSON into a frozen `Task` or raises `InvalidTask` naming every field
at fault. `Task.model_json_schema()` is the published JSON Schema.
"""

from __future__ import annotations

import base64
import binascii
import math
from collections.abc import Mapping
from typing import Annotated, Any, Literal

from pydantic import Field, ValidationError, field_validator, model_validator

from core.errors import FieldProblem, InvalidTask
from core.model.schema_types import (
    BoxIn,
    CylinderIn,
    Name,
    PoseIn,
    SphereIn,
    Strict,
    Vec3,
    check_one_shape,
)
from core.model.stl import StlError, parse_stl

MAX_TRAJECTORIES = 16
MAX_FRAMES = 2000
MAX_OBSTACLES = 64
MAX_MESH_BASE64_CHARS = 4_000_000
MAX_DURATION_S = 3600.0
MAX_TIME_S = 86_400.0
MAX_OBJECTIVE_WEIGHT = 1e6


class FrameIn(PoseIn):
    """A target tool frame in the world, with an optional time ``t`` (s)."""

    t: Annotated[float, Field(ge=0, le=MAX_TIME_S, allow_inf_nan=False, strict=True)] | None = (
        Field(default=None, description="s from the trajectory's start")
    )


MAX_FORCE_N = 10_000.0
MAX_TORQUE_NM = 1_000.0
Force = Annotated[float, Field(ge=-MAX_FORCE_N, le=MAX_FORCE_N, allow_inf_nan=False, strict=True)]
Moment = Annotated[
    float, Field(ge=-MAX_TORQUE_NM, le=MAX_TORQUE_NM, allow_inf_nan=False, strict=True)
]
MAX_HOME_JOINTS = 32
JointValue = Annotated[
    float, Field(ge=-4 * math.pi, le=4 * math.pi, allow_inf_nan=False, strict=True)
]


class WrenchIn(Strict):
    """The load a process puts on the tool (drilling, polishing), held along its
    trajectory and its dwell: a force (N) and a torque (N·m) acting on the tool at its
    tool point, along the axes of ``frame`` (the tool point's own, or the world's)."""

    force_n: tuple[Force, Force, Force] = Field(
        default=(0.0, 0.0, 0.0), description="N, on the tool at its tool point"
    )
    torque_nm: tuple[Moment, Moment, Moment] = Field(
        default=(0.0, 0.0, 0.0), description="N·m, on the tool about its tool point"
    )
    frame: Literal["tcp", "world"] = Field(
        default="tcp", description="the axes the force and torque are given along"
    )


class HomeIn(Strict):
    """Where the cycle starts and ends: joint values (rad, one per joint of the design)
    or a tool pose (reached by IK, any branch)."""

    joints: tuple[JointValue, ...] | None = Field(
        default=None, min_length=1, max_length=MAX_HOME_JOINTS, description="rad, joint 1 first"
    )
    pose: PoseIn | None = Field(default=None, description="the tool point's pose in the world")

    @model_validator(mode="after")
    def _one(self) -> HomeIn:
        if (self.joints is None) == (self.pose is None):
            raise ValueError("give one of joints or pose")
        return self


class TrajectoryIn(Strict):
    name: Name = "trajectory"
    samples: Annotated[int, Field(strict=True)] | None = Field(
        default=None,
        ge=2,
        le=MAX_FRAMES,
        description=(
            "resample the trajectory to this many frames, linear in position and slerp in "
            "rotation: evenly in time when the frames have t, else evenly along the path, "
            "measured as metres travelled plus 0.1 m per radian turned"
        ),
    )
    frames: tuple[FrameIn, ...] = Field(min_length=1, max_length=MAX_FRAMES)
    duration_s: (
        Annotated[float, Field(gt=0, le=MAX_DURATION_S, allow_inf_nan=False, strict=True)] | None
    ) = Field(default=None, description="the most time the trajectory may take (s)")
    max_tcp_speed_m_s: (
        Annotated[float, Field(gt=0, le=10, allow_inf_nan=False, strict=True)] | None
    ) = Field(default=None, description="the tool point's top speed along the path (m/s)")
    max_tcp_acceleration_m_s2: (
        Annotated[float, Field(gt=0, le=100, allow_inf_nan=False, strict=True)] | None
    ) = Field(default=None, description="the tool point's top acceleration (m/s²)")
    dwell_s: (
        Annotated[float, Field(ge=0, le=MAX_DURATION_S, allow_inf_nan=False, strict=True)] | None
    ) = Field(default=None, description="time (s) held still at the last frame")
    wrench: WrenchIn | None = Field(
        default=None, description="the load the process puts on the tool along the trajectory"
    )

    @model_validator(mode="after")
    def _times(self) -> TrajectoryIn:
        timed = [f.t is not None for f in self.frames]
        if any(timed) and not all(timed):
            raise ValueError("give t on every frame or on none")
        given = [self.duration_s is not None, self.max_tcp_speed_m_s is not None]
        if all(timed) and any(given):
            raise ValueError(
                "frames with t are timed already: drop duration_s and max_tcp_speed_m_s"
            )
        if all(given):
            raise ValueError("give duration_s or max_tcp_speed_m_s, not both")
        if self.max_tcp_acceleration_m_s2 is not None and self.max_tcp_speed_m_s is None:
            raise ValueError("max_tcp_acceleration_m_s2 goes with max_tcp_speed_m_s")
        if all(timed):
            times = [f.t for f in self.frames]
            for i in range(1, len(times)):
                if not times[i] > times[i - 1]:  # type: ignore[operator]
                    raise ValueError(
                        f"t must increase: frame {i} has t={times[i]} <= {times[i - 1]}"
                    )
        if self.samples is not None and len(self.frames) < 2:
            raise ValueError("resampling (samples) needs at least two frames")
        return self


class ToleranceIn(Strict):
    position: Annotated[float, Field(gt=0, le=1, allow_inf_nan=False, strict=True)] = Field(
        default=0.002, description="m"
    )
    orientation: Annotated[float, Field(gt=0, le=3.1416, allow_inf_nan=False, strict=True)] = Field(
        default=0.035, description="rad"
    )
    free_axis: Literal["x", "y", "z"] | None = Field(
        default=None, description="tool axis that must match; rotation about it is free"
    )


class MeshIn(Strict):
    stl_base64: str = Field(min_length=1, max_length=MAX_MESH_BASE64_CHARS)
    scale: Annotated[float, Field(gt=0, le=1000, allow_inf_nan=False, strict=True)] = 1.0

    @field_validator("stl_base64")
    @classmethod
    def _readable(cls, value: str) -> str:
        try:
            parse_stl(base64.b64decode(value, validate=True))
        except (binascii.Error, StlError) as exc:
            raise ValueError(f"not a base64-encoded STL mesh: {exc}") from None
        return value

    def triangles(self) -> Any:
        return parse_stl(base64.b64decode(self.stl_base64)) * self.scale


class ObstacleIn(Strict):
    name: Name
    box: BoxIn | None = None
    cylinder: CylinderIn | None = None
    sphere: SphereIn | None = None
    mesh: MeshIn | None = None
    pose: PoseIn = PoseIn()

    @model_validator(mode="after")
    def _one_shape(self) -> ObstacleIn:
        check_one_shape(self)
        return self


class PayloadIn(Strict):
    mass: Annotated[float, Field(ge=0, le=100, allow_inf_nan=False, strict=True)] = 0.0
    com: Vec3 = Field(default=(0.0, 0.0, 0.0), description="m, in the tool frame")


PartObjective = Literal["count", "price", "mass"]
Objective = (
    PartObjective
    | tuple[PartObjective, Literal["cycle_time"]]
    | dict[
        str,
        Annotated[float, Field(ge=0, le=MAX_OBJECTIVE_WEIGHT, allow_inf_nan=False, strict=True)],
    ]
)


MAX_CLEARANCE_M = 0.5  # a clearance above this is a typo for millimetres
MAX_REGION_M = 10.0  # a base region's edge (m): a cell, not a hall
MAX_REGION_STEP_M = 1.0
RegionEdge = Annotated[float, Field(ge=0, le=MAX_REGION_M, allow_inf_nan=False, strict=True)]
RegionYaw = Annotated[
    float, Field(ge=-2 * math.pi, le=2 * math.pi, allow_inf_nan=False, strict=True)
]


class RegionIn(Strict):
    """Where the base may stand: a box of positions of its origin centred on the base's
    ``xyz`` (edges along the world axes), and a range of yaw about the world z added to
    its orientation."""

    size_m: tuple[RegionEdge, RegionEdge, RegionEdge] = Field(
        default=(0.0, 0.0, 0.0), description="the box's edge lengths along world x, y, z (m)"
    )
    yaw_rad: tuple[RegionYaw, RegionYaw] = Field(
        default=(0.0, 0.0),
        description="the least and most yaw (rad) about the world z added to the base's "
        "orientation",
    )
    step_m: (
        Annotated[float, Field(gt=0, le=MAX_REGION_STEP_M, allow_inf_nan=False, strict=True)] | None
    ) = Field(
        default=None,
        description="the grid (m) the chosen position snaps to, counted from the box's "
        "centre along each axis; none: any position in the box",
    )
    prefer: Literal["centre", "clearance"] | None = Field(
        default=None,
        description="among the base positions the design found does the task from, the one "
        "nearest the region's centre, or the one farthest from the obstacles (a tie-breaker: "
        "the objective still decides the design); none: the first found",
    )

    @model_validator(mode="after")
    def _yaw_range(self) -> RegionIn:
        lo, hi = self.yaw_rad
        if lo > hi:
            raise ValueError(f"yaw_rad is [least, most]: {lo} > {hi}")
        if hi - lo > 2 * math.pi:
            raise ValueError(f"yaw_rad spans {hi - lo:.6g} rad, more than a turn (2π)")
        return self


class BaseIn(PoseIn):
    """Where the arm stands: a pose, and optionally a region around it that the search
    places the base in (`RegionIn`)."""

    region: RegionIn | None = None


class Task(Strict):
    """A design task: where the arm stands, what its tool must follow, what is in the way."""

    name: Name = "task"
    base: BaseIn = BaseIn()
    end_effector: str = Field(min_length=1)
    trajectories: tuple[TrajectoryIn, ...] = Field(min_length=1, max_length=MAX_TRAJECTORIES)
    tolerance: ToleranceIn = ToleranceIn()
    obstacles: tuple[ObstacleIn, ...] = Field(default=(), max_length=MAX_OBSTACLES)
    payload: PayloadIn = PayloadIn()
    objective: Objective = "count"
    cycle_time_s: (
        Annotated[float, Field(gt=0, le=MAX_DURATION_S, allow_inf_nan=False, strict=True)] | None
    ) = Field(
        default=None,
        description="the most time the whole cycle may take (s): its trajectories, the "
        "transitions between them and its dwells",
    )
    order: Literal["as_listed", "any"] = Field(
        default="as_listed",
        description="the order the trajectories are done in: as listed, or any (the planner "
        "picks the shortest)",
    )
    home: HomeIn | None = Field(
        default=None,
        description="where the cycle starts and ends; none: it starts at the first "
        "trajectory and ends at the last",
    )
    clearance_m: Annotated[float, Field(ge=0.0, le=MAX_CLEARANCE_M, allow_inf_nan=False)] | None = (
        Field(
            default=None,
            description="the least distance (m) the arm's moving parts keep from every obstacle "
            "at every frame (the end effector, which works at them, and the parts fixed to the "
            "base must only not touch them); none or 0: the arm may touch them",
        )
    )

    @model_validator(mode="after")
    def _unique_names(self) -> Task:
        for what, names in (
            ("obstacle", [o.name for o in self.obstacles]),
            ("trajectory", [t.name for t in self.trajectories]),
        ):
            seen: set[str] = set()
            for n in names:
                if n in seen:
                    raise ValueError(f"{what} names must be unique: {n!r} appears twice")
                seen.add(n)
        if self.home is not None and "home" in seen:
            raise ValueError("a task with a home must not name a trajectory 'home'")
        return self

    @property
    def has_cycle(self) -> bool:
        """Whether the arm moves between trajectories (more than one, or a home)."""
        return len(self.trajectories) > 1 or self.home is not None


def _problems(exc: ValidationError) -> list[FieldProblem]:
    return validation_problems(list(exc.errors()))


def validation_problems(errors: list[Any]) -> list[FieldProblem]:
    """Field problems of pydantic errors (dicts with ``loc``, ``msg``, ``type``)."""
    locs = [tuple(str(p) for p in e["loc"]) for e in errors]
    out = []
    for err, loc in zip(errors, locs, strict=True):
        # a failed item makes its enclosing list "too short" as well: report the item only
        if err["type"] == "too_short" and any(o[: len(loc)] == loc and o != loc for o in locs):
            continue
        # pydantic adds union members and validator names to locations; they are not fields
        fields = [p for p in loc if not p.startswith(("function-", "literal[", "dict["))]
        out.append(FieldProblem(".".join(fields), err["msg"].removeprefix("Value error, ")))
    return out


def parse_task(data: Mapping[str, Any] | Any) -> Task:
    """Validate task JSON (already decoded); raise `InvalidTask` naming each bad field."""
    if not isinstance(data, Mapping):
        raise InvalidTask([FieldProblem("", "a task is a JSON object")])
    try:
        return Task.model_validate(data)
    except ValidationError as exc:
        raise InvalidTask(_problems(exc)) from None


def task_json_schema() -> dict[str, Any]:
    """The JSON Schema of the task format."""
    schema = Task.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "armsynth task"
    return schema


__all__ = ["Task", "parse_task", "task_json_schema"]
