"""The hebi-x catalog against HEBI's own SDK (hebi-py), the kinematics HEBI's Arm API runs."""

from __future__ import annotations

import pytest

from core.model.catalog import Catalog
from core.model.parts import PartKind
from tests.oracles.hebi_compare import Difference, kit_differences, part_differences

TOLERANCE = 1e-6  # m, kg, N·m, rad/s, kg·m²


def _over(rows: list[Difference]) -> list[str]:
    return [f"{r.subject} {r.figure}: {r.value:.3g}" for r in rows if r.value > TOLERANCE]


@pytest.fixture(scope="module")
def parts(hebi: Catalog) -> list[Difference]:
    return part_differences(hebi)


def test_every_actuator_bracket_and_link_is_a_hebi_element(hebi: Catalog) -> None:
    """Each actuator, bracket and link of hebi-x names its HRDF element."""
    kinds = (PartKind.ACTUATOR, PartKind.BRACKET, PartKind.LINK)
    assert [p.id for p in hebi if p.kind in kinds and p.hrdf is None] == []


def test_every_part_agrees_with_hebis_sdk(parts: list[Difference]) -> None:
    """Output frames at random joint values, masses, centres of mass, ratings and
    actuator inertias of every HEBI part equal the SDK's within 1e-6."""
    assert _over(parts) == []


def test_every_part_was_compared(hebi: Catalog, parts: list[Difference]) -> None:
    """The comparison covers each of the 6 actuators, 6 brackets, 20 links and the gripper."""
    compared = {r.subject for r in parts}
    assert compared == {p.id for p in hebi if p.hrdf is not None}
    assert len(compared) == 6 + 6 + 20 + 1


def test_every_kit_agrees_with_hebis_sdk(hebi: Catalog) -> None:
    """Each kit as HRDF: every element's output frame, the tcp, the centres of mass and
    the gravity torques at random joint values equal the SDK's within 1e-6."""
    rows = kit_differences(hebi)
    assert {r.subject for r in rows} == {
        "A-2084-01",
        "A-2085-03",
        "A-2085-04",
        "A-2085-05",
        "A-2085-06",
    }
    assert _over(rows) == []
