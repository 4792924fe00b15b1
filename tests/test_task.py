"""Task and design validation: each bad input names its field."""

from __future__ import annotations

import base64
import math
from typing import Any

import numpy as np
import pytest

from core.errors import IncompatibleConnection, InvalidDesign, InvalidTask, UnknownPart
from core.kinematics.prepared import prepare
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.stl import box_triangles, write_stl
from core.model.targets import Targets, resolve_task, sampled_frames
from core.model.task import parse_task, task_json_schema

FRAME = {"xyz": [0.4, 0.0, 0.3], "quat_xyzw": [1.0, 0.0, 0.0, 0.0]}


def _task(**changes: Any) -> dict[str, Any]:
    task: dict[str, Any] = {
        "end_effector": "gripper",
        "trajectories": [{"name": "a", "frames": [FRAME, FRAME]}],
    }
    task.update(changes)
    return task


def _fields(task: dict[str, Any]) -> list[str]:
    with pytest.raises(InvalidTask) as info:
        parse_task(task)
    return [p.field for p in info.value.problems]


def test_a_non_unit_quaternion_names_its_frame() -> None:
    """quat_xyzw of norm 2 is refused at trajectories.0.frames.1."""
    bad = {"xyz": [0, 0, 0], "quat_xyzw": [2.0, 0, 0, 0]}
    assert _fields(_task(trajectories=[{"frames": [FRAME, bad]}])) == ["trajectories.0.frames.1"]


def test_nan_in_a_position_names_the_coordinate() -> None:
    """A NaN coordinate is refused at its index."""
    bad = {"xyz": [0, math.nan, 0]}
    assert _fields(_task(trajectories=[{"frames": [bad]}])) == ["trajectories.0.frames.0.xyz.1"]


def test_an_empty_trajectory_is_refused() -> None:
    """A trajectory with no frames names its frames field."""
    assert _fields(_task(trajectories=[{"frames": []}])) == ["trajectories.0.frames"]


def test_no_trajectory_is_refused() -> None:
    """A task needs at least one trajectory."""
    assert _fields(_task(trajectories=[])) == ["trajectories"]


def test_decreasing_times_are_refused() -> None:
    """t must increase along a trajectory."""
    frames = [{**FRAME, "t": 1.0}, {**FRAME, "t": 0.5}]
    with pytest.raises(InvalidTask) as info:
        parse_task(_task(trajectories=[{"frames": frames}]))
    assert [p.field for p in info.value.problems] == ["trajectories.0"]
    assert "t must increase" in info.value.problems[0].problem


def test_rpy_and_quaternion_together_are_refused() -> None:
    """A pose gives at most one rotation."""
    bad = {"xyz": [0, 0, 0], "rpy": [0, 0, 0], "quat_xyzw": [0, 0, 0, 1]}
    assert _fields(_task(base=bad)) == ["base"]


def test_an_unknown_field_is_refused() -> None:
    """A misspelt field is an error, not silently ignored."""
    assert _fields(_task(tolerances={"position": 0.01})) == ["tolerances"]


def test_an_obstacle_with_two_shapes_is_refused() -> None:
    """An obstacle has exactly one shape."""
    o = {"name": "x", "box": {"size": [1, 1, 1]}, "sphere": {"radius": 1}}
    assert _fields(_task(obstacles=[o])) == ["obstacles.0"]


def test_a_mesh_that_is_not_stl_is_refused() -> None:
    """stl_base64 must decode to an STL mesh."""
    o = {"name": "m", "mesh": {"stl_base64": base64.b64encode(b"hello").decode()}}
    assert _fields(_task(obstacles=[o])) == ["obstacles.0.mesh.stl_base64"]


def test_a_mesh_obstacle_is_accepted() -> None:
    """A binary STL box as base64 becomes a mesh obstacle."""
    stl = base64.b64encode(write_stl(box_triangles((0.1, 0.2, 0.3)))).decode()
    task = parse_task(_task(obstacles=[{"name": "m", "mesh": {"stl_base64": stl}}]))
    assert task.obstacles[0].mesh is not None
    assert task.obstacles[0].mesh.triangles().shape == (12, 3, 3)


def test_an_end_effector_not_in_the_catalog_names_the_field(hebi: Catalog) -> None:
    """end_effector must be one of the catalog's end effectors."""
    with pytest.raises(InvalidTask) as info:
        prepare(parse_task(_task(end_effector="X5-4")), hebi)
    assert [p.field for p in info.value.problems] == ["end_effector"]


def test_resampling_gives_the_asked_number_of_frames_and_keeps_the_ends() -> None:
    """samples=7 between two frames: 7 frames, the first and last as given."""
    a = {"xyz": [0.0, 0.0, 0.0], "quat_xyzw": [0, 0, 0, 1]}
    b = {"xyz": [0.6, 0.0, 0.0], "quat_xyzw": [0, 0, math.sin(0.5), math.cos(0.5)]}
    (targets,) = resolve_task(parse_task(_task(trajectories=[{"samples": 7, "frames": [a, b]}])))
    assert len(targets) == 7
    assert targets.tool_in_world[3][:3, 3].tolist() == pytest.approx([0.3, 0.0, 0.0])
    assert math.atan2(targets.tool_in_world[3][1, 0], targets.tool_in_world[3][0, 0]) == (
        pytest.approx(0.5)
    )
    assert targets.tool_in_world[-1][:3, 3].tolist() == pytest.approx([0.6, 0.0, 0.0])


def test_the_json_schema_describes_every_top_level_field() -> None:
    """The published schema lists the task's fields and requires the essentials."""
    schema = task_json_schema()
    assert set(schema["properties"]) == {
        "name",
        "base",
        "end_effector",
        "trajectories",
        "tolerance",
        "obstacles",
        "payload",
        "objective",
        "cycle_time_s",
        "clearance_m",
        "order",
        "home",
    }
    assert set(schema["required"]) == {"end_effector", "trajectories"}


def test_an_unknown_part_names_its_position(hebi: Catalog) -> None:
    """A design naming a part the catalog lacks is refused at parts.2.part."""
    with pytest.raises(UnknownPart) as info:
        Design.from_json({"parts": ["base-plate", "X5-4", "X9-99"]}, hebi)
    assert [p.field for p in info.value.problems] == ["parts.2.part"]


def test_an_incompatible_connection_names_the_child(hebi: Catalog) -> None:
    """An actuator straight onto an actuator is refused at parts.2."""
    with pytest.raises(IncompatibleConnection) as info:
        Design.from_json({"parts": ["base-plate", "X5-4", "X5-9"]}, hebi)
    assert [p.field for p in info.value.problems] == ["parts.2"]


def test_a_design_must_start_with_a_base(hebi: Catalog) -> None:
    """The first part must be a base."""
    with pytest.raises(InvalidDesign) as info:
        Design.from_json({"parts": ["X5-4"]}, hebi)
    assert [p.field for p in info.value.problems] == ["parts.0.part"]


def test_a_mount_orientation_must_be_one_the_interface_allows(tiny: Catalog) -> None:
    """The tiny elbow mounts at 0 or 90 deg; 45 is refused, 90 accepted."""
    with pytest.raises(IncompatibleConnection):
        Design.from_json({"parts": ["tbase", "J1", {"part": "elbow", "orientation_deg": 45}]}, tiny)
    design = Design.from_json(
        {"parts": ["tbase", "J1", {"part": "elbow", "orientation_deg": 90}]}, tiny
    )
    assert design.one_line(tiny) == "tbase > J1 > elbow@90"


def test_a_design_round_trips_through_json(hebi: Catalog) -> None:
    """Design.from_json(design.to_json()) is the same, hashable value."""
    design = Design.from_json(
        {"parts": ["base-plate", "X5-4", "link-325-180", "X5-1", "flange"]}, hebi
    )
    again = Design.from_json(design.to_json(), hebi)
    assert again == design and hash(again) == hash(design)


@pytest.mark.parametrize(
    ("trajectory", "problem"),
    [
        (
            {"frames": [{**FRAME, "t": 0.0}, {**FRAME, "t": 1.0}], "duration_s": 2.0},
            "frames with t are timed already",
        ),
        ({"frames": [FRAME, FRAME], "duration_s": 2.0, "max_tcp_speed_m_s": 0.1}, "not both"),
        (
            {"frames": [FRAME, FRAME], "max_tcp_acceleration_m_s2": 1.0},
            "max_tcp_acceleration_m_s2 goes with max_tcp_speed_m_s",
        ),
    ],
)
def test_conflicting_timings_are_refused(trajectory: dict[str, Any], problem: str) -> None:
    """Two ways of timing one trajectory, or an acceleration without a speed: refused at
    the trajectory, saying which."""
    with pytest.raises(InvalidTask) as info:
        parse_task(_task(trajectories=[trajectory]))
    assert [p.field for p in info.value.problems] == ["trajectories.0"]
    assert problem in info.value.problems[0].problem


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"cycle_time_s": 0}, "cycle_time_s"),
        ({"cycle_time_s": "5"}, "cycle_time_s"),
        (
            {"trajectories": [{"frames": [FRAME, FRAME], "duration_s": -1}]},
            "trajectories.0.duration_s",
        ),
        (
            {"trajectories": [{"frames": [FRAME, FRAME], "max_tcp_speed_m_s": math.inf}]},
            "trajectories.0.max_tcp_speed_m_s",
        ),
    ],
)
def test_bad_timing_numbers_name_their_field(changes: dict[str, Any], field: str) -> None:
    """A zero, negative, infinite or string time or speed is refused at its field."""
    assert _fields(_task(**changes)) == [field]


def test_committed_examples_are_what_the_generator_writes() -> None:
    """examples/*.json equal examples/generate.py's output."""
    from examples.generate import render

    for path, text in render().items():
        assert path.read_text(encoding="utf-8") == text, path.name


def test_a_short_path_is_sampled_every_stride_th_frame_and_at_its_end() -> None:
    """25 frames, stride 4, a cap of 24: frames 0, 4, … 24 (the cap does not apply)."""
    targets = Targets("t", np.tile(np.eye(4), (25, 1, 1)), None)
    assert sampled_frames(targets, 4, 24) == [0, 4, 8, 12, 16, 20, 24]


def test_a_long_path_is_sampled_at_its_binding_frames_and_evenly() -> None:
    """A 900-frame line away from the base: about 24 frames in order, the first and last
    (the nearest and farthest) among them, spread along the whole line."""
    tool = np.tile(np.eye(4), (900, 1, 1))
    tool[:, 0, 3] = np.linspace(0.2, 0.8, 900)
    frames = sampled_frames(Targets("t", tool, None), 4, 24, np.zeros(3))
    assert frames == sorted(set(frames)) and 20 <= len(frames) <= 26
    assert (frames[0], frames[-1]) == (0, 899) and max(np.diff(frames)) <= 900 / 20
