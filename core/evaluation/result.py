"""What an evaluation finds: per-frame results, per-joint loads, a verdict and reasons."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated

from pydantic import Field, computed_field

from core.model.reasons import Reason
from core.model.serial import BY_ALIAS, Num9, Pairs
from core.motion.results import CyclePlan, MotionResult


@dataclass(frozen=True, slots=True)
class FrameResult:
    """One target frame: joint values (rad), the errors (m, rad) of the arm's ``tcp`` (its
    tool point) against the frame, contacts and clearances (m).

    ``collisions``: obstacle names hit, and ``self:<part>/<part>`` for self-contacts.
    ``clearance_m``: least distance to each obstacle and to the arm itself (key
    ``self``), when clearances were computed; negative or zero means contact.
    """

    q_rad: tuple[Num9, ...]
    position_error_m: Num9
    orientation_error_rad: Num9
    reached: bool
    collisions: tuple[str, ...] = ()
    clearance_m: Pairs = ()
    within_limits: bool = True


@dataclass(frozen=True, slots=True)
class TrajectoryResult:
    """One trajectory followed from one first-frame solution (a branch)."""

    name: str
    frames: tuple[FrameResult, ...]
    times_s: tuple[float, ...] | None
    max_joint_step_rad: Num9
    max_joint_speed_rad_s: tuple[Num9, ...] | None


@dataclass(frozen=True, slots=True)
class JointLoad:
    """The largest static (gravity) torque at one joint over all frames, with payload."""

    __pydantic_config__ = BY_ALIAS

    joint: int
    part_id: Annotated[str, Field(alias="part")]
    max_torque_nm: Num9
    continuous_torque_nm: float
    trajectory: str
    frame: int

    @computed_field  # type: ignore[prop-decorator]
    @property
    def ok(self) -> bool:
        return self.max_torque_nm <= self.continuous_torque_nm


@dataclass(frozen=True, slots=True)
class Evaluation:
    """The verdict on one design for one task, and everything behind it.

    ``ik_error``: mean over evaluated frames of position error (m) plus weighted
    orientation error (0.1 m/rad by default): the search's measure of progress. Errors
    are those of the ``tcp`` frame (the tool point) against the task's frames.
    """

    ok: bool
    reasons: tuple[Reason, ...]
    trajectories: tuple[TrajectoryResult, ...]
    loads: tuple[JointLoad, ...]
    ik_error: Num9
    frames_reached: int
    frames_total: int
    design: str = ""
    frames_evaluated: int = 0
    stats: Annotated[dict[str, float], Field(exclude=True)] = field(default_factory=dict)
    motion: MotionResult | None = None  # when the dynamic checks ran
    cycle: CyclePlan | None = None  # a task with a cycle: its order and transitions

    @computed_field  # type: ignore[prop-decorator]
    @property
    def matched_frame(self) -> str:
        """The arm's frame matched to the task's frames: its tool point."""
        return "tcp"
