"""The package's MuJoCo model as a MuJoCo user drives it: position actuators from the
``home`` keyframe, a torque mode, its scene, objects the user adds, and the URDF opened by
MuJoCo itself."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from core.kinematics.prepared import prepare
from core.model.catalog import Catalog, get_catalog
from core.model.design import Design
from core.model.parts import ActuatorSpec
from tests.helpers import PACKAGE_EXAMPLES, example_task

pytestmark = pytest.mark.slow  # the package fixture's searches

STEP_RAD = 1.0
STEP_S = 2.0
SPEED_SLACK = 1e-3  # the bound is approached from below; coupling between joints aside


def _arm(package: Path) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(package / "mjcf" / f"{package.name}.xml"))


def _urdf_model(package: Path) -> pin.Model:
    return pin.buildModelFromUrdf(str(package / "urdf" / f"{package.name}.urdf"))


def _first_frame(package: Path, n: int) -> np.ndarray:
    with (package / "trajectory.csv").open(newline="") as f:
        row = next(csv.DictReader(f))
    return np.array([float(row[f"joint_{k + 1}"]) for k in range(n)])


def _actuators(package: Path, hebi: Catalog) -> list[ActuatorSpec]:
    """Each joint's actuator in the catalog, from design.json's parts in order."""
    design = Design.from_json(json.loads((package / "design.json").read_text())["design"], hebi)
    return [p.actuator for p in design.parts(hebi) if p.actuator is not None]


@pytest.mark.parametrize("example", PACKAGE_EXAMPLES)
def test_each_joint_carries_its_actuators_armature_and_damping(
    packages: dict[str, Path], hebi: Catalog, example: str
) -> None:
    """Joint k's armature is its actuator's rotor inertia times the gear ratio squared,
    its damping the peak torque over the no-load speed, its force limit the peak."""
    package = packages[example]
    model = _arm(package)
    for j, spec in enumerate(_actuators(package, hebi)):
        assert spec.gear_ratio is not None and spec.rotor_inertia_kg_m2 is not None
        assert model.dof_armature[j] == pytest.approx(
            spec.rotor_inertia_kg_m2 * spec.gear_ratio**2, rel=1e-12
        )
        assert model.dof_damping[j] == pytest.approx(
            spec.peak_torque_nm / spec.max_speed_rad_s, rel=1e-12
        )
        assert list(model.jnt_actfrcrange[j]) == [-spec.peak_torque_nm, spec.peak_torque_nm]


@pytest.mark.parametrize("example", PACKAGE_EXAMPLES)
def test_the_home_keyframe_is_the_motion_s_first_frame(
    packages: dict[str, Path], example: str
) -> None:
    """Keyframe ``home``: the joints at trajectory.csv's first row, the position actuators
    commanding it, the motors at zero."""
    package = packages[example]
    model = _arm(package)
    key = model.key("home")
    home = _first_frame(package, model.nq)
    np.testing.assert_allclose(key.qpos, home, atol=1e-9)
    np.testing.assert_allclose(key.ctrl, [*home, *np.zeros(model.nq)], atol=1e-9)


@pytest.mark.parametrize("example", PACKAGE_EXAMPLES)
def test_the_arm_holds_its_home_pose_on_its_position_actuators(
    packages: dict[str, Path], example: str
) -> None:
    """From ``home``, with gravity and the payload, the arm stays within 0.01 rad of it
    for 2 s."""
    package = packages[example]
    model = _arm(package)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    worst = 0.0
    for _ in range(int(STEP_S / model.opt.timestep)):
        mujoco.mj_step(model, data)
        worst = max(worst, float(np.abs(data.qpos - model.key("home").qpos).max()))
    assert worst < 0.01


@pytest.mark.parametrize("example", PACKAGE_EXAMPLES)
def test_a_step_of_each_joint_stays_within_its_rated_speed(
    packages: dict[str, Path], hebi: Catalog, example: str
) -> None:
    """A step of ±1 rad on one joint's position actuator at a time, from ``home`` (with
    gravity, which may help the step): no joint goes faster than its no-load speed."""
    package = packages[example]
    model = _arm(package)
    rated = np.array([a.max_speed_rad_s for a in _actuators(package, hebi)])
    data = mujoco.MjData(model)
    fastest = 0.0
    for joint in range(model.nq):
        for sign in (1.0, -1.0):
            mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
            data.ctrl[joint] += sign * STEP_RAD
            for _ in range(int(STEP_S / model.opt.timestep)):
                mujoco.mj_step(model, data)
                fastest = max(fastest, float(np.max(np.abs(data.qvel) / rated)))
    assert 0.05 < fastest <= 1 + SPEED_SLACK


def test_the_motors_drive_the_arm_when_the_position_actuators_are_off(
    packages: dict[str, Path],
) -> None:
    """With actuator group 0 disabled, the motors drive: a torque of half the peak on
    joint 1 from rest turns it that way, and zero torque leaves the gravity-compensated
    arm at rest."""
    package = packages["weld-seam"]
    model = _arm(package)
    model.opt.disableactuator = 1 << 0
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    data.ctrl[:] = 0
    for _ in range(250):
        mujoco.mj_step(model, data)
    assert float(np.abs(data.qvel).max()) < 1e-6
    peak = model.actuator_forcerange[model.nq, 1]
    data.ctrl[model.nq] = peak / 2
    for _ in range(250):
        mujoco.mj_step(model, data)
    assert data.qvel[0] > 0.01
    assert data.actuator_force[model.nq] == pytest.approx(peak / 2)


def _flat_top(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[int, np.ndarray] | None:
    """The box geom on a moving body of the arm whose face points up (within 15°) and is
    highest: (geom, the face's centre), or None."""
    best: tuple[float, int, np.ndarray] | None = None
    for g in range(model.ngeom):
        if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_BOX:
            continue
        if model.body_weldid[model.geom_bodyid[g]] == 0:
            continue  # on the world or welded to it
        axes = data.geom_xmat[g].reshape(3, 3)
        for k in range(3):
            for sign in (1.0, -1.0):
                normal = sign * axes[:, k]
                if normal[2] < math.cos(math.radians(15)):
                    continue
                top = data.geom_xpos[g] + normal * model.geom_size[g, k]
                if best is None or top[2] > best[0]:
                    best = (float(top[2]), g, top)
    return None if best is None else (best[1], best[2])


@pytest.mark.parametrize("example", [e for e in PACKAGE_EXAMPLES if e != "arc-1dof"])
def test_a_box_dropped_on_the_arm_comes_to_rest_on_it(
    packages: dict[str, Path], example: str
) -> None:
    """A 50 g box added to mjcf/scene.xml with MuJoCo's default contact bits, dropped
    3 cm above the arm's highest upward face, lands on the arm and stays on it (the arm
    holding home on its position actuators). (arc-1dof's arm is a torch on one joint:
    nothing to land on.)"""
    package = packages[example]
    spec = mujoco.MjSpec.from_file(str(package / "mjcf" / "scene.xml"))
    scene = spec.compile()
    data = mujoco.MjData(scene)
    mujoco.mj_resetDataKeyframe(scene, data, scene.key("home").id)
    mujoco.mj_forward(scene, data)
    found = _flat_top(scene, data)
    assert found is not None, "no upward box face on the arm's moving bodies"
    face, top = found
    drop = top + np.array([0.0, 0.0, 0.03 + 0.01])
    box = spec.worldbody.add_body(name="dropped", pos=drop)
    box.add_freejoint()
    box.add_geom(name="dropped", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03, 0.03, 0.01], mass=0.05)
    spec.keys[0].qpos = [*data.qpos, *drop, 1.0, 0.0, 0.0, 0.0]
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    geom = model.geom("dropped").id
    body = model.body("dropped").id
    arm_geoms = {g for g in range(model.ngeom) if model.body_weldid[model.geom_bodyid[g]] != 0}
    arm_geoms.discard(geom)
    for _ in range(int(3.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    touching = {
        c.geom2 if c.geom1 == geom else c.geom1
        for c in data.contact[: data.ncon]
        if geom in (c.geom1, c.geom2)
    }
    assert face in touching
    assert touching <= arm_geoms
    velocity = np.zeros(6)  # (angular, linear) of the box, in the world
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body, velocity, 0)
    assert float(np.linalg.norm(velocity[3:])) < 0.01  # m/s: at rest on the arm
    assert data.xpos[body][2] == pytest.approx(top[2] + 0.01, abs=0.005)


@pytest.mark.parametrize("example", PACKAGE_EXAMPLES)
def test_the_scene_has_the_floor_the_obstacles_and_every_task_frame(
    packages: dict[str, Path], hebi: Catalog, example: str
) -> None:
    """mjcf/scene.xml: the arm, a floor no higher than the base, one geom per box or
    sphere obstacle (a mesh: its pieces), and a site per task frame at the frame."""
    package = packages[example]
    model = mujoco.MjModel.from_xml_path(str(package / "mjcf" / "scene.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    task = example_task(example)
    names = [model.geom(g).name for g in range(model.ngeom)]
    assert "floor" in names
    assert model.geom("floor").pos[2] <= task.base.to_pose().matrix()[2, 3]
    for obstacle in task.obstacles:
        assert any(
            n == f"obstacle_{obstacle.name}" or n.startswith(f"obstacle_{obstacle.name}_")
            for n in names
        )
    for targets in prepare(task, hebi).targets:
        for k, frame in enumerate(targets.tool_in_world):
            site = model.site(f"target_{targets.name}_{k}").id
            np.testing.assert_allclose(data.site_xpos[site], frame[:3, 3], atol=1e-9)


@pytest.mark.parametrize("example", PACKAGE_EXAMPLES)
def test_mujoco_opens_the_urdf_and_agrees_with_pinocchio(
    packages: dict[str, Path], example: str
) -> None:
    """MuJoCo's own URDF import (its <mujoco> element names the mesh folder) gives the
    URDF's joints, total mass and, at random joint values, each joint's output link where
    Pinocchio puts it (1e-9 m)."""
    package = packages[example]
    model = mujoco.MjModel.from_xml_path(str(package / "urdf" / f"{package.name}.urdf"))
    data = mujoco.MjData(model)
    urdf = _urdf_model(package)
    urdf_data = urdf.createData()
    assert [model.joint(j).name for j in range(model.njnt)] == [
        f"joint_{k + 1}" for k in range(urdf.nq)
    ]
    assert float(model.body_subtreemass[0]) == pytest.approx(pin.computeTotalMass(urdf), rel=1e-9)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, urdf.nq)
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        pin.framesForwardKinematics(urdf, urdf_data, q)
        for j in range(model.njnt):
            body = model.jnt_bodyid[j]
            link = urdf.getFrameId(model.body(body).name)
            np.testing.assert_allclose(data.xpos[body], urdf_data.oMf[link].translation, atol=1e-9)


def test_the_catalog_gives_every_hebi_actuator_a_gear_ratio_and_rotor_estimate() -> None:
    """hebi-x: each actuator has HEBI's published gear ratio and a rotor estimate."""
    hebi = get_catalog("hebi-x")
    ratios = {p.id: p.actuator.gear_ratio for p in hebi if p.actuator is not None}
    assert ratios == {
        "X5-1": 272.22,
        "X5-4": 762.22,
        "X5-9": 1742.22,
        "X8-3": 272.22,
        "X8-9": 762.22,
        "X8-16": 1462.22,
    }
    assert all(p.actuator.rotor_inertia_kg_m2 for p in hebi if p.actuator is not None)


def test_a_non_convex_mesh_is_drawn_from_its_file_and_collided_as_prisms(
    packages: dict[str, Path],
) -> None:
    """The weld seam's torch neck (not convex): one geom drawing meshes/welding_torch_0.stl
    in group 2 without contacts, its collision prisms in group 3, all on one body."""
    package = packages["weld-seam"]
    model = _arm(package)
    (name,) = [
        model.geom(g).name for g in range(model.ngeom) if model.geom(g).name.endswith("_visual")
    ]
    assert "welding-torch" in name
    visual = model.geom(name)
    assert (visual.contype[0], visual.conaffinity[0], visual.group[0]) == (0, 0, 2)
    drawn = model.mesh(visual.dataid[0])
    assert Path(model.paths[model.mesh_pathadr[drawn.id] :].split(b"\0")[0].decode()).name == (
        "welding_torch_0.stl"
    )
    prisms = [
        g
        for g in range(model.ngeom)
        if model.geom(g).name.startswith(name.removesuffix("visual")) and g != visual.id
    ]
    assert len(prisms) > 100
    assert {int(model.geom_group[g]) for g in prisms} == {3}
    assert {int(model.geom_bodyid[g]) for g in [*prisms, visual.id]} == {visual.bodyid[0]}
