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
        wrist = p[None] - np.matmul(rotations, v.T).transpose(2, 0, 1)  # (B, F, 3)
        apart = wrist - o_1[:, None]
        if slack.any():  # (the box's per-axis distance; a fixed base skips it)
            apart = np.maximum(np.abs(apart) - slack, 0.0)
        distance = _lengths(apart)
    else:
        a = np.zeros(3)
        a[AXIS_INDEX[free_axis]] = 1.0
        along = v @ a  # (B,)
        radius = np.linalg.norm(v - along[:, None] * a, axis=1)  # (B,)
        normal = rotations[:, :, AXIS_INDEX[free_axis]]  # R* a, (F, 3)
        centre = p[None] - along[:, None, None] * normal[None]  # (B, F, 3)
        w = o_1[:, None] - centre
        height = np.einsum("bfi,fi->bf", w, normal)
        across = _lengths(w - height[..., None] * normal[None])
        distance = np.sqrt(height**2 + (across - radius[:, None]) ** 2)
        distance = np.maximum(distance - np.linalg.norm(slack), 0.0)  # to the box's corner
    reach = links + position_m + orientation_rad * np.linalg.norm(v, axis=1) + SLACK_M
    ok = distance <= reach[:, None]
    ok[chains.sliding[:, n - 1]] = True
    return np.asarray(ok)


def _lengths(vectors: Array) -> Array:
    """The lengths of ``vectors`` (..., 3): as `np.linalg.norm` over the last axis, in a
    fifth of its time on (B, F, 3) stacks."""
    return np.asarray(np.sqrt(np.einsum("...i,...i->...", vectors, vectors)))


# -- chains of few joints -------------------------------------------------------------------
#
# Let J_a be the chain's first revolute joint and J_b its last: T = P J_a G J_b S, with P
# the part before J_a (A_0 and any sliding joints before it), G the part between and S the
# part after. With the tool at (p*, R*), the frame F = T* S⁻¹ after J_b has an origin and
# a z axis (J_b's) that do not depend on J_b's angle. Seen from J_a (in P's frame) they
# are Rz(q_a)·g and Rz(q_a)·e, g and e those of G alone, a function of the other joints.
# Turning about z keeps five figures of a point and a direction: the height g_z, the
# radius |g_xy|, the axis's e_z, and g_xy·e_xy and g_xy×e_xy. A frame is reached only if
# some values of the other joints give all five within the tolerances' reach of the
# frame's own: ε + θ|v| for the point (v: S's lever, as above), θ for the direction, and
# what follows for the products. Five conditions on at most three joints: most frames
# such a chain cannot reach fail them.
#
# The other revolute joints (at most two) are searched cell by cell (`FEW_JOINT_CELLS`
# a side, each cell halved up to `FEW_JOINT_DEPTH` times): over a cell a joint of G moves
# g by at most its half-width times g's distance from its axis at the cell's centre, and
# e by the half-width times the sine of e's angle to it, each grown by what the joints
# after it move (a distance from an axis is largest at a slide's ends), so a cell whose
# centre misses a figure by more than that cannot hold a solution. A slide (at most
# two, anywhere) moves points along a line and turns nothing: at a cell's centre the
# height, dot and cross differences are affine in the slides (figured at their box's
# corners), and each keeps them to a strip; the cell fails when the strips leave
# nothing of the box (an interval for one slide, a convex polygon for two), or when the
# radii differ by more than the tolerance plus twice the most the slides move from the
# middle of what is left (each radius changes by at most the slides' change). A chain
# is turned away only when every cell is; a search past `FEW_JOINT_MOST_CELLS` cells
# gives up (reachable).
FEW_JOINT_CELLS = 8
FEW_JOINT_DEPTH = 6
FEW_JOINT_MOST_CELLS = 20_000
FEW_JOINT_TURNS = 2  # revolute joints besides the first and last
FEW_JOINT_SLIDES = 2
Flags = NDArray[np.bool_]
Within = tuple[float, float, float]  # position (m), orientation (rad), base slack (m)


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


@njit(cache=True, inline="always")
def _span(
    fixed: Array,
    sliding: Flags,
    values: Array,
    start: int,
    stop: int,
    out: Array,
    axes: Array,
) -> None:
    """``out`` = fixed[start] M_start fixed[start+1] … M_{stop-1} fixed[stop], each joint
    M_j at ``values[j]`` (rad, or m where it slides); ``axes[j]`` (6,): joint j's origin
    and axis in ``fixed[start]``'s frame."""
    for i in range(4):
        for k in range(4):
            out[i, k] = fixed[start, i, k]
    for j in range(start, stop):
        for i in range(3):
            axes[j, i] = out[i, 3]
            axes[j, 3 + i] = out[i, 2]
        slides = sliding[j]
        value = values[j]
        c, s = (1.0, 0.0) if slides else (math.cos(value), math.sin(value))
        for i in range(3):  # row by row: · Tz(s) or · Rz(q), then · fixed[j + 1]
            x, y, z, t = out[i, 0], out[i, 1], out[i, 2], out[i, 3]
            if slides:  # the translation moves along the z column
                t += value * z
            else:  # the x and y columns turn
                x, y = c * x + s * y, c * y - s * x
            for k in range(4):
                out[i, k] = x * fixed[j + 1, 0, k] + y * fixed[j + 1, 1, k] + z * fixed[j + 1, 2, k]
            out[i, 3] += t


@njit(cache=True, inline="always")
def _figures(
    px: float, py: float, pz: float, ax: float, ay: float, az: float, out: Array, row: int
) -> None:
    """The five figures of a point and a direction (see the section), then the point's x,
    y and distance (``out[row]``, 8)."""
    out[row, 0] = pz
    out[row, 1] = math.sqrt(px * px + py * py)
    out[row, 2] = az
    out[row, 3] = px * ax + py * ay
    out[row, 4] = px * ay - py * ax
    out[row, 5], out[row, 6] = px, py
    out[row, 7] = math.sqrt(px * px + py * py + pz * pz)


@njit(cache=True, inline="always")
def _off_axis(x: float, y: float, z: float, axes: Array, row: int) -> float:
    """The length of (x, y, z) × ``axes[row, 3:6]`` (a unit axis; read by index, no
    array view): a point's distance from the axis's line (from a point on it), or the
    sine of a direction's angle to it."""
    zx, zy, zz = axes[row, 3], axes[row, 4], axes[row, 5]
    cx, cy, cz = y * zz - z * zy, z * zx - x * zz, x * zy - y * zx
    return math.sqrt(cx * cx + cy * cy + cz * cz)


@njit(cache=True, inline="always")
def _leans(
    mid: Array,
    axes: Array,
    turns: NDArray[np.int64],
    slides: NDArray[np.int64],
    moves: Array,
    leans: Array,
) -> None:
    """Per joint of ``turns``, ``leans`` (m, 2): the most distance (m) of G's end
    (``mid``, with the slides at their low ends) from its axis (``axes``) over the
    slides' box (``moves`` (s, 3): each slide's move from its low end to its high in G,
    zero outside G; a distance from a line is largest at a corner, and only the slides
    after a joint move G's end away from its axis), and the sine of G's z axis's angle
    to it (the slides turn nothing)."""
    s = slides.shape[0]
    for k in range(turns.shape[0]):
        a = axes[turns[k]]
        lean = 0.0
        x, y, z = mid[0, 3] - a[0], mid[1, 3] - a[1], mid[2, 3] - a[2]
        for corner in range(1 << s):
            rx, ry, rz = x, y, z
            for i in range(s):
                if (corner >> i) & 1 and slides[i] > turns[k]:
                    rx, ry, rz = rx + moves[i, 0], ry + moves[i, 1], rz + moves[i, 2]
            lean = max(lean, _off_axis(rx, ry, rz, axes, turns[k]))
        leans[k, 0] = lean
        leans[k, 1] = _off_axis(mid[0, 2], mid[1, 2], mid[2, 2], axes, turns[k])


@njit(cache=True)
def _wanted(
    fixed: Array,
    sliding: Flags,
    values: Array,
    joints: tuple[int, int],
    target: Array,
    scratch: Array,
    out: Array,
    row: int,
) -> None:
    """The figures (``out``) of the frame after J_b at ``target``, seen from J_a
    (``joints``: a and b), the joints before J_a and after J_b at ``values``;
    ``scratch`` (2, 4, 4)."""
    first, last = joints
    n = sliding.shape[0]
    pre, post = scratch[0], scratch[1]
    spare = np.empty((n, 6))
    _span(fixed, sliding, values, 0, first, pre, spare)
    _span(fixed, sliding, values, last + 1, n, post, spare)
    lx, ly, lz = _apply(post.T, post[0, 3], post[1, 3], post[2, 3])  # rot(S)ᵀ t_S
    ox, oy, oz = _apply(target, lx, ly, lz)
    ox, oy, oz = target[0, 3] - ox, target[1, 3] - oy, target[2, 3] - oz
    dx, dy, dz = _apply(target, post[2, 0], post[2, 1], post[2, 2])
    px, py, pz = _apply(pre.T, ox - pre[0, 3], oy - pre[1, 3], oz - pre[2, 3])
    ax, ay, az = _apply(pre.T, dx, dy, dz)
    _figures(px, py, pz, ax, ay, az, out, row)


@njit(cache=True)
def _box_cells(lo: Array, width: Array, cells: NDArray[np.int64], stack: Array) -> int:
    """The box's first cells into ``stack`` (rows: centres, half-widths, level 0); how
    many."""
    m = lo.shape[0]
    total = 1
    for k in range(m):
        total *= cells[k]
    index = np.zeros(m, dtype=np.int64)
    for row in range(total):
        for k in range(m):
            half = width[k] / cells[k] / 2.0
            stack[row, k] = lo[k] + (2 * index[k] + 1) * half
            stack[row, m + k] = half
        stack[row, 2 * m] = 0.0
        for k in range(m):  # the next cell, odometer-wise
            index[k] += 1
            if index[k] < cells[k]:
                break
            index[k] = 0
    return total


@njit(cache=True)
def _split(stack: Array, top: int, m: int, parent: Array) -> int:
    """Replace the cell at ``top`` by its children (each dimension of some width
    halved); the new top. ``parent`` (a row of ``stack``) is scratch."""
    parent[:] = stack[top]
    spread = 0
    for k in range(m):
        if parent[m + k] > 0.0:
            spread += 1
    for child in range(1 << spread):
        bit = 0
        for k in range(m):
            half = parent[m + k]
            if half > 0.0:
                side = 1.0 if (child >> bit) & 1 else -1.0
                bit += 1
                stack[top, k] = parent[k] + side * half / 2.0
                stack[top, m + k] = half / 2.0
            else:
                stack[top, k] = parent[k]
                stack[top, m + k] = 0.0
        stack[top, 2 * m] = parent[2 * m] + 1.0
        top += 1
    return top


@njit(cache=True, inline="always")
def _keep(low: float, high: float, at_0: float, at_1: float, allowed: float) -> tuple[float, float]:
    """[low, high] ∩ {t : |at_0 + t (at_1 - at_0)| <= allowed} (possibly empty: low > high)."""
    slope = at_1 - at_0
    if abs(slope) < 1e-15:
        return (low, high) if abs(at_0) <= allowed else (1.0, 0.0)
    a, b = (-allowed - at_0) / slope, (allowed - at_0) / slope
    return max(low, min(a, b)), min(high, max(a, b))


@njit(cache=True, inline="always")
def _radius_at(figures: Array, t_0: float, t_1: float) -> float:
    """The radius of a point at slide fractions (``t_0``, ``t_1``), from its x and y at
    the corners (``figures`` rows 0, 1 and, with two slides, 2; affine in the slides)."""
    x, y = figures[0, 5], figures[0, 6]
    gx, gy = x + t_0 * (figures[1, 5] - x), y + t_0 * (figures[1, 6] - y)
    if figures.shape[0] > 2:
        gx, gy = gx + t_1 * (figures[2, 5] - x), gy + t_1 * (figures[2, 6] - y)
    return math.sqrt(gx * gx + gy * gy)


@njit(cache=True, inline="always")
def _holds_one(have: Array, want: Array, slide_m: float, near: float, products: float) -> bool:
    """`_cell_holds` with at most one slide (``slide_m`` long; rows 0 and 1 its ends)."""
    low, high = 0.0, 1.0
    for f in (0, 3, 4):
        allowed = near if f == 0 else products
        low, high = _keep(low, high, have[0, f] - want[0, f], have[1, f] - want[1, f], allowed)
        if low > high:
            return False
    t = (low + high) / 2.0  # the radii there
    radius = _radius_at(have, t, 0.0) - _radius_at(want, t, 0.0)
    return abs(radius) <= near + slide_m * (high - low)


@njit(cache=True)
def _clip(polygon: Array, count: int, a: float, b: float, c: float, out: Array) -> int:
    """The convex ``polygon`` (its first ``count`` rows) cut to a t_0 + b t_1 <= c, into
    ``out``; its new count (0: nothing is left; -1: more corners than ``out`` holds,
    which rounding on a polygon nearly a line could make)."""
    kept = 0
    for v in range(count):
        if kept + 2 > out.shape[0]:
            return -1
        x, y = polygon[v, 0], polygon[v, 1]
        u, w = polygon[(v + 1) % count, 0], polygon[(v + 1) % count, 1]
        here, there = a * x + b * y - c, a * u + b * w - c
        if here <= 0.0:
            out[kept, 0], out[kept, 1] = x, y
            kept += 1
        if (here <= 0.0) != (there <= 0.0):
            r = here / (here - there)
            out[kept, 0], out[kept, 1] = x + r * (u - x), y + r * (w - y)
            kept += 1
    return kept


@njit(cache=True)
def _holds_two(
    have: Array, want: Array, slides_m: Array, near: float, products: float, polygons: Array
) -> bool:
    """`_cell_holds` with two slides (``slides_m`` long; rows 0, 1, 2 and 3 the corners
    low-low, high-low, low-high, high-high): the fractions of the slides each affine
    difference keeps form a convex polygon (``polygons`` (2, 16, 2) is scratch; six cuts
    of a square leave at most ten corners)."""
    square = ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0))
    for v in range(4):
        polygons[0, v, 0], polygons[0, v, 1] = square[v]
    count, side = 4, 0
    for f in (0, 3, 4):
        allowed = near if f == 0 else products
        at = have[0, f] - want[0, f]
        d_0, d_1 = have[1, f] - want[1, f] - at, have[2, f] - want[2, f] - at
        for sign in (1.0, -1.0):  # sign · (at + d_0 t_0 + d_1 t_1) <= allowed
            count = _clip(
                polygons[side],
                count,
                sign * d_0,
                sign * d_1,
                allowed - sign * at,
                polygons[1 - side],
            )
            side = 1 - side
            if count == 0:
                return False
            if count < 0:
                return True  # (undecided: the cell may hold a solution)
    t_0, t_1 = 0.0, 0.0  # the radii at the polygon's centre
    for v in range(count):
        t_0, t_1 = t_0 + polygons[side, v, 0] / count, t_1 + polygons[side, v, 1] / count
    spread = 0.0  # the most the slides move from there (m), over the polygon
    for v in range(count):
        apart = abs(polygons[side, v, 0] - t_0) * slides_m[0]
        spread = max(spread, apart + abs(polygons[side, v, 1] - t_1) * slides_m[1])
    radius = _radius_at(have, t_0, t_1) - _radius_at(want, t_0, t_1)
    return abs(radius) <= near + 2.0 * spread


@njit(cache=True, inline="always")
def _cell_holds(
    have: Array,
    want: Array,
    slides_m: Array,
    slide_m: float,
    near: float,
    bent: float,
    products: float,
    polygons: Array,
) -> bool:
    """Whether a cell may hold a solution: ``have`` and ``want`` (4, 8), the chain's and
    the frame's figures and points' x and y at the slides' corners (`_corner`; rows 0
    and 1 the same without a slide), the slides ``slides_m`` long (``slide_m``: the
    first's length, 0 without a slide, passed apart as the kernel's hot path reads it);
    ``near``, ``bent`` and ``products``: what the height and radius, the axis, and the
    products may differ by. The radii differ by at most the tolerance plus twice the
    most the slides move from the middle of what the other figures leave (each radius
    changes by at most the slides' change)."""
    if abs(have[0, 2] - want[0, 2]) > bent:
        return False
    if slides_m.shape[0] < 2:
        return _holds_one(have, want, slide_m, near, products)
    return _holds_two(have, want, slides_m, near, products, polygons)


@njit(cache=True)
def _layout(sliding: Flags) -> tuple[int, int, NDArray[np.int64], NDArray[np.int64]]:
    """The chain's first and last revolute joints (-1 where there is none), its
    sliding ones and the revolute ones between the first and last (G's turns)."""
    first, last = -1, -1
    for j in range(sliding.shape[0]):
        if not sliding[j]:
            first = j if first < 0 else first
            last = j
    turns = np.array([j for j in range(first + 1, last) if not sliding[j]], dtype=np.int64)
    return first, last, np.flatnonzero(sliding), turns


@njit(cache=True)
def _box(low: Array, high: Array) -> tuple[Array, Array, NDArray[np.int64]]:
    """The revolute joints' box: each range's start and width (rad; a full turn where
    it is unlimited) and its first cells."""
    m = low.shape[0]
    lo, width = np.empty(m), np.empty(m)
    cells = np.ones(m, dtype=np.int64)
    for k in range(m):
        a, b = low[k], high[k]
        if not (math.isfinite(a) and math.isfinite(b)) or b - a > 2 * math.pi:
            a, b = -math.pi, math.pi
        cells[k] = FEW_JOINT_CELLS if b > a else 1
        lo[k], width[k] = a, b - a
    return lo, width, cells


@njit(cache=True)
def _first_cells(low: Array, high: Array) -> tuple[Array, Array, int]:
    """The search's stack of cells over the turns' box (limits ``low``, ``high``),
    holding its first cells (`_box_cells`) and room for the splits of a depth-first
    search; a row of scratch for `_split`; how many cells it holds."""
    lo, width, cells = _box(low, high)
    m = low.shape[0]
    stack = np.empty((int(np.prod(cells)) + 4 * (FEW_JOINT_DEPTH + 1), 2 * m + 1))
    return stack, np.empty(2 * m + 1), _box_cells(lo, width, cells, stack)


@njit(cache=True, inline="always")
def _allowance_m(within: Within, lever_m: float) -> float:
    """How far (m) a point's height and radius may differ: the position tolerance, the
    orientation tolerance times the lever after the last joint, the base's slack."""
    position_m, orientation_rad, slack_m = within
    return position_m + orientation_rad * lever_m + slack_m + SLACK_M


@njit(cache=True)
def _lever_m(fixed: Array, last: int, travel_m: Array) -> float:
    """The most S's lever is (m): its lengths after joint ``last``, each slide at its
    longest (``travel_m`` (n,): zero for a revolute joint)."""
    lever = 0.0
    n = travel_m.shape[0]
    for j in range(last + 1, fixed.shape[0]):
        lever += _length(fixed[j]) + (travel_m[j] if j < n else 0.0)
    return lever


@njit(cache=True, inline="always")
def _corner(values: Array, slides: NDArray[np.int64], ends: Array, corner: int) -> None:
    """The slides at a corner of their box: slide i at its high end where bit i is set."""
    for i in range(slides.shape[0]):
        values[slides[i]] = ends[i, (corner >> i) & 1]


@njit(cache=True, inline="always")
def _cell_figures(
    fixed: Array,
    sliding: Flags,
    values: Array,
    joints: tuple[int, int],
    slides: NDArray[np.int64],
    ends: Array,
    turns: NDArray[np.int64],
    mid: Array,
    axes: Array,
    moves: Array,
    have: Array,
    leans: Array,
) -> None:
    """At a cell's centre (``values``), G's figures at the slides' corners (``have``:
    G's end moves along each slide inside G, its axis stays) and the joints' ``leans``
    (`_leans`); ``mid``, ``axes`` and ``moves`` are scratch."""
    first, last = joints
    _corner(values, slides, ends, 0)
    _span(fixed, sliding, values, first + 1, last, mid, axes)
    for i in range(slides.shape[0]):
        j = slides[i]
        inside = first < j < last
        for x in range(3):
            moves[i, x] = (ends[i, 1] - ends[i, 0]) * axes[j, 3 + x] if inside else 0.0
    _figures(mid[0, 3], mid[1, 3], mid[2, 3], mid[0, 2], mid[1, 2], mid[2, 2], have, 0)
    for corner in range(1, 1 << slides.shape[0]):
        px, py, pz = mid[0, 3], mid[1, 3], mid[2, 3]
        for i in range(slides.shape[0]):
            if (corner >> i) & 1:
                px, py, pz = px + moves[i, 0], py + moves[i, 1], pz + moves[i, 2]
        _figures(px, py, pz, mid[0, 2], mid[1, 2], mid[2, 2], have, corner)
    if slides.shape[0] == 0:
        for f in range(8):
            have[1, f] = have[0, f]
    _leans(mid, axes, turns, slides, moves, leans)


@njit(cache=True)
def _may_reach(
    fixed: Array, sliding: Flags, low: Array, high: Array, target: Array, within: Within
) -> bool:
    """Whether a chain (``fixed`` (n+1, 4, 4), ``sliding`` (n,), limits (n,)) may reach
    ``target`` (4, 4) within ``within`` (see the section's comment); True for a chain it
    does not decide."""
    n = sliding.shape[0]
    first, last, slides, turns = _layout(sliding)
    m, s = len(turns), len(slides)
    if first < 0 or first == last or m > FEW_JOINT_TURNS or s > FEW_JOINT_SLIDES:
        return True
    ends = np.empty((s, 2))  # each slide's two ends (m)
    travel = np.zeros(n)
    for i in range(s):
        ends[i, 0], ends[i, 1] = low[slides[i]], high[slides[i]]
        travel[slides[i]] = max(abs(ends[i, 0]), abs(ends[i, 1]))
    slides_m = ends[:, 1] - ends[:, 0]
    slide_m = slides_m[0] if s == 1 else 0.0  # (one slide: its length)
    point = _allowance_m(within, _lever_m(fixed, last, travel))
    turn = within[1] + SLACK_M
    values = np.zeros(n)
    scratch = np.zeros((2, 4, 4))
    mid = np.empty((4, 4))
    axes = np.empty((n, 6))
    moves = np.empty((s, 3))
    leans = np.zeros((m, 2))
    polygons = np.empty((2, 16, 2))
    corners = max(2, 1 << s)  # (rows 0 and 1 the same without a slide)
    want = np.empty((corners, 8))
    have = np.empty((corners, 8))
    joints = (first, last)
    for corner in range(corners):  # the frame's figures (slides before J_a, after J_b)
        _corner(values, slides, ends, corner)
        _wanted(fixed, sliding, values, joints, target, scratch, want, corner)
    stack, parent, top = _first_cells(low[turns], high[turns])
    tried = 0
    while top > 0:
        top -= 1
        tried += 1
        if tried > FEW_JOINT_MOST_CELLS:
            return True
        for k in range(m):
            values[turns[k]] = stack[top, k]
        _cell_figures(
            fixed, sliding, values, joints, slides, ends, turns, mid, axes, moves, have, leans
        )
        # over the cell, from the last joint of G back: how far its turn moves G's end
        # (its distance from the axis, and what the joints after it move it) and axis
        moved, bent = 0.0, 0.0
        for k in range(m - 1, -1, -1):
            half = stack[top, m + k]
            moved, bent = moved + (leans[k, 0] + moved) * half, bent + (leans[k, 1] + bent) * half
        near = point + moved
        farthest, radius = 0.0, 0.0
        for corner in range(corners):
            farthest, radius = max(farthest, have[corner, 7]), max(radius, want[corner, 1])
        farthest += moved
        products = near + radius * turn + farthest * bent
        bent += turn
        if not _cell_holds(have, want, slides_m, slide_m, near, bent, products, polygons):
            continue
        if stack[top, 2 * m] >= FEW_JOINT_DEPTH:
            return True
        top = _split(stack, top, m, parent)
    return False


@njit(cache=True)
def _may_reach_rows(
    fixed: Array, sliding: Flags, low: Array, high: Array, target: Array, within: Within
) -> Flags:
    out = np.empty(fixed.shape[0], dtype=np.bool_)
    for b in range(fixed.shape[0]):
        out[b] = _may_reach(fixed[b], sliding[b], low[b], high[b], target, within)
    return out


# -- the members of a relaxed chain ---------------------------------------------------------
#
# The members of a chain with slides (each slide fixed at a length) are chains without
# them, which the joint search decides one by one. They share their revolute joints and
# so their cells: the search is run once, each cell's G figured once with the slides at
# zero. A slide inside G moves G's end (and the joints after it) along its axis and turns
# nothing, so a member's figures, its distances from the joints' axes and so its leans
# follow from the cell's with a few products; the frame's figures and S's lever are each
# member's own, figured once.
#
# The members are held in a tree of boxes of their lengths (`_member_tree`, split along
# the widest side), each node with the range of its members' frame figures and the most
# their allowance is. A cell tests a node as a whole (`_node_holds`): over the node's box
# G's end moves by at most the half-widths along the slides' axes, so each figure by at
# most their sum weighted by how it changes along each axis, the leans grow by the
# half-widths times the slides' distances from the joints' axes, and the figures must
# come within the allowance of the range of the members'. A node the cell fails has no
# member the cell holds. A node whose lengths spread more than the cell's joints move G's
# end (or any node, in a cell of the deepest level) is split there and its halves tested;
# the others go to the cell's children as they are. A single member is held to the test
# its own search makes (`_member_holds`), and at a cell of the deepest level it is
# decided reachable only if it also holds in every cell above (the path is kept as the
# search goes down): the cells its own search reaches that one by. So each member gets
# the decision of its own search, and where the cells are wide their tests are made a box
# of members at a time. The search gives up (all still undecided may reach) past
# `FEW_JOINT_MOST_CELLS` tests a member, the most their own searches make together.
MEMBER_SPLIT = 1.0  # a node is split in a cell where its spread (m) > this x the cell's move


@njit(cache=True)
def _members_wanted(
    fixed: Array,
    sliding: Flags,
    slides: NDArray[np.int64],
    lengths_m: Array,
    joints: tuple[int, int],
    target: Array,
    within: Within,
) -> tuple[Array, Array]:
    """Each member's frame figures (P, 8; `_wanted`) and what its height and radius may
    differ by (P,; m, its own lever in): figured once where every slide is inside G
    (the slides before J_a and after J_b alone change them)."""
    count = lengths_m.shape[0]
    values = np.zeros(sliding.shape[0])
    scratch = np.zeros((2, 4, 4))
    want = np.empty((count, 8))
    point = np.empty(count)
    first, last = joints
    outside = 0
    for i in range(slides.shape[0]):
        outside += not first < slides[i] < last
    for p in range(count):
        if p > 0 and outside == 0:
            want[p], point[p] = want[0], point[0]
            continue
        for i in range(slides.shape[0]):
            values[slides[i]] = lengths_m[p, i]
        _wanted(fixed, sliding, values, joints, target, scratch, want, p)
        point[p] = _allowance_m(within, _length(scratch[1]))
    return want, point


@njit(cache=True, inline="always")
def _cell_bent(mid: Array, axes: Array, turns: NDArray[np.int64], halves: Array) -> float:
    """How far the cell's turns move G's axis (rad; as `_may_reach`, the slides turn
    nothing): the same for every member."""
    ex, ey, ez = mid[0, 2], mid[1, 2], mid[2, 2]
    bent = 0.0
    for k in range(turns.shape[0] - 1, -1, -1):
        bent = bent + (_off_axis(ex, ey, ez, axes, turns[k]) + bent) * halves[k]
    return bent


@njit(cache=True, inline="always")
def _member_holds(
    mid: Array,
    axes: Array,
    turns: NDArray[np.int64],
    moving: NDArray[np.int64],
    halves: Array,
    bent: float,
    turn: float,
    lengths_m: Array,
    want: Array,
    point: Array,
    p: int,
) -> bool:
    """`_cell_holds` for member ``p`` (its lengths ``lengths_m[p]`` of the slides at
    ``moving``, those inside G): G's axis against the member's (``want[p]``), G's end
    moved along those slides' axes, its distance from each turn's axis by the slides
    after that turn alone (the others move the axis as much), its figures against the
    member's own (``want[p]``, ``point[p]``). (Rows are read by index: no array views.)"""
    if abs(mid[2, 2] - want[p, 2]) > bent + turn:
        return False
    ex, ey = mid[0, 2], mid[1, 2]
    px, py, pz = mid[0, 3], mid[1, 3], mid[2, 3]
    for i in range(moving.shape[0]):
        b, length = moving[i], lengths_m[p, i]
        px, py, pz = px + length * axes[b, 3], py + length * axes[b, 4], pz + length * axes[b, 5]
    moved = 0.0
    for k in range(turns.shape[0] - 1, -1, -1):
        a = turns[k]
        rx, ry, rz = px - axes[a, 0], py - axes[a, 1], pz - axes[a, 2]
        for i in range(moving.shape[0]):
            if moving[i] < a:
                b, length = moving[i], lengths_m[p, i]
                rx, ry, rz = (
                    rx - length * axes[b, 3],
                    ry - length * axes[b, 4],
                    rz - length * axes[b, 5],
                )
        moved = moved + (_off_axis(rx, ry, rz, axes, a) + moved) * halves[k]
    near = point[p] + moved
    products = near + want[p, 1] * turn + (math.sqrt(px * px + py * py + pz * pz) + moved) * bent
    return bool(
        abs(pz - want[p, 0]) <= near
        and abs(px * ex + py * ey - want[p, 3]) <= products
        and abs(px * ey - py * ex - want[p, 4]) <= products
        and abs(math.sqrt(px * px + py * py) - want[p, 1]) <= near
    )


@njit(cache=True, inline="always")
def _halve(
    lengths_m: Array, order: NDArray[np.int64], a: int, b: int, low: Array, high: Array
) -> int:
    """Order the members ``order[a:b]`` (their lengths from ``low`` to ``high``) so that
    those shorter than the middle of their widest length come first; where the others
    start (the middle of the run if their lengths are all the same)."""
    widest = np.argmax(high - low)
    if high[widest] <= low[widest]:
        return (a + b) // 2
    cut, middle, last = (low[widest] + high[widest]) / 2.0, a, b - 1
    while middle <= last:
        if lengths_m[order[middle], widest] < cut:
            middle += 1
        else:
            order[middle], order[last] = order[last], order[middle]
            last -= 1
    return middle


@njit(cache=True)
def _member_tree(
    lengths_m: Array, inside: NDArray[np.int64], want: Array, point: Array
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], Array]:
    """A tree of the members (their lengths ``lengths_m`` (P, s); the slides inside G at
    columns ``inside``; frame figures ``want`` (P, 8) and allowances ``point`` (P,)),
    each node splitting its members at the middle of their widest length: its two
    children (-1 and its member at a leaf), its parent (-1 at the root), each node's
    member count, each member's leaf, and per node a row of `_node_holds`' figures: the
    centre and half-widths of its box of inside lengths (m), its members' lowest and
    highest figures 0 to 4, the most their allowance is (m) and its spread (m: its
    half-widths' sum, or half the spread of a figure its members' lengths outside G
    change)."""
    count, s = lengths_m.shape
    si = inside.shape[0]
    capacity = 2 * count
    children = np.full((capacity, 2), -1, dtype=np.int64)
    up = np.full(capacity, -1, dtype=np.int64)
    start = np.zeros(capacity, dtype=np.int64)
    stop = np.zeros(capacity, dtype=np.int64)
    rows = np.empty((capacity, 2 * si + 12))
    order = np.arange(count)
    leaf = np.empty(count, dtype=np.int64)
    low, high = np.empty(s), np.empty(s)
    todo = np.empty(capacity, dtype=np.int64)
    todo[0], waiting, nodes = 0, 1, 1
    stop[0] = count
    while waiting > 0:  # top-down: each node's box, and its split
        waiting -= 1
        node = todo[waiting]
        a, b = start[node], stop[node]
        low[:], high[:] = np.inf, -np.inf
        for r in range(a, b):
            for k in range(s):
                low[k] = min(low[k], lengths_m[order[r], k])
                high[k] = max(high[k], lengths_m[order[r], k])
        for i in range(si):
            rows[node, i] = (low[inside[i]] + high[inside[i]]) / 2.0
            rows[node, si + i] = (high[inside[i]] - low[inside[i]]) / 2.0
        if b - a == 1:
            leaf[order[a]], children[node, 1] = node, order[a]
            continue
        middle = _halve(lengths_m, order, a, b, low, high)
        for side, (x, y) in enumerate(((a, middle), (middle, b))):
            children[node, side], up[nodes] = nodes, node
            start[nodes], stop[nodes] = x, y
            todo[waiting] = nodes
            waiting, nodes = waiting + 1, nodes + 1
    figures = 2 * si
    for node in range(nodes - 1, -1, -1):  # bottom-up: the ranges of figures
        if children[node, 0] < 0:
            p = order[start[node]]
            for f in range(5):
                rows[node, figures + f] = rows[node, figures + 5 + f] = want[p, f]
            rows[node, figures + 10] = point[p]
        else:
            x, y = children[node, 0], children[node, 1]
            for f in range(5):
                rows[node, figures + f] = min(rows[x, figures + f], rows[y, figures + f])
                rows[node, figures + 5 + f] = max(
                    rows[x, figures + 5 + f], rows[y, figures + 5 + f]
                )
            rows[node, figures + 10] = max(rows[x, figures + 10], rows[y, figures + 10])
        spread = 0.0
        for i in range(si):
            spread += rows[node, si + i]
        for f in (0, 1, 3, 4):
            spread = max(spread, (rows[node, figures + 5 + f] - rows[node, figures + f]) / 2.0)
        rows[node, figures + 11] = spread
    return children[:nodes], up[:nodes], stop[:nodes] - start[:nodes], leaf, rows[:nodes]


@njit(cache=True, inline="always")
def _slide_coefficients(
    mid: Array, axes: Array, turns: NDArray[np.int64], moving: NDArray[np.int64], out: Array
) -> None:
    """Per slide inside G (at ``moving``), how much a metre of it changes, at most, G's
    end's height, dot and cross products with G's axis and radius, and then its distance
    from each turn's axis (zero for a turn after the slide: the slide moves that axis
    as much); ``out`` (si, 4 + m)."""
    ex, ey = mid[0, 2], mid[1, 2]
    for i in range(moving.shape[0]):
        b = axes[moving[i]]
        bx, by, bz = b[3], b[4], b[5]
        out[i, 0] = abs(bz)
        out[i, 1] = abs(bx * ex + by * ey)
        out[i, 2] = abs(bx * ey - by * ex)
        out[i, 3] = math.sqrt(bx * bx + by * by)
        for k in range(turns.shape[0]):
            out[i, 4 + k] = _off_axis(bx, by, bz, axes, turns[k]) if moving[i] > turns[k] else 0.0


@njit(cache=True, inline="always")
def _axis_within(rows: Array, node: int, lowest: int, axis: float, allowed: float) -> bool:
    """Whether G's axis's z (``axis``) comes within ``allowed`` of the range of the
    node's members' (`_member_tree`'s columns ``lowest`` and ``lowest + 5``)."""
    return bool(rows[node, lowest] - allowed <= axis <= rows[node, lowest + 5] + allowed)


@njit(cache=True, inline="always")
def _node_holds(
    mid: Array,
    axes: Array,
    turns: NDArray[np.int64],
    moving: NDArray[np.int64],
    rows: Array,
    node: int,
    halves: Array,
    bent: float,
    turn: float,
    coefficients: Array,
) -> tuple[bool, float]:
    """Whether a cell may hold a member of ``node`` (its row of `_member_tree`'s
    figures): `_member_holds` over the node's box and its members' figures, each
    bounded (see the section's comment; ``coefficients``: `_slide_coefficients`); and
    the most the cell's joints move G's end (m) over the box."""
    si = moving.shape[0]
    figures = 2 * si
    px, py, pz = mid[0, 3], mid[1, 3], mid[2, 3]
    for i in range(si):
        b, c = moving[i], rows[node, i]
        px, py, pz = px + c * axes[b, 3], py + c * axes[b, 4], pz + c * axes[b, 5]
    moved = 0.0
    for k in range(turns.shape[0] - 1, -1, -1):
        a = turns[k]
        rx, ry, rz = px - axes[a, 0], py - axes[a, 1], pz - axes[a, 2]
        grown = 0.0
        for i in range(si):
            b = moving[i]
            if b < a:  # (a slide before the turn moves its axis too)
                c = rows[node, i]
                rx, ry, rz = rx - c * axes[b, 3], ry - c * axes[b, 4], rz - c * axes[b, 5]
            else:
                grown += rows[node, si + i] * coefficients[i, 4 + k]
        moved = moved + (_off_axis(rx, ry, rz, axes, a) + grown + moved) * halves[k]
    height, radius, dot, cross, spread = 0.0, 0.0, 0.0, 0.0, 0.0
    for i in range(si):
        half = rows[node, si + i]
        spread += half
        height += half * coefficients[i, 0]
        dot += half * coefficients[i, 1]
        cross += half * coefficients[i, 2]
        radius += half * coefficients[i, 3]
    near = rows[node, figures + 10] + moved + SLACK_M
    low, high = figures, figures + 5  # (columns: the members' lowest and highest figures)
    if pz + height < rows[node, low] - near or pz - height > rows[node, high] + near:
        return False, moved
    r = math.sqrt(px * px + py * py)
    if r + radius < rows[node, low + 1] - near or r - radius > rows[node, high + 1] + near:
        return False, moved
    farthest = math.sqrt(r * r + pz * pz) + spread
    products = near + rows[node, high + 1] * turn + (farthest + moved) * bent + SLACK_M
    ex, ey = mid[0, 2], mid[1, 2]
    d, x = px * ex + py * ey, px * ey - py * ex
    if d + dot < rows[node, low + 3] - products or d - dot > rows[node, high + 3] + products:
        return False, moved
    if x + cross < rows[node, low + 4] - products or x - cross > rows[node, high + 4] + products:
        return False, moved
    return True, moved


@njit(cache=True)
def _decide(
    held: NDArray[np.int64],
    level: int,
    path: tuple[Array, Array, Array, Array],
    tree: tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]],
    turns: NDArray[np.int64],
    moving: NDArray[np.int64],
    members: tuple[Array, Array, Array],
    turn: float,
    out: Flags,
) -> None:
    """In a cell of the deepest level, decide reachable (``out``) each member held
    there (``held``: their leaves) that also holds in each cell above it (``path``: their
    G, axes, half-widths and how far their turns move G's axis, by level): the cells its
    own search reaches this one by. ``tree``: `_member_tree`'s children, parents and
    undecided counts, kept; ``members``: their lengths inside G, frame figures and
    allowances."""
    path_mid, path_axes, path_halves, path_bent = path
    children, up, undecided = tree
    lengths_m, want, point = members
    for leaf in held:
        p = children[leaf, 1]
        if out[p]:
            continue
        above = 0
        while above < level and _member_holds(
            path_mid[above],
            path_axes[above],
            turns,
            moving,
            path_halves[above],
            path_bent[above],
            turn,
            lengths_m,
            want,
            point,
            p,
        ):
            above += 1
        if above < level:
            continue
        out[p] = True
        node = leaf
        while node >= 0:
            undecided[node] -= 1
            node = up[node]


@njit(cache=True)
def _members_may_reach(
    fixed: Array,
    sliding: Flags,
    low: Array,
    high: Array,
    lengths_m: Array,
    target: Array,
    within: Within,
) -> Flags:
    """`_may_reach` of each member of one chain (``fixed`` (n+1, 4, 4), ``sliding`` and
    limits (n,)): the chain with its s slides fixed at a row of ``lengths_m`` (P, s)."""
    count = lengths_m.shape[0]
    first, last, slides, turns = _layout(sliding)
    m = len(turns)
    out = np.ones(count, dtype=np.bool_)
    if first < 0 or first == last or m > FEW_JOINT_TURNS:
        return out
    out[:] = False
    inside = np.array([i for i in range(len(slides)) if first < slides[i] < last], dtype=np.int64)
    moving = slides[inside]
    lengths_inside = np.ascontiguousarray(lengths_m[:, inside])
    want, point = _members_wanted(fixed, sliding, slides, lengths_m, (first, last), target, within)
    children, up, undecided, leaf, rows = _member_tree(lengths_m, inside, want, point)
    axis_at, spread_at = 2 * len(inside) + 2, 2 * len(inside) + 11  # (`_member_tree`)
    turn = within[1] + SLACK_M
    n = sliding.shape[0]
    values = np.zeros(n)  # (the slides at zero)
    stack, parent, top = _first_cells(low[turns], high[turns])
    capacity = stack.shape[0]
    alive_from = np.zeros(capacity, dtype=np.int64)  # each cell's nodes: a run of
    alive_count = np.zeros(capacity, dtype=np.int64)  # `alive`, those its parent held
    alive = np.zeros((FEW_JOINT_DEPTH + 2) * count, dtype=np.int64)  # (the root first)
    alive_count[:top] = 1
    mid, axes = np.empty((4, 4)), np.empty((n, 6))
    coefficients = np.empty((len(inside), 4 + m))
    path_mid = np.empty((FEW_JOINT_DEPTH + 1, 4, 4))
    path_axes = np.empty((FEW_JOINT_DEPTH + 1, n, 6))
    path_halves = np.empty((FEW_JOINT_DEPTH + 1, m))
    path_bent = np.empty(FEW_JOINT_DEPTH + 1)
    nodes = np.empty(len(up) + 1, dtype=np.int64)  # those a cell splits, to test
    tried, most = 0, FEW_JOINT_MOST_CELLS * count  # (tests, as many as their own searches)
    while top > 0:
        if tried > most:  # (it gives up: those undecided may reach)
            out[undecided[leaf] > 0] = True
            break
        top -= 1
        start, size = alive_from[top], alive_count[top]
        free, held = start + size, 0  # (later runs belong to cells already done)
        for k in range(m):
            values[turns[k]] = stack[top, k]
        _span(fixed, sliding, values, first + 1, last, mid, axes)
        halves = stack[top, m : 2 * m]
        bent = _cell_bent(mid, axes, turns, halves)
        level = int(stack[top, 2 * m])
        path_mid[level], path_axes[level], path_halves[level], path_bent[level] = (
            mid,
            axes,
            halves,
            bent,
        )
        _slide_coefficients(mid, axes, turns, moving, coefficients)
        for r in range(start, free):
            nodes[0], waiting = alive[r], 1
            while waiting > 0:
                waiting -= 1
                node = nodes[waiting]
                if undecided[node] == 0:
                    continue
                tried += 1
                if children[node, 0] < 0:  # a member, tested as its own search tests it
                    p = children[node, 1]
                    if _member_holds(
                        mid, axes, turns, moving, halves, bent, turn, lengths_inside, want, point, p
                    ):
                        alive[free + held] = node
                        held += 1
                    continue
                if not _axis_within(rows, node, axis_at, mid[2, 2], bent + turn + SLACK_M):
                    continue
                holds, moved = _node_holds(
                    mid, axes, turns, moving, rows, node, halves, bent, turn, coefficients
                )
                if not holds:
                    continue
                if level >= FEW_JOINT_DEPTH or rows[node, spread_at] > MEMBER_SPLIT * moved:
                    nodes[waiting], nodes[waiting + 1] = children[node, 0], children[node, 1]
                    waiting += 2
                else:
                    alive[free + held] = node
                    held += 1
        if held == 0:
            continue
        if level >= FEW_JOINT_DEPTH:  # (held: members alone)
            members = (lengths_inside, want, point)
            _decide(
                alive[free : free + held],
                level,
                (path_mid, path_axes, path_halves, path_bent),
                (children, up, undecided),
                turns,
                moving,
                members,
                turn,
                out,
            )
            continue
        children_at = _split(stack, top, m, parent)
        alive_from[top:children_at] = free
        alive_count[top:children_at] = held
        top = children_at
    return out


def may_reach_few_joints(
    chains: ChainArrays,
    frame_in_world: Array,
    tolerance: tuple[float, float, str | None],
    base_slack_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> NDArray[np.bool_]:
    """(B,): whether each of B stacked chains may reach ``frame_in_world`` (4, 4) within
    ``tolerance`` (as `within_reach`); False only where it provably cannot (see the
    section's comment). Decides chains with the tool's orientation held (no free axis)
    and, besides their first and last revolute joints, at most `FEW_JOINT_TURNS`
    revolute and `FEW_JOINT_SLIDES` sliding ones: others pass."""
    fixed = chains.fixed
    count, n = fixed.shape[0], fixed.shape[1] - 1
    position_m, orientation_rad, free_axis = tolerance
    if free_axis is not None or n < 2 or n - 2 > FEW_JOINT_TURNS + FEW_JOINT_SLIDES or count == 0:
        return np.ones(count, dtype=np.bool_)
    return np.asarray(
        _may_reach_rows(
            np.ascontiguousarray(fixed),
            np.ascontiguousarray(chains.sliding),
            np.ascontiguousarray(chains.lower_rad),
            np.ascontiguousarray(chains.upper_rad),
            np.ascontiguousarray(frame_in_world, dtype=np.float64),
            (float(position_m), float(orientation_rad), float(np.linalg.norm(base_slack_m))),
        )
    )


def members_may_reach_few_joints(
    chain: ChainArrays,
    lengths_m: Array,
    frame_in_world: Array,
    tolerance: tuple[float, float, str | None],
    base_slack_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> NDArray[np.bool_]:
    """(P,): `may_reach_few_joints` of each member of ``chain`` (one chain, not a
    stack): the chain with its sliding joints fixed at a row of ``lengths_m`` (P, s),
    as `core.kinematics.batch_ik.fix_slides` makes them. The same decisions, the cells
    searched once for all (see the section's comment)."""
    count = len(lengths_m)
    revolute = int((~chain.sliding).sum())
    free_axis = tolerance[2]
    if free_axis is not None or revolute < 2 or revolute - 2 > FEW_JOINT_TURNS or count == 0:
        return np.ones(count, dtype=np.bool_)
    return np.asarray(
        _members_may_reach(
            np.ascontiguousarray(chain.fixed, dtype=np.float64),
            np.ascontiguousarray(chain.sliding),
            np.ascontiguousarray(chain.lower_rad, dtype=np.float64),
            np.ascontiguousarray(chain.upper_rad, dtype=np.float64),
            np.ascontiguousarray(lengths_m, dtype=np.float64).reshape(count, -1),
            np.ascontiguousarray(frame_in_world, dtype=np.float64),
            (float(tolerance[0]), float(tolerance[1]), float(np.linalg.norm(base_slack_m))),
        )
    )


def compile_kernels() -> None:
    """Compile (or load from numba's cache) the joint search for the types it is given."""
    chain = ChainArrays(
        np.tile(np.eye(4), (1, 5, 1, 1)),
        np.full((1, 4), -np.inf),
        np.full((1, 4), np.inf),
        np.zeros((1, 4), dtype=np.bool_),
    )
    may_reach_few_joints(chain, np.eye(4), (0.001, 0.01, None))
    relaxed = ChainArrays(
        np.tile(np.eye(4), (5, 1, 1)),
        np.zeros(4),
        np.full(4, 0.1),
        np.array([False, True, False, False]),
    )
    members_may_reach_few_joints(relaxed, np.zeros((1, 1)), np.eye(4), (0.001, 0.01, None))
