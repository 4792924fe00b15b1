"""Rotation helpers, by round trips on seeded random samples."""

from __future__ import annotations

import numpy as np

from core.model.transforms import Pose, matrix_to_quat, matrix_to_rpy, quat_to_matrix, rpy_to_matrix


def _random_quats(n: int) -> list[tuple[float, float, float, float]]:
    rng = np.random.default_rng(11)
    out = []
    for q in rng.normal(size=(n, 4)):
        q /= np.linalg.norm(q)
        out.append((float(q[0]), float(q[1]), float(q[2]), float(q[3])))
    return out


def test_quaternion_matrix_round_trip() -> None:
    """matrix -> quaternion -> matrix is the identity on 200 random rotations."""
    for q in _random_quats(200):
        r = quat_to_matrix(q)
        np.testing.assert_allclose(quat_to_matrix(matrix_to_quat(r)), r, atol=1e-12)


def test_rpy_round_trip() -> None:
    """rpy -> matrix -> rpy -> matrix is the identity on 200 random rotations."""
    for q in _random_quats(200):
        r = quat_to_matrix(q)
        np.testing.assert_allclose(rpy_to_matrix(*matrix_to_rpy(r)), r, atol=1e-12)


def test_pose_matrix_round_trip() -> None:
    """Pose.from_matrix(pose.matrix()) gives back the same matrix."""
    for q in _random_quats(50):
        pose = Pose((0.1, -0.2, 0.3), q)
        np.testing.assert_allclose(
            Pose.from_matrix(pose.matrix()).matrix(), pose.matrix(), atol=1e-12
        )
