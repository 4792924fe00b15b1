"""Batched damped least-squares IK over many chains at once (structure of arrays).

Chains of one joint count stack into arrays (the search scores the children of several
nodes at once: `core.search.scoring` is its policy). A chain of n joints about z is

    tool_in_world(q) = A_0 · M(q_1) · A_1 · … · M(q_n) · A_n

with fixed transforms A_k (4x4) and M(q) = Rz(q) (rad) for an actuator's joint, or
Tz(q) (m) for a link of adjustable length (the search's relaxation of a family of
links that differ only in length: `core.model.catalog.LinkFamily`). Forward kinematics,
Jacobians (world-aligned, at the tool point), errors and Levenberg-Marquardt steps run
compiled, row by row (`core.kinematics.lm_kernel`), with the same error measure, damping, stopping
rules and step bound as `core.kinematics.ik`; each row stops on its own.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from core.kinematics.chain import mounted, place
from core.kinematics.ik import IkOptions, IkResult, orientation_weight
from core.kinematics.lm_kernel import forward_rows, solve_rows
from core.model.catalog import Connection, LinkFamily
from core.model.parts import Part
from core.model.transforms import AXES, Matrix, pose_matrix

Array = NDArray[np.float64]


class ChainArrays(NamedTuple):
    """A chain (or a stack of B chains) as arrays: the fixed transforms A_0..A_n
    ((n+1, 4, 4) or (B, n+1, 4, 4)), the joint limits ((n,) or (B, n): rad, or m for a
    sliding joint) and which joints slide ((n,) or (B, n), bool)."""

    fixed: Array
    lower_rad: Array
    upper_rad: Array
    sliding: NDArray[np.bool_]

    def rows(self, index: int | NDArray[np.intp] | slice) -> ChainArrays:
        """The stacked chains ``index`` selects (an int: that chain alone, unstacked)."""
        return ChainArrays(
            self.fixed[index], self.lower_rad[index], self.upper_rad[index], self.sliding[index]
        )


@dataclass(frozen=True, slots=True)
class ChainPrefix:
    """A chain built part by part: the fixed transforms A_0..A_{k-1} of its k joints so
    far, their limits (rad, or m for a sliding joint), which slide, and ``here``, the
    last part's output frame (in the last joint's frame, or in the world before the
    first joint)."""

    fixed: tuple[Matrix, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    here: Matrix
    empty: bool = True
    sliding: tuple[bool, ...] = ()

    @staticmethod
    def start(base_in_world: Matrix, yaw_rad: tuple[float, float] | None = None) -> ChainPrefix:
        """The empty chain at the base pose (world). ``yaw_rad``: the base turns about
        the world z through its origin within these limits (rad), a joint of its own
        before the chain's (a base placed within a region: `core.model.placement`)."""
        base = np.array(base_in_world, dtype=np.float64)
        if yaw_rad is None:
            return ChainPrefix((), (), (), base)
        upright = np.eye(4)
        upright[:3, 3] = base[:3, 3]
        turned = np.eye(4)
        turned[:3, :3] = base[:3, :3]
        return ChainPrefix((upright,), (yaw_rad[0],), (yaw_rad[1],), turned, True, (False,))

    def _joint(
        self, joint_in_body: Matrix, limits: tuple[float, float], slides: bool, after: Matrix
    ) -> ChainPrefix:
        return ChainPrefix(
            (*self.fixed, joint_in_body),
            (*self.lower, limits[0]),
            (*self.upper, limits[1]),
            after,
            False,
            (*self.sliding, slides),
        )

    def then(
        self, part: Part, connection: Connection, family: LinkFamily | None = None
    ) -> ChainPrefix:
        """This chain with ``part`` mounted on its output (not an end effector).

        ``family``: the link family ``part`` (its shortest member) stands for; the link
        then gets a sliding joint along the family's direction, over its lengths.
        """
        step = place(self.here, part, 0.0 if self.empty else connection.orientation_deg)
        assert step.next_output is not None, f"{part.id} has no output"
        if part.actuator is not None and step.joint_in_body is not None:
            limits = part.actuator.position_limits_rad or (-math.inf, math.inf)
            return self._joint(step.joint_in_body, limits, False, step.next_output)
        if family is not None and family.range_m > 0.0:
            # slide along the family's direction d (part frame): a frame whose z is d
            slide = family.slide_in_part
            joint_in_body = step.part_in_body @ slide
            after = slide.T @ pose_matrix(part.output_in_part())  # slide: a rotation
            return self._joint(joint_in_body, (0.0, family.range_m), True, after)
        return ChainPrefix(
            self.fixed, self.lower, self.upper, step.next_output, False, self.sliding
        )

    def tool(self, tool: Part, orientation_deg: float = 0.0) -> ChainArrays:
        """Fixed transforms A_0..A_n (n+1, 4, 4) and limits with ``tool`` (a part with a
        tool point: an end effector, real or virtual) mounted at the end."""
        assert tool.tool_pose is not None
        here = mounted(self.here, orientation_deg)
        return ChainArrays(
            np.array((*self.fixed, here @ pose_matrix(tool.tool_pose))),
            np.array(self.lower),
            np.array(self.upper),
            np.array(self.sliding, dtype=np.bool_),
        )


def chain_transforms(
    parts: Sequence[tuple[Part, Connection]],
    base_in_world: Matrix,
    sliding: Mapping[str, LinkFamily] | None = None,
    base_yaw_rad: tuple[float, float] | None = None,
) -> ChainArrays:
    """Fixed transforms A_0..A_n (n+1, 4, 4) of a chain ending in a tool, and its limits.

    The last part must carry a tool point (an end effector, real or virtual). A part
    whose id ``sliding`` maps to a family slides over that family's lengths.
    ``base_yaw_rad``: the base's yaw is a joint within these limits (`ChainPrefix.start`).
    """
    prefix = ChainPrefix.start(base_in_world, base_yaw_rad)
    for part, connection in parts[:-1]:
        prefix = prefix.then(part, connection, (sliding or {}).get(part.id))
    return prefix.tool(parts[-1][0], parts[-1][1].orientation_deg)


def stack_chains(chains: Sequence[ChainArrays]) -> ChainArrays:
    """Stacked fixed transforms (B, n+1, 4, 4), limits and joint kinds (B, n) of chains
    of one joint count."""
    n = len(chains[0].lower_rad)
    if any(len(c.lower_rad) != n for c in chains):
        raise ValueError("chains must share their joint count")
    return ChainArrays(
        np.array([c.fixed for c in chains]),
        np.array([c.lower_rad for c in chains]).reshape(len(chains), n),
        np.array([c.upper_rad for c in chains]).reshape(len(chains), n),
        np.array([c.sliding for c in chains], dtype=np.bool_).reshape(len(chains), n),
    )


def fix_slides(chain: ChainArrays, slides_m: Array) -> ChainArrays:
    """Stacked chains (B, n-s+1, 4, 4) without their s sliding joints: one chain per row
    of ``slides_m`` (B, s), each sliding joint fixed at that value (m) and folded into
    the fixed transforms around it. ``chain`` is one chain, not a stack."""
    count = len(slides_m)
    keep = ~chain.sliding
    n = int(keep.sum())
    fixed = np.empty((count, n + 1, 4, 4))
    current: Array = chain.fixed[0]  # (4, 4) until a slide makes it one per row
    k = slot = 0
    for j, slides in enumerate(chain.sliding):
        after = chain.fixed[j + 1]
        if slides:  # Tz(s) · after: the slide adds s times after's last row to its third
            lift = np.zeros((4, 4))
            lift[2] = after[3]
            current = current @ (after + slides_m[:, k, None, None] * lift)
            k += 1
        else:
            fixed[:, slot] = current
            slot += 1
            current = after
    fixed[:, slot] = current
    return ChainArrays(
        fixed,
        np.tile(chain.lower_rad[keep], (count, 1)),
        np.tile(chain.upper_rad[keep], (count, 1)),
        np.zeros((count, n), dtype=np.bool_),
    )


def forward(chains: ChainArrays, q: Array) -> tuple[Array, Array, Array]:
    """Tool frames (B, 4, 4), joint axes (B, n, 3) and joint origins (B, n, 3), world,
    of stacked chains at ``q`` (B, n)."""
    return forward_rows(
        np.ascontiguousarray(chains.fixed, dtype=np.float64),
        np.ascontiguousarray(chains.sliding),
        np.ascontiguousarray(q),
    )


@dataclass(frozen=True, slots=True)
class BatchSolve:
    """Solutions for a batch: joint values (B, n) rad, errors (B,) m and rad."""

    q_rad: Array
    position_error_m: Array
    orientation_error_rad: Array
    iterations: int


class BatchIk:
    """LM over a batch of chains with a common joint count (the rules: `core.kinematics.ik`)."""

    def __init__(
        self,
        chains: ChainArrays,
        options: IkOptions,
        position_tolerance_m: float,
        orientation_tolerance_rad: float,
        free_axis: str | None,
        base_slack_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        """``base_slack_m``: how far (m) the base may move either way along each world
        axis; position error up to that much per axis costs nothing (a relaxation of a
        base placed in a box: every frame may use its own offset)."""
        self.fixed = chains.fixed
        self.sliding = chains.sliding
        self.lower = chains.lower_rad
        self.upper = chains.upper_rad
        self.limited = bool(np.isfinite(self.lower).any() or np.isfinite(self.upper).any())
        self.options = options
        self.tol_p = position_tolerance_m
        self.tol_o = orientation_tolerance_rad
        self.axis = AXES[free_axis] if free_axis else None
        self.slack = np.array(base_slack_m, dtype=np.float64)
        # the kernel's arguments after the chains, the targets, the starts and the count
        self.rules = (
            orientation_weight(options, orientation_tolerance_rad),
            options.damping,
            position_tolerance_m * options.converged_fraction,
            orientation_tolerance_rad * options.converged_fraction,
            options.min_improvement,
            options.max_step_rad,
            -1 if self.axis is None else self.axis,
            self.slack,
        )

    def solve(
        self, rows: NDArray[np.intp], target: Array, q_start: Array, max_iterations: int
    ) -> BatchSolve:
        """Solve chains ``rows`` (indices into the batch) to targets (B, 4, 4)."""
        q, p_err, o_err, iterations = solve_rows(
            np.ascontiguousarray(self.fixed[rows]),
            np.ascontiguousarray(self.sliding[rows]),
            np.ascontiguousarray(self.lower[rows]),
            np.ascontiguousarray(self.upper[rows]),
            self.limited,
            np.ascontiguousarray(target, dtype=np.float64),
            np.ascontiguousarray(q_start, dtype=np.float64),
            max_iterations,
            *self.rules,
        )
        return BatchSolve(q, p_err, o_err, iterations)


class ChainIk:
    """`core.kinematics.ik.IkSolver`'s solve for one chain, compiled: the same rules and results
    (to rounding) from the chain's arrays instead of a Pinocchio model per iteration."""

    def __init__(
        self,
        chain: ChainArrays,
        options: IkOptions,
        position_tolerance_m: float,
        orientation_tolerance_rad: float,
        free_axis: str | None,
    ) -> None:
        self.batch = BatchIk(
            stack_chains([chain]),
            options,
            position_tolerance_m,
            orientation_tolerance_rad,
            free_axis,
        )
        # a path solves frame after frame: the chain's arrays are made contiguous once
        # (their conversions cost as much as a short solve)
        b = self.batch
        self._fixed = np.ascontiguousarray(b.fixed)
        self._sliding = np.ascontiguousarray(b.sliding)
        self._lower = np.ascontiguousarray(b.lower)
        self._upper = np.ascontiguousarray(b.upper)

    def solve(self, target: Matrix, q_start: Array, max_iterations: int) -> IkResult:
        """Solve for the tool frame at ``target`` (4x4, world), starting at ``q_start``."""
        q, p_err, o_err, iterations = solve_rows(
            self._fixed,
            self._sliding,
            self._lower,
            self._upper,
            self.batch.limited,
            np.ascontiguousarray(target[None], dtype=np.float64),
            np.array(q_start, dtype=np.float64).reshape(1, -1),
            max_iterations,
            *self.batch.rules,
        )
        return IkResult(q[0], float(p_err[0]), float(o_err[0]), iterations)


def chain_arrays(
    chains: Sequence[Sequence[tuple[Part, Connection]]], base_in_world: Matrix
) -> ChainArrays:
    """Stacked fixed transforms (B, n+1, 4, 4) and limits (B, n) of chains of one DoF."""
    return stack_chains([chain_transforms(c, base_in_world) for c in chains])
