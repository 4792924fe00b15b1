"""The timed motion in a package: ``motion.csv`` and the pictures a reviewer looks at.

``motion.csv``: ``trajectory, t, joint_1..n`` (rad), ``velocity_1..n`` (rad/s),
``acceleration_1..n`` (rad/s²), ``effort_1..n`` (N·m), ``envelope_1..n`` (N·m: the torque
the actuator can give at that speed): every sample of the cycle in order, each segment
on its own even grid from t = 0 and named in the ``trajectory`` column (a trajectory by
its name, a transition ``transition:<from>-><to>``, a dwell ``dwell:<trajectory>``),
joint values shifted by the same whole turns as ``trajectory.csv``.
``plots/torque.png``: each joint's torque over time against its torque-speed envelope
at the speed it turns; ``plots/tcp_error.png``: the simulated tcp's error at each frame
against the position tolerance.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from core.model.parts import ActuatorSpec
from core.motion.results import MotionResult, TimedTrajectory


def segments(
    motion: MotionResult, turns: Sequence[np.ndarray]
) -> list[tuple[TimedTrajectory, np.ndarray, bool]]:
    """The motion's segments in the cycle's order (the trajectories alone without a
    cycle), each with the whole-turn shift (rad) of its joints and whether it is one of
    the task's trajectories: ``turns[k]`` is trajectory k's, and a transition or a dwell
    takes the first's (a cycle moves continuously: it has one shift)."""
    shifts = {m.name: shift for m, shift in zip(motion.sampled, turns, strict=True)}
    return [
        (m, shifts.get(m.name, turns[0]), m.name in shifts) for m in motion.cycle or motion.sampled
    ]


def write_motion_csv(
    path: Path,
    motion: MotionResult,
    turns: Sequence[np.ndarray],
    actuators: Sequence[ActuatorSpec],
) -> None:
    """``motion.csv``; ``turns[k]``: the whole-turn shift (rad) of trajectory k's joints
    (a cycle's transitions and dwells take the first's: a cycle has one shift);
    ``actuators``: the joints' actuators, in order (their envelopes)."""
    n = motion.sampled[0].q_rad.shape[1] if motion.sampled else 0
    header = ["trajectory", "t"]
    for what in ("joint", "velocity", "acceleration", "effort", "envelope"):
        header += [f"{what}_{k + 1}" for k in range(n)]
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(header)
        for m, shift, _ in segments(motion, turns):
            q = m.q_rad - shift
            envelope = np.stack(
                [a.available_torque_nm(m.qd_rad_s[:, k]) for k, a in enumerate(actuators)], axis=1
            )
            for i, t in enumerate(m.t_s):
                values = [*q[i], *m.qd_rad_s[i], *m.qdd_rad_s2[i], *m.tau_nm[i], *envelope[i]]
                writer.writerow([m.name, f"{t:.6f}", *[f"{v:.9g}" for v in values]])


def write_plots(
    directory: Path, motion: MotionResult, actuators: Sequence[ActuatorSpec], tolerance_m: float
) -> list[Path]:
    """``torque.png`` and (after a simulated run) ``tcp_error.png``; the paths written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory.mkdir(parents=True, exist_ok=True)
    written = []
    n = len(actuators)
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.8 * n + 0.6), sharex=True, squeeze=False)
    for k, (ax, actuator) in enumerate(zip(axes[:, 0], actuators, strict=True)):
        offset = 0.0
        for m in motion.cycle or motion.sampled:
            t = m.t_s + offset
            ax.plot(t, np.abs(m.tau_nm[:, k]), color="tab:blue", lw=1.2)
            ax.plot(t, actuator.available_torque_nm(m.qd_rad_s[:, k]), color="tab:red", lw=1)
            offset = float(t[-1])
        ax.axhline(actuator.continuous_torque_nm, color="tab:gray", ls="--", lw=0.8)
        ax.set_ylabel(f"joint_{k + 1}\nN·m")
    axes[0, 0].set_title("|torque| (blue), envelope at that speed (red), continuous (dashed)")
    axes[-1, 0].set_xlabel("t (s), the cycle's segments one after another")
    fig.tight_layout()
    written.append(directory / "torque.png")
    fig.savefig(written[-1], dpi=90)
    plt.close(fig)
    if motion.simulation is not None and motion.simulation.frame_errors_m:
        fig, ax = plt.subplots(figsize=(8, 3))
        names = list(dict.fromkeys(e[0] for e in motion.simulation.frame_errors_m))
        for name in names:
            points = [(t, err) for n_, t, err in motion.simulation.frame_errors_m if n_ == name]
            ax.plot([p[0] for p in points], [p[1] * 1000 for p in points], marker=".", label=name)
        ax.axhline(tolerance_m * 1000, color="tab:red", ls="--", lw=1, label="tolerance")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("tcp error (mm)")
        ax.set_title("simulated run: tcp against the task frames")
        ax.legend(fontsize=8)
        fig.tight_layout()
        written.append(directory / "tcp_error.png")
        fig.savefig(written[-1], dpi=90)
        plt.close(fig)
    return written
