"""Lower bounds on the distance of each collision pair, compiled (numba).

Each geometry lies inside its bounding box (its shape's own axis-aligned box, placed in
its joint's frame) and inside the sphere about the box's centre through its corners. A
pair's distance is then at least the larger of the gap between the two spheres and
each sphere's gap to the other's box. `core.kinematics.arm` keeps the boxes and calls
`pair_gaps` with the joints' placements (`joints_in_world`: the serial chain's forward
kinematics without Pinocchio's per-joint Python objects); coal checks exactly only the
pairs whose bound is within their margin.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

Array = NDArray[np.float64]
Indices = NDArray[np.int64]
# per geometry its joint, its box's centre (G, 3) m, axes (G, 3, 3) and half sizes (G, 3)
# m in that joint's frame, its sphere's radius (G,) m; then per pair its two geometries
Boxes = tuple[Indices, Array, Array, Array, Array, Indices, Indices]


@njit(cache=True)
def _sphere_to_box_m(offset: Array, axes: Array, half_m: Array, radius_m: float) -> float:
    """The distance (m) from a sphere (its centre ``offset`` from a box's centre, or the
    opposite: the box is symmetric; world axes; ``radius_m``) to the box (world ``axes``
    (3, 3), ``half_m`` (3,)); at most 0 where they meet."""
    total = 0.0
    for i in range(3):
        along = offset[0] * axes[0, i] + offset[1] * axes[1, i] + offset[2] * axes[2, i]
        outside = abs(along) - half_m[i]
        if outside > 0.0:
            total += outside * outside
    return math.sqrt(total) - radius_m


@njit(cache=True)
def joints_in_world(joint_in_parent: Array, q: Array) -> tuple[Array, Array]:
    """The placements in the world of a serial chain's joints: rotations (J, 3, 3) and
    translations (J, 3), joint 0 the world itself, joint k at ``joint_in_parent[k]``
    (J, 4, 4) in joint k-1's frame and turned by ``q[k - 1]`` (rad) about its z."""
    count = joint_in_parent.shape[0]
    rotations = np.empty((count, 3, 3))
    translations = np.zeros((count, 3))
    rotations[0] = np.eye(3)
    placed = np.empty((3, 3))
    for k in range(1, count):
        p = joint_in_parent[k]
        for i in range(3):
            acc = translations[k - 1, i]
            for m in range(3):
                acc += rotations[k - 1, i, m] * p[m, 3]
                placed[i, m] = (
                    rotations[k - 1, i, 0] * p[0, m]
                    + rotations[k - 1, i, 1] * p[1, m]
                    + rotations[k - 1, i, 2] * p[2, m]
                )
            translations[k, i] = acc
        c, s = math.cos(q[k - 1]), math.sin(q[k - 1])
        for i in range(3):
            rotations[k, i, 0] = c * placed[i, 0] + s * placed[i, 1]
            rotations[k, i, 1] = -s * placed[i, 0] + c * placed[i, 1]
            rotations[k, i, 2] = placed[i, 2]
    return rotations, translations


@njit(cache=True)
def pair_gaps(rotations: Array, translations: Array, boxes: Boxes) -> Array:
    """Per pair of ``boxes`` (`Boxes`), a lower bound (m) on its distance (see the
    module). ``rotations`` (J, 3, 3) and ``translations`` (J, 3): the joints' placements
    in the world."""
    joint, center_m, axes, half_m, radius_m, first, second = boxes
    count = center_m.shape[0]
    world_center = np.empty((count, 3))
    world_axes = np.empty((count, 3, 3))
    for g in range(count):
        j = joint[g]
        for i in range(3):
            acc = translations[j, i]
            for k in range(3):
                acc += rotations[j, i, k] * center_m[g, k]
            world_center[g, i] = acc
            for c in range(3):
                acc = 0.0
                for k in range(3):
                    acc += rotations[j, i, k] * axes[g, k, c]
                world_axes[g, i, c] = acc
    gaps = np.empty(first.shape[0])
    apart = np.empty(3)
    for p in range(first.shape[0]):
        a, b = first[p], second[p]
        for i in range(3):
            apart[i] = world_center[a, i] - world_center[b, i]
        distance = math.sqrt(apart[0] ** 2 + apart[1] ** 2 + apart[2] ** 2)
        gap = distance - radius_m[a] - radius_m[b]
        gap = max(gap, _sphere_to_box_m(apart, world_axes[b], half_m[b], radius_m[a]))
        gap = max(gap, _sphere_to_box_m(apart, world_axes[a], half_m[a], radius_m[b]))
        gaps[p] = gap
    return gaps


@njit(cache=True)
def near_pairs(joint_in_parent: Array, q: Array, boxes: Boxes, margin_m: Array) -> Indices:
    """The pairs whose bound (`pair_gaps`, the joints placed by `joints_in_world` at
    ``q``) is within their ``margin_m``: those coal must check (one call for both)."""
    rotations, translations = joints_in_world(joint_in_parent, q)
    return np.flatnonzero(pair_gaps(rotations, translations, boxes) <= margin_m)


def compile_kernels() -> None:
    """Compile (or load from numba's cache) the kernels for the types the arm passes."""
    joints_in_world(np.eye(4)[None].repeat(2, axis=0), np.zeros(1))
    one = np.zeros(1, dtype=np.int64)
    boxes = (one, np.zeros((1, 3)), np.eye(3)[None], np.ones((1, 3)), np.ones(1), one, one)
    pair_gaps(np.eye(3)[None], np.zeros((1, 3)), boxes)
    near_pairs(np.eye(4)[None].repeat(2, axis=0), np.zeros(1), boxes, np.zeros(1))
