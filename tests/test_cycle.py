"""The whole cycle: reach goals, order, dwell, home, process loads and the transitions
planned between trajectories (real OMPL, toppra and MuJoCo)."""

from __future__ import annotations

import csv
import dataclasses
import itertools
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import coal
import numpy as np
import pinocchio as pin
import pytest
from fastapi.testclient import TestClient

from core.budget import Budget, OutOfBudget, StopCause
from core.evaluation.cycle import Stop, plan_cycle
from core.evaluation.result import Evaluation
from core.evaluation.solve import EvaluatorOptions, evaluate
from core.export.package import write_package
from core.kinematics.arm import ArmContext, build_arm, tcp_pose
from core.kinematics.prepared import PreparedTask, prepare
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.reasons import ReasonCode
from core.model.task import Task, parse_task
from core.motion.planning import PathChecker, PlanningOptions, plan_transition
from core.search import SearchOptions, search
from service.app import create_app
from service.settings import Settings
from tests.helpers import ROOT, example_task, fk_frames, kit
from tests.oracles.hebi_runner import hebi_python

# the 4-joint kit, its tool swept from one side to the other by joint 1
QA = np.array([-1.2, 0.9, 1.6, 0.0])
QB = np.array([1.2, 0.9, 1.6, 0.0])
ONE_JOINT = ("tbase", "J1", "rod-200", "tip")  # joint limits ±2.8 rad: no way round
# a wall where its rod points at q = 0: nothing joins q < 0 to q > 0
ONE_JOINT_WALL = {
    "name": "wall",
    "box": {"size": [0.05, 0.02, 0.3]},
    "pose": {"xyz": [0.15, 0, 0.05]},
}


def _arm(design: Design, catalog: Catalog) -> Any:
    return build_arm(list(zip(design.parts(catalog), design.chain, strict=True)), ArmContext())


def _goal(frame: dict[str, Any], name: str, **extra: Any) -> dict[str, Any]:
    return {"name": name, "frames": [frame], **extra}


def _wall_task(hebi: Catalog, **extra: Any) -> tuple[Design, Task]:
    """Two reach goals of the 4-joint kit; a post where its tool passes halfway."""
    design = kit("A-2085-04", hebi)
    fa, fb = fk_frames(design, hebi, [QA, QB])
    middle = tcp_pose(_arm(design, hebi), (QA + QB) / 2)[:3, 3]
    post = {
        "name": "post",
        "box": {"size": [0.05, 0.05, 0.25]},
        "pose": {"xyz": [float(middle[0]), float(middle[1]), float(middle[2]) - 0.05]},
    }
    task = {
        "name": "wall",
        "end_effector": design.chain[-1].part_id,
        "trajectories": [_goal(fa, "a"), _goal(fb, "b")],
        "obstacles": [post],
        **extra,
    }
    return design, parse_task(task)


def _motion_rows(path: Path) -> tuple[list[str], np.ndarray, np.ndarray]:
    """motion.csv: each row's segment name, its t and its joint values."""
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    n = sum(1 for key in rows[0] if key.startswith("joint_"))
    q = np.array([[float(r[f"joint_{k + 1}"]) for k in range(n)] for r in rows])
    return [r["trajectory"] for r in rows], np.array([float(r["t"]) for r in rows]), q


class _UrdfReplay:
    """An independent contact check: the package's URDF loaded by Pinocchio with its
    collision geometry, against the task's box obstacles in coal, configuration by
    configuration (no code of the evaluator's)."""

    def __init__(self, package: Path, task: Task) -> None:
        urdf = next((package / "urdf").glob("*.urdf"))
        self.model = pin.buildModelFromUrdf(str(urdf))
        self.geometry = pin.buildGeomFromUrdf(
            self.model, str(urdf), pin.COLLISION, package_dirs=[str(package.parent)]
        )
        self.data = self.model.createData()
        self.geometry_data = self.geometry.createData()
        self.boxes = []
        for obstacle in task.obstacles:
            assert obstacle.box is not None
            shape = coal.Box(*obstacle.box.size)
            place = coal.Transform3s(np.eye(3), np.array(obstacle.pose.xyz))
            self.boxes.append((shape, place))

    def hits(self, q: np.ndarray) -> bool:
        pin.updateGeometryPlacements(
            self.model, self.data, self.geometry, self.geometry_data, np.asarray(q)
        )
        for k, placement in enumerate(self.geometry_data.oMg):
            geometry = self.geometry.geometryObjects[k].geometry
            mine = coal.Transform3s(placement.rotation, placement.translation)
            for shape, place in self.boxes:
                result = coal.CollisionResult()
                if coal.collide(geometry, mine, shape, place, coal.CollisionRequest(), result):
                    return True
        return False

    def tcp(self, q: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q))
        return np.array(self.data.oMf[self.model.getFrameId("tcp")].translation)


def _dense(replay: _UrdfReplay, q: np.ndarray) -> list[np.ndarray]:
    """The joint path through ``q`` (rows) with at most 0.05 rad of any joint and 1 cm of
    tool travel between two configurations."""
    out = [q[0]]
    for a, b in itertools.pairwise(q):
        n = max(1, math.ceil(float(np.abs(b - a).max()) / 0.05))
        travel = float(np.linalg.norm(replay.tcp(b) - replay.tcp(a)))
        n = max(n, math.ceil(travel / 0.01))
        out.extend(a + (b - a) * (k / n) for k in range(1, n + 1))
    return out


@pytest.fixture(scope="module")
def wall_package(hebi: Catalog, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Task]:
    design, task = _wall_task(hebi)
    evaluation = evaluate(design, prepare(task, hebi))
    assert evaluation.ok, [r.message for r in evaluation.reasons]
    root = tmp_path_factory.mktemp("wall") / "wall"
    return write_package(root, design, hebi, task, evaluation), task


def test_the_straight_joint_path_between_the_goals_passes_through_the_post(
    wall_package: tuple[Path, Task],
) -> None:
    """(What the planner is needed for.) The straight joint path from a to b hits the
    post, by the independent check."""
    package, task = wall_package
    replay = _UrdfReplay(package, task)
    assert any(replay.hits(q) for q in _dense(replay, np.stack([QA, QB])))


def test_a_planned_transition_in_motion_csv_is_clear_of_the_post_when_replayed_densely(
    wall_package: tuple[Path, Task],
) -> None:
    """motion.csv's transition a->b, replayed at ≤ 0.05 rad and ≤ 1 cm steps on the
    package's URDF, never touches the post."""
    package, task = wall_package
    names, _, q = _motion_rows(package / "motion.csv")
    moving = q[[n == "transition:a->b" for n in names]]
    replay = _UrdfReplay(package, task)
    assert len(moving) > 10
    assert [k for k, qk in enumerate(_dense(replay, moving)) if replay.hits(qk)] == []


def test_motion_csv_carries_the_cycle_in_order_from_goal_to_goal(
    wall_package: tuple[Path, Task],
) -> None:
    """The rows run a, then the transition, then b; the transition starts at a's joint
    values and ends at b's (to 1e-6 rad)."""
    package, _ = wall_package
    names, _, q = _motion_rows(package / "motion.csv")
    assert list(dict.fromkeys(names)) == ["a", "transition:a->b", "b"]
    moving = q[[n == "transition:a->b" for n in names]]
    np.testing.assert_allclose(moving[0], q[names.index("a")], atol=1e-6)
    np.testing.assert_allclose(moving[-1], q[names.index("b")], atol=1e-6)


def test_the_cycle_time_is_the_transitions_and_the_report_gives_each_segment(
    hebi: Catalog,
) -> None:
    """Two reach goals take no time; the cycle is the transition's duration, and the
    motion's segments say so."""
    design, task = _wall_task(hebi)
    evaluation = evaluate(design, prepare(task, hebi))
    motion = evaluation.motion
    assert motion is not None
    kinds = [(s.kind, s.name) for s in motion.segments]
    assert kinds == [
        ("trajectory", "a"),
        ("transition", "transition:a->b"),
        ("trajectory", "b"),
    ]
    assert motion.cycle_time_s == pytest.approx(motion.segments[1].duration_s, abs=1e-6)
    assert motion.cycle_time_s > 0.5


def test_a_cycle_planned_before_is_replayed_along_its_own_corners(hebi: Catalog) -> None:
    """Given the cycle with a corner added halfway along the first leg of a->b (a path
    the planner would not give), the evaluation moves along exactly those corners."""
    design, task = _wall_task(hebi)
    prepared = prepare(task, hebi)
    first = evaluate(design, prepared)
    assert first.cycle is not None
    (move,) = first.cycle.transitions
    corners = np.array(move.waypoints_rad)
    detour = np.insert(corners, 1, (corners[0] + corners[1]) / 2, axis=0)
    known = dataclasses.replace(move, waypoints_rad=tuple(tuple(q) for q in detour.tolist()))
    again = evaluate(design, prepared, cycle=dataclasses.replace(first.cycle, transitions=(known,)))
    assert again.ok, [r.message for r in again.reasons]
    assert again.cycle is not None
    np.testing.assert_array_equal(np.array(again.cycle.transitions[0].waypoints_rad), detour)


def test_a_cycle_planned_before_whose_move_is_not_clear_is_planned_again(
    hebi: Catalog,
) -> None:
    """Given a cycle whose move a->b is the straight path through the post, the
    evaluation plans its own: more than two corners."""
    design, task = _wall_task(hebi)
    prepared = prepare(task, hebi)
    first = evaluate(design, prepared)
    assert first.cycle is not None
    (move,) = first.cycle.transitions
    straight = dataclasses.replace(
        move, waypoints_rad=(move.waypoints_rad[0], move.waypoints_rad[-1]), planned=False
    )
    again = evaluate(
        design, prepared, cycle=dataclasses.replace(first.cycle, transitions=(straight,))
    )
    assert again.ok, [r.message for r in again.reasons]
    assert again.cycle is not None
    (planned,) = again.cycle.transitions
    assert planned.planned and len(planned.waypoints_rad) > 2


def test_a_dwell_adds_exactly_its_time_to_the_cycle(hebi: Catalog) -> None:
    """dwell_s = 1.25 on goal a: a segment dwell:a of 1.25 s, and the cycle longer by it."""
    design, task = _wall_task(hebi)
    dwelt = parse_task(
        {
            **task.model_dump(exclude_none=True),
            "trajectories": [
                {**task.trajectories[0].model_dump(exclude_none=True), "dwell_s": 1.25},
                task.trajectories[1].model_dump(exclude_none=True),
            ],
        }
    )
    plain = evaluate(design, prepare(task, hebi)).motion
    held = evaluate(design, prepare(dwelt, hebi)).motion
    assert plain is not None and held is not None
    dwell = [s for s in held.segments if s.kind == "dwell"]
    assert [(s.name, s.duration_s) for s in dwell] == [("dwell:a", 1.25)]
    assert held.cycle_time_s - plain.cycle_time_s == pytest.approx(1.25, abs=1e-6)


def test_order_any_visits_every_goal_once_on_a_shorter_cycle_than_as_listed(
    hebi: Catalog,
) -> None:
    """Three goals listed far-near-far: with order any each is visited once, and the
    joint moves are no longer than in the listed order."""
    design = kit("A-2085-04", hebi)
    qs = [QA, QB, np.array([-0.9, 0.9, 1.6, 0.0])]
    frames = fk_frames(design, hebi, qs)
    goals = [_goal(f, name) for f, name in zip(frames, "abc", strict=True)]
    base = {"name": "three", "end_effector": design.chain[-1].part_id, "trajectories": goals}
    listed = evaluate(design, prepare(parse_task(base), hebi))
    chosen = evaluate(design, prepare(parse_task({**base, "order": "any"}), hebi))
    assert listed.cycle is not None and chosen.cycle is not None
    assert sorted(chosen.cycle.order) == ["a", "b", "c"]
    assert listed.motion is not None and chosen.motion is not None
    assert chosen.motion.cycle_time_s < listed.motion.cycle_time_s


def test_a_home_pose_starts_and_ends_the_cycle(hebi: Catalog, tmp_path: Path) -> None:
    """With a home pose, the cycle goes home -> a -> b -> home: motion.csv starts and ends
    at the home's joint values."""
    design, task = _wall_task(hebi)
    (home,) = fk_frames(design, hebi, [np.array([0.0, 1.2, 2.0, 0.3])])
    homed = parse_task(
        {**task.model_dump(exclude_none=True), "home": {"pose": home}, "obstacles": []}
    )
    evaluation = evaluate(design, prepare(homed, hebi))
    assert evaluation.ok, [r.message for r in evaluation.reasons]
    assert evaluation.cycle is not None and evaluation.cycle.home_rad is not None
    package = write_package(tmp_path / "homed", design, hebi, homed, evaluation)
    names, _, q = _motion_rows(package / "motion.csv")
    assert names[0] == "transition:home->a" and names[-1] == "transition:b->home"
    np.testing.assert_allclose(q[0], q[-1], atol=1e-6)
    replay = _UrdfReplay(package, homed)
    np.testing.assert_allclose(replay.tcp(q[0]), home["xyz"], atol=2e-3)


def test_home_joints_of_another_count_fail_naming_both_counts(hebi: Catalog) -> None:
    """A 6-value home for the 4-joint arm: the reason says 6 and 4."""
    design, task = _wall_task(hebi, home={"joints": [0.0] * 6})
    evaluation = evaluate(design, prepare(task, hebi))
    assert [(r.code, r.message) for r in evaluation.reasons] == [
        (ReasonCode.HOME, "the home gives 6 joint values, the design has 4 joints")
    ]


def _walled_goals(tiny: Catalog) -> tuple[Design, Task]:
    """The one-joint arm and two reach goals either side of the wall (q = -1 and 1)."""
    design = Design.of(list(ONE_JOINT))
    fa, fb = fk_frames(design, tiny, [np.array([-1.0]), np.array([1.0])])
    task = parse_task(
        {
            "end_effector": "tip",
            "trajectories": [_goal(fa, "a"), _goal(fb, "b")],
            "obstacles": [ONE_JOINT_WALL],
        }
    )
    return design, task


def test_goals_no_transition_joins_fail_with_a_reason_naming_both(tiny: Catalog) -> None:
    """A one-joint arm (limits ±2.8 rad) with a wall between its goals: no way round, and
    the reason names a and b."""
    design, task = _walled_goals(tiny)
    options = EvaluatorOptions(planning=PlanningOptions(time_limit_s=0.2, attempts=1))
    evaluation = evaluate(design, prepare(task, tiny), options)
    assert [r.code for r in evaluation.reasons] == [ReasonCode.NO_TRANSITION]
    assert "from 'a' to 'b'" in evaluation.reasons[0].message


def _timed_evaluations(
    design: Design, prepared: PreparedTask, plannings: list[PlanningOptions]
) -> list[tuple[float, Evaluation]]:
    """The design evaluated with each of ``plannings``: the time it took (s), and the
    evaluation."""
    out = []
    for planning in plannings:
        began = time.perf_counter()
        evaluation = evaluate(design, prepared, EvaluatorOptions(planning=planning))
        out.append((time.perf_counter() - began, evaluation))
    return out


def test_a_transition_not_found_is_not_searched_again_when_reruns_are_off(
    tiny: Catalog,
) -> None:
    """The one-joint arm's goals either side of the wall, 3 attempts of 0.3 s: with
    `rerun_unfound` the three runs take at least 0.9 s; without, one run, under 0.6 s,
    and the reason says one run."""
    design, task = _walled_goals(tiny)
    plannings = [
        PlanningOptions(time_limit_s=0.3, attempts=3, rerun_unfound=rerun)
        for rerun in (True, False)
    ]
    runs = _timed_evaluations(design, prepare(task, tiny), plannings)
    elapsed = [s for s, _ in runs]
    reasons = [e.reasons[0].message for _, e in runs]
    assert elapsed[0] >= 0.9 and elapsed[1] < 0.6
    assert "(straight, then 3 planner runs of 0.3 s," in reasons[0]
    assert "(straight, then 1 planner run of 0.3 s," in reasons[1]


def test_a_coarser_planner_step_checks_fewer_states_and_the_path_stays_clear(
    hebi: Catalog, wall_package: tuple[Path, Task]
) -> None:
    """The 4-joint kit's move past the post, planned with OMPL's step along a motion at
    0.05 and at 0.1 rad: both paths are planned (not straight) and clear of the post at
    ≤ 0.05 rad and ≤ 1 cm steps by the independent check on the design's URDF, and the
    coarser step checks fewer states."""
    design, _ = _wall_task(hebi)
    package, task = wall_package
    prepared = prepare(task, hebi)
    arm = build_arm(list(zip(design.parts(hebi), design.chain, strict=True)), prepared.context)
    checks, paths = [], []
    for step in (0.05, 0.1):
        checker = PathChecker(arm, PlanningOptions(planner_step_rad=step))
        path = plan_transition(checker, QA, QB)
        assert path is not None and path.planned
        checks.append(checker.checks)
        paths.append(path.waypoints_rad)
    replay = _UrdfReplay(package, task)
    assert [k for p in paths for k, q in enumerate(_dense(replay, p)) if replay.hits(q)] == []
    assert checks[1] < checks[0]


def test_a_cycle_is_planned_again_with_more_branches_only_when_asked(tiny: Catalog) -> None:
    """The one-joint arm's moves either side of the wall, three frames each (one branch
    each, fewer than the cycle weighs), 0.3 s planner runs: with `more_branches` the
    failed cycle is planned again (two runs, at least 0.6 s); without, once (under
    0.5 s); both fail naming the move from a to b."""
    design = Design.of(list(ONE_JOINT))
    sides = [[np.array([q]) for q in (-1.2, -1.1, -1.0)], [np.array([q]) for q in (1.0, 1.1, 1.2)]]
    moves = [
        {"name": name, "frames": fk_frames(design, tiny, qs)}
        for name, qs in zip(("a", "b"), sides, strict=True)
    ]
    task = parse_task({"end_effector": "tip", "trajectories": moves, "obstacles": [ONE_JOINT_WALL]})
    plannings = [
        PlanningOptions(time_limit_s=0.3, attempts=1, more_branches=again)
        for again in (True, False)
    ]
    runs = _timed_evaluations(design, prepare(task, tiny), plannings)
    elapsed = [s for s, _ in runs]
    reasons = [[(r.code, "from 'a' to 'b'" in r.message) for r in e.reasons] for _, e in runs]
    assert elapsed[0] >= 0.6 and elapsed[1] < 0.5
    assert reasons == [[(ReasonCode.NO_TRANSITION, True)]] * 2


def test_planning_a_cycle_again_shares_the_cycle_s_limit(tiny: Catalog) -> None:
    """The one-joint arm's goals either side of the wall, three branches each, planned
    with 0.1 s runs and a 0.5 s cycle limit: counted from now, the planner tries branch
    after branch for at least 0.5 s; counted from 10 s ago (as when a first round took
    the time), it gives up at its first failed move, within 0.25 s; both say why."""
    design, task = _walled_goals(tiny)
    context = prepare(task, tiny).context
    arm = build_arm(list(zip(design.parts(tiny), design.chain, strict=True)), context)
    options = PlanningOptions(time_limit_s=0.1, attempts=1, cycle_limit_s=0.5)
    sides = [
        Stop(name, values, values)
        for name, values in (
            ("a", tuple(np.array([q]) for q in (-1.0, -1.2, -1.4))),
            ("b", tuple(np.array([q]) for q in (1.0, 1.2, 1.4))),
        )
    ]
    elapsed, reasons = [], []
    for ago_s in (0.0, 10.0):
        checker = PathChecker(arm, options)
        began = time.perf_counter()
        plan, _, why = plan_cycle(
            checker, sides, None, False, np.ones(1), None, None, began - ago_s
        )
        elapsed.append(time.perf_counter() - began)
        reasons.append(None if why is None else why.code)
        assert plan is None
    assert elapsed[0] >= 0.5 and elapsed[1] < 0.25
    assert reasons == [ReasonCode.NO_TRANSITION] * 2


def test_a_push_on_the_tool_adds_minus_j_transpose_f_to_every_joint(tiny: Catalog) -> None:
    """A 40 N push along the world's x on a timed path of the 3-joint arm: each joint's
    torque grows by -(axis × lever)·f, computed by hand from the joint axes and the tool
    point, at every sample (to 1e-6 N·m)."""
    design = Design.of(["tbase", "J1", "elbow", "J1", "rod-200", "J1", "tip"])
    qs = [np.array([0.2, 0.6 + 0.1 * k, -0.4]) for k in range(5)]
    frames = fk_frames(design, tiny, qs, times=[0.5 * k for k in range(5)])
    push = {"force_n": [40.0, 0.0, 0.0], "frame": "world"}
    plain = {"end_effector": "tip", "trajectories": [{"name": "drill", "frames": frames}]}
    pushed = {
        "end_effector": "tip",
        "trajectories": [{"name": "drill", "frames": frames, "wrench": push}],
    }
    options = EvaluatorOptions(check_torque=False)
    without = evaluate(design, prepare(parse_task(plain), tiny), options).motion
    with_push = evaluate(design, prepare(parse_task(pushed), tiny), options).motion
    assert without is not None and with_push is not None
    (a,), (b,) = without.sampled, with_push.sampled
    np.testing.assert_allclose(a.q_rad, b.q_rad, atol=1e-12)
    arm = _arm(design, tiny)
    force = np.array([40.0, 0.0, 0.0])
    for q, extra in zip(b.q_rad, b.tau_nm - a.tau_nm, strict=True):
        pin.forwardKinematics(arm.model, arm.data, q)
        tool = tcp_pose(arm, q)[:3, 3]
        hand = []
        for joint in range(1, arm.model.njoints):
            placement = arm.data.oMi[joint]
            axis = placement.rotation[:, 2]  # the actuators turn about their z
            lever = tool - placement.translation
            hand.append(-float(np.dot(np.cross(axis, lever), force)))
        np.testing.assert_allclose(extra, hand, atol=1e-6)
    assert max(j.peak_torque_nm for j in with_push.joints) > max(
        j.peak_torque_nm for j in without.joints
    )


def test_count_then_cycle_time_returns_the_faster_of_equal_count_designs(tiny: Catalog) -> None:
    """Two reach goals a half turn apart either side: "count" stops at its first arm of
    the fewest parts; ["count", "cycle_time"] returns one of as many parts whose cycle is
    faster, and says how many it weighed."""
    fa, fb = fk_frames(Design.of(list(ONE_JOINT)), tiny, [np.array([-2.0]), np.array([2.0])])
    goals = [_goal(fa, "a"), _goal(fb, "b")]
    options = SearchOptions(time_limit_s=20, tie_break_s=2.0)
    results = [
        search(
            parse_task({"end_effector": "tip", "objective": objective, "trajectories": goals}),
            tiny,
            options,
        )
        for objective in ("count", ["count", "cycle_time"])
    ]
    (plain, timed) = results
    assert plain.evaluation is not None and plain.evaluation.motion is not None
    assert timed.evaluation is not None and timed.evaluation.motion is not None
    assert timed.cost == plain.cost
    assert timed.evaluation.motion.cycle_time_s < plain.evaluation.motion.cycle_time_s - 0.05
    assert timed.ties is not None and timed.ties.checked > 1
    assert f"is the fastest of {timed.ties.checked} designs of that cost" in timed.message


@pytest.mark.slow
@pytest.mark.parametrize(
    ("example", "segments"),
    [
        (
            "machine-tending",
            [
                "transition:home->load",
                "load",
                "dwell:load",
                "transition:load->place",
                "place",
                "dwell:place",
                "transition:place->home",
            ],
        ),
        ("two-seam-weld", ["seam-near", "transition:seam-near->seam-far", "seam-far"]),
    ],
)
def test_a_cycle_example_gives_a_design_whose_whole_cycle_runs_in_simulation(
    hebi: Catalog, example: str, segments: list[str]
) -> None:
    """The search finds a design for each cycle example; its motion is the whole cycle in
    order, within every envelope, and the simulated run of all of it keeps the tcp within
    tolerance at every frame."""
    task = example_task(example)
    result = search(task, hebi, SearchOptions(time_limit_s=15))
    assert result.evaluation is not None and result.evaluation.ok, result.message
    motion = result.evaluation.motion
    assert motion is not None and motion.simulation is not None
    assert [s.name for s in motion.segments] == segments
    assert all(j.within_envelope and j.within_rating for j in motion.joints)
    assert motion.simulation.within_tolerance
    assert motion.simulation.simulated_s == pytest.approx(motion.cycle_time_s, abs=0.05)


def test_an_evaluation_through_the_api_plans_and_times_the_cycle(
    hebi: Catalog, tmp_path: Path
) -> None:
    """POST /v1/evaluations of the kit on the two goals and the post: ok, the cycle's
    order and planned transition, and each segment's duration, in the response."""
    design, task = _wall_task(hebi)
    settings = Settings(data_dir=str(tmp_path / "data"))
    body = {"design": {"parts": [c.part_id for c in design.chain]}, "task": task.model_dump()}
    with TestClient(create_app(settings), base_url="http://localhost") as client:
        r = client.post("/v1/evaluations", json=json.loads(json.dumps(body)))
    assert r.status_code == 200 and r.json()["ok"] is True, r.text
    cycle, motion = r.json()["cycle"], r.json()["motion"]
    assert cycle["order"] == ["a", "b"]
    assert [(t["start"], t["end"], t["planned"]) for t in cycle["transitions"]] == [
        ("a", "b", True)
    ]
    assert [s["name"] for s in motion["segments"]] == ["a", "transition:a->b", "b"]
    assert motion["cycle_time_s"] == pytest.approx(
        sum(s["duration_s"] for s in motion["segments"]), abs=1e-5
    )


@pytest.mark.slow
def test_armsynth_evaluate_reports_each_segment_of_the_cycle(hebi: Catalog, tmp_path: Path) -> None:
    """The command line's evaluate on the same: exit 0, a line per segment."""
    design, task = _wall_task(hebi)
    (tmp_path / "task.json").write_text(task.model_dump_json(exclude_none=True))
    (tmp_path / "design.json").write_text(json.dumps({"parts": [c.part_id for c in design.chain]}))
    run = subprocess.run(
        [sys.executable, "-m", "service.cli", "evaluate", "design.json", "task.json"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
        check=False,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert run.returncode == 0, run.stderr
    lines = [
        line.split()[-1]
        for line in run.stdout.splitlines()
        if line.startswith("  ") and " s  " in line
    ]
    assert lines == ["a", "transition:a->b", "b"]


def test_a_stop_asked_while_planning_ends_the_planner_at_once(tiny: Catalog) -> None:
    """The one-joint arm's impossible move, planned with a budget whose poll asks to stop
    after 20 validity checks: OutOfBudget (stopped) is raised long before the planner's
    own 2 s, within a few hundred more checks."""
    design = Design.of(list(ONE_JOINT))
    (frame,) = fk_frames(design, tiny, [np.array([-1.0])])
    task = parse_task(
        {"end_effector": "tip", "trajectories": [_goal(frame, "a")], "obstacles": [ONE_JOINT_WALL]}
    )
    prepared = prepare(task, tiny)
    arm = build_arm(list(zip(design.parts(tiny), design.chain, strict=True)), prepared.context)
    checker = PathChecker(arm, PlanningOptions())
    budget = Budget(poll=lambda: checker.checks > 20, poll_interval_s=0.0)
    with pytest.raises(OutOfBudget) as stopped:
        plan_transition(checker, np.array([-1.0]), np.array([1.0]), budget)
    assert stopped.value.cause == StopCause.STOPPED
    assert checker.checks < 500


@pytest.mark.slow
def test_hebis_arm_api_plays_the_whole_cycle_on_an_imitation_group(
    wall_package: tuple[Path, Task], tmp_path: Path
) -> None:
    """The package's run_arm.py on HEBI's imitation group: every segment of the cycle
    (the goals and the planned transition) in order, each waypoint commanded at its
    joint values (float32: 1e-6 rad)."""
    package, _ = wall_package
    log = tmp_path / "commands.csv"
    run = subprocess.run(
        [str(hebi_python()), str(package / "hebi" / "run_arm.py"), "--imitation", str(log)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    with (package / "hebi" / "waypoints.csv").open(newline="") as f:
        waypoints = list(csv.DictReader(f))
    with log.open(newline="") as f:
        commands = list(csv.DictReader(f))
    assert list(dict.fromkeys(w["trajectory"] for w in waypoints)) == [
        "a",
        "transition:a->b",
        "b",
    ]
    assert [(c["trajectory"], c["frame"]) for c in commands] == [
        (w["trajectory"], w["frame"]) for w in waypoints
    ]
    n = sum(1 for key in waypoints[0] if key.startswith("joint_"))
    for command, waypoint in zip(commands, waypoints, strict=True):
        np.testing.assert_allclose(
            [float(command[f"position_{k + 1}"]) for k in range(n)],
            [float(waypoint[f"joint_{k + 1}"]) for k in range(n)],
            atol=1e-6,
        )


def test_a_given_start_that_already_meets_the_tolerance_is_kept_as_it_is(
    hebi: Catalog,
) -> None:
    """Goal a's solution moved 1.8 mm off (still within the 2 mm tolerance), given as the
    start: the evaluation keeps it exactly (a search's result is evaluated again from the
    branches its goal check passed on, and must find the same ones)."""
    design, task = _wall_task(hebi)
    prepared = prepare(task, hebi)
    arm = _arm(design, hebi)
    jacobian = pin.computeFrameJacobian(
        arm.model, arm.data, QA, arm.tcp_frame, pin.LOCAL_WORLD_ALIGNED
    )[:3]
    off = QA + np.linalg.pinv(jacobian) @ np.array([0.0018, 0.0, 0.0])
    evaluation = evaluate(design, prepared, starts=[[off], []])
    assert evaluation.trajectories[0].frames[0].q_rad == tuple(float(v) for v in off)
