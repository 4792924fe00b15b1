"""Rigid transforms as immutable values, and the few rotation helpers the engine needs.

A `Pose` is the placement of a child frame in a parent frame: translation in metres,
rotation as a unit quaternion (x, y, z, w). Matrices are 4x4 homogeneous numpy arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Matrix = NDArray[np.float64]


def rot_x(angle_rad: float) -> Matrix:
    """3x3 rotation about x by ``angle_rad`` (rad)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle_rad: float) -> Matrix:
    """3x3 rotation about y by ``angle_rad`` (rad)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle_rad: float) -> Matrix:
    """3x3 rotation about z by ``angle_rad`` (rad)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> Matrix:
    """URDF convention: R = Rz(yaw) · Ry(pitch) · Rx(roll); angles in rad."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def matrix_to_rpy(rotation: Matrix) -> tuple[float, float, float]:
    """Inverse of `rpy_to_matrix` (rad), with pitch in [-π/2, π/2]."""
    r = rotation
    pitch = math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0]))
    if abs(math.cos(pitch)) < 1e-9:  # gimbal lock: put all of the yaw into roll
        return (math.atan2(-r[1, 2], r[1, 1]), pitch, 0.0)
    return (math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0]))


def quat_to_matrix(quat_xyzw: tuple[float, float, float, float]) -> Matrix:
    """3x3 rotation of a unit quaternion given as (x, y, z, w)."""
    x, y, z, w = quat_xyzw
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quat(rotation: Matrix) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) of a 3x3 rotation, with w >= 0."""
    r = rotation
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = ((r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, s / 4)
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = (s / 4, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s, (r[2, 1] - r[1, 2]) / s)
    elif r[1, 1] > r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        q = ((r[0, 1] + r[1, 0]) / s, s / 4, (r[1, 2] + r[2, 1]) / s, (r[0, 2] - r[2, 0]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        q = ((r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, s / 4, (r[1, 0] - r[0, 1]) / s)
    norm = math.sqrt(sum(c * c for c in q))
    sign = -1.0 if q[3] < 0 else 1.0
    return (q[0] * sign / norm, q[1] * sign / norm, q[2] * sign / norm, q[3] * sign / norm)


def homogeneous(rotation: Matrix, translation_m: Matrix | tuple[float, ...]) -> Matrix:
    """4x4 homogeneous matrix from a 3x3 rotation and a translation (m)."""
    out = np.eye(4)
    out[:3, :3] = rotation
    out[:3, 3] = translation_m
    return out


@dataclass(frozen=True, slots=True)
class Pose:
    """Placement of a child frame in a parent frame.

    ``xyz_m``: translation in metres. ``quat_xyzw``: unit quaternion of the rotation.
    """

    xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat_xyzw: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)

    @staticmethod
    def from_matrix(matrix: Matrix) -> Pose:
        """The pose of a 4x4 homogeneous matrix."""
        t = matrix[:3, 3]
        return Pose((float(t[0]), float(t[1]), float(t[2])), matrix_to_quat(matrix[:3, :3]))

    @staticmethod
    def from_xyz_rpy(
        xyz_m: tuple[float, float, float], rpy_rad: tuple[float, float, float]
    ) -> Pose:
        """The pose of a translation (m) and URDF roll-pitch-yaw angles (rad)."""
        return Pose(xyz_m, matrix_to_quat(rpy_to_matrix(*rpy_rad)))

    def matrix(self) -> Matrix:
        """This pose as a 4x4 homogeneous matrix."""
        return homogeneous(quat_to_matrix(self.quat_xyzw), self.xyz_m)


IDENTITY = Pose()

_MATRICES: dict[Pose, Matrix] = {}


def pose_matrix(pose: Pose) -> Matrix:
    """``pose.matrix()``, computed once per distinct pose; the array is read-only."""
    cached = _MATRICES.get(pose)
    if cached is None:
        cached = pose.matrix()
        cached.flags.writeable = False
        if len(_MATRICES) < 100_000:
            _MATRICES[pose] = cached
    return cached


AXES = {"x": 0, "y": 1, "z": 2}  # a free tool axis's name → its column


def orientation_error_rad(
    rotation: NDArray[np.float64], target: NDArray[np.float64], free_axis: int | None
) -> float:
    """The angle (rad) between a rotation (3×3) and a target frame's (its 3×3 block):
    the whole rotation's, or with a free axis (0, 1, 2: x, y, z) only that axis's."""
    if free_axis is None:
        cos = (np.trace(target[:3, :3].T @ rotation[:3, :3]) - 1.0) / 2.0
        return math.acos(max(-1.0, min(1.0, float(cos))))
    cos = float(rotation[:3, free_axis] @ target[:3, free_axis])
    return math.acos(max(-1.0, min(1.0, cos)))


def wrap_rad(angles: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angles (rad) wrapped into [-π, π)."""
    return np.asarray((angles + math.pi) % (2 * math.pi) - math.pi)
