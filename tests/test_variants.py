"""The variant assignment against brute force: every assignment built as its own
Pinocchio model, its static torques taken from Pinocchio's gravity term."""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest

from core.kinematics.arm import ArmContext, build_arm
from core.model.catalog import Catalog, Connection
from core.model.design import Design
from core.model.objective import part_cost
from core.search.variants import MAX_RANKED, assign_variants, static_torque_model
from tests.helpers import kit

BASE = np.eye(4)


def _assignments(design: Design, catalog: Catalog) -> list[Design]:
    """Every concrete design the variants of ``design``'s actuators give, in the
    catalog's order (the first actuator's variant changing slowest)."""
    slots = [i for i, c in enumerate(design.chain) if catalog.part(c.part_id).is_actuator]
    groups = [catalog.variant_groups.get(design.chain[i].part_id, ()) for i in slots]
    out = []
    for pick in itertools.product(*groups):
        chain = list(design.chain)
        for i, part_id in zip(slots, pick, strict=True):
            chain[i] = Connection(part_id, chain[i].orientation_deg)
        out.append(Design(tuple(chain)))
    return out


def _gravity_nm(design: Design, catalog: Catalog, frames: np.ndarray) -> np.ndarray:
    """Pinocchio's static torques of ``design`` built as it is, at every frame."""
    arm = build_arm(list(zip(design.parts(catalog), design.chain, strict=True)), ArmContext(BASE))
    return np.array([pin.computeGeneralizedGravity(arm.model, arm.data, q) for q in frames])


def _frames(nq: int, count: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, (count, nq))


@pytest.mark.parametrize("name", ["A-2085-03", "A-2085-05"])
def test_the_linear_torque_model_gives_each_assignments_own_gravity_torques(
    hebi: Catalog, name: str
) -> None:
    design = kit(name, hebi)
    parts = design.parts(hebi)
    actuator_index = [i for i, p in enumerate(parts) if p.actuator is not None]
    options = [hebi.variant_groups.get(parts[i].id, (parts[i].id,)) for i in actuator_index]
    points = [
        (i, hebi.part(v).inertial.com_m)
        for i, variants in zip(actuator_index, options, strict=True)
        for v in variants
    ]
    arm = build_arm(list(zip(parts, design.chain, strict=True)), ArmContext(BASE), points=points)
    frames = _frames(arm.nq, 7, seed=3)
    base, contributions = static_torque_model(arm, hebi, options, frames, parts, actuator_index)
    for concrete in _assignments(design, hebi):
        picks = [options[j].index(concrete.chain[i].part_id) for j, i in enumerate(actuator_index)]
        model_nm = base + sum(contributions[:, j, v] for j, v in enumerate(picks))
        np.testing.assert_allclose(model_nm, _gravity_nm(concrete, hebi, frames), atol=1e-9)


def test_the_assignment_ranks_the_cheapest_assignments_that_carry_their_torques(
    hebi: Catalog,
) -> None:
    design = kit("A-2085-05", hebi)
    frames = _frames(design.dof(hebi), 40, seed=11)

    def cost_of(part_id: str) -> float:
        return part_cost(hebi.part(part_id), "price")

    expected = []
    for number, concrete in enumerate(_assignments(design, hebi)):
        peak = np.abs(_gravity_nm(concrete, hebi, frames)).max(axis=0)
        ratings = [hebi.part(p).actuator for p in concrete.part_ids]
        limits = [a.continuous_torque_nm for a in ratings if a is not None]
        if np.all(peak <= np.array(limits) + 1e-9):
            cost = sum(cost_of(c.part_id) for c in concrete.chain[1:])
            expected.append((cost, number, concrete))
    expected.sort(key=lambda e: (e[0], e[1]))
    assert 0 < len(expected) < len(_assignments(design, hebi))  # the torques tell them apart
    choice = assign_variants(design, hebi, ArmContext(BASE), [frames], None, cost_of)
    assert [(d, c) for d, c in choice.ranked] == [
        (d, pytest.approx(c)) for c, _, d in expected[:MAX_RANKED]
    ]
