"""What an evaluation finds: per-frame results, per-joint loads, a verdict and reasons."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from core.model.reasons import Reason

if TYPE_CHECKING:
    from core.motion.dynamics import MotionResult


@dataclass(frozen=True, slots=True)
class FrameResult:
    """One target frame: joint values (rad), the errors (m, rad) of the arm's ``tcp`` (its
    tool point) against the frame, contacts and clearances (m).

    ``collisions``: obstacle names hit, and ``self:<part>/<part>`` for self-contacts.
    ``clearance_m``: least distance to each obstacle and to the arm itself (key
    ``self``), when clearances were computed; negative or zero means contact.
    """

    q_rad: tuple[float, ...]
    position_error_m: float
    orientation_error_rad: float
    reached: bool
    collisions: tuple[str, ...] = ()
    clearance_m: tuple[tuple[str, float], ...] = ()
    within_limits: bool = True

    def to_json(self) -> dict[str, Any]:
        return {
            "q_rad": [round(v, 9) for v in self.q_rad],
            "position_error_m": _num(self.position_error_m),
            "orientation_error_rad": _num(self.orientation_error_rad),
            "reached": self.reached,
            "collisions": list(self.collisions),
            "clearance_m": {k: _num(v) for k, v in self.clearance_m},
            "within_limits": self.within_limits,
        }


@dataclass(frozen=True, slots=True)
class TrajectoryResult:
    """One trajectory followed from one first-frame solution (a branch)."""

    name: str
    frames: tuple[FrameResult, ...]
    times_s: tuple[float, ...] | None
    max_joint_step_rad: float
    max_joint_speed_rad_s: tuple[float, ...] | None

    def to_json(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "max_joint_step_rad": _num(self.max_joint_step_rad),
            "max_joint_speed_rad_s": (
                None
                if self.max_joint_speed_rad_s is None
                else [_num(v) for v in self.max_joint_speed_rad_s]
            ),
            "times_s": None if self.times_s is None else list(self.times_s),
            "frames": [f.to_json() for f in self.frames],
        }


@dataclass(frozen=True, slots=True)
class JointLoad:
    """The largest static (gravity) torque at one joint over all frames, with payload."""

    joint: int
    part_id: str
    max_torque_nm: float
    continuous_torque_nm: float
    trajectory: str
    frame: int

    @property
    def ok(self) -> bool:
        return self.max_torque_nm <= self.continuous_torque_nm

    def to_json(self) -> dict[str, Any]:
        return {
            "joint": self.joint,
            "part": self.part_id,
            "max_torque_nm": _num(self.max_torque_nm),
            "continuous_torque_nm": self.continuous_torque_nm,
            "trajectory": self.trajectory,
            "frame": self.frame,
            "ok": self.ok,
        }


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
    ik_error: float
    frames_reached: int
    frames_total: int
    design: str = ""
    frames_evaluated: int = 0
    stats: dict[str, float] = field(default_factory=dict)
    motion: MotionResult | None = None  # when the dynamic checks ran

    def to_json(self) -> dict[str, Any]:
        return {
            "ok": self.ok,
            "design": self.design,
            "matched_frame": "tcp",
            "reasons": [r.to_json() for r in self.reasons],
            "ik_error": _num(self.ik_error),
            "frames_reached": self.frames_reached,
            "frames_total": self.frames_total,
            "frames_evaluated": self.frames_evaluated,
            "loads": [ld.to_json() for ld in self.loads],
            "trajectories": [t.to_json() for t in self.trajectories],
            "motion": None if self.motion is None else self.motion.to_json(),
        }


def _num(value: float) -> float | None:
    return None if not math.isfinite(value) else round(float(value), 9)
