"""The bounds that spare coal most collision pairs (`core.kinematics.gap_kernel`): never
above a pair's distance, and tight enough to rule out a floor a sphere cannot."""

from __future__ import annotations

import base64
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from core.kinematics.arm import (
    ArmModel,
    _pair_gaps,
    build_arm,
    colliding_pairs,
    in_contact,
    mesh_pieces,
)
from core.kinematics.gap_kernel import joints_in_world
from core.kinematics.prepared import prepare
from core.model.catalog import Catalog
from core.model.stl import write_stl
from core.model.task import parse_task
from tests.helpers import kit

OBSTACLES: list[dict[str, Any]] = [
    {"name": "floor", "box": {"size": [2.0, 2.0, 0.02]}, "pose": {"xyz": [0, 0, -0.5]}},
    {"name": "post", "box": {"size": [0.05, 0.3, 0.6]}, "pose": {"xyz": [0.3, 0.1, 0.2]}},
    {"name": "ball", "sphere": {"radius": 0.08}, "pose": {"xyz": [-0.2, 0.3, 0.3]}},
    {
        "name": "pipe",
        "cylinder": {"radius": 0.04, "length": 0.5},
        "pose": {"xyz": [0.0, -0.3, 0.25], "quat_xyzw": [0.383, 0.0, 0.0, 0.924]},
    },
]


def _arm(hebi: Catalog) -> ArmModel:
    design = kit("A-2085-06", hebi)
    task = parse_task(
        {
            "end_effector": design.chain[-1].part_id,
            "trajectories": [{"frames": [{"xyz": [0.4, 0.0, 0.3]}]}],
            "obstacles": OBSTACLES,
        }
    )
    prepared = prepare(task, hebi)
    chain = list(zip(design.parts(hebi), design.chain, strict=True))
    return build_arm(chain, prepared.context)


def _distances(arm: ArmModel, q: np.ndarray) -> np.ndarray:
    pin.forwardKinematics(arm.model, arm.data, q)
    pin.updateGeometryPlacements(arm.model, arm.data, arm.geometry, arm.geometry_data)
    return np.array(
        [
            pin.computeDistance(arm.geometry, arm.geometry_data, k).min_distance
            for k in range(len(arm.geometry.collisionPairs))
        ]
    )


def test_no_bound_is_above_coals_distance_at_200_random_joint_values(hebi: Catalog) -> None:
    """For every pair of the 6-joint kit among a floor, a post, a ball and a tilted pipe,
    at 200 random joint values, the bound is at most coal's distance (1e-9 m; 0 where
    coal says they overlap)."""
    arm = _arm(hebi)
    rng = np.random.default_rng(3)
    worst = -np.inf
    for _ in range(200):
        q = rng.uniform(-np.pi, np.pi, arm.nq)
        apart = np.maximum(_distances(arm, q), 0.0)
        worst = max(worst, float((_pair_gaps(arm, q) - apart).max()))
    assert worst <= 1e-9


def _centre(arm: ArmModel, geometry: int) -> np.ndarray:
    """Geometry ``geometry``'s bounding-box centre in the world (after the placements)."""
    placement = arm.data.oMi[int(arm.bounds.joint[geometry])]
    return np.asarray(placement.act(arm.bounds.center_m[geometry]))


def test_a_floor_wider_than_the_arm_is_ruled_out_without_coal(hebi: Catalog) -> None:
    """At q = 0, 0.45 m above a 2 m floor plate, no floor pair is left for coal, though
    the plate's bounding sphere (1.41 m radius) meets every part's."""
    arm = _arm(hebi)
    floor = arm.arm_geometry_count + arm.obstacle_names.index("floor")
    pairs = arm.geometry.collisionPairs
    on_floor = [k for k in arm.obstacle_pairs if pairs[k].second == floor]
    q = np.zeros(arm.nq)
    gaps = _pair_gaps(arm, q)
    pin.forwardKinematics(arm.model, arm.data, q)  # (for the centres)
    radius = arm.bounds.radius_m
    spheres = [
        float(np.linalg.norm(_centre(arm, pairs[k].first) - _centre(arm, floor)))
        - radius[pairs[k].first]
        - radius[floor]
        for k in on_floor
    ]
    assert len(on_floor) > 10 and max(spheres) < 0.0
    assert [k for k in on_floor if gaps[k] <= arm.pair_margin_m[k]] == []


def test_the_compiled_chain_places_every_joint_where_pinocchio_does(hebi: Catalog) -> None:
    """At 50 random joint values of the 6-joint kit, the joints' placements of
    `joints_in_world` equal Pinocchio's forward kinematics (1e-12)."""
    arm = _arm(hebi)
    rng = np.random.default_rng(5)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, arm.nq)
        rotations, translations = joints_in_world(arm.bounds.joint_in_parent, q)
        pin.forwardKinematics(arm.model, arm.data, q)
        expected = np.array([m.homogeneous for m in arm.data.oMi])
        np.testing.assert_allclose(rotations, expected[:, :3, :3], atol=1e-12)
        np.testing.assert_allclose(translations, expected[:, :3, 3], atol=1e-12)


def _shell(n: int) -> np.ndarray:
    """Triangles of a box's four walls and roof, 0.9 × 0.9 × 0.8 m about the base, each
    face a grid of n × n squares (10 n² triangles)."""
    out = []
    lo, hi = np.array([-0.45, -0.45, 0.0]), np.array([0.45, 0.45, 0.8])
    for axis in range(3):
        for side in (lo, hi):
            if axis == 2 and side is lo:
                continue  # no floor: the arm stands there
            u, v = [a for a in range(3) if a != axis]
            for i in range(n):
                for j in range(n):
                    corners = []
                    for di, dj in ((0, 0), (1, 0), (1, 1), (0, 1)):
                        p = np.empty(3)
                        p[axis] = side[axis]
                        p[u] = lo[u] + (hi[u] - lo[u]) * (i + di) / n
                        p[v] = lo[v] + (hi[v] - lo[v]) * (j + dj) / n
                        corners.append(p)
                    out += [
                        [corners[0], corners[1], corners[2]],
                        [corners[0], corners[2], corners[3]],
                    ]
    return np.array(out)


def test_a_mesh_checked_in_pieces_touches_the_arm_where_the_whole_mesh_does(
    hebi: Catalog,
) -> None:
    """The 6-joint kit inside a 360-triangle shell with 2 cm clearance: at 300 random
    joint values the arm geometries in contact with the shell's pieces are those coal
    finds in contact with the whole mesh, and `in_contact` agrees (some in contact, some
    clear)."""
    triangles = _shell(6)
    assert len(mesh_pieces(triangles)) == 16
    assert sorted(map(tuple, np.concatenate(mesh_pieces(triangles)).reshape(-1, 9))) == sorted(
        map(tuple, triangles.reshape(-1, 9))
    )
    design = kit("A-2085-06", hebi)
    task = parse_task(
        {
            "end_effector": design.chain[-1].part_id,
            "trajectories": [{"frames": [{"xyz": [0.4, 0.0, 0.3]}]}],
            "obstacles": [
                {
                    "name": "shell",
                    "mesh": {"stl_base64": base64.b64encode(write_stl(triangles)).decode()},
                }
            ],
            "clearance_m": 0.02,
        }
    )
    prepared = prepare(task, hebi)
    (shell,) = prepared.context.obstacles
    arm = build_arm(list(zip(design.parts(hebi), design.chain, strict=True)), prepared.context)
    pairs = arm.geometry.collisionPairs
    there = coal.Transform3s(shell.pose_in_world[:3, :3], shell.pose_in_world[:3, 3])
    rng = np.random.default_rng(7)
    touching = 0
    for _ in range(300):
        q = rng.uniform(-np.pi, np.pi, arm.nq)
        found = {pairs[k].first for k in colliding_pairs(arm, q) if k in arm.obstacle_pairs}
        pin.updateGeometryPlacements(arm.model, arm.data, arm.geometry, arm.geometry_data, q)
        expected = set()
        for k in sorted(set(arm.obstacle_pairs)):
            g = pairs[k].first
            request = coal.CollisionRequest()
            request.security_margin = float(arm.pair_margin_m[k])
            placed = arm.geometry_data.oMg[g]
            here = coal.Transform3s(placed.rotation, placed.translation)
            shape = arm.geometry.geometryObjects[g].geometry
            if coal.collide(shape, here, shell.shape, there, request, coal.CollisionResult()):
                expected.add(g)
        assert found == expected
        assert in_contact(arm, q) == bool(colliding_pairs(arm, q))
        touching += bool(expected)
    assert 0 < touching < 300
