"""Forward kinematics of the HEBI kits, against chains computed here from the reference."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from numpy.typing import NDArray

from core.kinematics.arm import ArmContext, build_arm
from core.model.catalog import Catalog
from tests.helpers import KITS, kit

# Reference figures (shared/reference/hebi-x-series.md), re-entered here on purpose.
OUTPUT_OFFSET_M = {"X5": 0.03105, "X8": 0.0451}
BRACKETS = {
    "X5HeavyRightOutside": ((0, -0.0375, 0.055), math.pi / 2),
    "X5LightRight": ((0, -0.043, 0.04), math.pi / 2),
}
LINK_EDGE_M = 0.02  # the SDK's figure, which the reference says wins
CHAINS = {
    "A-2085-03": ["X5-4", "HRO", "X5-9", "L", "X5-4"],
    "A-2085-04": ["X5-4", "HRO", "X5-9", "L", "X5-4", "L", "X5-1"],
    "A-2085-05": ["X8-9", "HRO", "X8-16", "L", "X8-9", "L", "X5-1", "LR", "X5-1"],
    "A-2085-06": ["X8-9", "HRO", "X8-16", "L", "X8-9", "L", "X5-1", "LR", "X5-1", "LR", "X5-1"],
}


def _t(xyz: tuple[float, float, float]) -> NDArray[np.float64]:
    m = np.eye(4)
    m[:3, 3] = xyz
    return m


def _rx(a: float) -> NDArray[np.float64]:
    m = np.eye(4)
    m[1:3, 1:3] = [[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]]
    return m


def _rz(a: float) -> NDArray[np.float64]:
    m = np.eye(4)
    m[:2, :2] = [[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]]
    return m


def reference_chain(kit_name: str, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Last actuator's output frame in the first actuator's input frame, at q."""
    out = np.eye(4)
    joint = 0
    for item in CHAINS[kit_name]:
        if item.startswith("X"):
            out = out @ _t((0, 0, OUTPUT_OFFSET_M[item[:2]])) @ _rz(q[joint])
            joint += 1
        elif item == "L":  # extension 0.325, twist π
            ext, tw = 0.325, math.pi
            out = out @ _t((ext, -LINK_EDGE_M * math.sin(tw), LINK_EDGE_M * (1 + math.cos(tw))))
            out = out @ _rx(tw)
        else:
            xyz, roll = BRACKETS["X5HeavyRightOutside" if item == "HRO" else "X5LightRight"]
            out = out @ _t(xyz) @ _rx(roll)
    return out


@pytest.mark.parametrize("kit_name", KITS)
def test_kit_forward_kinematics_equals_the_reference_chain(kit_name: str, hebi: Catalog) -> None:
    """The flange of each kit, built from the catalog, sits where the reference puts it."""
    design = kit(kit_name, hebi)
    parts = design.parts(hebi)
    arm = build_arm(list(zip(parts, design.chain, strict=True)), ArmContext())
    base_output = parts[0].output_in_part().matrix()
    rng = np.random.default_rng(7)
    for _ in range(10):
        q = rng.uniform(-math.pi, math.pi, arm.nq)
        pin.framesForwardKinematics(arm.model, arm.data, q)
        flange = np.asarray(arm.data.oMf[arm.tool0_frame].homogeneous)
        got = np.linalg.inv(base_output) @ flange
        np.testing.assert_allclose(got, reference_chain(kit_name, q), atol=1e-12)


@pytest.mark.parametrize(("kit_name", "dof"), list(zip(KITS, (3, 4, 5, 6), strict=True)))
def test_kit_has_the_reference_number_of_joints(kit_name: str, dof: int, hebi: Catalog) -> None:
    """A-2085-0N has N joints."""
    assert kit(kit_name, hebi).dof(hebi) == dof
