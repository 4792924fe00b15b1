"""Why a design fails a task: a code and a sentence, with the frames, obstacle or joint
it concerns. The evaluator, the dynamic checks and the search all say it this way."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class ReasonCode(StrEnum):
    """Why a design fails a task."""

    INCOMPLETE = "incomplete"
    WRONG_END_EFFECTOR = "wrong_end_effector"
    UNREACHABLE = "unreachable"
    COLLISION = "collision"
    SELF_COLLISION = "self_collision"
    JOINT_LIMIT = "joint_limit"
    DISCONTINUITY = "discontinuity"
    OVER_SPEED = "over_speed"
    OVER_TORQUE = "over_torque"
    OVER_ENVELOPE = "over_envelope"
    OVER_RMS = "over_rms"
    TOO_SLOW = "too_slow"
    TRACKING = "tracking"
    NO_TRANSITION = "no_transition"
    HOME = "home"


@dataclass(frozen=True, slots=True)
class Reason:
    """One reason for a failed verdict, with the frames, obstacle or joint it concerns.

    ``joint`` is 1-based (``joint_1`` of the URDF); frames are 0-based indices into the
    (resampled) trajectory.
    """

    code: ReasonCode
    message: str
    trajectory: str | None = None
    frames: tuple[int, ...] = ()
    obstacle: str | None = None
    joint: int | None = None
