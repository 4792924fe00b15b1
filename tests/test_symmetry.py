"""Symmetry pruning: after an actuator that turns freely, a child's mount orientation is
a joint offset, so the tree keeps the first orientation only (`core.search.tree`)."""

from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pinocchio as pin
import pytest

from core.kinematics.arm import ArmContext, build_arm
from core.kinematics.prepared import PreparedTask, prepare
from core.model.catalog import Catalog, Connection, load_catalog
from core.model.design import Design
from core.model.task import parse_task
from core.search import SearchOptions, SearchStatus, search
from core.search.tree import DesignTree, TreeLimits, turns_freely
from parts_catalog import CATALOGS_DIR
from tests.helpers import brute_force_cost, fk_frames, smooth_motion, task_json

ORIENTATIONS_DEG = [0.0, 90.0, 180.0, 270.0]


@pytest.fixture(scope="module")
def tiny_turning(tmp_path_factory: pytest.TempPathFactory) -> Catalog:
    """The tiny catalog with joints that turn freely (no position limits) and the elbow
    mountable at four orientations."""
    root = tmp_path_factory.mktemp("tiny-turning")
    shutil.copytree(CATALOGS_DIR / "tiny", root, dirs_exist_ok=True)
    data = json.loads((root / "parts.json").read_text())
    for part in data["parts"]:
        if part["kind"] == "actuator":
            del part["actuator"]["position_limits_rad"]
        if part["id"] == "elbow":
            part["input"]["mount_orientations_deg"] = ORIENTATIONS_DEG
    (root / "parts.json").write_text(json.dumps(data))
    (root / "catalog.json").write_text(
        json.dumps({"name": "tiny-turning", "description": "tiny, free joints", "currency": "USD"})
    )
    return load_catalog(root)


def _design(orientation_deg: float) -> Design:
    return Design(
        (
            Connection("tbase"),
            Connection("J1"),
            Connection("elbow", orientation_deg),
            Connection("J1"),
            Connection("rod-200"),
            Connection("J1"),
            Connection("tip"),
        )
    )


def _placements(catalog: Catalog, design: Design, q: np.ndarray) -> list[np.ndarray]:
    """The world pose of every collision geometry and of the tcp, at ``q``."""
    arm = build_arm(list(zip(design.parts(catalog), design.chain, strict=True)), ArmContext())
    pin.forwardKinematics(arm.model, arm.data, q)
    pin.updateFramePlacements(arm.model, arm.data)
    pin.updateGeometryPlacements(arm.model, arm.data, arm.geometry, arm.geometry_data)
    poses = [m.homogeneous for m in arm.geometry_data.oMg]
    return [*poses, arm.data.oMf[arm.tcp_frame].homogeneous]


def test_hebi_actuators_turn_freely_and_tinys_do_not(hebi: Catalog, tiny: Catalog) -> None:
    """X-series joints have no position limits; tiny's J1 stops at ±2.8 rad."""
    assert all(turns_freely(p) for p in hebi if p.actuator is not None)
    assert not turns_freely(tiny.part("J1"))


@pytest.mark.parametrize("orientation_deg", ORIENTATIONS_DEG[1:])
def test_a_mount_orientation_after_a_free_joint_is_a_joint_offset(
    tiny_turning: Catalog, orientation_deg: float
) -> None:
    """The elbow at 90, 180 or 270° on J1 puts every geometry and the tcp where the elbow
    at 0° does with J1 turned that much further (1e-12), at random joints."""
    q = np.random.default_rng(int(orientation_deg)).uniform(-math.pi, math.pi, 3)
    offset = q + np.array([math.radians(orientation_deg), 0.0, 0.0])
    turned = _placements(tiny_turning, _design(orientation_deg), q)
    first = _placements(tiny_turning, _design(0.0), offset)
    assert len(turned) == len(first)
    for a, b in zip(turned, first, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12)


def test_the_tree_keeps_the_first_orientation_after_a_free_joint(
    tiny_turning: Catalog, tiny: Catalog
) -> None:
    """After free J1 the elbow comes once (at 0°), after tiny's limited J1 at 0 and 90°."""
    limits = TreeLimits(max_dof=3, max_parts=9, max_connectors_in_row=1)
    turning = DesignTree(tiny_turning, tiny_turning.part("tip"), limits)
    limited = DesignTree(tiny, tiny.part("tip"), limits)
    after_j1 = Design.of(["tbase", "J1"])

    def elbows(tree: DesignTree, design: Design) -> list[float]:
        return [c.orientation_deg for c in tree.children(design) if c.part_id == "elbow"]

    assert elbows(turning, after_j1) == [0.0]
    assert elbows(limited, after_j1) == [0.0, 90.0]


def _task(catalog: Catalog, objective: str, orientation_deg: float) -> PreparedTask:
    qs = smooth_motion(np.array([0.3, 0.8, -0.6]), np.array([0.4, 0.3, 0.5]), 12)
    frames = fk_frames(_design(orientation_deg), catalog, qs)
    return prepare(parse_task(task_json("tip", frames, objective=objective)), catalog)


PRUNED = SearchOptions(max_dof=3, max_parts=8, max_connectors_in_row=1, time_limit_s=120)


@pytest.mark.parametrize("objective", ["count", "price"])
@pytest.mark.parametrize("orientation_deg", [90.0, 270.0])
def test_search_with_symmetry_pruned_costs_the_brute_force_minimum(
    tiny_turning: Catalog, objective: str, orientation_deg: float
) -> None:
    """A motion made by a design with the elbow at 90° or 270°: the search, which never
    tries those orientations, proves the brute-force minimum over every orientation."""
    prepared = _task(tiny_turning, objective, orientation_deg)
    result = search(prepared, tiny_turning, PRUNED)
    assert result.status == SearchStatus.OPTIMAL
    assert result.design is not None
    assert all(c.orientation_deg == 0.0 for c in result.design.chain)
    assert result.cost == pytest.approx(brute_force_cost(prepared, PRUNED))
