"""A chain's reach, bounded without inverse kinematics: which target frames it cannot
reach within the tolerances, whatever its joint values.

A chain of revolute joints (`core.kinematics.batch_ik.ChainArrays`: fixed transforms
A_0 … A_n, joint k turning about the z axis of the frame after A_{k-1}) places joint k's
origin o_k at A_0 J_1 A_1 … A_{k-1}, and its tcp at p = o_n + R_n t_n, where t_k is
A_k's translation and R_n the rotation of the frame after J_n. Two facts bound it:

- rotations keep lengths, so |o_n − o_1| ≤ L = |t_1| + … + |t_{n-1}|;
- R_n = R_tcp · rot(A_n)ᵀ, so o_n = p − R_tcp v with v = rot(A_n)ᵀ t_n: the tcp's
  position and orientation fix the last joint's origin (the wrist point).

A frame (p*, R*) is reached within ε (m) and θ (rad) only if |p − p*| ≤ ε and R = E R*
with E a rotation of at most θ (with a free tool axis a: R = E R* rot(a, φ), any φ), so
o_n lies within ε + θ|v| of p* − R* v (of the circle p* − R* rot(a, φ) v). A frame whose
wrist point (or circle) is farther than L + ε + θ|v| from o_1 is out of reach: the
bound never turns away a frame the chain can reach. A sliding joint (a link whose length
is relaxed) moves the next origin along its z by at most the larger of its limits'
magnitudes, which L then counts; a chain whose last joint slides is not bounded.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from core.kinematics.batch_ik import Array, ChainArrays

AXIS_INDEX = {"x": 0, "y": 1, "z": 2}
SLACK_M = 1e-9  # rounding kept on the side of reach


def within_reach(
    chains: ChainArrays,
    frames_in_world: Array,
    tolerance: tuple[float, float, str | None],
    base_slack_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> NDArray[np.bool_]:
    """(B, F): whether each of B stacked chains may reach each of F frames ((F, 4, 4),
    world) within ``tolerance`` (position m, orientation rad, free axis or None); False
    only where it provably cannot (see the module). ``base_slack_m``: how far (m) the
    base may move either way along each world axis (the chain then stands anywhere in
    that box: the distance is to the box of o_1's positions)."""
    fixed = chains.fixed
    count, n = fixed.shape[0], fixed.shape[1] - 1
    if n == 0:
        return np.ones((count, len(frames_in_world)), dtype=np.bool_)
    position_m, orientation_rad, free_axis = tolerance
    links = np.linalg.norm(fixed[:, 1:n, :3, 3], axis=2).sum(axis=1)  # L, (B,)
    travel = np.maximum(np.abs(chains.lower_rad), np.abs(chains.upper_rad))
    slides = np.where(chains.sliding, travel, 0.0)  # (revolute joints' limits may be inf)
    links = links + slides[:, : n - 1].sum(axis=1)
    last = fixed[:, n]
    v = np.einsum("bji,bj->bi", last[:, :3, :3], last[:, :3, 3])  # rot(A_n)ᵀ t_n, (B, 3)
    o_1 = fixed[:, 0, :3, 3]
    p = frames_in_world[:, :3, 3]  # (F, 3)
    rotations = frames_in_world[:, :3, :3]  # (F, 3, 3)
    slack = np.asarray(base_slack_m, dtype=np.float64)
    if free_axis is None:
        wrist = p[None] - np.einsum("fij,bj->bfi", rotations, v)  # (B, F, 3)
        apart = wrist - o_1[:, None]
        if slack.any():  # (the box's per-axis distance; a fixed base skips it)
            apart = np.maximum(np.abs(apart) - slack, 0.0)
        distance = np.linalg.norm(apart, axis=2)
    else:
        a = np.zeros(3)
        a[AXIS_INDEX[free_axis]] = 1.0
        along = v @ a  # (B,)
        radius = np.linalg.norm(v - along[:, None] * a, axis=1)  # (B,)
        normal = rotations[:, :, AXIS_INDEX[free_axis]]  # R* a, (F, 3)
        centre = p[None] - along[:, None, None] * normal[None]  # (B, F, 3)
        w = o_1[:, None] - centre
        height = np.einsum("bfi,fi->bf", w, normal)
        across = np.linalg.norm(w - height[..., None] * normal[None], axis=2)
        distance = np.sqrt(height**2 + (across - radius[:, None]) ** 2)
        distance = np.maximum(distance - np.linalg.norm(slack), 0.0)  # to the box's corner
    reach = links + position_m + orientation_rad * np.linalg.norm(v, axis=1) + SLACK_M
    ok = distance <= reach[:, None]
    ok[chains.sliding[:, n - 1]] = True
    return np.asarray(ok)
