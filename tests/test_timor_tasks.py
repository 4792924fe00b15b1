"""Timor's tasks as armsynth tasks: tasks written in Timor's format, loaded by
timor-python itself (checked by its task schema), converted; the goal poses are Timor's
own, and the tolerances and the base region accept what Timor's accept."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from core.interop.timor_tasks import TimorTaskUnsupported, convert_task
from core.model.stl import box_triangles, write_stl
from core.model.task import parse_task
from core.model.transforms import orientation_error_rad, pose_matrix
from tests.helpers import armsynth
from tests.oracles.timor_runner import run_timor

pytestmark = pytest.mark.slow  # timor-python runs in a process of its own

EYE = np.eye(4).tolist()


def _at(x: float, y: float, z: float, yaw: float = 0.0) -> list[list[float]]:
    c, s = math.cos(yaw), math.sin(yaw)
    return [[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, z], [0.0, 0.0, 0.0, 1.0]]


def _tolerated(
    nominal: list[list[float]], *tolerances: tuple[str, float, float], **more: Any
) -> dict[str, Any]:
    return {
        "nominal": nominal,
        "toleranceProjection": [t[0] for t in tolerances],
        "tolerance": [[t[1], t[2]] for t in tolerances],
        **more,
    }


PICK_PLACE: dict[str, Any] = {
    "header": {
        "ID": "pick_place_cell",
        "taskName": "pick, hold, place, back",
        "gravity": [0, 0, -9.81],
    },
    "frames": {"table": {"transformation": _at(0.5, 0.0, 0.2, 0.3), "parent": "world"}},
    "obstacles": [
        {
            "ID": "table",
            "name": "table",
            "collision": {
                "type": "box",
                "parameters": {"x": 0.6, "y": 0.8, "z": 0.05},
                "pose": _at(0.5, 0.0, 0.15),
            },
        },
        {
            "ID": "fixture",
            "collision": [
                {
                    "type": "mesh",
                    "parameters": {"file": "assets/fixture.stl", "scale": [1.0, 1.0, 1.0]},
                    "pose": _at(0.4, 0.3, 0.2),
                },
                {"type": "sphere", "parameters": {"r": 0.05}, "pose": _at(0.4, -0.3, 0.25)},
            ],
        },
    ],
    "goals": [
        {
            "ID": "pick",
            "type": "at",
            "goalPose": _tolerated(
                _at(0.05, 0.1, 0.1, 1.0),
                ("r_sph", 0.0, 0.01),
                ("Theta_R", 0.0, 0.1),
                nominalParent="table",
            ),
        },
        {"ID": "hold", "type": "pause", "duration": 1.5},
        {
            "ID": "place",
            "type": "reach",
            "goalPose": _tolerated(_at(0.3, -0.35, 0.35), ("r_sph", 0.0, 0.02)),
        },
        {"ID": "back", "type": "returnTo", "returnToGoal": "pick"},
    ],
    "constraints": [
        {"type": "allGoalsFulfilledInOrder", "order": ["pick", "hold", "place", "back"]},
        {"type": "joint", "parts": ["q", "dq", "tau"]},
        {"type": "collisionFree"},
        {
            "type": "basePlacement",
            "pose": _tolerated(_at(0.0, 0.0, 0.0), ("x", -0.1, 0.2), ("y", -0.1, 0.1)),
        },
    ],
}

SEAM: dict[str, Any] = {
    "header": {"ID": "seam_with_force"},
    "obstacles": [],
    "goals": [
        {
            "ID": "seam",
            "type": "follow",
            "trajectory": {
                "t": [2.0, 3.0, 4.5],
                "pose": [
                    _tolerated(_at(0.4, y, 0.3), ("r_sph", 0.0, 0.003), ("Theta_R", 0.0, 0.05))
                    for y in (-0.1, 0.0, 0.1)
                ],
            },
            "externalForce": [0.0, 0.0, -20.0],
        }
    ],
}


def _write(root: Path, task: dict[str, Any]) -> Path:
    path = root / f"{task['header']['ID']}.json"
    path.write_text(json.dumps(task), encoding="utf-8")
    (root / "assets").mkdir(exist_ok=True)
    (root / "assets" / "fixture.stl").write_bytes(write_stl(box_triangles((0.1, 0.1, 0.2))))
    return path


def test_a_pick_and_place_task_becomes_a_cycle_in_order(tmp_path: Path) -> None:
    """Goals in the order constraint's order, the pause the pick's dwell, the return a
    reach goal at the pick's pose; the tightest tolerance; the base region centred on
    the middle of its x range; the table, the fixture's mesh and its sphere."""
    converted = convert_task(_write(tmp_path, PICK_PLACE), "gripper")
    task = converted.task
    assert [t["name"] for t in task["trajectories"]] == ["pick", "place", "back"]
    assert [t.get("dwell_s") for t in task["trajectories"]] == [1.5, None, None]
    assert task["trajectories"][2]["frames"] == task["trajectories"][0]["frames"]
    assert (task["order"], task["tolerance"]) == (
        "as_listed",
        {"position": 0.01, "orientation": 0.1},
    )
    assert task["base"]["xyz"] == pytest.approx([0.05, 0.0, 0.0])
    assert task["base"]["region"] == {"size_m": pytest.approx([0.3, 0.2, 0.0])}
    shapes = [
        (o["name"], next(k for k in ("box", "mesh", "sphere") if k in o)) for o in task["obstacles"]
    ]
    assert shapes == [("table", "box"), ("fixture-1", "mesh"), ("fixture-2", "sphere")]
    assert parse_task(task).name == "pick_place_cell"
    assert converted.notes[0].startswith("goal 'back' returns to the pose of 'pick'")


def _nudged(
    target: np.ndarray, rng: np.random.Generator, reach_m: float, turn_rad: float
) -> np.ndarray:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = rng.uniform(0, turn_rad)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    turn = np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k
    out = target.copy()
    out[:3, :3] = turn @ target[:3, :3]
    step = rng.normal(size=3)
    out[:3, 3] += step / np.linalg.norm(step) * rng.uniform(0, reach_m)
    return out


BASE_GRID = [(x, y) for x in np.linspace(-0.2, 0.3, 11) for y in np.linspace(-0.2, 0.2, 9)]
HAIR = 1e-9  # the base probes sit this far off the grid, off the region's edges


@pytest.fixture(scope="module")
def read_by_timor(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """Both tasks written, converted, and read by Timor once: with 200 poses about the
    pick goal (half beyond its tolerance) and base positions on a grid over and around
    the base region, each asked of Timor's tolerances."""
    root = tmp_path_factory.mktemp("timor-tasks")
    files = [_write(root, PICK_PLACE), _write(root, SEAM)]
    ours = [parse_task(convert_task(f, "gripper").task) for f in files]
    target = pose_matrix(ours[0].trajectories[0].frames[0].to_pose())
    rng = np.random.default_rng(3)
    probes = [_nudged(target, rng, 0.02, 0.2) for _ in range(200)]
    base_probes = [_at(x + HAIR, y + HAIR, 0.0) for x, y in BASE_GRID]
    asked = [
        {
            "file": str(files[0]),
            "probes": {"pick": [p.tolist() for p in probes]},
            "base_probes": base_probes,
        },
        {"file": str(files[1])},
    ]
    theirs = run_timor({"do": "tasks", "tasks": asked})
    return {"ours": ours, "theirs": theirs, "target": target, "probes": probes}


def test_timor_reads_the_tasks_and_the_poses_are_its_own(read_by_timor: dict[str, Any]) -> None:
    """Timor loads both tasks (its schema passes them); each goal's pose in the world
    (through the frame tree) is the converted trajectory's frame, to 1e-12."""
    ours, theirs = read_by_timor["ours"], read_by_timor["theirs"]
    pick = next(g for g in theirs[0]["goals"] if g["ID"] == "pick")
    seam = theirs[1]["goals"][0]
    ours_pick = pose_matrix(ours[0].trajectories[0].frames[0].to_pose())
    ours_seam = [pose_matrix(f.to_pose()) for f in ours[1].trajectories[0].frames]
    assert np.abs(ours_pick - np.array(pick["nominal"])).max() < 1e-12
    assert (
        max(np.abs(a - np.array(b)).max() for a, b in zip(ours_seam, seam["poses"], strict=True))
        < 1e-12
    )
    assert (theirs[0]["obstacle_geometries"], len(ours[0].obstacles)) == (3, 3)


def test_the_tolerance_accepts_what_timors_accepts(read_by_timor: dict[str, Any]) -> None:
    """Each of the 200 poses about the pick goal meets the converted tolerance (position
    distance, rotation angle) exactly when it meets Timor's r_sph and Theta_R."""
    task, target = read_by_timor["ours"][0], read_by_timor["target"]
    pick = next(g for g in read_by_timor["theirs"][0]["goals"] if g["ID"] == "pick")
    ours = [
        bool(np.linalg.norm(p[:3, 3] - target[:3, 3]) <= task.tolerance.position
             and orientation_error_rad(p[:3, :3], target, None) <= task.tolerance.orientation)
        for p in read_by_timor["probes"]
    ]  # fmt: skip
    assert ours == pick["valid"]
    assert 40 < sum(ours) < 160


def test_the_base_region_holds_what_timors_base_tolerance_holds(
    read_by_timor: dict[str, Any],
) -> None:
    """Base positions on a grid over and around the region: inside the converted region
    (centre ± half its size) exactly where Timor's x and y tolerances hold."""
    base = read_by_timor["ours"][0].base
    assert base.region is not None
    half = np.array(base.region.size_m) / 2
    centre = np.array(base.xyz)
    ours = [
        bool(np.all(np.abs(np.array([x + HAIR, y + HAIR, 0.0]) - centre) <= half + 1e-12))
        for x, y in BASE_GRID
    ]
    assert ours == read_by_timor["theirs"][0]["base"]["valid"]
    assert 0 < sum(ours) < len(ours)


def test_what_armsynth_cannot_express_is_refused_by_name(tmp_path: Path) -> None:
    """A box tolerance on a goal, a return to the start, another gravity and an
    end-effector constraint: each named by its field."""
    task = json.loads(json.dumps(PICK_PLACE))
    task["header"]["gravity"] = [0, 0, -1.62]
    task["goals"][2]["goalPose"]["toleranceProjection"] = ["x", "r_sph"]
    task["goals"][2]["goalPose"]["tolerance"] = [[-0.01, 0.01], [0, 0.02]]
    task["goals"][3].pop("returnToGoal")
    task["constraints"].append({"type": "endEffector", "pose": _tolerated(EYE, ("r_sph", 0, 0.1))})
    with pytest.raises(TimorTaskUnsupported) as refused:
        convert_task(_write(tmp_path, task), "gripper")
    assert [p.field for p in refused.value.problems] == [
        "header.gravity",
        "constraints.4.type",
        "goals.2.goalPose.toleranceProjection.0",
        "goals.3.returnToGoal",
    ]


def test_a_follow_goal_is_a_timed_trajectory_with_its_force(tmp_path: Path) -> None:
    task = convert_task(_write(tmp_path, SEAM), "welding-torch").task
    (seam,) = task["trajectories"]
    assert ([f["t"] for f in seam["frames"]], seam["wrench"]) == (
        [0.0, 1.0, 2.5],
        {"force_n": [0.0, 0.0, -20.0], "torque_nm": [0.0, 0.0, 0.0], "frame": "world"},
    )
    assert task["tolerance"] == {"position": 0.003, "orientation": 0.05}


def test_the_command_prints_the_task_and_its_notes(tmp_path: Path) -> None:
    """`armsynth task import-timor`: the task on standard output, the notes on error."""
    done = armsynth(
        "task", "import-timor", str(_write(tmp_path, PICK_PLACE)), "--end-effector", "gripper"
    )
    assert (done.returncode, parse_task(json.loads(done.stdout)).end_effector) == (0, "gripper")
    assert done.stderr.splitlines()[0].startswith("note: goal 'back' returns to the pose of 'pick'")
