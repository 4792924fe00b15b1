"""Choosing actuator variants: the cheapest assignment that meets torque and speed.

Actuators of one variant group share kinematics and geometry, so a joint trajectory
found for one serves them all. What differs is mass (which changes the static torques
at the joints before it), continuous torque, speed and cost. The static torque is
linear in each housing's mass contribution, so for every frame

    τ(assignment) = τ(without the housings) + Σ_j m_v(j) · J_c(j,v)(q)ᵀ · (0, 0, 9.81)

with J_c the translational Jacobian at the centre of mass of variant v of actuator j.
Every assignment is checked exactly (vectorised); the cheapest feasible one wins, ties
going to the catalog's order.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from core.kinematics.arm import ArmContext, ArmModel, build_arm
from core.model.catalog import Catalog, Connection
from core.model.design import Design
from core.model.parts import Part

GRAVITY_UP_M_S2 = np.array([0.0, 0.0, 9.81])
MAX_ASSIGNMENTS = 60_000
MAX_RANKED = 8  # feasible assignments handed on, cheapest first, for the dynamic checks
ASSIGNMENT_CHUNK = 32  # assignments whose torques are checked together


@dataclass(frozen=True, slots=True)
class VariantChoice:
    """The result of an assignment: the concrete design, or why none exists.

    ``joint`` (1-based) names the joint no variant can serve, when ``design`` is None.
    """

    design: Design | None
    cost: float
    max_torque_nm: tuple[float, ...] = ()
    reason: str = ""
    joint: int | None = None
    ranked: tuple[tuple[Design, float], ...] = ()  # feasible assignments, cheapest first
    rejected: Design | None = None  # a complete design turned away by the dynamic checks
    rejected_cycle_s: float = float("inf")  # its cycle time (s)


def static_torque_model(
    arm: ArmModel,
    catalog: Catalog,
    options: Sequence[tuple[str, ...]],
    frames: NDArray[np.float64],
    parts: Sequence[Part],
    actuator_index: Sequence[int],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The static torques (N·m) at every frame as a linear model of the variants:
    ``base[f]`` without any actuator housing's mass, ``contributions[f, j, v]`` what
    variant v of actuator j adds at every joint (see the module)."""
    model, data = arm.model, arm.data
    n = arm.nq
    widest = max(len(v) for v in options)
    # the points in their joints' frames, and the joints (velocity indices) moving them
    point_joint = [model.frames[fid].parentJoint for fid in arm.point_frames]
    point_in_joint_m = np.array(
        [model.frames[fid].placement.translation for fid in arm.point_frames]
    )
    moves = np.zeros((len(point_joint), n))
    for k, joint in enumerate(point_joint):
        for ancestor in model.supports[joint][1:]:
            moves[k, model.joints[ancestor].idx_v] = 1.0
    base_torque = np.empty((len(frames), n))
    columns = np.empty((len(frames), 6, n))  # the joints' spatial axes in the world frame
    joints_in_world = np.empty((len(frames), model.njoints, 4, 4))
    for f, q in enumerate(frames):
        base_torque[f] = pin.computeGeneralizedGravity(model, data, q)
        columns[f] = pin.computeJointJacobians(model, data, q).reshape(6, n)
        joints_in_world[f] = [m.homogeneous for m in data.oMi]
    held = joints_in_world[:, point_joint]
    points_m = np.einsum("fkab,kb->fka", held[..., :3, :3], point_in_joint_m) + held[..., :3, 3]
    # a point's upward speed per joint speed: v_z + ω_x p_y - ω_y p_x (world-frame axes)
    lift = (
        columns[:, None, 2, :]
        + columns[:, None, 3, :] * points_m[:, :, 1, None]
        - columns[:, None, 4, :] * points_m[:, :, 0, None]
    ) * moves
    masses_kg = np.zeros((n, widest))
    slot = np.zeros((n, widest), dtype=np.intp)  # the point of variant v of actuator j
    k = 0
    for j, variants in enumerate(options):
        for v, variant in enumerate(variants):
            masses_kg[j, v] = catalog.part(variant).inertial.mass_kg
            slot[j, v] = k
            k += 1
    contributions = masses_kg[None, :, :, None] * GRAVITY_UP_M_S2[2] * lift[:, slot, :]
    for j in range(n):  # the built model carries the representative's mass: take it out
        base_torque -= contributions[:, j, options[j].index(parts[actuator_index[j]].id)]
    return base_torque, contributions


def assign_variants(
    design: Design,
    catalog: Catalog,
    context: ArmContext,
    joint_paths: Sequence[NDArray[np.float64]],
    joint_speeds_rad_s: NDArray[np.float64] | None,
    cost_of: Callable[[str], float],
) -> VariantChoice:
    """Cheapest variants for the actuators of ``design`` along ``joint_paths``.

    ``joint_paths``: one (frames, nq) array of joint values (rad) per trajectory.
    ``joint_speeds_rad_s``: the largest speed each joint needs, or None when untimed.
    """
    parts = design.parts(catalog)
    actuator_index = [i for i, p in enumerate(parts) if p.actuator is not None]
    options = [catalog.variant_groups.get(parts[i].id, (parts[i].id,)) for i in actuator_index]
    points: list[tuple[int, tuple[float, float, float]]] = []
    for i, variants in zip(actuator_index, options, strict=True):
        points.extend((i, catalog.part(v).inertial.com_m) for v in variants)
    arm = build_arm(list(zip(parts, design.chain, strict=True)), context, points=points)
    n = arm.nq
    frames = np.concatenate([np.asarray(p).reshape(-1, n) for p in joint_paths]) if n else None
    if n == 0 or frames is None:
        cost = sum(cost_of(c.part_id) for c in design.chain[1:])
        return VariantChoice(design, cost, ranked=((design, cost),))
    base_torque, contributions = static_torque_model(
        arm, catalog, options, frames, parts, actuator_index
    )
    ratings = [[catalog.part(v).actuator for v in variants] for variants in options]
    cont = [np.array([a.continuous_torque_nm for a in r if a]) for r in ratings]
    speed = [np.array([a.max_speed_rad_s for a in r if a]) for r in ratings]
    costs = [np.array([cost_of(v) for v in variants]) for variants in options]
    # joints no variant can serve for speed are infeasible whatever the torques
    allowed = []
    for j in range(n):
        ok = np.ones(len(options[j]), dtype=bool)
        if joint_speeds_rad_s is not None:
            ok &= speed[j] >= joint_speeds_rad_s[j] - 1e-12
        if not ok.any():
            return VariantChoice(
                None,
                np.inf,
                reason=(
                    f"joint_{j + 1} must turn at {joint_speeds_rad_s[j]:.2f} rad/s "  # type: ignore[index]
                    f"and no variant of {parts[actuator_index[j]].id} is that fast"
                ),
                joint=j + 1,
            )
        allowed.append(np.flatnonzero(ok))
    combos = np.array(list(itertools.islice(itertools.product(*allowed), MAX_ASSIGNMENTS)))
    total = sum(costs[j][combos[:, j]] for j in range(n))
    limits = np.stack([cont[j][combos[:, j]] for j in range(n)], axis=1)
    # cheapest first (ties to the catalog's order), checked a chunk at a time until
    # MAX_RANKED are feasible: the frames × assignments torques of all are rarely needed
    order = np.lexsort((np.arange(len(combos)), total))
    peak = np.full((len(combos), n), np.inf)  # the largest |torque| (N·m), where checked
    feasible = np.zeros(len(combos), dtype=bool)
    for start in range(0, len(order), ASSIGNMENT_CHUNK):
        chunk = order[start : start + ASSIGNMENT_CHUNK]
        torque = np.repeat(base_torque[:, None, :], len(chunk), axis=1)
        for j in range(n):
            torque += contributions[:, j, combos[chunk, j], :]
        peak[chunk] = np.abs(torque).max(axis=0)
        feasible[chunk] = np.all(peak[chunk] <= limits[chunk] + 1e-9, axis=1)
        if feasible.sum() >= MAX_RANKED:
            break
    fixed = sum(
        cost_of(c.part_id)
        for i, c in enumerate(design.chain[1:], start=1)
        if i not in actuator_index
    )
    if not feasible.any():
        worst = int(np.argmax((peak / limits).min(axis=0)))
        best_ratio = float((peak[:, worst] / limits[:, worst]).min())
        return VariantChoice(
            None,
            np.inf,
            reason=(
                f"joint_{worst + 1} ({parts[actuator_index[worst]].id}): no variant carries the "
                f"static torque ({best_ratio:.2f}× the strongest rating at best)"
            ),
            joint=worst + 1,
        )
    passing = order[feasible[order]]  # cheapest first
    ranked = []
    for pick in passing[:MAX_RANKED]:
        chain = list(design.chain)
        for j, i in enumerate(actuator_index):
            chain[i] = Connection(options[j][int(combos[pick, j])], chain[i].orientation_deg)
        ranked.append((Design(tuple(chain)), float(total[pick] + fixed)))
    best = int(passing[0])
    return VariantChoice(
        ranked[0][0], ranked[0][1], tuple(float(v) for v in peak[best]), ranked=tuple(ranked)
    )
