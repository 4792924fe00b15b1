"""Each example's package as a ROS 2 user builds and runs it: Debian's colcon and
ament_cmake build and test it, ROS's xacro expands its xacro files, and Pinocchio (which
reads SRDF as MoveIt does) finds in the SRDF the evaluator's own collision rule and the
home pose; the ros2_control and MoveIt files name the URDF's joints and limits."""

from __future__ import annotations

import csv
import json
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from core.export.urdf import part_link_name
from core.kinematics.arm import build_arm
from core.kinematics.prepared import prepare
from core.model.catalog import Catalog
from core.model.design import Design
from core.motion.timing import TimingOptions
from tests.helpers import PACKAGE_EXAMPLES, example_task

pytestmark = pytest.mark.slow  # colcon, xacro and the package fixture's searches

VENV_BIN = Path(sys.executable).parent  # xacro's command, beside the tests' python


def _ros_env(home: Path) -> dict[str, str]:
    """Debian's python and tools first on PATH, as a ROS 2 install has them; xacro found
    after them (the virtual environment's, as ROS's own would be)."""
    return {"HOME": str(home), "PATH": f"/usr/bin:/bin:{VENV_BIN}", "LANG": "C.UTF-8"}


def _urdf(package: Path) -> Path:
    return package / "urdf" / f"{package.name}.urdf"


def _xacro(source: Path, out: Path, *args: str) -> Path:
    done = subprocess.run(
        [str(VENV_BIN / "xacro"), str(source), *args, "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    return out


def _model(urdf: Path) -> pin.Model:
    return pin.buildModelFromUrdf(str(urdf))


def _design(package: Path, catalog: Catalog) -> Design:
    """The design the package's design.json records."""
    return Design.from_json(json.loads((package / "design.json").read_text())["design"], catalog)


@pytest.fixture(scope="module")
def workspace(packages: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A colcon workspace with every example's package, built and tested."""
    root = tmp_path_factory.mktemp("colcon")
    (root / "src").mkdir()
    for package in packages.values():
        (root / "src" / package.name).symlink_to(package, target_is_directory=True)
    env = _ros_env(root)
    for verb in ("build", "test"):
        done = subprocess.run(
            ["colcon", verb, "--event-handlers", "console_direct-"],
            cwd=root,
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert done.returncode == 0, done.stdout + done.stderr
    return root


def test_colcon_installs_every_package_into_the_ament_index(
    workspace: Path, packages: dict[str, Path]
) -> None:
    """colcon build installs each package, registered in the ament index, with its
    config, launch files and MoveIt's .setup_assistant."""
    for package in packages.values():
        share = workspace / "install" / package.name / "share"
        assert (share / "ament_index" / "resource_index" / "packages" / package.name).is_file()
        installed = share / package.name
        for path in ("config", "launch/demo.launch.py", ".setup_assistant", "urdf"):
            assert (installed / path).exists(), (package.name, path)


def test_ament_index_python_finds_each_installed_package(
    workspace: Path, packages: dict[str, Path]
) -> None:
    """Debian's python with ament_index_python, on the workspace's install prefixes (what
    sourcing install/setup.sh sets), finds each package's share directory, whose URDF is
    the package's."""
    prefixes = ":".join(str(workspace / "install" / p.name) for p in packages.values())
    for package in packages.values():
        done = subprocess.run(
            [
                "/usr/bin/python3",
                "-c",
                "import sys; from ament_index_python.packages import "
                "get_package_share_directory as share; print(share(sys.argv[1]))",
                package.name,
            ],
            env={**_ros_env(workspace), "AMENT_PREFIX_PATH": prefixes},
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert done.returncode == 0, done.stderr
        share = Path(done.stdout.strip())
        assert share == workspace / "install" / package.name / "share" / package.name
        installed = (share / "urdf" / f"{package.name}.urdf").read_text()
        assert installed == _urdf(package).read_text()


def test_colcon_test_runs_each_package_s_three_tests_and_all_pass(
    workspace: Path, packages: dict[str, Path]
) -> None:
    """colcon test-result: per package the urdf, xacro and moveit tests, none failing."""
    done = subprocess.run(
        ["colcon", "test-result", "--all"],
        cwd=workspace,
        env=_ros_env(workspace),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stdout
    results = re.findall(
        r"test_results/([a-z0-9_]+)/(\w+)\.xml: 1 test, 0 errors, 0 failures, 0 skipped",
        done.stdout,
    )
    expected = {(p.name, t) for p in packages.values() for t in ("urdf", "xacro", "moveit")}
    assert set(results) == expected


@pytest.mark.parametrize("example", PACKAGE_EXAMPLES)
def test_the_xacro_macro_with_a_prefix_is_the_urdf_s_arm_renamed(
    packages: dict[str, Path], example: str, tmp_path: Path
) -> None:
    """urdf/<name>.urdf.xacro with prefix:=left_ gives the URDF's kinematics and masses,
    every frame but world prefixed (Pinocchio, at random joint values)."""
    package = packages[example]
    plain = _model(_urdf(package))
    source = package / "urdf" / f"{package.name}.urdf.xacro"
    left = _model(_xacro(source, tmp_path / "left.urdf", "prefix:=left_"))
    names = [f.name for f in plain.frames]
    assert [f.name for f in left.frames] == [
        n if n in ("universe", "world") else f"left_{n}" for n in names
    ]
    plain_data, left_data = plain.createData(), left.createData()
    for _ in range(5):
        q = pin.randomConfiguration(plain)
        pin.framesForwardKinematics(plain, plain_data, q)
        pin.framesForwardKinematics(left, left_data, q)
        for a, b in zip(plain_data.oMf, left_data.oMf, strict=True):
            np.testing.assert_allclose(a.homogeneous, b.homogeneous, atol=1e-12)
    np.testing.assert_allclose(pin.computeTotalMass(left), pin.computeTotalMass(plain), rtol=1e-12)


@pytest.mark.parametrize("example", PACKAGE_EXAMPLES)
def test_the_ros2_control_description_runs_every_joint_on_mock_hardware_from_home(
    packages: dict[str, Path], example: str, tmp_path: Path
) -> None:
    """config/<name>.urdf.xacro expands to the arm with one ros2_control system on
    mock_components/GenericSystem: each revolute joint commanded by position, reporting
    position and velocity, starting at the motion's first frame (trajectory.csv)."""
    package = packages[example]
    out = _xacro(package / "config" / f"{package.name}.urdf.xacro", tmp_path / "moveit.urdf")
    robot = ET.parse(out).getroot()
    (system,) = robot.findall("ros2_control")
    assert system.findtext("hardware/plugin") == "mock_components/GenericSystem"
    model = _model(_urdf(package))
    first = _first_frame(package, model.nq)
    joints = system.findall("joint")
    assert [j.get("name") for j in joints] == [f"joint_{k + 1}" for k in range(model.nq)]
    for joint, home in zip(joints, first, strict=True):
        assert [c.get("name") for c in joint.findall("command_interface")] == ["position"]
        states = {
            s.get("name"): float(s.findtext("param")) for s in joint.findall("state_interface")
        }
        assert states.keys() == {"position", "velocity"}
        assert states["position"] == pytest.approx(home, abs=1e-9)
        assert states["velocity"] == 0.0


def _first_frame(package: Path, n: int) -> np.ndarray:
    with (package / "trajectory.csv").open(newline="") as f:
        row = next(csv.DictReader(f))
    return np.array([float(row[f"joint_{k + 1}"]) for k in range(n)])


@pytest.mark.parametrize("example", PACKAGE_EXAMPLES)
def test_the_srdf_leaves_exactly_the_evaluators_pairs_to_check(
    packages: dict[str, Path], hebi: Catalog, example: str
) -> None:
    """Pinocchio reads the SRDF as MoveIt does: of all pairs of the URDF's collision
    links, what its disable_collisions leave are exactly the part pairs the evaluator
    checks (core.kinematics.arm)."""
    package = packages[example]
    urdf = _urdf(package)
    model = _model(urdf)
    geometry = pin.buildGeomFromUrdf(
        model, str(urdf), pin.GeometryType.COLLISION, package_dirs=[str(package.parent)]
    )
    geometry.addAllCollisionPairs()
    pin.removeCollisionPairs(model, geometry, str(package / "config" / f"{package.name}.srdf"))

    def link(g: int) -> str:
        return model.frames[geometry.geometryObjects[g].parentFrame].name

    left = {frozenset((link(p.first), link(p.second))) for p in geometry.collisionPairs}
    design = _design(package, hebi)
    parts = design.parts(hebi)
    arm = build_arm(
        list(zip(parts, design.chain, strict=True)), prepare(example_task(example), hebi).context
    )
    checked = set()
    for k in arm.self_pairs:
        pair = arm.geometry.collisionPairs[k]
        a, b = (
            int(arm.geometry.geometryObjects[i].name.split(":")[0])
            for i in (pair.first, pair.second)
        )
        checked.add(frozenset((part_link_name(a, parts[a]), part_link_name(b, parts[b]))))
    assert left == checked


@pytest.mark.parametrize("example", PACKAGE_EXAMPLES)
def test_the_srdf_home_state_is_the_motion_s_first_frame(
    packages: dict[str, Path], example: str
) -> None:
    """Pinocchio's reading of the SRDF's group state ``home``: trajectory.csv's first row."""
    package = packages[example]
    model = _model(_urdf(package))
    pin.loadReferenceConfigurations(model, str(package / "config" / f"{package.name}.srdf"))
    np.testing.assert_allclose(
        model.referenceConfigurations["home"], _first_frame(package, model.nq), atol=1e-9
    )


def _yaml(package: Path, name: str) -> dict:
    return yaml.safe_load((package / "config" / name).read_text())


@pytest.mark.parametrize("example", PACKAGE_EXAMPLES)
def test_the_controllers_and_limits_are_the_urdf_s_joints(
    packages: dict[str, Path], example: str
) -> None:
    """The trajectory controller, MoveIt's controller and joint limits name the URDF's
    revolute joints in order, with its speed limits and the timing's acceleration."""
    package = packages[example]
    model = _model(_urdf(package))
    joints = [f"joint_{k + 1}" for k in range(model.nq)]
    controllers = _yaml(package, "ros2_controllers.yaml")
    assert controllers["controller_manager"]["ros__parameters"]["arm_controller"]["type"] == (
        "joint_trajectory_controller/JointTrajectoryController"
    )
    assert controllers["arm_controller"]["ros__parameters"]["joints"] == joints
    moveit = _yaml(package, "moveit_controllers.yaml")["moveit_simple_controller_manager"]
    assert moveit["controller_names"] == ["arm_controller"]
    assert moveit["arm_controller"]["joints"] == joints
    limits = _yaml(package, "joint_limits.yaml")["joint_limits"]
    assert list(limits) == joints
    speeds = [limits[j]["max_velocity"] for j in joints]
    np.testing.assert_allclose(speeds, model.velocityLimit, rtol=1e-12)
    acceleration = TimingOptions().max_joint_acceleration_rad_s2
    assert {limits[j]["max_acceleration"] for j in joints} == {acceleration}


@pytest.mark.parametrize("example", PACKAGE_EXAMPLES)
def test_kinematics_asks_for_the_position_only_below_six_joints(
    packages: dict[str, Path], example: str
) -> None:
    """kinematics.yaml sets KDL's position_only_ik exactly when the arm has < 6 joints."""
    package = packages[example]
    nq = _model(_urdf(package)).nq
    arm = _yaml(package, "kinematics.yaml")["arm"]
    assert arm["kinematics_solver"] == "kdl_kinematics_plugin/KDLKinematicsPlugin"
    assert arm.get("position_only_ik", False) is (nq < 6)


def test_the_demo_launch_file_is_the_setup_assistant_s(packages: dict[str, Path]) -> None:
    """launch/demo.launch.py builds MoveIt's config from the package's own xacro and SRDF
    and hands it to generate_demo_launch (compiled; moveit_configs_utils is ROS's)."""
    for package in packages.values():
        text = (package / "launch" / "demo.launch.py").read_text()
        compile(text, "demo.launch.py", "exec")
        assert f'MoveItConfigsBuilder("{package.name}", package_name="{package.name}")' in text
        assert f'file_path="config/{package.name}.urdf.xacro"' in text
        assert f'file_path="config/{package.name}.srdf"' in text
        assert "generate_demo_launch(moveit_config)" in text
