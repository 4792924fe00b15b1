"""The evaluator's verdicts on trajectories made by forward kinematics of known designs."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from core.evaluation.solve import EvaluatorOptions, evaluate
from core.kinematics.prepared import prepare
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.reasons import ReasonCode
from core.model.task import parse_task
from core.model.transforms import Pose, quat_to_matrix, rot_x
from tests.helpers import KITS, fk_frames, kit, smooth_motion, task_json

SWING = (np.array([0.0, 0.5, 1.0]), np.array([0.8, 0.3, -0.4]))


def _evaluate(
    design: Design, catalog: Catalog, task: dict[str, Any], options: EvaluatorOptions | None = None
) -> Any:
    return evaluate(design, prepare(parse_task(task), catalog), options)


def _swing_frames(hebi: Catalog, frames: int = 20) -> list[dict[str, Any]]:
    return fk_frames(kit("A-2085-03", hebi), hebi, smooth_motion(*SWING, frames))


@pytest.mark.parametrize("kit_name", KITS)
def test_a_kit_can_follow_its_own_motion(kit_name: str, hebi: Catalog) -> None:
    """A trajectory made by FK of a smooth motion of a kit is followed at every frame by
    that kit; the only complaint allowed is A-2085-06's X5-1 wrist (joint_4) carrying
    HEBI's 0.246 kg gripper above its 1 N·m continuous rating."""
    design = kit(kit_name, hebi)
    rng = np.random.default_rng(3)
    n = design.dof(hebi)
    qs = smooth_motion(rng.uniform(-1, 1, n), rng.uniform(-0.5, 0.5, n), 20)
    ev = _evaluate(design, hebi, task_json("gripper", fk_frames(design, hebi, qs)))
    expected = [(ReasonCode.OVER_TORQUE, 4)] if kit_name == "A-2085-06" else []
    assert [(r.code, r.joint) for r in ev.reasons] == expected
    assert ev.frames_reached == ev.frames_total == 20


def test_a_frame_out_of_reach_is_reported_by_its_index(hebi: Catalog) -> None:
    """Frame 5 moved 2 m out is the one frame reported unreachable."""
    frames = _swing_frames(hebi)
    frames[5] = {"xyz": [2.5, 0.0, 0.3], "quat_xyzw": frames[5]["quat_xyzw"]}
    ev = _evaluate(kit("A-2085-03", hebi), hebi, task_json("gripper", frames))
    assert [(r.code, r.trajectory, r.frames) for r in ev.reasons] == [
        (ReasonCode.UNREACHABLE, "path", (5,))
    ]


def test_a_box_in_the_arms_path_is_reported_by_name(hebi: Catalog) -> None:
    """A box around the tool's position at frame 10 is a collision with 'post' there."""
    frames = _swing_frames(hebi)
    obstacle = {
        "name": "post",
        "box": {"size": [0.04, 0.04, 0.04]},
        "pose": {"xyz": frames[10]["xyz"]},
    }
    ev = _evaluate(kit("A-2085-03", hebi), hebi, task_json("gripper", frames, obstacles=[obstacle]))
    assert [(r.code, r.obstacle) for r in ev.reasons] == [(ReasonCode.COLLISION, "post")]
    assert 10 in ev.reasons[0].frames


def test_clearance_to_each_obstacle_is_reported(hebi: Catalog) -> None:
    """A floor 5 cm below the base reports a positive clearance for each frame."""
    floor = {"name": "floor", "box": {"size": [2, 2, 0.02]}, "pose": {"xyz": [0, 0, -0.06]}}
    ev = _evaluate(
        kit("A-2085-03", hebi), hebi, task_json("gripper", _swing_frames(hebi), obstacles=[floor])
    )
    assert ev.ok
    clearances = [dict(f.clearance_m)["floor"] for f in ev.trajectories[0].frames]
    assert len(clearances) == 20 and min(clearances) > 0.0


def test_a_payload_too_heavy_for_the_shoulder_is_reported_against_it(hebi: Catalog) -> None:
    """With the forearm hanging down, 3 kg overloads joint_2 (X5-9, 9 N·m) and no other."""
    design = kit("A-2085-03", hebi)
    qs = smooth_motion(np.array([0.0, 0.0, math.pi / 2]), np.array([0.6, 0.0, 0.0]), 12)
    ev = _evaluate(
        design, hebi, task_json("gripper", fk_frames(design, hebi, qs), payload={"mass": 3.0})
    )
    assert [(r.code, r.joint) for r in ev.reasons] == [(ReasonCode.OVER_TORQUE, 2)]
    assert ev.loads[1].max_torque_nm > ev.loads[1].continuous_torque_nm == 9.0


def test_the_same_task_without_payload_passes_the_torque_check(hebi: Catalog) -> None:
    """The hanging-forearm motion with no payload is within every rating."""
    design = kit("A-2085-03", hebi)
    qs = smooth_motion(np.array([0.0, 0.0, math.pi / 2]), np.array([0.6, 0.0, 0.0]), 12)
    ev = _evaluate(design, hebi, task_json("gripper", fk_frames(design, hebi, qs)))
    assert ev.ok and all(load.ok for load in ev.loads)


def test_a_too_fast_timed_trajectory_is_reported_against_the_slow_joint(hebi: Catalog) -> None:
    """Swinging joint_2 (X5-9, 1.466 rad/s) by 0.8 rad in 1 s is over its speed, alone."""
    design = kit("A-2085-03", hebi)
    qs = smooth_motion(np.array([0.0, 0.3, 1.0]), np.array([0.0, 0.8, 0.0]), 21)
    times = [k / 20 for k in range(21)]
    ev = _evaluate(design, hebi, task_json("gripper", fk_frames(design, hebi, qs, times=times)))
    assert [(r.code, r.joint) for r in ev.reasons] == [(ReasonCode.OVER_SPEED, 2)]


def test_coarse_frames_are_reported_as_a_joint_discontinuity(hebi: Catalog) -> None:
    """Frames 1 rad apart in joint space exceed the 0.5 rad step limit."""
    design = kit("A-2085-03", hebi)
    qs = [np.array([0.0, 0.3, 1.0]) + k * np.array([1.0, 0.0, 0.0]) for k in range(3)]
    ev = _evaluate(design, hebi, task_json("gripper", fk_frames(design, hebi, qs)))
    assert [(r.code, r.frames) for r in ev.reasons] == [(ReasonCode.DISCONTINUITY, (1, 2))]


def _spun(frames: list[dict[str, Any]], seed: int) -> list[dict[str, Any]]:
    """Frames turned about their own x axis by random angles."""
    rng = np.random.default_rng(seed)
    out = []
    for f in frames:
        r = quat_to_matrix(tuple(f["quat_xyzw"])) @ rot_x(rng.uniform(-math.pi, math.pi))
        out.append(
            {
                "xyz": f["xyz"],
                "quat_xyzw": list(
                    Pose.from_matrix(
                        np.block([[r, np.zeros((3, 1))], [np.zeros((1, 3)), np.ones((1, 1))]])
                    ).quat_xyzw
                ),
            }
        )
    return out


def test_a_free_tool_axis_ignores_rotation_about_it(hebi: Catalog) -> None:
    """Frames spun about tool x are doable with free_axis x, not with full orientation.

    (Spinning about tool z would not do: the kit's last joint turns about it.)
    """
    frames = _spun(_swing_frames(hebi), seed=1)
    design = kit("A-2085-03", hebi)
    free = _evaluate(
        design,
        hebi,
        task_json(
            "gripper", frames, tolerance={"position": 0.002, "orientation": 0.035, "free_axis": "x"}
        ),
    )
    full = _evaluate(design, hebi, task_json("gripper", frames))
    assert free.ok
    assert [r.code for r in full.reasons] == [ReasonCode.UNREACHABLE]


def test_the_evaluation_is_deterministic(hebi: Catalog) -> None:
    """Evaluating twice gives the same joint values, to the bit."""
    task = task_json("gripper", _swing_frames(hebi))
    a = _evaluate(kit("A-2085-04", hebi), hebi, task)
    b = _evaluate(kit("A-2085-04", hebi), hebi, task)
    assert [f.q_rad for f in a.trajectories[0].frames] == [
        f.q_rad for f in b.trajectories[0].frames
    ]


def test_a_partial_design_is_scored_with_a_virtual_end_effector(hebi: Catalog) -> None:
    """Without an end effector the verdict is 'incomplete', yet every frame is solved."""
    design = kit("A-2085-03", hebi)
    partial = Design(design.chain[:-1])
    ev = _evaluate(partial, hebi, task_json("gripper", _swing_frames(hebi)))
    assert [r.code for r in ev.reasons] == [ReasonCode.INCOMPLETE]
    assert ev.frames_reached == 20


def test_a_design_with_another_end_effector_fails_the_task(hebi: Catalog) -> None:
    """The task names the end effector; a design ending in another one is refused."""
    ev = _evaluate(
        kit("A-2085-03", hebi, end_effector="flange"),
        hebi,
        task_json("gripper", _swing_frames(hebi)),
    )
    assert ReasonCode.WRONG_END_EFFECTOR in [r.code for r in ev.reasons]


def test_branches_in_contact_at_the_first_frame_are_not_followed_when_one_passes() -> None:
    """Kit A-2085-06 on the bench's 20-frame motion: of its three first-frame solutions
    the first two self-collide; only the clean one is followed, and it passes."""
    from bench.evaluator import _task
    from bench.make_tasks import kit_design

    design = kit_design("A-2085-06")
    ev = evaluate(design, _task(design), EvaluatorOptions())
    assert ev.ok and ev.stats["branches_followed"] == 1
