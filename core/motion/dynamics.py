"""Dynamics of a design doing its task: a timed motion, torques along it, a simulated run.

`check_motion` times each trajectory's joint path (`core.motion.timing`), runs inverse dynamics
(Pinocchio RNEA, payload included) along it and judges every joint: the torque at each
sample against the torque-speed envelope at that sample's speed, and the RMS torque over
the whole cycle against the continuous rating. Then the trajectories' durations against
their ``duration_s`` and the task's ``cycle_time_s``. When all of that holds, the motion
is simulated in MuJoCo (`core.motion.simulate`, the arm with its self-contact pairs; the
obstacles are the evaluator's to check, at every frame) and the tool point must stay
within the task's tolerance. Reasons name the joint, the time and the figures.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from core.budget import Budget, check
from core.kinematics.arm import ArmModel, build_arm
from core.kinematics.prepared import PreparedTask
from core.model.design import Design
from core.model.parts import ActuatorSpec
from core.model.reasons import Reason, ReasonCode
from core.model.targets import ToolLoad
from core.motion.mjcf import design_to_mjcf
from core.motion.planning import PathChecker, PlanningOptions, subdivide
from core.motion.results import (
    HOME,
    CyclePlan,
    JointDynamics,
    MotionResult,
    SegmentTiming,
    TimedTrajectory,
    TrajectoryTiming,
    dwell_name,
)
from core.motion.simulate import SimulationOptions, simulate
from core.motion.timing import (
    TimingOptions,
    TimingRequest,
    held,
    slowed,
    time_trajectory,
)

Array = NDArray[np.float64]
MAX_SLOWDOWN = 50.0  # the most a freely timed motion is slowed to keep RMS torques rated
SLOWDOWN_STEPS = 12  # bisection steps: the factor to within 0.1 %
TRANSITION_KNOT_RAD = 0.25  # a transition's spline runs through its corners and points this close


@dataclass(frozen=True, slots=True)
class DynamicsOptions:
    """Settings of the dynamic checks; ``simulation`` None skips the simulated run."""

    timing: TimingOptions = field(default_factory=TimingOptions)
    simulation: SimulationOptions | None = field(default_factory=SimulationOptions)


def _requests(prepared: PreparedTask) -> list[TimingRequest]:
    tol = prepared.task.tolerance
    out = []
    for spec, targets in zip(prepared.task.trajectories, prepared.targets, strict=True):
        out.append(
            TimingRequest(
                spec.name,
                targets.times_s,
                spec.duration_s,
                spec.max_tcp_speed_m_s,
                spec.max_tcp_acceleration_m_s2,
                targets.tool_in_world,
                (tol.position, tol.orientation, tol.free_axis),
                ToolLoad.of(spec),
            )
        )
    return out


def joined(name: str, pieces: Sequence[TimedTrajectory]) -> TimedTrajectory:
    """Motions that each start where the last one ended, at rest, as one (t from 0)."""
    t = [pieces[0].t_s]
    offset = pieces[0].duration_s
    for piece in pieces[1:]:
        t.append(piece.t_s[1:] + offset)
        offset += piece.duration_s

    def stack(values: list[Array]) -> Array:
        return np.concatenate([values[0], *[v[1:] for v in values[1:]]])

    return TimedTrajectory(
        name,
        np.concatenate(t),
        stack([p.q_rad for p in pieces]),
        stack([p.qd_rad_s for p in pieces]),
        stack([p.qdd_rad_s2 for p in pieces]),
        stack([p.tau_nm for p in pieces]),
        np.array([0.0, offset]),
        pieces[0].load,
    )


def time_transition(
    arm: ArmModel,
    actuators: Sequence[ActuatorSpec],
    corners_rad: Array,
    name: str,
    checker: PathChecker,
    options: DynamicsOptions,
    budget: Budget | None = None,
) -> tuple[TimedTrajectory, bool]:
    """A planned transition timed as the trajectories are (TOPP-RA, the same limits; a
    spline through its corners, subdivided at `TRANSITION_KNOT_RAD`), and whether the
    timed motion is clear when checked densely (`PathChecker.first_contact`). When the
    spline rounds a corner into contact, the arm stops at every corner instead: each
    straight piece timed on its own, which runs exactly on the checked path."""

    def timed(corners: Array) -> TimedTrajectory:
        path = subdivide(corners, TRANSITION_KNOT_RAD)
        request = TimingRequest(name)
        return time_trajectory(
            arm.model, arm.tcp_frame, actuators, path, request, options.timing, budget
        )

    smooth = timed(corners_rad)
    if checker.first_contact(smooth.q_rad, budget) is None:
        return smooth, True
    pieces = [timed(corners_rad[i : i + 2]) for i in range(len(corners_rad) - 1)]
    stopping = joined(name, pieces)
    return stopping, checker.first_contact(stopping.q_rad, budget) is None


def joint_figures(
    motions: Sequence[TimedTrajectory], actuators: Sequence[ActuatorSpec], part_ids: Sequence[str]
) -> tuple[JointDynamics, ...]:
    """Each joint's peak against the envelope and RMS against the rating, over the cycle."""
    out = []
    for k, (actuator, part_id) in enumerate(zip(actuators, part_ids, strict=True)):
        worst = (-1.0, 0.0, "", 0.0, 0.0, 0.0)  # ratio, torque, trajectory, t, speed, envelope
        square_sum, span, top_speed, busy = 0.0, 0.0, 0.0, 0.0
        for m in motions:
            tau, speed = np.abs(m.tau_nm[:, k]), np.abs(m.qd_rad_s[:, k])
            available = actuator.available_torque_nm(speed)
            ratio = tau / np.maximum(available, 1e-12)
            i = int(np.argmax(ratio))
            if ratio[i] > worst[0]:
                worst = (
                    float(ratio[i]),
                    float(tau[i]),
                    m.name,
                    float(m.t_s[i]),
                    float(speed[i]),
                    float(available[i]),
                )
            if len(m.t_s) > 1:
                dt = np.diff(m.t_s)
                square_sum += float(np.sum(dt * (tau[:-1] ** 2 + tau[1:] ** 2) / 2))
                span += float(m.t_s[-1] - m.t_s[0])
                use = np.maximum(ratio, speed / actuator.max_speed_rad_s)
                busy += float(np.sum(dt * (use[:-1] + use[1:]) / 2))
            else:
                square_sum += float(tau[0] ** 2)
                span += 0.0
            top_speed = max(top_speed, float(speed.max()))
        rms = (square_sum / span) ** 0.5 if span > 0 else float(np.sqrt(square_sum))
        out.append(
            JointDynamics(
                k + 1,
                part_id,
                worst[1],
                worst[3],
                worst[2],
                worst[4],
                worst[5],
                rms,
                actuator.continuous_torque_nm,
                top_speed,
                actuator.max_speed_rad_s,
                busy / span if span > 0 else worst[0],
            )
        )
    return tuple(out)


def _reasons(
    prepared: PreparedTask,
    trajectories: Sequence[TimedTrajectory],
    motions: Sequence[TimedTrajectory],
    joints: Sequence[JointDynamics],
    limiting: int | None,
) -> list[Reason]:
    """What the motion breaks: ``trajectories`` in the task's order, ``motions`` the whole
    cycle."""
    reasons = []
    for j in joints:
        if not j.within_envelope:
            reasons.append(
                Reason(
                    ReasonCode.OVER_ENVELOPE,
                    f"joint_{j.joint} {j.part_id} needs {j.peak_torque_nm:.2f} N·m at "
                    f"t = {j.peak_time_s:.2f} s of {j.peak_trajectory!r}, envelope "
                    f"{j.envelope_at_peak_nm:.2f} at {j.speed_at_peak_rad_s:.2f} rad/s",
                    trajectory=j.peak_trajectory,
                    joint=j.joint,
                )
            )
        if not j.within_rating:
            reasons.append(
                Reason(
                    ReasonCode.OVER_RMS,
                    f"joint_{j.joint} {j.part_id} carries {j.rms_torque_nm:.2f} N·m RMS over "
                    f"the cycle, above its continuous rating {j.continuous_torque_nm:g} N·m",
                    joint=j.joint,
                )
            )
    limiter = (
        f"joint_{limiting} {joints[limiting - 1].part_id}" if limiting is not None else "no joint"
    )
    for spec, m in zip(prepared.task.trajectories, trajectories, strict=True):
        if spec.duration_s is not None and m.duration_s > spec.duration_s * (1 + 1e-9):
            reasons.append(
                Reason(
                    ReasonCode.TOO_SLOW,
                    f"{spec.name!r} takes at least {m.duration_s:.2f} s, the task allows "
                    f"{spec.duration_s:g} s ({limiter} limits it)",
                    trajectory=spec.name,
                    joint=limiting,
                )
            )
    cycle = sum(m.duration_s for m in motions)  # the whole cycle
    allowed = prepared.task.cycle_time_s
    if allowed is not None and cycle > allowed * (1 + 1e-9):
        reasons.append(
            Reason(
                ReasonCode.TOO_SLOW,
                f"the cycle takes at least {cycle:.2f} s, the task allows {allowed:g} s "
                f"({limiter} limits it)",
                joint=limiting,
            )
        )
    return reasons


def _sustainable(
    model: pin.Model,
    motions: tuple[TimedTrajectory, ...],
    free: Sequence[bool],
    actuators: Sequence[ActuatorSpec],
    part_ids: Sequence[str],
    options: DynamicsOptions,
    budget: Budget | None = None,
) -> tuple[TimedTrajectory, ...]:
    """The freely timed trajectories slowed uniformly, as little as needed, so that every
    joint's RMS torque over the cycle is within its continuous rating (the fastest
    motion the actuators can sustain); unchanged when it already is, or when no
    slow-down up to `MAX_SLOWDOWN` achieves it (the check then says so)."""

    def at(factor: float) -> tuple[TimedTrajectory, ...]:
        check(budget)
        return tuple(
            slowed(model, m, factor, options.timing) if f else m
            for m, f in zip(motions, free, strict=True)
        )

    def sustained(candidate: tuple[TimedTrajectory, ...]) -> bool:
        return all(j.within_rating for j in joint_figures(candidate, actuators, part_ids))

    if not any(free) or sustained(motions):
        return motions
    slowest = at(MAX_SLOWDOWN)
    if not sustained(slowest):
        return motions
    low, high = 1.0, MAX_SLOWDOWN
    for _ in range(SLOWDOWN_STEPS):
        middle = (low * high) ** 0.5
        if sustained(at(middle)):
            high = middle
        else:
            low = middle
    return at(high)


def check_motion(
    design: Design,
    prepared: PreparedTask,
    joint_paths: Sequence[Array],
    options: DynamicsOptions | None = None,
    budget: Budget | None = None,
    cycle: CyclePlan | None = None,
) -> MotionResult:
    """Time, load and simulate a complete design along its joint paths (one (frames, nq)
    array per trajectory, the IK solutions the evaluator found) and, for a task with a
    cycle, along the transitions the evaluator planned (``cycle``), with the dwells.
    ``budget`` is checked all along (`core.budget`): `OutOfBudget` leaves the check
    unfinished."""
    options = options or DynamicsOptions()
    catalog = prepared.catalog
    parts = design.parts(catalog)
    moves = cycle is not None and bool(cycle.transitions)
    arm = build_arm(
        list(zip(parts, design.chain, strict=True)), prepared.context, with_geometry=moves
    )
    actuators = [parts[i].actuator for i in arm.joint_parts]
    assert all(a is not None for a in actuators)
    specs: list[ActuatorSpec] = [a for a in actuators if a is not None]
    part_ids = [parts[i].id for i in arm.joint_parts]
    requests = _requests(prepared)
    timed = {
        request.name: time_trajectory(
            arm.model, arm.tcp_frame, specs, path, request, options.timing, budget
        )
        for path, request in zip(joint_paths, requests, strict=True)
    }
    free = {r.name: r.times_s is None and r.duration_s is None for r in requests}
    reasons = _moves_and_dwells(arm, specs, prepared, cycle, timed, free, options, budget)
    order = _segment_order(prepared, cycle)
    names = [name for _, name in order]
    slowed_all = _sustainable(
        arm.model,
        tuple(timed[n] for n in names),
        [free[n] for n in names],
        specs,
        part_ids,
        options,
        budget,
    )
    segments = dict(zip(names, slowed_all, strict=True))
    motions = tuple(segments[n] for n in names)
    trajectories = tuple(segments[r.name] for r in requests)
    joints = joint_figures(motions, specs, part_ids)
    limiting = max(joints, key=lambda j: j.utilisation).joint if joints else None
    reasons += _reasons(prepared, trajectories, motions, joints, limiting)
    simulation = None
    if not reasons and options.simulation is not None and arm.nq:
        tol = prepared.task.tolerance
        by_name = {t.name: t for t in prepared.targets}
        simulation = simulate(
            design_to_mjcf(design, catalog, prepared, "arm"),
            motions,
            [by_name.get(n) for n in names],
            specs,
            (tol.position, tol.orientation, tol.free_axis),
            options.simulation,
            budget,
            continuous=cycle is not None or len(trajectories) == 1,
        )
        if not simulation.within_tolerance:
            reasons.append(
                Reason(
                    ReasonCode.TRACKING,
                    f"in simulation the tcp misses frame {simulation.worst_frame} of "
                    f"{simulation.worst_trajectory!r} by "
                    f"{simulation.max_position_error_m * 1000:.2f} mm "
                    f"({simulation.max_orientation_error_rad:.3f} rad); tolerance "
                    f"{tol.position * 1000:g} mm, {tol.orientation:g} rad",
                    trajectory=simulation.worst_trajectory,
                    frames=(simulation.worst_frame,),
                )
            )
    timing = tuple(TrajectoryTiming.of(m) for m in trajectories)
    starts = np.concatenate([[0.0], np.cumsum([m.duration_s for m in motions])])
    spans = tuple(
        SegmentTiming(kind, m.name, float(start), m.duration_s)
        for (kind, _), m, start in zip(order, motions, starts, strict=False)
    )
    return MotionResult(
        timing, joints, limiting, simulation, tuple(reasons), spans, trajectories, motions
    )


def _moves_and_dwells(
    arm: ArmModel,
    actuators: Sequence[ActuatorSpec],
    prepared: PreparedTask,
    cycle: CyclePlan | None,
    timed: dict[str, TimedTrajectory],
    free: dict[str, bool],
    options: DynamicsOptions,
    budget: Budget | None,
) -> list[Reason]:
    """Add the cycle's transitions (timed, from where the timed trajectory before ends to
    where the one after starts, and checked again) and the dwells to ``timed`` (by name),
    with whether each is freely timed to ``free``; the reasons a timed transition fails."""
    reasons = []
    checker = PathChecker(arm, PlanningOptions())  # (the dense check's steps are the rule)
    for t in cycle.transitions if cycle is not None else ():
        corners = np.array(t.waypoints_rad, dtype=np.float64)
        if t.start in timed:
            corners[0] = timed[t.start].q_rad[-1]
        if t.end in timed:
            corners[-1] = timed[t.end].q_rad[0]
        motion, clear = time_transition(arm, actuators, corners, t.name, checker, options, budget)
        timed[t.name], free[t.name] = motion, True
        if not clear:
            reasons.append(
                Reason(
                    ReasonCode.NO_TRANSITION,
                    f"the timed {t.name!r} is not clear of contact, even stopping at each "
                    "corner of its planned path",
                    trajectory=t.end if t.end != HOME else t.start,
                )
            )
    for spec in prepared.task.trajectories:
        if spec.dwell_s:
            name = dwell_name(spec.name)
            last = timed[spec.name].q_rad[-1]
            timed[name] = held(
                arm.model, name, last, spec.dwell_s, ToolLoad.of(spec), options.timing
            )
            free[name] = False
    return reasons


def _segment_order(prepared: PreparedTask, cycle: CyclePlan | None) -> list[tuple[str, str]]:
    """The cycle's segments in order, (kind, name): transitions and trajectories as the
    plan has them (the task's order without one), each trajectory's dwell after it."""
    plain = [("trajectory", t.name) for t in prepared.task.trajectories]
    order = cycle.segments() if cycle is not None else plain
    dwell = {t.name: t.dwell_s for t in prepared.task.trajectories if t.dwell_s}
    out = []
    for kind, name in order:
        out.append((kind, name))
        if kind == "trajectory" and name in dwell:
            out.append(("dwell", dwell_name(name)))
    return out
