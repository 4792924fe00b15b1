"""The verdict of an evaluation: per-trajectory figures, reasons for failure, loads."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from core.evaluation.result import FrameResult, JointLoad, TrajectoryResult
from core.kinematics.arm import ArmModel, load_torques_nm
from core.model.parts import Part
from core.model.reasons import Reason, ReasonCode
from core.model.targets import Targets, ToolLoad


@dataclass(slots=True)
class Branch:
    """A trajectory followed from one first-frame solution: frames solved, their
    indices, how many failed (unreached, colliding, discontinuous), summed error (m)."""

    frames: list[FrameResult]
    indices: list[int]
    failed: int  # frames unreached, colliding or discontinuous
    error: float  # sum of weighted errors


def frames_where(
    frames: Sequence[FrameResult], indices: Sequence[int], test: object
) -> tuple[int, ...]:
    return tuple(i for fr, i in zip(frames, indices, strict=True) if test(fr))  # type: ignore[operator]


def _hits(arm: ArmModel) -> str:
    """How the arm meets an obstacle: it hits it, or with a clearance comes too close."""
    margin = float(arm.pair_margin_m.max()) if len(arm.pair_margin_m) else 0.0
    return f"comes within {margin * 1000:g} mm of" if margin > 0 else "hits"


def trajectory_result(targets: Targets, branch: Branch, arm: ArmModel) -> TrajectoryResult:
    qs = np.array([f.q_rad for f in branch.frames]).reshape(len(branch.frames), arm.nq)
    steps = np.abs(np.diff(qs, axis=0)) if len(qs) > 1 and arm.nq else np.zeros((0, arm.nq))
    max_step = float(steps.max()) if steps.size else 0.0
    times = None
    speeds = None
    if targets.times_s is not None:
        times = tuple(float(targets.times_s[i]) for i in branch.indices)
        if steps.size:
            dt = np.diff(np.array(times))
            speeds = tuple(float(v) for v in (steps / dt[:, None]).max(axis=0))
        else:
            speeds = tuple(0.0 for _ in range(arm.nq))
    return TrajectoryResult(targets.name, tuple(branch.frames), times, max_step, speeds)


def trajectory_reasons(
    targets: Targets,
    branch: Branch,
    arm: ArmModel,
    parts: Sequence[Part],
    result: TrajectoryResult,
    max_joint_step_rad: float,
    check_speed: bool,
) -> list[Reason]:
    frames, idx, name = branch.frames, branch.indices, targets.name
    reasons: list[Reason] = []
    unreached = frames_where(frames, idx, lambda f: not f.reached)
    if unreached:
        worst = max((f for f in frames if not f.reached), key=lambda f: f.position_error_m)
        reasons.append(
            Reason(
                ReasonCode.UNREACHABLE,
                f"{len(unreached)} of {len(targets)} frames of {name!r} are out of reach "
                f"(frames {frame_ranges(unreached)}; worst position error "
                f"{worst.position_error_m:.4f} m, orientation error "
                f"{worst.orientation_error_rad:.3f} rad)",
                trajectory=name,
                frames=unreached,
            )
        )
    hit_names: list[str] = []
    for f in frames:
        hit_names.extend(h for h in f.collisions if h not in hit_names)
    for hit in hit_names:
        where = frames_where(frames, idx, lambda f, h=hit: h in f.collisions)
        if hit.startswith("self:"):
            reasons.append(
                Reason(
                    ReasonCode.SELF_COLLISION,
                    f"parts {hit[5:]} collide in {name!r} (frames {frame_ranges(where)})",
                    trajectory=name,
                    frames=where,
                )
            )
        else:
            reasons.append(
                Reason(
                    ReasonCode.COLLISION,
                    f"the arm {_hits(arm)} obstacle {hit!r} in {name!r} "
                    f"(frames {frame_ranges(where)})",
                    trajectory=name,
                    frames=where,
                    obstacle=hit,
                )
            )
    out_of_limits = frames_where(frames, idx, lambda f: not f.within_limits)
    if out_of_limits:
        reasons.append(
            Reason(
                ReasonCode.JOINT_LIMIT,
                f"joint limits exceeded in {name!r}",
                trajectory=name,
                frames=out_of_limits,
            )
        )
    if arm.nq and len(frames) > 1:
        qs = np.array([f.q_rad for f in frames])
        steps = np.abs(np.diff(qs, axis=0))
        jumps = tuple(idx[k + 1] for k in range(len(steps)) if steps[k].max() > max_joint_step_rad)
        if jumps:
            joint = int(np.argmax(steps.max(axis=0))) + 1
            reasons.append(
                Reason(
                    ReasonCode.DISCONTINUITY,
                    f"joints jump by up to {steps.max():.2f} rad between frames of {name!r} "
                    f"(into frames {frame_ranges(jumps)}; limit {max_joint_step_rad} rad)",
                    trajectory=name,
                    frames=jumps,
                    joint=joint,
                )
            )
        if check_speed and result.max_joint_speed_rad_s is not None and result.times_s is not None:
            dt = np.diff(np.array(result.times_s))
            speed = steps / dt[:, None]
            for k in range(arm.nq):
                actuator = parts[arm.joint_parts[k]].actuator
                assert actuator is not None
                fast = tuple(
                    idx[j + 1] for j in range(len(speed)) if speed[j, k] > actuator.max_speed_rad_s
                )
                if fast:
                    reasons.append(
                        Reason(
                            ReasonCode.OVER_SPEED,
                            f"joint_{k + 1} ({parts[arm.joint_parts[k]].id}) must turn at up to "
                            f"{speed[:, k].max():.2f} rad/s, above its "
                            f"{actuator.max_speed_rad_s:g} rad/s "
                            f"(frames {frame_ranges(fast)} of {name!r})",
                            trajectory=name,
                            frames=fast,
                            joint=k + 1,
                        )
                    )
    return reasons


def static_loads(
    arm: ArmModel,
    chosen: Sequence[tuple[Targets, Branch]],
    parts: Sequence[Part],
    on_tool: Sequence[ToolLoad | None] = (),
) -> tuple[JointLoad, ...]:
    """Each joint's largest static torque over the chosen frames: gravity with the
    payload, and the process's load on the tool (``on_tool[k]`` along trajectory k)."""
    best = np.zeros(arm.nq)
    where: list[tuple[str, int]] = [("", 0)] * arm.nq
    for number, (targets, branch) in enumerate(chosen):
        load = on_tool[number] if number < len(on_tool) else None
        for fr, i in zip(branch.frames, branch.indices, strict=True):
            q = np.array(fr.q_rad)
            held = pin.computeGeneralizedGravity(arm.model, arm.data, q)
            if load is not None:
                held = held + load_torques_nm(arm.model, arm.data, arm.tcp_frame, q, load)
            tau = np.abs(held)
            for j in np.flatnonzero(tau > best).tolist():
                best[j] = tau[j]
                where[j] = (targets.name, i)
    loads = []
    for k in range(arm.nq):
        part = parts[arm.joint_parts[k]]
        assert part.actuator is not None
        loads.append(
            JointLoad(
                k + 1,
                part.id,
                float(best[k]),
                part.actuator.continuous_torque_nm,
                where[k][0],
                where[k][1],
            )
        )
    return tuple(loads)


def frame_ranges(indices: Sequence[int]) -> str:
    """'0-3, 7, 9-10' for [0, 1, 2, 3, 7, 9, 10]."""
    out: list[str] = []
    start = prev = None
    for i in indices:
        if start is None:
            start = prev = i
        elif i == prev + 1:  # type: ignore[operator]
            prev = i
        else:
            out.append(f"{start}" if start == prev else f"{start}-{prev}")
            start = prev = i
    if start is not None:
        out.append(f"{start}" if start == prev else f"{start}-{prev}")
    return ", ".join(out)
