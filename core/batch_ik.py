"""Batched damped least-squares IK over many chains at once (structure of arrays).

Chains of one joint count stack into arrays (the search scores the children of several
nodes at once: `core.search.scoring` is its policy). A chain of n revolute joints about z
is

    tool_in_world(q) = A_0 · Rz(q_1) · A_1 · … · Rz(q_n) · A_n

with fixed transforms A_k (4x4). Forward kinematics, Jacobians (world-aligned, at the
tool point), errors and Levenberg-Marquardt steps run compiled, row by row
(`core.lm_kernel`), with the same error measure, damping, stopping rules and step
bound as `core.ik`; each row stops on its own.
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
from core.lm_kernel import forward_rows, solve_rows
from core.parts import Part
from core.transforms import AXES, Matrix, pose_matrix

Array = NDArray[np.float64]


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
    return forward_rows(np.ascontiguousarray(fixed, dtype=np.float64), np.ascontiguousarray(q))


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

    def solve(
        self, rows: NDArray[np.intp], target: Array, q_start: Array, max_iterations: int
    ) -> BatchSolve:
        """Solve chains ``rows`` (indices into the batch) to targets (B, 4, 4)."""
        opt = self.options
        q, p_err, o_err, iterations = solve_rows(
            np.ascontiguousarray(self.fixed[rows]),
            np.ascontiguousarray(self.lower[rows]),
            np.ascontiguousarray(self.upper[rows]),
            self.limited,
            np.ascontiguousarray(target, dtype=np.float64),
            np.ascontiguousarray(q_start, dtype=np.float64),
            max_iterations,
            opt.orientation_weight_m_per_rad,
            opt.damping,
            self.tol_p * opt.converged_fraction,
            self.tol_o * opt.converged_fraction,
            opt.min_improvement,
            opt.max_step_rad,
            -1 if self.axis is None else self.axis,
        )
        return BatchSolve(q, p_err, o_err, iterations)


def chain_arrays(
    chains: Sequence[Sequence[tuple[Part, Connection]]], base_in_world: Matrix
) -> ChainArrays:
    """Stacked fixed transforms (B, n+1, 4, 4) and limits (B, n) of chains of one DoF."""
    return stack_chains([chain_transforms(c, base_in_world) for c in chains])
