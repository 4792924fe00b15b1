"""Readable text of an evaluation, for the terminal."""

from __future__ import annotations

import math

from core.evaluation.result import Evaluation


def _fmt(value: float, scale: float = 1.0, digits: int = 1) -> str:
    return "-" if not math.isfinite(value) else f"{value * scale:.{digits}f}"


def evaluation_text(ev: Evaluation, task_name: str) -> str:
    """A few lines: the design, the verdict and its reasons, per-trajectory figures, loads."""
    lines = [f"design   {ev.design}", f"task     {task_name}: {ev.frames_total} frames"]
    if ev.ok:
        lines.append("verdict  OK: the design does the task")
    else:
        lines.append(f"verdict  FAILS ({len(ev.reasons)} reason{'s' * (len(ev.reasons) != 1)})")
        lines.extend(f"  - {r.code}: {r.message}" for r in ev.reasons)
    for t in ev.trajectories:
        reached = sum(1 for f in t.frames if f.reached)
        worst_p = max((f.position_error_m for f in t.frames), default=0.0)
        worst_o = max((f.orientation_error_rad for f in t.frames), default=0.0)
        clear: dict[str, float] = {}
        for f in t.frames:
            for name, d in f.clearance_m:
                clear[name] = min(clear.get(name, math.inf), d)
        lines.append(
            f"trajectory {t.name}: {reached}/{len(t.frames)} frames reached; worst error "
            f"{_fmt(worst_p, 1000)} mm, {_fmt(worst_o, 1, 3)} rad; largest joint step "
            f"{t.max_joint_step_rad:.3f} rad"
        )
        if t.max_joint_speed_rad_s is not None:
            speeds = ", ".join(f"{v:.2f}" for v in t.max_joint_speed_rad_s)
            lines.append(f"  joint speeds (rad/s): {speeds}")
        if clear:
            text = ", ".join(f"{k} {_fmt(v, 1000)} mm" for k, v in clear.items())
            lines.append(f"  least clearance: {text}")
    if ev.loads:
        lines.append("static torque (N·m, with payload) / continuous rating:")
        lines.extend(
            f"  joint_{ld.joint} {ld.part_id}: {ld.max_torque_nm:.2f} / "
            f"{ld.continuous_torque_nm:g}{'' if ld.ok else '  OVER'}"
            for ld in ev.loads
        )
    motion = ev.motion
    if motion is not None and motion.trajectories:
        limiting = f", limited by joint_{motion.limiting_joint}" if motion.limiting_joint else ""
        lines.append(f"cycle    {motion.cycle_time_s:.2f} s{limiting}")
        if len(motion.segments) > 1:
            lines.extend(
                f"  {s.start_s:7.2f} s  {s.duration_s:6.2f} s  {s.name}" for s in motion.segments
            )
        lines.append("dynamics (N·m, rad/s): peak / envelope there, RMS / continuous, top speed")
        lines.extend(
            f"  joint_{j.joint} {j.part_id}: {j.peak_torque_nm:.2f} / {j.envelope_at_peak_nm:.2f} "
            f"at t = {j.peak_time_s:.2f} s, {j.rms_torque_nm:.2f} / {j.continuous_torque_nm:g}, "
            f"{j.max_speed_rad_s:.2f} / {j.no_load_speed_rad_s:.2f}"
            for j in motion.joints
        )
        if motion.simulation is not None:
            sim = motion.simulation
            lines.append(
                f"simulated tcp error: largest {sim.max_position_error_m * 1000:.2f} mm, RMS "
                f"{sim.rms_position_error_m * 1000:.2f} mm, largest "
                f"{sim.max_orientation_error_rad:.3f} rad"
                f"{'' if sim.within_tolerance else '  OVER TOLERANCE'}"
            )
    return "\n".join(lines)
