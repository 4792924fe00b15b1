"""A task's trajectories as arrays of target tool frames in the world, resampled."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.model.task import Task, TrajectoryIn
from core.model.transforms import matrix_to_quat, quat_to_matrix

ARC_LENGTH_M_PER_RAD = 0.1  # weighs rotation against translation when spacing samples


@dataclass(frozen=True, slots=True)
class Targets:
    """One trajectory's target tool frames.

    ``tool_in_world``: (n, 4, 4) homogeneous matrices. ``times_s``: (n,) or None.
    """

    name: str
    tool_in_world: NDArray[np.float64]
    times_s: NDArray[np.float64] | None

    def __len__(self) -> int:
        return len(self.tool_in_world)


@dataclass(frozen=True, slots=True)
class ToolLoad:
    """The load a process puts on the tool at its tool point: ``force_n`` (N) and
    ``torque_nm`` (N·m) along the tool point's axes, or the world's when ``in_world``."""

    force_n: tuple[float, float, float]
    torque_nm: tuple[float, float, float]
    in_world: bool

    @staticmethod
    def of(trajectory: TrajectoryIn) -> ToolLoad | None:
        """The trajectory's ``wrench`` as a load, or None."""
        w = trajectory.wrench
        if w is None:
            return None
        return ToolLoad(w.force_n, w.torque_nm, w.frame == "world")

    @property
    def wrench(self) -> NDArray[np.float64]:
        """(6,): force then torque."""
        return np.array([*self.force_n, *self.torque_nm], dtype=np.float64)


def _slerp(q0: NDArray[np.float64], q1: NDArray[np.float64], u: float) -> NDArray[np.float64]:
    dot = float(np.dot(q0, q1))
    if dot < 0:
        q1, dot = -q1, -dot
    if dot > 0.9995:
        q = q0 + u * (q1 - q0)
        return q / np.linalg.norm(q)
    theta = math.acos(dot)
    return (math.sin((1 - u) * theta) * q0 + math.sin(u * theta) * q1) / math.sin(theta)


def between(a: NDArray[np.float64], b: NDArray[np.float64], fraction: float) -> NDArray[np.float64]:
    """The frame ``fraction`` of the way from frame ``a`` to ``b`` (4x4), interpolated as
    resampling does: linear in position, slerp in rotation."""
    qa = np.array(matrix_to_quat(a[:3, :3]))
    qb = np.array(matrix_to_quat(b[:3, :3]))
    x, y, z, w = _slerp(qa, qb, fraction)
    out = np.eye(4)
    out[:3, :3] = quat_to_matrix((float(x), float(y), float(z), float(w)))
    out[:3, 3] = a[:3, 3] + fraction * (b[:3, 3] - a[:3, 3])
    return out


def resolve(trajectory: TrajectoryIn) -> Targets:
    """Targets of one trajectory, resampled to ``samples`` frames when given.

    Resampling is linear in position and slerp in rotation, spaced evenly in time when
    the frames are timed, else evenly along the path (m, with rad weighed 0.1 m/rad).
    """
    poses = [f.to_pose() for f in trajectory.frames]
    xyz = np.array([p.xyz_m for p in poses])
    quats = np.array([p.quat_xyzw for p in poses])
    times = (
        np.array([float(f.t) for f in trajectory.frames])  # type: ignore[arg-type]
        if trajectory.frames[0].t is not None
        else None
    )
    if trajectory.samples is not None:
        if times is not None:
            knots = times
        else:
            steps = [0.0]
            for i in range(1, len(poses)):
                d = float(np.linalg.norm(xyz[i] - xyz[i - 1]))
                dq = min(1.0, abs(float(np.dot(quats[i], quats[i - 1]))))
                steps.append(steps[-1] + d + ARC_LENGTH_M_PER_RAD * 2 * math.acos(dq) + 1e-12)
            knots = np.array(steps)
        wanted = np.linspace(knots[0], knots[-1], trajectory.samples)
        new_xyz, new_quats = [], []
        for s in wanted:
            k = int(np.clip(np.searchsorted(knots, s, side="right") - 1, 0, len(knots) - 2))
            u = float((s - knots[k]) / (knots[k + 1] - knots[k]))
            new_xyz.append(xyz[k] + u * (xyz[k + 1] - xyz[k]))
            new_quats.append(_slerp(quats[k], quats[k + 1], u))
        xyz, quats = np.array(new_xyz), np.array(new_quats)
        times = wanted if times is not None else None
    frames = np.repeat(np.eye(4)[None], len(xyz), axis=0)
    for i in range(len(xyz)):
        x, y, z, w = quats[i]
        frames[i, :3, :3] = quat_to_matrix((x, y, z, w))
        frames[i, :3, 3] = xyz[i]
    return Targets(trajectory.name, frames, times)


def resolve_task(task: Task) -> tuple[Targets, ...]:
    """Targets of every trajectory of a task, in task order."""
    return tuple(resolve(t) for t in task.trajectories)


def sampled_frames(
    targets: Targets,
    stride: int,
    max_frames: int | None = None,
    origin_m: NDArray[np.float64] | None = None,
) -> list[int]:
    """The frames a score or a strided evaluation looks at, in order: every
    ``stride``-th frame and the last. When that is more than ``max_frames`` (a long
    path), about ``max_frames`` instead: the first and the last, the frames that bind
    (nearest to and farthest from ``origin_m``, the base, and the extremes of each
    component of the tool's z axis), and the rest spread evenly along the path."""
    n = len(targets)
    frames = list(range(0, n, stride))
    if frames[-1] != n - 1:
        frames.append(n - 1)
    if max_frames is None or len(frames) <= max_frames:
        return frames
    position = targets.tool_in_world[:, :3, 3]
    axis = targets.tool_in_world[:, :3, 2]
    reach = np.linalg.norm(position - (np.zeros(3) if origin_m is None else origin_m), axis=1)
    binding = {0, n - 1, int(np.argmin(reach)), int(np.argmax(reach))}
    for k in range(3):
        binding |= {int(np.argmin(axis[:, k])), int(np.argmax(axis[:, k]))}
    spread = np.linspace(0, n - 1, max(max_frames - len(binding), 2)).round().astype(int)
    return sorted(binding | {int(i) for i in spread})
