"""Base placement: the search chooses where the base stands within the task's region."""

from __future__ import annotations

import dataclasses
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from core.errors import InvalidTask
from core.evaluation.solve import EvaluatorOptions, evaluate
from core.export.package import package_name, write_package
from core.kinematics.batch_ik import BatchIk, chain_transforms, forward, stack_chains
from core.kinematics.ik import IkOptions
from core.kinematics.prepared import prepare
from core.model.catalog import Catalog, Connection
from core.model.design import Design
from core.model.placement import BasePlacement, BaseRegion, base_matrix, placed_task
from core.model.serial import to_json
from core.model.task import BaseIn, parse_task
from core.model.transforms import Pose
from core.search import SearchOptions, SearchStatus, search
from core.search.acceptance import placements, placements_of
from core.search.tree import DesignTree, TreeLimits
from tests.helpers import (
    ROOT,
    TINY_3R,
    accepted_cost,
    brute_force_cost,
    enumerate_designs,
    task_json,
    tiny_3r_frames,
)
from tests.test_e2e import Service, _call

SMALL = SearchOptions(max_dof=3, max_parts=9, time_limit_s=120)
# the motion is made with the base at the world origin; the task's base stands 0.3 m away
TRUE_BASE = (0.0, 0.0, 0.0)
NOMINAL = [0.3, 0.0, 0.0]


_frames = tiny_3r_frames


def _task(tiny: Catalog, base: dict[str, Any], frames: list[dict[str, Any]] | None = None) -> Any:
    return parse_task(task_json("tip", frames or _frames(tiny), base=base))


def _inside(region: BaseRegion, placement: BasePlacement) -> bool:
    lo, hi = region.yaw_rad
    return all(
        abs(o) <= h + 1e-12 for o, h in zip(placement.offset_m, region.half_m, strict=True)
    ) and (lo <= placement.yaw_rad <= hi)


def test_frames_out_of_reach_from_the_region_s_centre_are_done_from_its_edge(
    tiny: Catalog,
) -> None:
    """From the centre every frame is out of reach; with the base free in the region the
    search finds a design whose base is inside it, and that design, evaluated anew with
    its base fixed there, does every frame."""
    fixed = search(prepare(_task(tiny, {"xyz": NOMINAL}), tiny), tiny, SMALL)
    task = _task(tiny, {"xyz": NOMINAL, "region": {"size_m": [0.6, 0.6, 0.0]}})
    result = search(prepare(task, tiny), tiny, SMALL)
    assert fixed.status == SearchStatus.NOT_FOUND
    assert result.status == SearchStatus.OPTIMAL and result.design is not None
    assert result.placement is not None
    region = BaseRegion.of(task)
    assert region is not None and _inside(region, result.placement)
    again = evaluate(result.design, prepare(placed_task(task, result.placement), tiny))
    assert again.ok and again.frames_reached == 12


def test_the_chosen_base_snaps_to_the_region_s_grid(tiny: Catalog) -> None:
    """With ``step_m`` every coordinate of the chosen offset is a multiple of the step."""
    region = {"size_m": [0.6, 0.6, 0.0], "step_m": 0.15}
    result = search(prepare(_task(tiny, {"xyz": NOMINAL, "region": region}), tiny), tiny, SMALL)
    assert result.placement is not None
    steps = np.array(result.placement.offset_m) / 0.15
    assert np.allclose(steps, np.round(steps), atol=1e-6)


def test_a_region_of_one_pose_gives_the_fixed_pose_s_result_and_proof(tiny: Catalog) -> None:
    """A region with no extent and one yaw: the same design, cost, bound and counts as
    the base pose alone."""
    base = {"xyz": list(TRUE_BASE)}
    point = {**base, "region": {"size_m": [0.0, 0.0, 0.0], "yaw_rad": [0.0, 0.0]}}
    fixed = search(prepare(_task(tiny, base), tiny), tiny, SMALL)
    same = search(prepare(_task(tiny, point), tiny), tiny, SMALL)
    assert fixed.status == same.status == SearchStatus.OPTIMAL
    assert (same.design, same.cost, same.lower_bound) == (
        fixed.design,
        fixed.cost,
        fixed.lower_bound,
    )
    assert (same.progress.expanded, same.progress.generated, same.progress.evaluations) == (
        fixed.progress.expanded,
        fixed.progress.generated,
        fixed.progress.evaluations,
    )


def test_the_search_s_optimum_equals_brute_force_over_the_region_s_grid(tiny: Catalog) -> None:
    """On ``tiny``, the least cost brute force admits at any of the grid's base
    positions is the search's optimum, and the search's base is a grid point."""
    task = _task(tiny, {"xyz": NOMINAL, "region": {"size_m": [0.6, 0.6, 0.0], "step_m": 0.3}})
    prepared = prepare(task, tiny)
    region = prepared.region
    assert region is not None
    grid = [
        BasePlacement((x, y, 0.0))
        for x in region.axis_values(0) or ()
        for y in region.axis_values(1) or ()
    ]
    costs = {p: brute_force_cost(prepared.placed(p), SMALL) for p in grid}
    result = search(prepared, tiny, SMALL)
    assert len(grid) == 9 and math.isfinite(min(costs.values()))
    assert result.status == SearchStatus.OPTIMAL
    assert result.cost == pytest.approx(min(costs.values()))
    assert result.placement is not None and result.placement in grid


def test_designs_placed_in_one_batch_get_the_placements_each_gets_alone(tiny: Catalog) -> None:
    """The 3-joint arm the frames were made with and every 3-joint tiny design, their
    placements in a region with a free yaw looked for in one batch (`placements_of`):
    each design's list is the one `placements` gives it alone, and some designs have
    placements and some none."""
    region = {"size_m": [0.8, 0.6, 0.0], "yaw_rad": [-0.2, 0.2]}
    prepared = prepare(_task(tiny, {"xyz": NOMINAL, "region": region}), tiny)
    others = [d for d in enumerate_designs(tiny, 3, 1) if d.dof(tiny) == 3]
    designs = [Design.of(TINY_3R), *others]
    options = EvaluatorOptions()
    batch = placements_of(designs, prepared, options, [()] * len(designs))
    alone = [placements(d, prepared, options) for d in designs]
    assert batch == alone
    assert any(batch) and not all(batch)


def test_a_yaw_range_lets_the_search_turn_the_base(tiny: Catalog) -> None:
    """Frames made with the base turned by 0.6 rad about z: a base at yaw 0 with the yaw
    free in [0, 1] rad gets a design whose chosen yaw is within the range and whose
    evaluation at it passes."""
    frames = _frames(tiny, Pose.from_xyz_rpy((0.0, 0.0, 0.0), (0.0, 0.0, 0.6)))
    task = _task(tiny, {"xyz": [0.0, 0.0, 0.0], "region": {"yaw_rad": [0.0, 1.0]}}, frames)
    result = search(prepare(task, tiny), tiny, SMALL)
    assert result.design is not None and result.placement is not None
    assert 0.0 <= result.placement.yaw_rad <= 1.0
    assert evaluate(result.design, prepare(placed_task(task, result.placement), tiny)).ok


def test_the_reach_bound_never_exceeds_the_distance_from_any_placement(tiny: Catalog) -> None:
    """The distance the tree's reach bound uses, from the region, is at most the distance
    from the base output at 200 random placements in the region (yaw included)."""
    task = _task(
        tiny,
        {"xyz": NOMINAL, "rpy": [0.0, 0.0, 0.4], "region": {"size_m": [0.4, 0.2, 0.1],
                                                            "yaw_rad": [-0.5, 1.0]}},
    )  # fmt: skip
    prepared = prepare(task, tiny)
    tree = DesignTree(tiny, tiny.part("tip"), TreeLimits(3, 9, 2))
    points = np.concatenate([t.tool_in_world[:, :3, 3] for t in prepared.targets])
    bound = tree.distances_m("tbase", prepared, points)
    rng = np.random.default_rng(0)
    base = Design((Connection("tbase"),))
    for _ in range(200):
        placement = BasePlacement(
            tuple(rng.uniform(-1, 1, 3) * [0.2, 0.1, 0.05]), float(rng.uniform(-0.5, 1.0))
        )
        output = tree.base_point(base, base_matrix(task.base, placement))
        assert (bound <= np.linalg.norm(points - output, axis=1) + 1e-12).all()


def test_the_relaxed_ik_takes_up_position_error_within_the_slack_per_axis(
    tiny: Catalog,
) -> None:
    """A chain without joints (its tool fixed) and a target 0.1 m along x and 0.03 m
    along y from its tool: with 0.05 m of slack on each axis the error left is 0.05 m
    (x only); with (0.1, 0.03, 0) it is 0."""
    rigid = Design.of(["tbase", "tip"])
    chain = stack_chains(
        [chain_transforms(list(zip(rigid.parts(tiny), rigid.chain, strict=True)), np.eye(4))]
    )
    tools, _, _ = forward(chain, np.zeros((1, 0)))
    target = tools.copy()
    target[0, :2, 3] += (0.1, 0.03)
    errors = []
    for slack in ((0.05, 0.05, 0.05), (0.1, 0.03, 0.0)):
        solver = BatchIk(chain, IkOptions(), 1e-4, 1e-3, None, slack)
        sol = solver.solve(np.zeros(1, dtype=np.intp), target, np.zeros((1, 0)), 10)
        errors.append(float(sol.position_error_m[0]))
    assert errors == pytest.approx([0.05, 0.0], abs=1e-12)


def test_a_placed_task_s_base_is_the_region_s_centre_moved_and_turned() -> None:
    """The placed base: xyz plus the offset, the yaw about world z before the base's own
    orientation; the region is gone."""
    task = parse_task(
        task_json("tip", [{"xyz": [0.3, 0, 0.2]}],
                  base={"xyz": [1.0, 2.0, 0.5], "rpy": [0.1, 0.0, 0.2],
                        "region": {"size_m": [0.4, 0.4, 0.0], "yaw_rad": [-1, 1]}})
    )  # fmt: skip
    placed = placed_task(task, BasePlacement((0.1, -0.2, 0.0), 0.3))
    expected = base_matrix(task.base, BasePlacement((0.1, -0.2, 0.0), 0.3))
    assert placed.base.region is None
    assert np.allclose(placed.base.to_pose().matrix(), expected, atol=1e-9)
    assert np.allclose(expected[:3, 3], [1.1, 1.8, 0.5])


@pytest.mark.parametrize(
    ("region", "field", "words"),
    [
        ({"yaw_rad": [1.0, 0.5]}, "base.region", "yaw_rad is [least, most]"),
        ({"yaw_rad": [-4.0, 4.0]}, "base.region", "more than a turn"),
        ({"size_m": [-0.1, 0.0, 0.0]}, "base.region.size_m.0", "greater than or equal to 0"),
        ({"size_m": [0.1, 0.1, 0.1], "step_m": 0}, "base.region.step_m", "greater than 0"),
        ({"size": [0.1, 0.1, 0.1]}, "base.region.size", "Extra inputs"),
    ],
)
def test_a_bad_region_is_refused_naming_its_field(
    region: dict[str, Any], field: str, words: str
) -> None:
    """Each bad region is an `InvalidTask` naming the field and the problem."""
    with pytest.raises(InvalidTask) as caught:
        parse_task(task_json("tip", [{"xyz": [0.3, 0, 0.2]}], base={"region": region}))
    (problem,) = caught.value.problems
    assert problem.field == field and words in problem.problem


@pytest.fixture(scope="module")
def placed_package(tmp_path_factory: pytest.TempPathFactory, hebi: Catalog) -> tuple[Any, Path]:
    """The 4-joint kit motion with its base free in a 0.4 m box (4 cm grid): the
    search's result and its package."""
    task = json.loads((ROOT / "bench" / "tasks" / "kit-4dof.json").read_text())
    task["base"] = {"xyz": [0.0, 0.0, 0.0], "region": {"size_m": [0.4, 0.4, 0.4], "step_m": 0.04}}
    parsed = parse_task(task)
    result = search(parsed, hebi, SearchOptions(time_limit_s=60))
    assert result.design is not None and result.evaluation is not None
    root = write_package(
        tmp_path_factory.mktemp("placed") / package_name(parsed),
        result.design,
        hebi,
        parsed,
        result.evaluation,
        to_json(result.summary()),
        result.placement,
    )
    return result, root


@pytest.mark.slow
def test_the_package_of_a_placed_base_stands_the_arm_there(placed_package: Any) -> None:
    """design.json's base is the placed pose and says the offset; the URDF's world joint,
    the HRDF's robot frame and MuJoCo's first joint (against the URDF's, in Pinocchio)
    put the base there; the README says where it stands."""
    result, root = placed_package
    frame = base_matrix(BaseIn(), result.placement)
    doc = json.loads((root / "design.json").read_text())
    urdf = yourdfpy.URDF.load(str(root / "urdf" / f"{root.name}.urdf"), load_meshes=False)
    world = next(j for j in urdf.robot.joints if j.parent == "world")
    hrdf = ET.parse(root / "hrdf" / f"{root.name}.hrdf").getroot()
    model = pin.buildModelFromUrdf(str(root / "urdf" / f"{root.name}.urdf"))
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    mj = mujoco.MjModel.from_xml_path(str(root / "mjcf" / f"{root.name}.xml"))
    mjd = mujoco.MjData(mj)
    mujoco.mj_forward(mj, mjd)
    assert doc["base"]["xyz"] == pytest.approx(list(result.placement.offset_m), abs=1e-9)
    assert doc["base_placement"]["offset_m"] == list(result.placement.offset_m)
    assert np.allclose(world.origin, frame, atol=1e-9)
    assert [float(v) for v in hrdf.get("trans", "").split()] == pytest.approx(
        list(result.placement.offset_m), abs=1e-9
    )
    assert np.allclose(mjd.xanchor[0], data.oMi[1].translation, atol=1e-9)
    readme = (root / "README.md").read_text()
    x, y, z = result.placement.offset_m
    assert result.base.message in readme
    assert f"Mount the base at ({x:.6g}, {y:.6g}, {z:.6g}) m, rpy (0, 0, 0) rad" in readme
    assert max(abs(o) for o in result.placement.offset_m) > 0  # (it moved)


@pytest.mark.slow
def test_a_job_with_a_base_region_records_where_the_base_stands(
    service: Service, tiny: Catalog
) -> None:
    """Through the API and a real worker: the job's result says where the search stood
    the base (the region's edge, on its 0.1 m grid), and its design document stands it
    there and keeps the region."""
    service.start_workers(1)
    region = {"size_m": [0.6, 0.6, 0.0], "step_m": 0.1}
    task = task_json("tip", _frames(tiny), base={"xyz": NOMINAL, "region": region})
    status, job = _call(
        f"{service.url}/v1/jobs", "POST", {"task": task, "catalog": "tiny", "options": {}}
    )
    assert status == 202, job
    done = service.wait(job["id"], lambda j: j["status"] in ("succeeded", "failed"))
    _, design = _call(f"{service.url}/v1/jobs/{job['id']}/design")
    base = done["result"]["base"]
    assert done["status"] == "succeeded"
    assert (base["offset_m"], base["xyz"]) == ([-0.3, 0.0, 0.0], [0.0, 0.0, 0.0])
    assert base["message"].startswith("the base stands at (0, 0, 0) m")
    assert design["base"]["xyz"] == [0.0, 0.0, 0.0]
    assert design["base_placement"]["region"] == {**region, "yaw_rad": [0.0, 0.0]}


@pytest.mark.parametrize("nominal_x", [0.03, -0.02])
def test_preferring_the_centre_picks_the_admitted_grid_point_nearest_it(
    tiny: Catalog, nominal_x: float
) -> None:
    """A region along x on a 1 cm grid, the centre preferred: the search's base is the
    grid point nearest the centre among those its design is admitted at (each checked
    by the acceptance test with the base fixed there; a 2 cm position tolerance makes
    several of them do)."""
    region = {"size_m": [0.1, 0.0, 0.0], "step_m": 0.01, "prefer": "centre"}
    base = {"xyz": [nominal_x, 0.0, 0.0], "region": region}
    task = parse_task(task_json("tip", _frames(tiny), base=base, tolerance={"position": 0.02}))
    prepared = prepare(task, tiny)
    result = search(prepared, tiny, SMALL)
    assert result.design is not None and result.placement is not None
    grid = [BasePlacement((x, 0.0, 0.0)) for x in prepared.region.axis_values(0) or ()]  # type: ignore[union-attr]
    admitted = [
        p for p in grid if math.isfinite(accepted_cost(result.design, prepared.placed(p), SMALL))
    ]
    nearest = min(admitted, key=lambda p: abs(p.offset_m[0]))
    assert len(admitted) >= 2
    assert result.placement == nearest


def _least_clearance(design: Design, prepared: Any, options: SearchOptions) -> float:
    """The least clearance (m) of the design's goal evaluation to an obstacle."""
    ev = evaluate(design, prepared, dataclasses.replace(options.goal, clearance=True))
    return min(
        d for t in ev.trajectories for f in t.frames for name, d in f.clearance_m if name != "self"
    )


def test_preferring_clearance_moves_the_base_away_from_an_obstacle(tiny: Catalog) -> None:
    """A post behind the region: with clearance preferred the design is the same, and
    its base stands where its least clearance to the post is larger than where the
    search stands it otherwise."""
    post = {"name": "post", "box": {"size": [0.04, 0.3, 0.6]}, "pose": {"xyz": [-0.15, 0, 0.3]}}
    chosen = []
    for prefer in ({}, {"prefer": "clearance"}):
        region = {"size_m": [0.1, 0.0, 0.0], "step_m": 0.01, **prefer}
        base = {"xyz": [0.03, 0.0, 0.0], "region": region}
        task = parse_task(
            task_json("tip", _frames(tiny), base=base, tolerance={"position": 0.02},
                      obstacles=[post])
        )  # fmt: skip
        prepared = prepare(task, tiny)
        result = search(prepared, tiny, SMALL)
        assert result.design is not None and result.placement is not None
        least = _least_clearance(result.design, prepared.placed(result.placement), SMALL)
        chosen.append((result.design, result.cost, least))
    (plain, plain_cost, plain_m), (far, far_cost, far_m) = chosen
    assert (far, far_cost) == (plain, plain_cost)
    assert far_m > plain_m + 0.005


def test_a_base_rests_on_the_table_under_its_region_but_never_stands_in_an_obstacle(
    tiny: Catalog,
) -> None:
    """The region-edge task over a table (its top at the base's height): the base rests
    on it and the design is found at the region's edge; with a block 8 mm high under
    that spot (below the arm's first joint, inside the base plate) no design is."""
    table = {"name": "table", "box": {"size": [1.5, 1.5, 0.04]}, "pose": {"xyz": [0, 0, -0.02]}}
    block = {"name": "block", "box": {"size": [0.1, 0.1, 0.008]}, "pose": {"xyz": [0, 0, 0.004]}}
    base = {"xyz": NOMINAL, "region": {"size_m": [0.6, 0.6, 0.0], "step_m": 0.1}}
    results, tasks = [], []
    for obstacles in ([table], [table, block]):
        tasks.append(prepare(parse_task(task_json("tip", _frames(tiny), base=base,
                                                  obstacles=obstacles)), tiny))  # fmt: skip
        results.append(search(tasks[-1], tiny, SMALL))
    on_table, blocked = results
    edge = BasePlacement((-0.3, 0.0, 0.0))
    assert on_table.placement == edge and on_table.design is not None
    # the arm itself clears the block there: only its base stands in it
    assert evaluate(on_table.design, tasks[1].placed(edge)).ok
    assert blocked.design is None and blocked.status == SearchStatus.NOT_FOUND
