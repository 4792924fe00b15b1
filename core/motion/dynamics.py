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
from core.kinematics.arm import build_arm
from core.kinematics.prepared import PreparedTask
from core.model.design import Design
from core.model.parts import ActuatorSpec
from core.model.reasons import Reason, ReasonCode
from core.motion.mjcf import design_to_mjcf
from core.motion.results import (
    JointDynamics,
    MotionResult,
    TimedTrajectory,
    TrajectoryTiming,
)
from core.motion.simulate import SimulationOptions, simulate
from core.motion.timing import (
    TimingOptions,
    TimingRequest,
    slowed,
    time_trajectory,
)

Array = NDArray[np.float64]
MAX_SLOWDOWN = 50.0  # the most a freely timed motion is slowed to keep RMS torques rated
SLOWDOWN_STEPS = 12  # bisection steps: the factor to within 0.1 %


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
            )
        )
    return out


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
    motions: Sequence[TimedTrajectory],
    joints: Sequence[JointDynamics],
    limiting: int | None,
) -> list[Reason]:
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
    for spec, m in zip(prepared.task.trajectories, motions, strict=True):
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
    cycle = sum(m.duration_s for m in motions)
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
) -> MotionResult:
    """Time, load and simulate a complete design along its joint paths (one (frames, nq)
    array per trajectory, the IK solutions the evaluator found). ``budget`` is checked
    all along (`core.budget`): `OutOfBudget` leaves the check unfinished."""
    options = options or DynamicsOptions()
    catalog = prepared.catalog
    parts = design.parts(catalog)
    arm = build_arm(
        list(zip(parts, design.chain, strict=True)), prepared.context, with_geometry=False
    )
    actuators = [parts[i].actuator for i in arm.joint_parts]
    assert all(a is not None for a in actuators)
    specs: list[ActuatorSpec] = [a for a in actuators if a is not None]
    part_ids = [parts[i].id for i in arm.joint_parts]
    requests = _requests(prepared)
    motions = tuple(
        time_trajectory(arm.model, arm.tcp_frame, specs, path, request, options.timing, budget)
        for path, request in zip(joint_paths, requests, strict=True)
    )
    free = [r.times_s is None and r.duration_s is None for r in requests]
    motions = _sustainable(arm.model, motions, free, specs, part_ids, options, budget)
    joints = joint_figures(motions, specs, part_ids)
    limiting = max(joints, key=lambda j: j.utilisation).joint if joints else None
    reasons = _reasons(prepared, motions, joints, limiting)
    simulation = None
    if not reasons and options.simulation is not None and arm.nq:
        tol = prepared.task.tolerance
        simulation = simulate(
            design_to_mjcf(design, catalog, prepared, "arm"),
            motions,
            prepared.targets,
            specs,
            (tol.position, tol.orientation, tol.free_axis),
            options.simulation,
            budget,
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
    timing = tuple(TrajectoryTiming.of(m) for m in motions)
    return MotionResult(timing, joints, limiting, simulation, tuple(reasons), motions)
