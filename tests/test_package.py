"""The package of a found design, opened by the tools users open it with: Pinocchio,
yourdfpy, urdfdom's check_urdf, MuJoCo, HEBI's SDK and ROS's catkin_pkg."""

from __future__ import annotations

import csv
import json
import py_compile
import re
import subprocess
import zipfile
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from catkin_pkg.package import parse_package

from core.evaluation.solve import evaluate
from core.export.package import write_package, zip_package
from core.export.ros import ROS_NAME, ros_package_name
from core.kinematics.arm import ArmModel, build_arm, colliding_pairs
from core.kinematics.prepared import prepare
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.stl import box_triangles, parse_stl
from core.model.targets import resolve_task
from core.model.task import parse_task
from core.motion.mjcf import convex_pieces
from core.motion.simulate import SimulationOptions
from tests.helpers import (
    PACKAGE_EXAMPLES,
    ROOT,
    armsynth,
    example_task,
    fk_frames,
    smooth_motion,
    task_json,
)
from tests.oracles.hebi_runner import hebi_python, run_hebi

pytestmark = pytest.mark.slow  # each runs the command line, a server or an oracle

EXAMPLES = PACKAGE_EXAMPLES
WELD = ROOT / "examples" / "weld-seam.json"
_task = example_task


def _rows(package: Path) -> list[dict[str, str]]:
    with (package / "trajectory.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def _q(row: dict[str, str], n: int) -> np.ndarray:
    return np.array([float(row[f"joint_{k + 1}"]) for k in range(n)])


def _urdf_model(package: Path) -> tuple[pin.Model, pin.Data]:
    model = pin.buildModelFromUrdf(str(package / "urdf" / f"{package.name}.urdf"))
    return model, model.createData()


def test_the_package_has_every_file(package: Path) -> None:
    """A HEBI design's package: manifest, CMake, URDF and its xacro, mesh, ros2_control
    and MoveIt, MJCF, HRDF, HEBI's Arm API files, launch, RViz, the package's test,
    design, trajectory, report and README, and nothing else."""
    names = {p.relative_to(package).as_posix() for p in package.rglob("*") if p.is_file()}
    assert names == {
        "package.xml",
        "CMakeLists.txt",
        "urdf/weld_seam_arm.urdf",
        "urdf/weld_seam_arm_macro.xacro",
        "urdf/weld_seam_arm.urdf.xacro",
        "config/weld_seam_arm.urdf.xacro",
        "config/weld_seam_arm.ros2_control.xacro",
        "config/weld_seam_arm.srdf",
        "config/initial_positions.yaml",
        "config/ros2_controllers.yaml",
        "config/moveit_controllers.yaml",
        "config/joint_limits.yaml",
        "config/kinematics.yaml",
        "launch/demo.launch.py",
        "launch/moveit.rviz",
        ".setup_assistant",
        "test/test_package.py",
        "meshes/welding_torch_0.stl",
        "mjcf/weld_seam_arm.xml",
        "mjcf/scene.xml",
        "hrdf/weld_seam_arm.hrdf",
        "hebi/arm.cfg.yaml",
        "hebi/gains.xml",
        "hebi/waypoints.csv",
        "hebi/run_arm.py",
        "launch/display.launch.py",
        "rviz/display.rviz",
        "design.json",
        "trajectory.csv",
        "motion.csv",
        "plots/torque.png",
        "plots/tcp_error.png",
        "report.json",
        "README.md",
    }


@pytest.mark.parametrize("example", EXAMPLES)
def test_the_readme_lists_exactly_the_files_present(
    packages: dict[str, Path], example: str
) -> None:
    """The package README's file list is the package's files, one line each."""
    package = packages[example]
    listed = re.findall(r"^- `([^`]+)`:", (package / "README.md").read_text(), re.MULTILINE)
    present = sorted(p.relative_to(package).as_posix() for p in package.rglob("*") if p.is_file())
    assert sorted(listed) == present


def test_text_files_end_lines_with_lf_only(package: Path) -> None:
    """No file of the package has a carriage return (trajectory.csv was CRLF)."""
    texts = [p for p in package.rglob("*") if p.is_file() and p.suffix not in (".stl", ".png")]
    assert [p.name for p in texts if b"\r" in p.read_bytes()] == []


@pytest.mark.parametrize("example", EXAMPLES)
def test_following_the_csv_puts_tcp_on_the_task_frames(
    packages: dict[str, Path], example: str
) -> None:
    """Pinocchio (with its meshes) and yourdfpy open every example's URDF unmodified and,
    fed trajectory.csv, put tcp on the task's frames within its tolerance."""
    package = packages[example]
    task = _task(example)
    targets = [f for t in resolve_task(task) for f in t.tool_in_world]
    urdf = str(package / "urdf" / f"{package.name}.urdf")
    model, data = _urdf_model(package)
    geometry = pin.buildGeomFromUrdf(model, urdf, pin.COLLISION, package_dirs=[str(package.parent)])
    assert geometry.ngeoms > 0
    robot = yourdfpy.URDF.load(urdf)
    rows = _rows(package)
    assert len(rows) == len(targets)
    tcp = model.getFrameId("tcp")
    axis = {"x": 0, "y": 1, "z": 2}.get(task.tolerance.free_axis or "")
    for row, target in zip(rows, targets, strict=True):
        q = _q(row, model.nq)
        assert np.all(q >= model.lowerPositionLimit) and np.all(q <= model.upperPositionLimit)
        pin.framesForwardKinematics(model, data, q)
        placed = data.oMf[tcp].homogeneous
        robot.update_cfg(q)
        np.testing.assert_allclose(robot.get_transform("tcp", "world"), placed, atol=1e-9)
        assert np.linalg.norm(placed[:3, 3] - target[:3, 3]) <= task.tolerance.position
        if axis is None:
            angle = np.linalg.norm(pin.log3(target[:3, :3].T @ placed[:3, :3]))
        else:
            angle = np.arccos(np.clip(placed[:3, axis] @ target[:3, axis], -1, 1))
        assert angle <= task.tolerance.orientation


def test_flange_and_tool0_follow_rep_199(package: Path) -> None:
    """flange and tool0 share their origin; tool0's z is flange's x; tcp hangs off tool0."""
    model, data = _urdf_model(package)
    q = _q(_rows(package)[3], model.nq)
    pin.framesForwardKinematics(model, data, q)
    flange = data.oMf[model.getFrameId("flange")]
    tool0 = data.oMf[model.getFrameId("tool0")]
    np.testing.assert_allclose(flange.translation, tool0.translation, atol=1e-12)
    np.testing.assert_allclose(tool0.rotation[:, 2], flange.rotation[:, 0], atol=1e-12)
    tcp = data.oMf[model.getFrameId("tcp")]
    assert np.linalg.norm(tcp.translation - tool0.translation) == pytest.approx(
        np.hypot(0.06 * np.sin(np.radians(22.5)), 0.15 + 0.06 * np.cos(np.radians(22.5)))
    )


@pytest.mark.parametrize("example", EXAMPLES)
def test_check_urdf_accepts_the_urdf(packages: dict[str, Path], example: str) -> None:
    """urdfdom's check_urdf parses every example's URDF and finds its 6 named frames."""
    package = packages[example]
    done = subprocess.run(
        ["check_urdf", str(package / "urdf" / f"{package.name}.urdf")],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    for link in ("base_link", "base", "flange", "tool0", "end_effector", "tcp"):
        assert re.search(rf"child\(\d+\):\s+{link}\b", done.stdout), link


@pytest.mark.parametrize("example", EXAMPLES)
def test_mujoco_opens_the_mjcf_and_agrees_with_the_urdf(
    packages: dict[str, Path], example: str
) -> None:
    """MuJoCo loads mjcf/ unmodified; its tcp site at every trajectory.csv row equals the
    URDF's tcp (1e-6 m); no contact at those rows; per joint a position actuator and a
    motor (disabled at load), both limited at the peak torque."""
    package = packages[example]
    mj = mujoco.MjModel.from_xml_path(str(package / "mjcf" / f"{package.name}.xml"))
    md = mujoco.MjData(mj)
    model, data = _urdf_model(package)
    assert mj.njnt == model.nq and mj.nu == 2 * model.nq
    np.testing.assert_allclose(mj.actuator_forcerange[:, 1], [*model.effortLimit] * 2, rtol=1e-12)
    assert list(mj.actuator_group) == [0] * model.nq + [1] * model.nq
    assert mj.opt.disableactuator == 1 << 1  # the motors' group
    site = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_SITE, "tcp")
    tcp = model.getFrameId("tcp")
    for row in _rows(package):
        q = _q(row, model.nq)
        md.qpos[:] = q
        mujoco.mj_forward(mj, md)
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(md.site_xpos[site], data.oMf[tcp].translation, atol=1e-6)
        assert [c.dist for c in md.contact[: md.ncon] if c.dist < 0] == []


def _touching(name: str) -> str:
    """What a geom belongs to: a part's chain index (``p<index>_...``) or an obstacle."""
    if name.startswith("obstacle_"):
        return "obstacle"
    return name[1:].split("_", 1)[0]


def _contacts_in_configurations(arm: ArmModel, mj: mujoco.MjModel, count: int) -> int:
    """Assert that at ``count`` random joint values MuJoCo's contacts are coal's, pair for
    pair (part against part, part against the obstacles; a floor left out); how many of
    the configurations were in contact."""
    objects = arm.geometry.geometryObjects

    def owner(g: int) -> str:
        name = objects[g].name
        return "obstacle" if name.startswith("obstacle:") else name.split(":")[0]

    md = mujoco.MjData(mj)
    floor = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    rng = np.random.default_rng(5)
    touching = 0
    for _ in range(count):
        q = rng.uniform(-np.pi, np.pi, arm.nq)
        md.qpos[:] = q
        mujoco.mj_forward(mj, md)
        coal_says = set()
        for k in colliding_pairs(arm, q):
            pair = arm.geometry.collisionPairs[k]
            coal_says.add(frozenset((owner(pair.first), owner(pair.second))))
        mujoco_says = {
            frozenset((_touching(mj.geom(c.geom1).name), _touching(mj.geom(c.geom2).name)))
            for c in md.contact[: md.ncon]
            if c.dist < 0 and floor not in (c.geom1, c.geom2)
        }
        assert mujoco_says == coal_says, q
        touching += bool(coal_says)
    return touching


@pytest.mark.parametrize("example", EXAMPLES)
def test_mujoco_finds_the_contacts_the_evaluator_finds(
    packages: dict[str, Path], hebi: Catalog, example: str
) -> None:
    """At 100 random joint values of each example's arm in mjcf/scene.xml, MuJoCo's
    contacts are coal's, pair for pair."""
    package = packages[example]
    design = Design.from_json(json.loads((package / "design.json").read_text())["design"], hebi)
    arm = build_arm(
        list(zip(design.parts(hebi), design.chain, strict=True)),
        prepare(_task(example), hebi).context,
    )
    mj = mujoco.MjModel.from_xml_path(str(package / "mjcf" / "scene.xml"))
    touching = _contacts_in_configurations(arm, mj, 100)
    assert touching > 5 or arm.nq == 1  # configurations in contact were tried


def test_a_non_convex_mesh_becomes_a_prism_per_triangle() -> None:
    """A box mesh stays one convex piece; the window frame (4 boxes, 48 triangles) does not."""
    assert len(convex_pieces(box_triangles((0.1, 0.2, 0.3)))) == 1
    frame = json.loads((ROOT / "examples" / "window-seal.json").read_text())["obstacles"][0]
    import base64

    triangles = parse_stl(base64.b64decode(frame["mesh"]["stl_base64"]))
    pieces = convex_pieces(triangles)
    assert len(pieces) == 48 and all(p.shape == (6, 3) for p in pieces)


@pytest.mark.parametrize("example", EXAMPLES)
def test_hebis_sdk_opens_the_hrdf_and_agrees_with_the_urdf(
    packages: dict[str, Path], example: str
) -> None:
    """hebi-py loads hrdf/ unmodified; at every trajectory.csv row its end-effector frame
    is the URDF's tcp and its last actuator's output the URDF's tool0 (1e-6 m)."""
    package = packages[example]
    model, data = _urdf_model(package)
    rows = [_q(row, model.nq).tolist() for row in _rows(package)]
    hrdf = (package / "hrdf" / f"{package.name}.hrdf").read_text()
    result = run_hebi([{"hrdf": hrdf, "q": rows}])["models"][0]
    assert result["error"] is None and result["dof"] == model.nq
    tcp, tool0 = model.getFrameId("tcp"), model.getFrameId("tool0")
    for q, frames in zip(rows, result["frames"], strict=True):
        pin.framesForwardKinematics(model, data, np.array(q))
        np.testing.assert_allclose(frames["EndEffector"][0], data.oMf[tcp].homogeneous, atol=1e-6)
        np.testing.assert_allclose(
            np.asarray(frames["output"][-2])[:3, 3], data.oMf[tool0].translation, atol=1e-6
        )


@pytest.mark.parametrize("example", EXAMPLES)
def test_hebis_gravity_compensation_carries_the_payload_as_the_urdf_does(
    packages: dict[str, Path], example: str
) -> None:
    """At every trajectory.csv row, HEBI's gravity torques for the HRDF equal
    Pinocchio's for the URDF, payload link included (1e-6 N·m)."""
    package = packages[example]
    model, data = _urdf_model(package)
    rows = [_q(row, model.nq) for row in _rows(package)]
    hrdf = (package / "hrdf" / f"{package.name}.hrdf").read_text()
    (result,) = run_hebi([{"hrdf": hrdf, "q": [q.tolist() for q in rows]}])["models"]
    for q, frames in zip(rows, result["frames"], strict=True):
        ours = pin.computeGeneralizedGravity(model, data, q)
        np.testing.assert_allclose(frames["gravity_torques"], ours, atol=1e-6)


@pytest.mark.parametrize("example", EXAMPLES)
def test_hebis_arm_api_plans_the_waypoints_in_the_motion_s_time(
    packages: dict[str, Path], example: str
) -> None:
    """hebi/run_arm.py --dry-run, in hebi-py's environment: HEBI's config loader reads
    arm.cfg.yaml, its HRDF loads, its goals take the waypoints, and its trajectory solver
    plans each trajectory in the timed motion's duration (to the files' rounding)."""
    package = packages[example]
    report = json.loads((package / "report.json").read_text())
    durations = {t["name"]: t["duration_s"] for t in report["evaluation"]["motion"]["trajectories"]}
    run = subprocess.run(
        [str(hebi_python()), str(package / "hebi" / "run_arm.py"), "--dry-run"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    # (the SDK prints notices of optional modules it lacks on stdout too)
    planned = dict(re.findall(r"^(.+): \d+ waypoints, ([\d.]+) s$", run.stdout, re.MULTILINE))
    assert planned.keys() == durations.keys()
    for name, seconds in planned.items():
        assert float(seconds) == pytest.approx(durations[name], abs=2e-6)  # both rounded


def _csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _columns(row: dict[str, str], what: str, n: int) -> np.ndarray:
    return np.array([float(row[f"{what}_{k + 1}"]) for k in range(n)])


@pytest.fixture(scope="module")
def imitation_runs(packages: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> dict:
    """Each example's hebi/run_arm.py --imitation: HEBI's Arm API (config, HRDF, gains,
    compensation plugins) playing the motion on the SDK's imitation group."""
    out = {}
    for example, package in packages.items():
        log = tmp_path_factory.mktemp(f"imitation-{example}") / "commands.csv"
        run = subprocess.run(
            [str(hebi_python()), str(package / "hebi" / "run_arm.py"), "--imitation", str(log)],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert run.returncode == 0, run.stderr
        out[example] = _csv(log)
    return out


@pytest.mark.parametrize("example", EXAMPLES)
def test_hebis_arm_api_commands_every_waypoint_on_an_imitation_group(
    packages: dict[str, Path], imitation_runs: dict, example: str
) -> None:
    """At each waypoint's time the Arm API commands the waypoint's joints and velocities
    (HEBI's commands are float32: 1e-6 rad, 1e-5 rad/s)."""
    package = packages[example]
    waypoints = _csv(package / "hebi" / "waypoints.csv")
    commands = imitation_runs[example]
    n = sum(1 for key in waypoints[0] if key.startswith("joint_"))
    assert [(c["trajectory"], c["frame"]) for c in commands] == [
        (w["trajectory"], w["frame"]) for w in waypoints
    ]
    for command, waypoint in zip(commands, waypoints, strict=True):
        np.testing.assert_allclose(
            _columns(command, "position", n), _columns(waypoint, "joint", n), atol=1e-6
        )
        velocity = _columns(waypoint, "velocity", n) if waypoint["frame"] != "0" else 0
        np.testing.assert_allclose(_columns(command, "velocity", n), velocity, atol=1e-5)


@pytest.mark.parametrize("example", EXAMPLES)
def test_hebis_gravity_compensation_with_the_payload_is_pinocchios(
    packages: dict[str, Path], imitation_runs: dict, example: str
) -> None:
    """Where each trajectory starts, at rest, the Arm API's effort (its gravity and
    dynamics compensation, payload included) is Pinocchio's gravity torque on the URDF
    (float32 efforts: 2e-5 N·m)."""
    package = packages[example]
    model, data = _urdf_model(package)
    starts = [c for c in imitation_runs[example] if c["frame"] == "0"]
    assert starts
    for command in starts:
        q = _columns(command, "position", model.nq)
        gravity = pin.computeGeneralizedGravity(model, data, q)
        np.testing.assert_allclose(_columns(command, "effort", model.nq), gravity, atol=2e-5)


def test_hebis_sdk_reads_the_gains_the_simulated_run_closed(package: Path) -> None:
    """hebi/gains.xml, read by hebi-py: control strategy 4 and, at the home pose, the
    simulated run's position gains (kp = m·ω², kd = 2ζ·m·ω with m from MuJoCo's mass
    matrix of the package's MJCF, its armature taken off), the output at the peak
    torques."""
    script = (
        "import json, sys, hebi\n"
        "c = hebi.GroupCommand(int(sys.argv[2])); c.read_gains(sys.argv[1])\n"
        "print(json.dumps({k: getattr(c, k).tolist() for k in ('control_strategy',"
        " 'position_kp', 'position_kd', 'position_max_output')}))\n"
    )
    model = mujoco.MjModel.from_xml_path(str(package / "mjcf" / f"{package.name}.xml"))
    run = subprocess.run(
        [str(hebi_python()), "-c", script, str(package / "hebi" / "gains.xml"), str(model.njnt)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert run.returncode == 0, run.stderr
    gains = json.loads(run.stdout.splitlines()[-1])
    data = mujoco.MjData(model)
    data.qpos[:] = _q(_rows(package)[0], model.nq)
    mujoco.mj_forward(model, data)
    mass = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)
    mass -= np.diag(model.dof_armature)  # the simulated run's model has no rotor inertia
    m = 1 / np.diag(np.linalg.inv(mass))
    omega = 2 * np.pi * SimulationOptions().bandwidth_hz
    assert gains["control_strategy"] == [4] * model.njnt
    np.testing.assert_allclose(gains["position_kp"], m * omega**2, rtol=1e-5)
    np.testing.assert_allclose(gains["position_kd"], 2 * m * omega, rtol=1e-5)
    np.testing.assert_allclose(gains["position_max_output"], model.jnt_actfrcrange[:, 1])


@pytest.mark.parametrize("example", EXAMPLES)
def test_hebis_base_frame_is_the_urdfs_base_link(packages: dict[str, Path], example: str) -> None:
    """The HRDF places HEBI's base frame where the URDF has base_link (the task's base
    pose), so a HEBI user who sets the arm at the task's base pose is not off by the
    base plate's thickness."""
    package = packages[example]
    model, data = _urdf_model(package)
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    hrdf = (package / "hrdf" / f"{package.name}.hrdf").read_text()
    (result,) = run_hebi([{"hrdf": hrdf, "q": []}])["models"]
    base_link = data.oMf[model.getFrameId("base_link")].homogeneous
    np.testing.assert_allclose(result["base_frame"], base_link, atol=1e-9)


def test_a_design_with_a_non_hebi_part_has_no_hrdf_and_says_why(
    tiny: Catalog, tmp_path: Path
) -> None:
    """A tiny-catalog arm's package has no hrdf/ and its README names the part."""
    design = Design.of(["tbase", "J1", "rod-200", "J1", "tip"])
    qs = smooth_motion(np.array([0.2, 0.4]), np.array([0.3, 0.2]), 6)
    task = parse_task(task_json("tip", fk_frames(design, tiny, qs), name="tiny-arm"))
    evaluation = evaluate(design, prepare(task, tiny))
    package = write_package(tmp_path / "pkg", design, tiny, task, evaluation)
    assert not (package / "hrdf").exists()
    assert (
        "There is no HRDF: part 1 ('J1') is not a HEBI part" in (package / "README.md").read_text()
    )


@pytest.mark.parametrize("example", EXAMPLES)
def test_the_ros_package_is_valid(packages: dict[str, Path], example: str) -> None:
    """catkin_pkg parses and validates package.xml (format 3, ament_cmake); CMakeLists
    installs exactly the package's folders but its test; the launch files compile."""
    package = packages[example]
    manifest = parse_package(str(package))
    manifest.validate()
    assert (manifest.package_format, manifest.get_build_type()) == (3, "ament_cmake")
    assert ROS_NAME.match(manifest.name) and manifest.name == package.name
    cmake = (package / "CMakeLists.txt").read_text()
    installed = re.search(r"install\(DIRECTORY ([^\n]+)", cmake)
    assert installed is not None
    folders = sorted(p.name for p in package.iterdir() if p.is_dir() and p.name != "test")
    assert sorted(installed.group(1).split()) == folders
    for launch in ("display", "demo"):
        py_compile.compile(str(package / "launch" / f"{launch}.launch.py"), doraise=True)


@pytest.mark.parametrize(
    ("text", "expected"),
    [("1-Arm Test", "arm_1_arm_test"), ("Weld--Seam", "weld_seam"), ("---", "arm")],
)
def test_package_names_are_valid_for_ros(text: str, expected: str) -> None:
    """A task name becomes a REP-144 package name: lower case, a letter first, single _."""
    assert ros_package_name(text) == expected and ROS_NAME.match(expected)


def test_the_zip_holds_the_package_folder(package: Path, tmp_path: Path) -> None:
    """zip_package puts the package folder at the top of the archive."""
    archive = zip_package(package, tmp_path / "arm.zip")
    names = zipfile.ZipFile(archive).namelist()
    assert "weld_seam_arm/urdf/weld_seam_arm.urdf" in names
    assert "weld_seam_arm/trajectory.csv" in names


ARC = str(ROOT / "examples" / "arc-1dof.json")


def test_motion_csv_is_the_timed_motion_and_trajectory_csv_has_its_times(package: Path) -> None:
    """motion.csv has q, velocity, acceleration, effort and the envelope at that speed
    per joint on an even grid from t = 0; trajectory.csv's t are the frames' times in that
    motion."""
    with (package / "motion.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    n = sum(1 for k in rows[0] if k.startswith("joint_"))
    assert list(rows[0]) == ["trajectory", "t"] + [
        f"{w}_{k + 1}"
        for w in ("joint", "velocity", "acceleration", "effort", "envelope")
        for k in range(n)
    ]
    t = np.array([float(r["t"]) for r in rows])
    assert t[0] == 0.0 and np.allclose(np.diff(t)[:-1], np.diff(t)[0], atol=1e-6)
    report = json.loads((package / "report.json").read_text())
    frame_times = report["evaluation"]["motion"]["trajectories"][0]["frame_times_s"]
    task = parse_task(json.loads(WELD.read_text()))
    given = [f.t for f in task.trajectories[0].frames]
    assert [float(r["t"]) for r in _rows(package)] == pytest.approx(frame_times)
    assert frame_times[0] == 0.0 and frame_times[-1] == pytest.approx(given[-1])


def test_motion_csv_s_envelope_is_each_actuator_s_at_that_speed(
    package: Path, hebi: Catalog
) -> None:
    """envelope_k at each sample is joint k's actuator's available torque at velocity_k,
    and the effort stays within it."""
    design = Design.from_json(json.loads((package / "design.json").read_text())["design"], hebi)
    actuators = [p.actuator for p in design.parts(hebi) if p.actuator is not None]
    with (package / "motion.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    for k, actuator in enumerate(actuators, start=1):
        speed = np.array([float(r[f"velocity_{k}"]) for r in rows])
        envelope = np.array([float(r[f"envelope_{k}"]) for r in rows])
        effort = np.array([float(r[f"effort_{k}"]) for r in rows])
        np.testing.assert_allclose(envelope, actuator.available_torque_nm(speed), rtol=1e-8)
        assert np.all(np.abs(effort) <= envelope * (1 + 1e-6))


def test_the_report_says_the_tcp_is_matched(package: Path) -> None:
    """report.json says which frame the errors are of: tcp."""
    report = json.loads((package / "report.json").read_text())
    assert report["evaluation"]["matched_frame"] == "tcp"


def test_armsynth_design_refuses_a_non_empty_out_without_force(tmp_path: Path) -> None:
    """--out naming a non-empty directory: exit 2 and nothing touched; --force replaces it."""
    (tmp_path / "keep.txt").write_text("mine")
    refused = armsynth("design", ARC, "--out", str(tmp_path), "--time-limit", "30")
    assert refused.returncode == 2 and "--out" in refused.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["keep.txt"]
    forced = armsynth("design", ARC, "--out", str(tmp_path), "--time-limit", "30", "--force")
    assert forced.returncode == 0, forced.stderr
    assert not (tmp_path / "keep.txt").exists() and (tmp_path / "package.xml").is_file()


def test_armsynth_design_writes_the_package_at_out_and_exits_0(tmp_path: Path) -> None:
    """armsynth design on the arc example: exit 0, one-line design, package at --out,
    and the design's notes last, as the package README has them."""
    result = armsynth("design", ARC, "--out", str(tmp_path), "--time-limit", "30")
    assert result.returncode == 0, result.stderr
    assert "base-plate > X5-1 > welding-torch" in result.stdout
    printed = re.findall(r"^note     (.+)$", result.stdout, re.MULTILINE)
    readme = (tmp_path / "README.md").read_text()
    assert printed and printed == re.findall(
        r"^- (.+)$", readme.split("## Notes on the design")[1].split("##")[0], re.MULTILINE
    )
    assert re.search(r"search ended after \d+\.\d s: proven optimal at cost 2\n$", result.stderr)
    assert (tmp_path / "urdf" / "arc_1dof_arm.urdf").is_file()


def test_armsynth_design_says_when_out_is_not_named_as_the_package(tmp_path: Path) -> None:
    """--out mydir: a note names the package and how package:// URIs resolve; --out
    named as the package: no note."""
    other = armsynth("design", ARC, "--out", str(tmp_path / "mydir"), "--time-limit", "30")
    named = armsynth("design", ARC, "--out", str(tmp_path / "arc_1dof_arm"), "--time-limit", "30")
    assert (other.returncode, named.returncode) == (0, 0)
    assert "note: the package is named 'arc_1dof_arm', its folder 'mydir'" in other.stderr
    assert "note:" not in named.stderr


def test_armsynth_design_exits_2_on_a_bad_epsilon() -> None:
    """A negative epsilon is a bad input, said plainly."""
    result = armsynth("design", str(WELD), "--epsilon", "-1")
    assert result.returncode == 2 and "epsilon" in result.stderr


def test_armsynth_design_exits_1_when_no_design_is_found(tmp_path: Path) -> None:
    """A frame 10 m away: exit 1, and the frame is named."""
    task = json.loads((ROOT / "examples" / "arc-1dof.json").read_text())
    task["trajectories"][0]["frames"][4] = {"xyz": [10.0, 0.0, 0.3]}
    path = tmp_path / "far.json"
    path.write_text(json.dumps(task))
    result = armsynth("design", str(path), "--out", str(tmp_path / "far"), "--time-limit", "20")
    assert result.returncode == 1
    assert "frames 4 of 'boss-weld' are beyond the reach" in result.stdout
    assert re.search(r"search ended after \d+\.\d s: no design found\n$", result.stderr)
