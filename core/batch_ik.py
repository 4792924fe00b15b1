"""Batched damped least-squares IK over many chains at once (structure of arrays).

Chains of one joint count stack into arrays (the search scores the children of several
nodes at once: `core.search.scoring` is its policy). A chain of n revolute joints about z
is

    tool_in_world(q) = A_0 · Rz(q_1) · A_1 · … · Rz(q_n) · A_n

with fixed transforms A_k (4x4). Forward kinematics, Jacobians (world-aligned, at the
tool point), errors and Levenberg-Marquardt steps run in numpy over the whole batch,
with the same error measure, damping, stopping rules and step bound as `core.ik`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from core.catalog import Connection
from core.chain import mounted, place
from core.ik import IkOptions
from core.parts import Part
from core.transforms import Matrix, pose_matrix

Array = NDArray[np.float64]
AXES = {"x": 0, "y": 1, "z": 2}


class ChainArrays(NamedTuple):
    """A chain (or a stack of B chains) as arrays: the fixed transforms A_0..A_n
    ((n+1, 4, 4) or (B, n+1, 4, 4)) and the joint limits (rad, (n,) or (B, n))."""

    fixed: Array
    lower_rad: Array
    upper_rad: Array


@dataclass(frozen=True, slots=True)
class ChainPrefix:
    """A chain built part by part: the fixed transforms A_0..A_{k-1} of its k joints so
    far, their limits (rad), and ``here``, the last part's output frame (in the last
    joint's frame, or in the world before the first joint)."""

    fixed: tuple[Matrix, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    here: Matrix
    empty: bool = True

    @staticmethod
    def start(base_in_world: Matrix) -> ChainPrefix:
        """The empty chain at the base pose (world)."""
        return ChainPrefix((), (), (), np.array(base_in_world, dtype=np.float64))

    def then(self, part: Part, connection: Connection) -> ChainPrefix:
        """This chain with ``part`` mounted on its output (not an end effector)."""
        step = place(self.here, part, 0.0 if self.empty else connection.orientation_deg)
        assert step.next_output is not None, f"{part.id} has no output"
        if part.actuator is not None and step.joint_in_body is not None:
            limits = part.actuator.position_limits_rad or (-math.inf, math.inf)
            return ChainPrefix(
                (*self.fixed, step.joint_in_body),
                (*self.lower, limits[0]),
                (*self.upper, limits[1]),
                step.next_output,
                False,
            )
        return ChainPrefix(self.fixed, self.lower, self.upper, step.next_output, False)

    def tool(self, tool: Part, orientation_deg: float = 0.0) -> ChainArrays:
        """Fixed transforms A_0..A_n (n+1, 4, 4) and limits with ``tool`` (a part with a
        tool point: an end effector, real or virtual) mounted at the end."""
        assert tool.tool_pose is not None
        here = mounted(self.here, orientation_deg)
        return ChainArrays(
            np.array((*self.fixed, here @ pose_matrix(tool.tool_pose))),
            np.array(self.lower),
            np.array(self.upper),
        )


def chain_transforms(
    parts: Sequence[tuple[Part, Connection]], base_in_world: Matrix
) -> ChainArrays:
    """Fixed transforms A_0..A_n (n+1, 4, 4) of a chain ending in a tool, and its limits.

    The last part must carry a tool point (an end effector, real or virtual).
    """
    prefix = ChainPrefix.start(base_in_world)
    for part, connection in parts[:-1]:
        prefix = prefix.then(part, connection)
    return prefix.tool(parts[-1][0], parts[-1][1].orientation_deg)


def stack_chains(chains: Sequence[ChainArrays]) -> ChainArrays:
    """Stacked fixed transforms (B, n+1, 4, 4) and limits (B, n) of chains of one DoF."""
    n = len(chains[0].lower_rad)
    if any(len(c.lower_rad) != n for c in chains):
        raise ValueError("chains must share their joint count")
    return ChainArrays(
        np.array([c.fixed for c in chains]),
        np.array([c.lower_rad for c in chains]).reshape(len(chains), n),
        np.array([c.upper_rad for c in chains]).reshape(len(chains), n),
    )


def forward(fixed: Array, q: Array) -> tuple[Array, Array, Array]:
    """Tool frames (B, 4, 4), joint axes (B, n, 3) and joint origins (B, n, 3), world."""
    n = q.shape[1]
    if n == 0:
        return fixed[:, 0].copy(), np.empty((len(q), 0, 3)), np.empty((len(q), 0, 3))
    # Rz(q_k) · A_{k+1} for every joint at once: Rz mixes the first two rows of A_{k+1}
    c = np.cos(q)[:, :, None]
    s = np.sin(q)[:, :, None]
    after = fixed[:, 1:]
    turned = after.copy()
    turned[:, :, 0] = c * after[:, :, 0] - s * after[:, :, 1]
    turned[:, :, 1] = s * after[:, :, 0] + c * after[:, :, 1]
    frames = np.empty((len(q), n, 4, 4))
    frame = fixed[:, 0]
    for k in range(n):
        frames[:, k] = frame
        frame = frame @ turned[:, k]
    return frame, frames[:, :, :3, 2], frames[:, :, :3, 3]


def _cross(a: Array, b: Array) -> Array:
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def _log3(rotation: Array) -> Array:
    """Rotation vectors (B, 3) of rotations (B, 3, 3), robust near 0 and π."""
    r = rotation
    cos = np.clip((r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2] - 1.0) / 2.0, -1.0, 1.0)
    angle = np.arccos(cos)
    v = np.stack([r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], 1)
    sin = np.sin(angle)
    factor = np.where(angle < 1e-6, 0.5, angle / np.where(sin > 1e-9, 2.0 * sin, 1.0))
    out = v * factor[:, None]
    near_pi = angle > math.pi - 1e-3
    if near_pi.any():
        for i in np.flatnonzero(near_pi):
            diag = np.sqrt(np.clip((np.diag(r[i]) + 1.0) / 2.0, 0.0, None))
            k = int(np.argmax(diag))
            axis = r[i][:, k] + np.eye(3)[k]
            out[i] = axis / np.linalg.norm(axis) * angle[i]
    return out


@dataclass(frozen=True, slots=True)
class BatchSolve:
    """Solutions for a batch: joint values (B, n) rad, errors (B,) m and rad."""

    q_rad: Array
    position_error_m: Array
    orientation_error_rad: Array
    iterations: int


class BatchIk:
    """LM over a batch of chains with a common joint count; see `core.ik` for the rules."""

    def __init__(
        self,
        fixed: Array,
        lower: Array,
        upper: Array,
        options: IkOptions,
        position_tolerance_m: float,
        orientation_tolerance_rad: float,
        free_axis: str | None,
    ) -> None:
        self.fixed = fixed
        self.lower = lower
        self.upper = upper
        self.limited = bool(np.isfinite(lower).any() or np.isfinite(upper).any())
        self.options = options
        self.tol_p = position_tolerance_m
        self.tol_o = orientation_tolerance_rad
        self.axis = AXES[free_axis] if free_axis else None

    def errors(self, tool: Array, target: Array) -> tuple[Array, Array, Array]:
        """Error 6-vectors (B, 6, unweighted), position (B,) m and orientation (B,) rad."""
        e = np.empty((len(tool), 6))
        e[:, :3] = target[:, :3, 3] - tool[:, :3, 3]
        if self.axis is None:
            e[:, 3:] = _log3(target[:, :3, :3] @ np.transpose(tool[:, :3, :3], (0, 2, 1)))
            o_err = np.linalg.norm(e[:, 3:], axis=1)
        else:
            a = tool[:, :3, self.axis]
            b = target[:, :3, self.axis]
            cross = _cross(a, b)
            s = np.linalg.norm(cross, axis=1)
            o_err = np.arctan2(s, np.einsum("bi,bi->b", a, b))
            scale = np.where(s > 1e-12, o_err / np.where(s > 1e-12, s, 1.0), 0.0)
            e[:, 3:] = cross * scale[:, None]
            flipped = (s <= 1e-12) & (o_err > 1.0)
            if flipped.any():  # antiparallel: turn about any normal to the tool axis
                helper = np.where(
                    np.abs(a[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]])
                )
                normal = _cross(a, helper)
                normal /= np.linalg.norm(normal, axis=1, keepdims=True)
                e[flipped, 3:] = normal[flipped] * o_err[flipped, None]
        return e, np.linalg.norm(e[:, :3], axis=1), o_err

    def solve(
        self, rows: NDArray[np.intp], target: Array, q_start: Array, max_iterations: int
    ) -> BatchSolve:
        """Solve chains ``rows`` (indices into the batch) to targets (B, 4, 4)."""
        opt = self.options
        w = opt.orientation_weight_m_per_rad
        fixed = self.fixed[rows]
        lower, upper = self.lower[rows], self.upper[rows]
        q = q_start.copy()
        count, n = q.shape
        best_q = q.copy()
        best_w = np.full(count, np.inf)
        best_p = np.full(count, np.inf)
        best_o = np.full(count, np.inf)
        previous = np.full(count, np.inf)
        active = np.ones(count, dtype=bool)
        done_p = self.tol_p * opt.converged_fraction
        done_o = self.tol_o * opt.converged_fraction
        if n == 0:
            tool, _, _ = forward(fixed, q)
            _, p_err, o_err = self.errors(tool, target)
            return BatchSolve(q, p_err, o_err, 0)
        eye = np.eye(n)
        iterations = 0
        for iterations in range(1, max_iterations + 1):
            idx = np.flatnonzero(active)
            tool, axes, origins = forward(fixed[idx], q[idx])
            e, p_err, o_err = self.errors(tool, target[idx])
            weighted = p_err + w * o_err
            better = weighted < best_w[idx]
            upd = idx[better]
            best_q[upd], best_w[upd] = q[upd], weighted[better]
            best_p[upd], best_o[upd] = p_err[better], o_err[better]
            stop = (p_err <= done_p) & (o_err <= done_o)
            if iterations > 2:
                stop |= weighted > previous[idx] * (1.0 - opt.min_improvement)
            previous[idx] = weighted
            active[idx[stop]] = False
            go = ~stop
            if not go.any():
                break
            idx, e, axes, origins, tool = idx[go], e[go], axes[go], origins[go], tool[go]
            jac = np.empty((len(idx), 6, n))
            jac[:, :3, :] = np.transpose(_cross(axes, tool[:, None, :3, 3] - origins), (0, 2, 1))
            jac[:, 3:, :] = np.transpose(axes, (0, 2, 1)) * w
            if self.axis is not None:
                a = tool[:, :3, self.axis]
                jac[:, 3:, :] -= a[:, :, None] * np.einsum("bi,bij->bj", a, jac[:, 3:, :])[:, None]
            e[:, 3:] *= w
            hessian = np.transpose(jac, (0, 2, 1)) @ jac
            damping = 0.5 * np.einsum("bi,bi->b", e, e) + opt.damping
            hessian += damping[:, None, None] * eye
            gradient = np.einsum("bij,bi->bj", jac, e)
            step = np.linalg.solve(hessian, gradient[:, :, None])[:, :, 0]
            biggest = np.abs(step).max(axis=1)
            scale = np.where(
                biggest > opt.max_step_rad, opt.max_step_rad / np.maximum(biggest, 1e-300), 1.0
            )
            q[idx] += step * scale[:, None]
            if self.limited:
                q[idx] = np.clip(q[idx], lower[idx], upper[idx])
        return BatchSolve(best_q, best_p, best_o, iterations)


def chain_arrays(
    chains: Sequence[Sequence[tuple[Part, Connection]]], base_in_world: Matrix
) -> ChainArrays:
    """Stacked fixed transforms (B, n+1, 4, 4) and limits (B, n) of chains of one DoF."""
    return stack_chains([chain_transforms(c, base_in_world) for c in chains])
