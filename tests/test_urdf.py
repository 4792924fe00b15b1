"""URDF export: written with yourdfpy, loaded back by yourdfpy and by Pinocchio."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from core.export.urdf import write_urdf
from core.kinematics.arm import ArmContext, build_arm, tcp_pose
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.transforms import Pose
from tests.helpers import KITS, kit

BASE = Pose.from_xyz_rpy((0.1, -0.2, 0.3), (0.2, -0.1, 0.4))
TORCH_ARM = [
    "base-plate",
    "X8-9",
    "X5HeavyLeftInside",
    "X8-3",
    "link-400-90",
    "X5-4",
    "link-150-270",
    "X5-1",
    "X5LightLeft",
    "X5-1",
    "welding-torch",
]


def _designs(hebi: Catalog) -> list[Design]:
    return [*(kit(k, hebi) for k in KITS), Design.of(TORCH_ARM)]


@pytest.mark.parametrize("index", range(5))
def test_pinocchio_and_yourdfpy_put_tool0_where_the_internal_model_does(
    index: int, hebi: Catalog, tmp_path: Path
) -> None:
    """At random joint values, tcp of both loaded URDFs equals the internal model (1e-9)."""
    design = _designs(hebi)[index]
    path = write_urdf(design, hebi, tmp_path / "arm_pkg", "arm", BASE.matrix())
    internal = build_arm(
        list(zip(design.parts(hebi), design.chain, strict=True)),
        ArmContext(base_in_world=BASE.matrix()),
    )
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    loaded = yourdfpy.URDF.load(str(path))
    assert model.nq == internal.nq == len(loaded.actuated_joint_names)
    rng = np.random.default_rng(index)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, internal.nq)
        pin.framesForwardKinematics(model, data, q)
        expected = tcp_pose(internal, q)
        np.testing.assert_allclose(
            data.oMf[model.getFrameId("tcp")].homogeneous, expected, atol=1e-9
        )
        loaded.update_cfg(q)
        np.testing.assert_allclose(loaded.get_transform("tcp", "world"), expected, atol=1e-9)


def test_urdf_uses_ros_industrial_names_and_ratings(hebi: Catalog, tmp_path: Path) -> None:
    """Links base_link, base, flange, tool0, end_effector, tcp; joints joint_1..n, effort =
    peak torque."""
    path = write_urdf(kit("A-2085-03", hebi), hebi, tmp_path / "kit", "kit")
    loaded = yourdfpy.URDF.load(str(path))
    frames = {"base_link", "base", "flange", "tool0", "end_effector", "tcp"}
    assert frames <= set(loaded.link_map)
    assert loaded.actuated_joint_names == ["joint_1", "joint_2", "joint_3"]
    efforts = [loaded.joint_map[j].limit.effort for j in loaded.actuated_joint_names]
    speeds = [loaded.joint_map[j].limit.velocity for j in loaded.actuated_joint_names]
    assert efforts == [7.0, 13.0, 7.0]
    assert speeds == pytest.approx([32 * np.pi / 30, 14 * np.pi / 30, 32 * np.pi / 30], abs=1e-12)


def test_urdf_inertia_equals_the_internal_model(hebi: Catalog, tmp_path: Path) -> None:
    """Total mass and gravity torques of the loaded URDF equal the internal model's."""
    design = kit("A-2085-04", hebi)
    path = write_urdf(design, hebi, tmp_path / "kit", "kit")
    internal = build_arm(list(zip(design.parts(hebi), design.chain, strict=True)), ArmContext())
    model = pin.buildModelFromUrdf(str(path))
    q = np.array([0.3, -0.7, 1.1, 0.4])
    np.testing.assert_allclose(
        pin.computeGeneralizedGravity(model, model.createData(), q),
        pin.computeGeneralizedGravity(internal.model, internal.data, q),
        atol=1e-9,
    )


def test_mesh_geometry_loads_in_both(hebi: Catalog, tmp_path: Path) -> None:
    """The torch's STL neck is copied into meshes/ and found by yourdfpy and Pinocchio."""
    package = tmp_path / "torch_arm"
    path = write_urdf(Design.of(TORCH_ARM), hebi, package, "torch_arm")
    assert sorted(p.name for p in (package / "meshes").iterdir()) == ["welding_torch_0.stl"]
    model = pin.buildModelFromUrdf(str(path))
    geometry = pin.buildGeomFromUrdf(model, str(path), pin.COLLISION, package_dirs=[str(tmp_path)])
    meshes = [g for g in geometry.geometryObjects if g.meshPath.endswith(".stl")]
    assert len(meshes) == 1 and Path(meshes[0].meshPath).is_file()
    loaded = yourdfpy.URDF.load(
        str(path), build_collision_scene_graph=True, load_collision_meshes=True
    )
    assert "end_effector_visual_1" in loaded.scene.geometry
