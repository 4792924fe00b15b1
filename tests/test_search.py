"""The design search: optimality by brute force, admissibility, recovery, diagnoses."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from core.kinematics.arm import build_arm
from core.kinematics.prepared import PreparedTask, prepare
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.parts import PartKind
from core.model.task import parse_task
from core.search import SearchNode, SearchOptions, SearchStatus, search
from core.search.acceptance import quick_score, tree_parent
from core.search.tree import DesignTree, MacroStep, TreeLimits
from tests.helpers import (
    accepted_cost,
    brute_force_cost,
    enumerate_designs,
    fk_frames,
    kit,
    smooth_motion,
    task_json,
)

TINY_2R = ["tbase", "J1", "rod-350", "J1", "tip"]
TINY_3R = ["tbase", "J1", "elbow", "J1", "rod-200", "J1", "tip"]


def _tiny_task(
    tiny: Catalog, chain: list[str], q0: list[float], amp: list[float], **extra: Any
) -> PreparedTask:
    design = Design.of(chain)
    qs = smooth_motion(np.array(q0), np.array(amp), 12)
    return prepare(parse_task(task_json("tip", fk_frames(design, tiny, qs), **extra)), tiny)


SMALL = SearchOptions(max_dof=3, max_parts=9, time_limit_s=120)


@pytest.mark.parametrize(
    ("chain", "q0", "amp", "objective"),
    [
        (TINY_2R, [0.2, 0.9], [0.6, -0.5], "count"),
        (TINY_2R, [0.2, 0.9], [0.6, -0.5], "price"),
        (TINY_3R, [0.3, 0.8, -0.6], [0.4, 0.3, 0.5], "count"),
        (TINY_3R, [0.3, 0.8, -0.6], [0.4, 0.3, 0.5], "mass"),
    ],
)
def test_search_returns_the_cheapest_design_brute_force_accepts(
    tiny: Catalog, chain: list[str], q0: list[float], amp: list[float], objective: str
) -> None:
    """On the tiny catalog, A* (ε = 0) costs exactly the brute-force minimum."""
    prepared = _tiny_task(tiny, chain, q0, amp, objective=objective)
    result = search(prepared, tiny, SMALL)
    assert result.status == SearchStatus.OPTIMAL
    assert result.cost == pytest.approx(brute_force_cost(prepared, SMALL))
    assert result.evaluation is not None and result.evaluation.ok


def test_no_design_is_reported_when_brute_force_finds_none(tiny: Catalog) -> None:
    """A 3-DoF full-orientation motion with one joint allowed: nothing, as brute force."""
    prepared = _tiny_task(tiny, TINY_3R, [0.3, 0.8, -0.6], [0.4, 0.3, 0.5])
    options = dataclasses.replace(SMALL, max_dof=1)
    assert brute_force_cost(prepared, options) == math.inf
    result = search(prepared, tiny, options)
    assert result.status == SearchStatus.NOT_FOUND and result.design is None


def test_f_never_exceeds_the_cheapest_accepted_completion(tiny: Catalog) -> None:
    """For every node of a small search, f <= the cost of its cheapest accepted leaf."""
    prepared = _tiny_task(tiny, TINY_3R, [0.3, 0.8, -0.6], [0.4, 0.3, 0.5])
    nodes: list[SearchNode] = []
    search(prepared, tiny, SMALL, observer=nodes.append)
    accepted: dict[Design, float] = {}
    for complete in enumerate_designs(tiny, SMALL.max_dof, SMALL.max_connectors_in_row):
        if len(complete) <= SMALL.max_parts:
            cost = accepted_cost(complete, prepared, SMALL)
            if math.isfinite(cost):
                accepted[complete] = cost
    checked = 0
    for node in nodes:
        below = [
            cost
            for d, cost in accepted.items()
            if d.chain[: len(node.design)] == node.design.chain and len(d) > len(node.design) + 1
        ]
        if below:
            assert node.f <= min(below) + 1e-9, node.design.one_line(tiny)
            checked += 1
    assert checked > 0


def _kit_task(hebi: Catalog, design: Design, seed: int) -> PreparedTask:
    rng = np.random.default_rng(seed)
    n = design.dof(hebi)
    qs = smooth_motion(rng.uniform(-1, 1, n), rng.uniform(-0.6, 0.6, n), 24)
    return prepare(parse_task(task_json("gripper", fk_frames(design, hebi, qs))), hebi)


def _until_cost(cost: float) -> Any:
    """A progress callback that stops the search once it holds a design this cheap."""
    return lambda progress: progress.best_cost <= cost


@pytest.mark.parametrize("kit_name", ["A-2085-03", "A-2085-04"])
def test_a_kit_motion_is_recovered_with_no_more_parts(kit_name: str, hebi: Catalog) -> None:
    """Synthesis on a kit's own motion gives a valid design costing no more than the kit."""
    original = kit(kit_name, hebi)
    result = search(
        _kit_task(hebi, original, 0),
        hebi,
        SearchOptions(time_limit_s=90),
        _until_cost(len(original) - 1),
    )
    assert result.evaluation is not None and result.evaluation.ok
    assert result.cost <= len(original) - 1


def _random_chain(hebi: Catalog, dof: int, rng: np.random.Generator) -> Design:
    actuators = ["X5-4", "X5-9", "X8-9", "X8-16"]
    connectors = [p.id for p in hebi if p.kind in (PartKind.LINK, PartKind.BRACKET)]
    chain = ["base-plate", str(rng.choice(actuators))]
    for _ in range(dof - 1):
        chain += [str(rng.choice(connectors)), str(rng.choice(actuators))]
    return Design.of([*chain, "gripper"])


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_random_chain_motion_is_recovered_with_no_more_parts(seed: int, hebi: Catalog) -> None:
    """Random 2- to 4-DoF chains: the design found is valid and no costlier."""
    rng = np.random.default_rng(seed)
    original = _random_chain(hebi, int(rng.integers(2, 5)), rng)
    result = search(
        _kit_task(hebi, original, seed),
        hebi,
        SearchOptions(time_limit_s=240),
        _until_cost(len(original) - 1),
    )
    assert result.evaluation is not None and result.evaluation.ok, result.message
    assert result.cost <= len(original) - 1


@pytest.mark.slow
def test_an_obstacle_on_the_simplest_arm_gives_another_valid_arm(hebi: Catalog) -> None:
    """A ball where the simplest arm's elbow passes makes the search pick another arm."""
    from tests.helpers import ROOT

    task_data = __import__("json").loads((ROOT / "examples" / "weld-seam.json").read_text())
    prepared = prepare(parse_task(task_data), hebi)
    first = search(prepared, hebi, SearchOptions(time_limit_s=60))
    assert first.design is not None and first.evaluation is not None
    arm = build_arm(
        list(zip(first.design.parts(hebi), first.design.chain, strict=True)), prepared.context
    )
    middle = first.evaluation.trajectories[0].frames[12]
    pin.forwardKinematics(arm.model, arm.data, np.array(middle.q_rad))
    elbow = arm.data.oMi[3].translation
    task_data["obstacles"].append(
        {"name": "ball", "sphere": {"radius": 0.05}, "pose": {"xyz": [float(v) for v in elbow]}}
    )
    second = search(parse_task(task_data), hebi, SearchOptions(time_limit_s=60))
    assert second.design is not None and second.design != first.design
    assert second.evaluation is not None and second.evaluation.ok


def test_an_unreachable_frame_gives_no_design_and_is_named(hebi: Catalog) -> None:
    """Frame 3 placed 10 m away: no design, and the result names frame 3."""
    frames = fk_frames(
        kit("A-2085-03", hebi),
        hebi,
        smooth_motion(np.array([0.0, 0.5, 1.0]), np.array([0.5, 0.2, 0.2]), 8),
    )
    frames[3] = {"xyz": [10.0, 0.0, 0.3]}
    result = search(parse_task(task_json("gripper", frames)), hebi, SearchOptions(time_limit_s=30))
    assert result.status == SearchStatus.NOT_FOUND
    assert result.beyond_reach == (("path", (3,)),)
    assert "frames 3 of 'path'" in result.message


def test_the_progress_callback_can_stop_the_search(hebi: Catalog) -> None:
    """A callback that returns True ends the search as cancelled, at once."""
    calls = []

    def stop(progress: Any) -> bool:
        calls.append(progress)
        return True

    prepared = _kit_task(hebi, kit("A-2085-04", hebi), 0)
    result = search(prepared, hebi, SearchOptions(progress_interval_s=0.0), stop)
    assert result.status == SearchStatus.CANCELLED
    assert calls[0].expanded <= 1


def test_the_search_is_deterministic_for_a_seed(tiny: Catalog) -> None:
    """Two searches with one seed return the same design after the same evaluations."""
    prepared = _tiny_task(tiny, TINY_3R, [0.3, 0.8, -0.6], [0.4, 0.3, 0.5])
    a = search(prepared, tiny, SMALL)
    b = search(prepared, tiny, SMALL)
    assert a.design == b.design and a.progress.evaluations == b.progress.evaluations


def test_expanding_nodes_in_batches_keeps_the_optimum(tiny: Catalog) -> None:
    """One node per step or eight: the same optimal cost, proven both ways."""
    prepared = _tiny_task(tiny, TINY_3R, [0.3, 0.8, -0.6], [0.4, 0.3, 0.5], objective="price")
    one = search(prepared, tiny, dataclasses.replace(SMALL, expansion_batch=1))
    eight = search(prepared, tiny, dataclasses.replace(SMALL, expansion_batch=8))
    assert one.status == eight.status == SearchStatus.OPTIMAL
    assert one.cost == pytest.approx(eight.cost)


def test_the_tree_parent_drops_the_last_macro_step(hebi: Catalog) -> None:
    """base > X5-4 > bracket > X5-9: parent base > X5-4; a connector end: the last
    actuator; the first actuator: the base; the base: none."""
    base, a, bracket, b = "base-plate", "X5-4", "X5HeavyRightOutside", "X5-9"
    assert tree_parent(Design.of([base, a, bracket, b]), hebi) == Design.of([base, a])
    assert tree_parent(Design.of([base, a, bracket]), hebi) == Design.of([base, a])
    assert tree_parent(Design.of([base, a]), hebi) == Design.of([base])
    assert tree_parent(Design.of([base]), hebi) is None


@pytest.mark.parametrize("relax", [False, True])
def test_the_search_scores_a_design_as_quick_score_does(hebi: Catalog, relax: bool) -> None:
    """Warm-started from its parents, a node's score in the search equals quick_score's,
    with link lengths relaxed or not (5 nodes with a link, 5 without)."""
    design = kit("A-2085-03", hebi)
    rng = np.random.default_rng(3)
    qs = smooth_motion(rng.uniform(-1, 1, 3), rng.uniform(-0.5, 0.5, 3), 16)
    prepared = prepare(parse_task(task_json("gripper", fk_frames(design, hebi, qs))), hebi)
    scored: dict[Design, SearchNode] = {}
    search(
        prepared,
        hebi,
        dataclasses.replace(SearchOptions(), max_expansions=40, relax_lengths=relax),
        observer=lambda node: scored.setdefault(node.design, node),
    )
    with_link = [d for d in scored if any(c.part_id in hebi.link_families for c in d.chain)]
    without = [d for d in scored if d.dof(hebi) >= 2 and d not in with_link]
    sample = with_link[:5] + without[:5]
    assert len(sample) == 10
    for d in sample:
        alone = quick_score(d, prepared, SearchOptions().quick, relaxed=relax)
        assert alone.frames_reached == scored[d].frames_reached
        assert alone.ik_error == pytest.approx(scored[d].ik_error, rel=1e-9)


def test_the_tree_generates_each_design_once(hebi: Catalog) -> None:
    """Every design below the base plate, to 3 joints, comes from exactly one parent."""
    limits = TreeLimits(max_dof=3, max_parts=16, max_connectors_in_row=2)
    tree = DesignTree(hebi, hebi.part("gripper"), limits)
    frontier = [(Design.of(["base-plate"]), 0)]
    generated: list[Design] = []
    while frontier:
        design, dof = frontier.pop()
        steps: list[MacroStep] = []
        tree.collect(design, 0.0, 0.0, dof, 0, steps, lambda _: 1.0)
        generated.extend(s.design for s in steps)
        frontier.extend(
            (s.design, s.dof)
            for s in steps
            if hebi.part(s.design.chain[-1].part_id).actuator is not None
        )
    assert len(generated) > 1000
    assert len(set(generated)) == len(generated)


def test_the_node_budget_stops_the_search_with_its_gap(hebi: Catalog) -> None:
    """max_nodes = 50: the search stops early, not proven, with a finite lower bound."""
    design = kit("A-2085-04", hebi)
    rng = np.random.default_rng(0)
    qs = smooth_motion(rng.uniform(-1, 1, 4), rng.uniform(-0.6, 0.6, 4), 24)
    prepared = prepare(parse_task(task_json("gripper", fk_frames(design, hebi, qs))), hebi)
    full = search(prepared, hebi, SearchOptions(time_limit_s=60))
    capped = search(prepared, hebi, SearchOptions(time_limit_s=60, max_nodes=50))
    assert full.status == SearchStatus.OPTIMAL
    assert capped.status != SearchStatus.OPTIMAL
    assert 50 <= capped.progress.generated < full.progress.generated
    assert math.isfinite(capped.lower_bound) and capped.lower_bound <= full.cost
