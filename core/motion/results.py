"""What the dynamic checks find, as results: a trajectory's timed motion, each joint's
figures along it, the simulated run's errors, and the verdict on the motion. Light to
import (numpy and pydantic only): the job contract and the API read these types without
loading the timing (TOPP-RA) or the simulator (MuJoCo)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import numpy as np
from numpy.typing import NDArray
from pydantic import Field, InstanceOf, computed_field
from pydantic.json_schema import SkipJsonSchema

from core.model.reasons import Reason
from core.model.serial import BY_ALIAS, Num6, Num9

Array = NDArray[np.float64]
TORQUE_SLACK = 1e-6  # relative; the timing's limits hold at its grid, samples lie between


@dataclass(frozen=True)
class TimedTrajectory:
    """One trajectory's timed motion, sampled every ``dt`` from t = 0.

    ``t_s`` (m,), ``q_rad``, ``qd_rad_s``, ``qdd_rad_s2``, ``tau_nm`` (m, nq);
    ``frame_times_s``: the time at each of the trajectory's frames.
    """

    name: str
    t_s: Array
    q_rad: Array
    qd_rad_s: Array
    qdd_rad_s2: Array
    tau_nm: Array
    frame_times_s: Array

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1]) if len(self.t_s) else 0.0


@dataclass(frozen=True, slots=True)
class SimulationResult:
    """How closely the simulated arm's ``tcp`` followed the task frames (m, rad)."""

    max_position_error_m: Num9
    rms_position_error_m: Num9
    max_orientation_error_rad: Num9
    rms_orientation_error_rad: Num9
    worst_trajectory: str
    worst_frame: int
    within_tolerance: bool
    simulated_s: Num6
    # (trajectory, t s, error m), for plots; not written to JSON
    frame_errors_m: Annotated[tuple[tuple[str, float, float], ...], Field(exclude=True)] = ()


@dataclass(frozen=True, slots=True)
class JointDynamics:
    """One joint along the timed motion.

    ``peak_torque_nm`` at ``peak_time_s`` of ``peak_trajectory``, where the joint turns
    at ``speed_at_peak_rad_s`` and the envelope gives ``envelope_at_peak_nm``: the
    sample that uses the envelope most. ``rms_torque_nm`` over the whole cycle against
    ``continuous_torque_nm``; ``max_speed_rad_s`` against the no-load speed.
    """

    __pydantic_config__ = BY_ALIAS

    joint: int
    part_id: Annotated[str, Field(alias="part")]
    peak_torque_nm: Num6
    peak_time_s: Num6
    peak_trajectory: str
    speed_at_peak_rad_s: Num6
    envelope_at_peak_nm: Num6
    rms_torque_nm: Num6
    continuous_torque_nm: float
    max_speed_rad_s: Num6
    no_load_speed_rad_s: float
    # the most of its limits the joint uses (1: all); not written to JSON
    utilisation: Annotated[float, Field(exclude=True)] = 0.0

    @computed_field  # type: ignore[prop-decorator]
    @property
    def within_envelope(self) -> bool:
        return self.peak_torque_nm <= self.envelope_at_peak_nm * (1 + TORQUE_SLACK) + 1e-9

    @computed_field  # type: ignore[prop-decorator]
    @property
    def within_rating(self) -> bool:
        return self.rms_torque_nm <= self.continuous_torque_nm


@dataclass(frozen=True, slots=True)
class TrajectoryTiming:
    """When one timed trajectory ends (s from its start) and reaches each of its frames."""

    name: str
    duration_s: Num6
    frame_times_s: tuple[Num6, ...]

    @staticmethod
    def of(timed: TimedTrajectory) -> TrajectoryTiming:
        times = tuple(float(v) for v in timed.frame_times_s)
        return TrajectoryTiming(timed.name, timed.duration_s, times)


@dataclass(frozen=True, slots=True)
class MotionResult:
    """The timed motion of a design, its joints' figures, its simulated run, and the
    reasons it fails (none: it carries the task at this speed). ``limiting_joint``
    (1-based) is the joint whose limits the motion uses most. ``trajectories``: each
    trajectory's duration and frame times; ``sampled``: the sampled motion itself (not
    written to JSON, so empty in a result read back from it)."""

    trajectories: tuple[TrajectoryTiming, ...]
    joints: tuple[JointDynamics, ...]
    limiting_joint: int | None
    simulation: SimulationResult | None
    reasons: tuple[Reason, ...]
    sampled: Annotated[
        tuple[InstanceOf[TimedTrajectory], ...], Field(exclude=True), SkipJsonSchema()
    ] = ()

    @property
    def ok(self) -> bool:
        return not self.reasons

    @computed_field  # type: ignore[prop-decorator]
    @property
    def cycle_time_s(self) -> float:
        """s: every trajectory in turn."""
        return round(sum(t.duration_s for t in self.trajectories), 6)
