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
from core.model.targets import ToolLoad

Array = NDArray[np.float64]
TORQUE_SLACK = 1e-6  # relative; the timing's limits hold at its grid, samples lie between
HOME = "home"  # the name of a task's home in the cycle


def dwell_name(trajectory: str) -> str:
    """The name of the dwell at the end of ``trajectory`` in the cycle."""
    return f"dwell:{trajectory}"


@dataclass(frozen=True)
class TimedTrajectory:
    """One trajectory's timed motion, sampled every ``dt`` from t = 0.

    ``t_s`` (m,), ``q_rad``, ``qd_rad_s``, ``qdd_rad_s2``, ``tau_nm`` (m, nq);
    ``frame_times_s``: the time at each of the trajectory's frames; ``load``: the
    process's load on the tool all along it (in ``tau_nm``), if any.
    """

    name: str
    t_s: Array
    q_rad: Array
    qd_rad_s: Array
    qdd_rad_s2: Array
    tau_nm: Array
    frame_times_s: Array
    load: ToolLoad | None = None

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1]) if len(self.t_s) else 0.0


@dataclass(frozen=True, slots=True)
class Transition:
    """A planned move from the end of ``start`` to the start of ``end`` (trajectory
    names, or ``home``): its corners (rad; first and last the two ends), whether a planner
    was needed (the straight joint path was not clear), and the time planning took."""

    start: str
    end: str
    waypoints_rad: tuple[tuple[Num9, ...], ...]
    planned: bool
    planning_s: Num9

    @property
    def name(self) -> str:
        return f"transition:{self.start}->{self.end}"


@dataclass(frozen=True, slots=True)
class CyclePlan:
    """The cycle: trajectories in ``order`` (names), the home's joint values (rad) when
    the task has one, and the transitions in the order they are made (home to the first
    trajectory, between each two, the last back home)."""

    order: tuple[str, ...]
    home_rad: tuple[Num9, ...] | None
    transitions: tuple[Transition, ...]
    planning_s: Num9

    def segments(self) -> list[tuple[str, str]]:
        """The cycle in order as (kind, name): "transition" or "trajectory"."""
        into = {t.end: t for t in self.transitions}
        out: list[tuple[str, str]] = []
        for name in self.order:
            if name in into:
                out.append(("transition", into[name].name))
            out.append(("trajectory", name))
        if self.home_rad is not None and HOME in into:
            out.append(("transition", into[HOME].name))
        return out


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
class SegmentTiming:
    """One segment of the cycle: a trajectory, a transition (``transition:a->b``) or a
    dwell (``dwell:<trajectory>``), from ``start_s`` of the cycle for ``duration_s``."""

    kind: str
    name: str
    start_s: Num6
    duration_s: Num6


@dataclass(frozen=True, slots=True)
class MotionResult:
    """The timed motion of a design, its joints' figures, its simulated run, and the
    reasons it fails (none: it carries the task at this speed). ``limiting_joint``
    (1-based) is the joint whose limits the motion uses most. ``trajectories``: each
    trajectory's duration and frame times (in the task's order); ``segments``: the whole
    cycle in order, transitions and dwells included; ``sampled``: each trajectory's
    sampled motion (task order) and ``cycle``: every segment's, in the cycle's order
    (neither written to JSON, so empty in a result read back from it)."""

    trajectories: tuple[TrajectoryTiming, ...]
    joints: tuple[JointDynamics, ...]
    limiting_joint: int | None
    simulation: SimulationResult | None
    reasons: tuple[Reason, ...]
    segments: tuple[SegmentTiming, ...] = ()
    sampled: Annotated[
        tuple[InstanceOf[TimedTrajectory], ...], Field(exclude=True), SkipJsonSchema()
    ] = ()
    cycle: Annotated[
        tuple[InstanceOf[TimedTrajectory], ...], Field(exclude=True), SkipJsonSchema()
    ] = ()

    @property
    def ok(self) -> bool:
        return not self.reasons

    @computed_field  # type: ignore[prop-decorator]
    @property
    def cycle_time_s(self) -> float:
        """s: the whole cycle (its trajectories, transitions and dwells)."""
        if self.segments:
            return round(sum(s.duration_s for s in self.segments), 6)
        return round(sum(t.duration_s for t in self.trajectories), 6)
