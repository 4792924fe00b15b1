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

import math

import numpy as np
from numba import njit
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


# -- chains of three or four joints -------------------------------------------------------
#
# With the tool at (p*, R*), the frame after the last joint J_n is F = T* A_n⁻¹: its
# origin o_n and its z axis (the last joint's) do not depend on q_n. Seen from joint 1
# (in A_0's frame), F's origin and axis are Rz(q_1)·g and Rz(q_1)·e, with g and e those
# of A_1 J_2 A_2 J_3 A_3 alone, a function of (q_2, q_3). Turning about z keeps five
# figures of a point and a direction: the height g_z, the radius |g_xy|, the axis's
# e_z, and g_xy·e_xy and g_xy×e_xy. A frame is reached only if some (q_2, q_3) gives all
# five within the tolerances' reach of the frame's own: ε + θ|v| for the point (v as
# above), θ for the direction, and what follows for the products. Five conditions on
# two joints: most frames a four-joint chain cannot reach fail them. The joints' square
# is searched cell by cell (`FOUR_JOINT_CELLS` a side, each cell halved up to
# `FOUR_JOINT_DEPTH` times): over a cell of half-widths w_2, w_3 the point moves at most
# (|t_2| + |t_3|)·w_2 + |t_3|·w_3 and the direction w_2 + w_3, so a cell whose centre
# misses a figure by more than that cannot hold a solution. A chain is turned away only
# when every cell is; a search past `FOUR_JOINT_MOST_CELLS` cells gives up (reachable).
FOUR_JOINT_CELLS = 16
FOUR_JOINT_DEPTH = 5
FOUR_JOINT_MOST_CELLS = 20_000


@njit(cache=True)
def _turn_z(c: float, s: float, x: float, y: float) -> tuple[float, float]:
    return c * x - s * y, s * x + c * y


@njit(cache=True)
def _apply(m: Array, x: float, y: float, z: float) -> tuple[float, float, float]:
    """The 3x3 block of ``m`` applied to (x, y, z)."""
    return (
        m[0, 0] * x + m[0, 1] * y + m[0, 2] * z,
        m[1, 0] * x + m[1, 1] * y + m[1, 2] * z,
        m[2, 0] * x + m[2, 1] * y + m[2, 2] * z,
    )


@njit(cache=True)
def _length(m: Array) -> float:
    """The length (m) of transform ``m``'s translation."""
    return math.sqrt(m[0, 3] ** 2 + m[1, 3] ** 2 + m[2, 3] ** 2)


@njit(cache=True)
def _figures(fixed: Array, q2: float, q3: float, out: Array) -> None:
    """Height, radius, axis z, dot and cross (``out``, 5) of A_1 J_2 A_2 J_3 A_3's origin
    and z axis, for a chain's fixed transforms ``fixed`` (5, 4, 4)."""
    c2, s2, c3, s3 = math.cos(q2), math.sin(q2), math.cos(q3), math.sin(q3)
    a3, b3 = fixed[3], fixed[2]
    tx, ty = _turn_z(c3, s3, a3[0, 3], a3[1, 3])
    zx, zy = _turn_z(c3, s3, a3[0, 2], a3[1, 2])
    ux, uy, uz = _apply(b3, tx, ty, a3[2, 3])
    ux, uy, uz = ux + b3[0, 3], uy + b3[1, 3], uz + b3[2, 3]
    vx, vy, vz = _apply(b3, zx, zy, a3[2, 2])
    ux, uy = _turn_z(c2, s2, ux, uy)
    vx, vy = _turn_z(c2, s2, vx, vy)
    a1 = fixed[1]
    gx, gy, gz = _apply(a1, ux, uy, uz)
    gx, gy, gz = gx + a1[0, 3], gy + a1[1, 3], gz + a1[2, 3]
    ex, ey, ez = _apply(a1, vx, vy, vz)
    out[0] = gz
    out[1] = math.sqrt(gx * gx + gy * gy)
    out[2] = ez
    out[3] = gx * ex + gy * ey
    out[4] = gx * ey - gy * ex


@njit(cache=True)
def _may_reach_four(
    fixed: Array,
    low: Array,
    high: Array,
    target: Array,
    position_m: float,
    orientation_rad: float,
    slack_m: float,
) -> bool:
    """Whether a four-joint chain (``fixed`` (5, 4, 4), joints 2 and 3 within ``low`` and
    ``high`` (2,), rad) may reach ``target`` (4, 4) (see the section's comment)."""
    a0, a4 = fixed[0], fixed[4]
    # the tool point from the last joint's frame, in the tool's axes: rot(A_n)ᵀ t_n
    lx, ly, lz = _apply(a4.T, a4[0, 3], a4[1, 3], a4[2, 3])
    ox, oy, oz = _apply(target, lx, ly, lz)
    ox, oy, oz = target[0, 3] - ox, target[1, 3] - oy, target[2, 3] - oz
    dx, dy, dz = _apply(target, a4[2, 0], a4[2, 1], a4[2, 2])  # R* rot(A_n)ᵀ e_z
    # both seen from A_0's frame
    p = _apply(a0.T, ox - a0[0, 3], oy - a0[1, 3], oz - a0[2, 3])
    d = _apply(a0.T, dx, dy, dz)
    want = np.empty(5)
    want[0] = p[2]
    want[1] = math.sqrt(p[0] * p[0] + p[1] * p[1])
    want[2] = d[2]
    want[3] = p[0] * d[0] + p[1] * d[1]
    want[4] = p[0] * d[1] - p[1] * d[0]
    point = position_m + orientation_rad * math.sqrt(lx * lx + ly * ly + lz * lz)
    point += slack_m + SLACK_M
    turn = orientation_rad + SLACK_M
    products = point + want[1] * turn
    allowed = np.array([point, point, turn, products, products])
    length_3 = _length(fixed[3])
    arm_2 = _length(fixed[2]) + length_3
    farthest = _length(fixed[1]) + arm_2
    span = np.empty(2)
    cells = np.empty(2, dtype=np.int64)
    start = np.empty(2)
    for k in range(2):
        lo, hi = low[k], high[k]
        if not (math.isfinite(lo) and math.isfinite(hi)) or hi - lo > 2.0 * math.pi:
            lo, hi = -math.pi, math.pi
        span[k] = hi - lo
        cells[k] = FOUR_JOINT_CELLS if span[k] > 0.0 else 1
        start[k] = lo
    # depth first over cells: centre q2, centre q3, half-widths w2, w3, and level
    stack = np.empty((cells[0] * cells[1] + 4 * (FOUR_JOINT_DEPTH + 1), 5))
    top = 0
    w2, w3 = span[0] / cells[0] / 2.0, span[1] / cells[1] / 2.0
    for i in range(cells[0]):
        for j in range(cells[1]):
            stack[top, 0] = start[0] + (2 * i + 1) * w2
            stack[top, 1] = start[1] + (2 * j + 1) * w3
            stack[top, 2] = w2
            stack[top, 3] = w3
            stack[top, 4] = 0.0
            top += 1
    have = np.empty(5)
    tried = 0
    while top > 0:
        top -= 1
        q2, q3 = stack[top, 0], stack[top, 1]
        w2, w3, level = stack[top, 2], stack[top, 3], stack[top, 4]
        tried += 1
        if tried > FOUR_JOINT_MOST_CELLS:
            return True
        _figures(fixed, q2, q3, have)
        moved = arm_2 * w2 + length_3 * w3
        bent = w2 + w3
        outside = (
            abs(have[0] - want[0]) > allowed[0] + moved
            or abs(have[1] - want[1]) > allowed[1] + moved
            or abs(have[2] - want[2]) > allowed[2] + bent
            or abs(have[3] - want[3]) > allowed[3] + moved + farthest * bent
            or abs(have[4] - want[4]) > allowed[4] + moved + farthest * bent
        )
        if outside:
            continue
        if level >= FOUR_JOINT_DEPTH:
            return True
        h2, h3 = w2 / 2.0, w3 / 2.0
        for a in range(2):
            if w2 == 0.0 and a == 1:
                continue
            for b in range(2):
                if w3 == 0.0 and b == 1:
                    continue
                stack[top, 0] = q2 + (2 * a - 1) * h2
                stack[top, 1] = q3 + (2 * b - 1) * h3
                stack[top, 2] = h2
                stack[top, 3] = h3
                stack[top, 4] = level + 1.0
                top += 1
    return False


@njit(cache=True)
def _may_reach_rows(
    fixed: Array,
    low: Array,
    high: Array,
    target: Array,
    position_m: float,
    orientation_rad: float,
    slack_m: float,
) -> NDArray[np.bool_]:
    out = np.empty(fixed.shape[0], dtype=np.bool_)
    for b in range(fixed.shape[0]):
        out[b] = _may_reach_four(
            fixed[b], low[b], high[b], target, position_m, orientation_rad, slack_m
        )
    return out


def may_reach_few_joints(
    chains: ChainArrays,
    frame_in_world: Array,
    tolerance: tuple[float, float, str | None],
    base_slack_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> NDArray[np.bool_]:
    """(B,): whether each of B stacked chains may reach ``frame_in_world`` (4, 4) within
    ``tolerance`` (as `within_reach`); False only where it provably cannot. Decides
    chains of three or four joints, none sliding, with the tool's orientation held (no
    free axis): others pass. A three-joint chain is searched as a four-joint one whose
    third joint stays at 0."""
    fixed = chains.fixed
    count, n = fixed.shape[0], fixed.shape[1] - 1
    out = np.ones(count, dtype=np.bool_)
    position_m, orientation_rad, free_axis = tolerance
    if free_axis is not None or n not in (3, 4) or count == 0:
        return out
    rows = np.flatnonzero(~chains.sliding.any(axis=1))
    if not len(rows):
        return out
    low = chains.lower_rad[rows, 1:3]
    high = chains.upper_rad[rows, 1:3]
    four = fixed[rows]
    if n == 3:  # a third joint held at 0: A_0 J_1 A_1 J_2 A_2 · I · J_3 A_3
        four = np.concatenate(
            [four[:, :3], np.tile(np.eye(4), (len(rows), 1, 1, 1)), four[:, 3:]], axis=1
        )
        low = np.stack([low[:, 0], np.zeros(len(rows))], axis=1)
        high = np.stack([high[:, 0], np.zeros(len(rows))], axis=1)
    slack = float(np.linalg.norm(base_slack_m))
    out[rows] = _may_reach_rows(
        np.ascontiguousarray(four),
        np.ascontiguousarray(low),
        np.ascontiguousarray(high),
        np.ascontiguousarray(frame_in_world, dtype=np.float64),
        position_m,
        orientation_rad,
        slack,
    )
    return out


def compile_kernels() -> None:
    """Compile (or load from numba's cache) the joint search for the types it is given."""
    chain = ChainArrays(
        np.tile(np.eye(4), (1, 5, 1, 1)),
        np.full((1, 4), -np.inf),
        np.full((1, 4), np.inf),
        np.zeros((1, 4), dtype=np.bool_),
    )
    may_reach_few_joints(chain, np.eye(4), (0.001, 0.01, None))
