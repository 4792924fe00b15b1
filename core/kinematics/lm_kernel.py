"""The batched Levenberg-Marquardt step loop, compiled (numba), one row at a time.

`core.kinematics.batch_ik.BatchIk` holds the rules (error measure, damping, stopping, step bound)
and calls `solve_rows`; this module is their machine form: the same arithmetic per row
as the whole-batch numpy form it replaced, without numpy's per-call overhead (a row's
iteration costs about a tenth). Rows are independent: each stops on its own.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

Array = NDArray[np.float64]
Flags = NDArray[np.bool_]


@njit(cache=True)
def _log3(r: Array, out: Array) -> None:
    """The rotation vector of rotation ``r`` (3x3) into ``out``; robust near 0 and π."""
    cos = (r[0, 0] + r[1, 1] + r[2, 2] - 1.0) / 2.0
    cos = min(1.0, max(-1.0, cos))
    angle = math.acos(cos)
    vx = r[2, 1] - r[1, 2]
    vy = r[0, 2] - r[2, 0]
    vz = r[1, 0] - r[0, 1]
    if angle > math.pi - 1e-3:
        best, k = -1.0, 0
        for i in range(3):
            d = math.sqrt(max((r[i, i] + 1.0) / 2.0, 0.0))
            if d > best:
                best, k = d, i
        ax = r[0, k] + (1.0 if k == 0 else 0.0)
        ay = r[1, k] + (1.0 if k == 1 else 0.0)
        az = r[2, k] + (1.0 if k == 2 else 0.0)
        norm = math.sqrt(ax * ax + ay * ay + az * az)
        out[0] = ax / norm * angle
        out[1] = ay / norm * angle
        out[2] = az / norm * angle
        return
    sin = math.sin(angle)
    factor = 0.5 if angle < 1e-6 else angle / (2.0 * sin if sin > 1e-9 else 1.0)
    out[0] = vx * factor
    out[1] = vy * factor
    out[2] = vz * factor


@njit(cache=True)
def _forward(
    fixed: Array, sliding: Flags, q: Array, tool: Array, axes: Array, origins: Array, work: Array
) -> None:
    """Tool frame (4x4), joint axes and origins (n, 3), world, of one chain at ``q``;
    joint k turns about its frame's z (rad), or slides along it (m) where ``sliding[k]``;
    ``work`` (3, 4, 4) is scratch space."""
    n = q.shape[0]
    frame, turned, nxt = work[0], work[1], work[2]  # (numba: loops, not slice copies)
    for i in range(4):
        for j in range(4):
            frame[i, j] = fixed[0, i, j]
    for k in range(n):
        for i in range(3):
            axes[k, i] = frame[i, 2]
            origins[k, i] = frame[i, 3]
        after = fixed[k + 1]
        if sliding[k]:
            for j in range(4):
                turned[0, j] = after[0, j]
                turned[1, j] = after[1, j]
                turned[2, j] = after[2, j] + q[k] * after[3, j]
                turned[3, j] = after[3, j]
        else:
            c, s = math.cos(q[k]), math.sin(q[k])
            for j in range(4):
                turned[0, j] = c * after[0, j] - s * after[1, j]
                turned[1, j] = s * after[0, j] + c * after[1, j]
                turned[2, j] = after[2, j]
                turned[3, j] = after[3, j]
        for i in range(3):  # the last row stays (0, 0, 0, 1)
            for j in range(4):
                acc = 0.0
                for m in range(4):
                    acc += frame[i, m] * turned[m, j]
                nxt[i, j] = acc
        for i in range(3):
            for j in range(4):
                frame[i, j] = nxt[i, j]
    for i in range(4):
        for j in range(4):
            tool[i, j] = frame[i, j]


@njit(cache=True)
def _errors(
    tool: Array, target: Array, axis: int, e: Array, rel: Array, v: Array
) -> tuple[float, float]:
    """Error 6-vector (unweighted) into ``e``; position (m) and orientation (rad) error.
    ``rel`` (3, 3) and ``v`` (3,) are scratch space."""
    for i in range(3):
        e[i] = target[i, 3] - tool[i, 3]
    p_err = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    if axis < 0:
        for i in range(3):
            for j in range(3):
                acc = 0.0
                for m in range(3):
                    acc += target[i, m] * tool[j, m]
                rel[i, j] = acc
        _log3(rel, v)
        e[3], e[4], e[5] = v[0], v[1], v[2]
        return p_err, math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    ax, ay, az = tool[0, axis], tool[1, axis], tool[2, axis]
    bx, by, bz = target[0, axis], target[1, axis], target[2, axis]
    cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    s = math.sqrt(cx * cx + cy * cy + cz * cz)
    o_err = math.atan2(s, ax * bx + ay * by + az * bz)
    scale = o_err / s if s > 1e-12 else 0.0
    e[3], e[4], e[5] = cx * scale, cy * scale, cz * scale
    if s <= 1e-12 and o_err > 1.0:  # antiparallel: turn about any normal to the tool axis
        if abs(ax) < 0.9:
            hx, hy, hz = 1.0, 0.0, 0.0
        else:
            hx, hy, hz = 0.0, 1.0, 0.0
        nx, ny, nz = ay * hz - az * hy, az * hx - ax * hz, ax * hy - ay * hx
        norm = math.sqrt(nx * nx + ny * ny + nz * nz)
        e[3], e[4], e[5] = nx / norm * o_err, ny / norm * o_err, nz / norm * o_err
    return p_err, o_err


@njit(cache=True)
def _dead_zone(e: Array, slack: Array, dead: Flags) -> float:
    """Shrink the position error (``e``'s first 3, world axes) by ``slack`` (m) per axis
    towards 0, marking in ``dead`` the axes it reaches 0 on; returns its new length (m).
    A base that may move by up to ``slack`` along each axis takes up that much error."""
    total = 0.0
    for i in range(3):
        left = abs(e[i]) - slack[i]
        dead[i] = left <= 0.0
        e[i] = 0.0 if dead[i] else (left if e[i] > 0.0 else -left)
        total += e[i] * e[i]
    return math.sqrt(total)


@njit(cache=True)
def _drop_rows(jac: Array, dead: Flags) -> None:
    """Zero the Jacobian's position rows on the axes `_dead_zone` took to 0 (moving the
    tool there changes no error)."""
    for i in range(3):
        if dead[i]:
            for k in range(jac.shape[1]):
                jac[i, k] = 0.0


@njit(cache=True)
def _solve_spd(h: Array, g: Array, out: Array, low: Array, y: Array) -> None:
    """``out`` = h⁻¹ g for a symmetric positive definite ``h`` (Cholesky); ``low``
    (n, n) and ``y`` (n,) are scratch space."""
    n = h.shape[0]
    for i in range(n):
        for j in range(i + 1):
            acc = h[i, j]
            for m in range(j):
                acc -= low[i, m] * low[j, m]
            if i == j:
                low[i, i] = math.sqrt(max(acc, 1e-300))
            else:
                low[i, j] = acc / low[j, j]
    for i in range(n):
        acc = g[i]
        for m in range(i):
            acc -= low[i, m] * y[m]
        y[i] = acc / low[i, i]
    for i in range(n - 1, -1, -1):
        acc = y[i]
        for m in range(i + 1, n):
            acc -= low[m, i] * out[m]
        out[i] = acc / low[i, i]


@njit(cache=True)
def _normal_equations(
    jac: Array, e: Array, lam: float, held: Flags, hessian: Array, gradient: Array
) -> None:
    """The damped normal equations of an LM step, JᵀJ + λI (``hessian``) and Jᵀe
    (``gradient``), over the joints not ``held``; a held joint's row and column are the
    identity's, and its ``gradient`` entry is left for the caller (its fixed step)."""
    n = jac.shape[1]
    for i in range(n):
        if held[i]:
            for j in range(n):
                hessian[i, j] = 1.0 if i == j else 0.0
                hessian[j, i] = hessian[i, j]
            continue
        acc = 0.0
        for m in range(6):
            acc += jac[m, i] * e[m]
        gradient[i] = acc
        for j in range(i + 1):
            if held[j]:
                continue
            acc = 0.0
            for m in range(6):
                acc += jac[m, i] * jac[m, j]
            hessian[i, j] = acc
            hessian[j, i] = acc
        hessian[i, i] += lam


@njit(cache=True)
def _bound_step(
    jac: Array,
    e: Array,
    q: Array,
    lower: Array,
    upper: Array,
    lam: float,
    step: Array,
    hessian: Array,
    gradient: Array,
    low: Array,
    y: Array,
    rest: Array,
    held: Flags,
) -> None:
    """Mend an LM ``step`` that takes joints past their limits: those joints move to
    the limit, and the others are solved again for the error that leaves (clipping alone
    would keep the others' share of the motion the clipped joints no longer make, and
    the iteration stalls at the limit). ``rest`` (6,) and ``held`` (n,) are scratch."""
    n = q.shape[0]
    hit = False
    for i in range(n):
        target = q[i] + step[i]
        if target < lower[i] or target > upper[i]:
            hit = True
    if not hit:
        return
    for m in range(6):
        rest[m] = e[m]
    for i in range(n):
        target = q[i] + step[i]
        held[i] = target < lower[i] or target > upper[i]
        if held[i]:
            step[i] = min(max(target, lower[i]), upper[i]) - q[i]
            for m in range(6):
                rest[m] -= jac[m, i] * step[i]
    _normal_equations(jac, rest, lam, held, hessian, gradient)
    for i in range(n):
        if held[i]:
            gradient[i] = step[i]
    _solve_spd(hessian, gradient, step, low, y)


@njit(cache=True)
def _jacobian(
    tool: Array, axes: Array, origins: Array, sliding: Flags, weight: float, axis: int, jac: Array
) -> None:
    """The tool's geometric Jacobian (6, n) in the world frame into ``jac``: linear rows,
    then angular rows times ``weight`` (m/rad); with a free tool ``axis`` (0, 1, 2), the
    angular rows lose their part about that axis (turning about it costs nothing)."""
    n = jac.shape[1]
    for k in range(n):
        zx, zy, zz = axes[k, 0], axes[k, 1], axes[k, 2]
        if sliding[k]:
            jac[0, k], jac[1, k], jac[2, k] = zx, zy, zz
            jac[3, k] = jac[4, k] = jac[5, k] = 0.0
            continue
        dx = tool[0, 3] - origins[k, 0]
        dy = tool[1, 3] - origins[k, 1]
        dz = tool[2, 3] - origins[k, 2]
        jac[0, k] = zy * dz - zz * dy
        jac[1, k] = zz * dx - zx * dz
        jac[2, k] = zx * dy - zy * dx
        jac[3, k] = zx * weight
        jac[4, k] = zy * weight
        jac[5, k] = zz * weight
    if axis >= 0:
        ax, ay, az = tool[0, axis], tool[1, axis], tool[2, axis]
        for k in range(n):
            along = ax * jac[3, k] + ay * jac[4, k] + az * jac[5, k]
            jac[3, k] -= ax * along
            jac[4, k] -= ay * along
            jac[5, k] -= az * along


@njit(cache=True)
def _take_step(
    q: Array, step: Array, max_step: float, limited: bool, lower: Array, upper: Array
) -> None:
    """Move ``q`` by ``step``, scaled down to at most ``max_step`` on every joint, then
    (``limited``) clipped to the joint limits."""
    n = q.shape[0]
    biggest = 0.0
    for i in range(n):
        biggest = max(biggest, abs(step[i]))
    scale = max_step / max(biggest, 1e-300) if biggest > max_step else 1.0
    for i in range(n):
        q[i] += step[i] * scale
        if limited:
            q[i] = min(max(q[i], lower[i]), upper[i])


@njit(cache=True)
def solve_rows(
    fixed: Array,
    sliding: Flags,
    lower: Array,
    upper: Array,
    limited: bool,
    target: Array,
    q_start: Array,
    max_iterations: int,
    weight: float,
    damping: float,
    done_p: float,
    done_o: float,
    min_improvement: float,
    max_step: float,
    axis: int,
    slack: Array,
) -> tuple[Array, Array, Array, int]:
    """LM for each row: chains ``fixed`` (B, n+1, 4, 4) with joint kinds ``sliding``
    (B, n: true for a prismatic joint) and limits (B, n) to targets
    (B, 4, 4) from ``q_start`` (B, n). Returns the best joint values, their position and
    orientation errors, and the most iterations a row took. ``axis``: the free tool axis
    (0, 1, 2) or -1. ``slack`` (3,): m of position error along each world axis that
    costs nothing (a base free to move that far either way; `_dead_zone`)."""
    count, n = q_start.shape
    best_q = q_start.copy()
    best_p = np.full(count, np.inf)
    best_o = np.full(count, np.inf)
    tool = np.empty((4, 4))
    axes = np.empty((n, 3))
    origins = np.empty((n, 3))
    e = np.empty(6)
    jac = np.empty((6, n))
    hessian = np.empty((n, n))
    gradient = np.empty(n)
    step = np.empty(n)
    work = np.empty((3, 4, 4))
    rel = np.empty((3, 3))
    v = np.empty(3)
    low = np.empty((n, n))
    y = np.empty(n)
    q = np.empty(n)
    rest = np.empty(6)
    held = np.zeros(n, dtype=np.bool_)
    free = np.zeros(n, dtype=np.bool_)  # no joint held: the plain LM step
    dead = np.zeros(3, dtype=np.bool_)
    slackened = slack[0] > 0.0 or slack[1] > 0.0 or slack[2] > 0.0
    most = 0
    for b in range(count):
        for i in range(n):
            q[i] = q_start[b, i]
        best_w = np.inf
        previous = np.inf
        iterations = 0
        for iterations in range(1, max_iterations + 1):
            _forward(fixed[b], sliding[b], q, tool, axes, origins, work)
            p_err, o_err = _errors(tool, target[b], axis, e, rel, v)
            if slackened:
                p_err = _dead_zone(e, slack, dead)
            weighted = p_err + weight * o_err
            if weighted < best_w:
                best_w = weighted
                for i in range(n):
                    best_q[b, i] = q[i]
                best_p[b] = p_err
                best_o[b] = o_err
            stop = p_err <= done_p and o_err <= done_o
            if iterations > 2 and weighted > previous * (1.0 - min_improvement):
                stop = True
            previous = weighted
            if stop or n == 0:
                break
            _jacobian(tool, axes, origins, sliding[b], weight, axis, jac)
            if slackened:
                _drop_rows(jac, dead)
            for i in range(3, 6):
                e[i] *= weight
            ee = 0.0
            for i in range(6):
                ee += e[i] * e[i]
            lam = 0.5 * ee + damping
            _normal_equations(jac, e, lam, free, hessian, gradient)
            _solve_spd(hessian, gradient, step, low, y)
            if limited:
                _bound_step(
                    jac, e, q, lower[b], upper[b], lam, step, hessian, gradient, low, y, rest, held
                )
            _take_step(q, step, max_step, limited, lower[b], upper[b])
        most = max(most, iterations)
    return best_q, best_p, best_o, most


@njit(cache=True)
def forward_rows(fixed: Array, sliding: Flags, q: Array) -> tuple[Array, Array, Array]:
    """`_forward` for each row: tool frames (B, 4, 4), joint axes and origins (B, n, 3)."""
    count, n = q.shape
    tools = np.empty((count, 4, 4))
    axes = np.empty((count, n, 3))
    origins = np.empty((count, n, 3))
    work = np.empty((3, 4, 4))
    for b in range(count):
        _forward(fixed[b], sliding[b], q[b], tools[b], axes[b], origins[b], work)
    return tools, axes, origins


def compile_kernels() -> None:
    """Compile (or load from numba's cache) every kernel for the argument types the
    solver passes, so that the first search does not wait for it."""
    fixed = np.tile(np.eye(4), (1, 2, 1, 1))
    q = np.zeros((1, 1))
    limits = np.full((1, 1), np.inf)
    sliding = np.zeros((1, 1), dtype=np.bool_)
    forward_rows(fixed, sliding, q)
    for axis in (-1, 2):
        solve_rows(
            fixed,
            sliding,
            -limits,
            limits,
            False,
            np.eye(4)[None],
            q,
            1,
            0.1,
            1e-6,
            1e-3,
            1e-3,
            0.01,
            0.6,
            axis,
            np.zeros(3),
        )


if __name__ == "__main__":
    compile_kernels()
