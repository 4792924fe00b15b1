"""Link lengths as a continuous variable: families of links, the sliding joint that
relaxes them in the scoring IK, and the search that branches on families."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bench.recall import feasible_cases, judge
from core.kinematics.arm import ArmContext, build_arm, tcp_pose
from core.kinematics.batch_ik import (
    BatchIk,
    ChainArrays,
    chain_arrays,
    chain_transforms,
    fix_slides,
    forward,
    stack_chains,
)
from core.kinematics.ik import IkOptions
from core.kinematics.prepared import prepare
from core.model.catalog import Catalog, Connection
from core.model.design import Design
from core.model.task import parse_task
from core.search import SearchNode, SearchOptions, SearchStatus, astar, search
from core.search.acceptance import Stage, quick_score, relaxed_kind, score_settings
from core.search.scoring import ScoreSettings, beyond_reach, members_beyond_reach
from tests.helpers import (
    ENLARGED,
    accepted_cost,
    brute_force_cost,
    enumerate_designs,
    fk_frames,
    kit,
    rods_task,
    smooth_motion,
    task_json,
    tiny_with_rods,
)


@pytest.fixture(scope="module")
def tiny_rods(tmp_path_factory: pytest.TempPathFactory) -> Catalog:
    """The tiny catalog with five rod lengths (0.125 to 0.425 m) instead of two."""
    return tiny_with_rods(tmp_path_factory.mktemp("tiny-rods"))


def test_hebi_links_form_one_family_per_twist(hebi: Catalog) -> None:
    """HEBI's 20 links are 4 families (one per twist) of the 5 extensions, along x."""
    families = {f.members: f for f in hebi.link_families.values()}
    assert sorted(families) == sorted(
        tuple(f"link-{e}-{t}" for e in (150, 250, 325, 400, 500)) for t in (0, 90, 180, 270)
    )
    for family in families.values():
        assert family.extensions_m == pytest.approx((0.0, 0.1, 0.175, 0.25, 0.35))
        assert family.direction == pytest.approx((1.0, 0.0, 0.0))


def test_brackets_and_actuators_are_in_no_family(hebi: Catalog) -> None:
    """Only links of one twist are grouped: no bracket or actuator has a family."""
    assert {hebi.part(p).kind.value for p in hebi.link_families} == {"link"}


def _relaxed_chain(catalog: Catalog, ids: list[str]) -> ChainArrays:
    """The chain of ``ids`` (the last an end effector) with every family link sliding."""
    parts = [(catalog.part(pid), Connection(pid)) for pid in ids]
    return stack_chains([chain_transforms(parts, np.eye(4), catalog.link_families)])


RELAXED_3R = ["base-plate", "X5-4", "link-150-90", "X8-9", "X5LightLeft", "X5-1", "gripper"]


@pytest.mark.parametrize("member", range(5))
def test_a_sliding_link_at_a_members_extension_is_that_member(hebi: Catalog, member: int) -> None:
    """A 3-joint chain with link(·, π/2) sliding, at member k's extension, has the tool
    frame Pinocchio gives the chain built with member k (1e-12), at random joints."""
    family = hebi.link_families["link-150-90"]
    chain = _relaxed_chain(hebi, RELAXED_3R)
    assert chain.sliding.tolist() == [[False, True, False, False]]
    assert chain.upper_rad[0, 1] == pytest.approx(0.35)
    q = np.random.default_rng(member).uniform(-np.pi, np.pi, 3)
    tool, _, _ = forward(chain, np.array([[q[0], family.extensions_m[member], q[1], q[2]]]))
    concrete = [*RELAXED_3R]
    concrete[2] = family.members[member]
    design = Design.of(concrete)
    arm = build_arm(
        list(zip(design.parts(hebi), design.chain, strict=True)),
        ArmContext(base_in_world=np.eye(4)),
    )
    np.testing.assert_allclose(tool[0], tcp_pose(arm, q), atol=1e-12)


def test_a_sliding_joints_jacobian_column_is_its_axis(hebi: Catalog) -> None:
    """The slide moves the tool along the joint's axis and does not turn it: central
    differences give (axis, 0) (1e-6)."""
    chain = _relaxed_chain(hebi, RELAXED_3R)
    q = np.array([[0.3, 0.12, -0.7, 1.1]])
    _, axes, _ = forward(chain, q)
    h = 1e-6
    dq = np.array([[0.0, h, 0.0, 0.0]])
    plus, _, _ = forward(chain, q + dq)
    minus, _, _ = forward(chain, q - dq)
    np.testing.assert_allclose((plus[0, :3, 3] - minus[0, :3, 3]) / (2 * h), axes[0, 1], atol=1e-6)
    np.testing.assert_allclose(plus[0, :3, :3], minus[0, :3, :3], atol=1e-12)


@pytest.mark.parametrize("objective", ["count", "price", "mass"])
@pytest.mark.parametrize("rod", ["rod-275", "rod-425"])
def test_search_on_five_rods_costs_the_brute_force_minimum(
    tiny_rods: Catalog, objective: str, rod: str
) -> None:
    """On tiny with five rods, the search with lengths relaxed proves optimal exactly the
    brute-force minimum over every design (each rod on its own)."""
    prepared = rods_task(tiny_rods, ["tbase", "J1", "elbow", "J1", rod, "J1", "tip"], objective)
    result = search(prepared, tiny_rods, ENLARGED)
    assert result.status == SearchStatus.OPTIMAL
    assert result.acceptance.link_lengths == "relaxed"
    assert result.cost == pytest.approx(brute_force_cost(prepared, ENLARGED))


def test_every_nodes_bound_is_below_its_cheapest_accepted_design(tiny_rods: Catalog) -> None:
    """With lengths relaxed, each node's f is at most the cost of every accepted design
    below it, whichever rods that design has."""
    prepared = rods_task(tiny_rods, ["tbase", "J1", "elbow", "J1", "rod-275", "J1", "tip"], "price")
    nodes: list[SearchNode] = []
    search(prepared, tiny_rods, ENLARGED, observer=nodes.append)
    family = tiny_rods.link_families["rod-200"]
    shortest = family.members[0]

    def as_node(design: Design, n: int) -> list[str]:  # its first n parts, as the tree has them
        return [shortest if c.part_id in family.members else c.part_id for c in design.chain[:n]]

    accepted: dict[Design, float] = {}
    for complete in enumerate_designs(tiny_rods, 3, 1):
        if len(complete) <= ENLARGED.max_parts:
            cost = accepted_cost(complete, prepared, ENLARGED)
            if math.isfinite(cost):
                accepted[complete] = cost
    assert accepted
    checked = 0
    for node in nodes:
        assert all(c.part_id not in family.members[1:] for c in node.design.chain)
        below = [
            cost
            for d, cost in accepted.items()
            if len(d) > len(node.design) + 1
            and [
                shortest if c.part_id in family.members else c.part_id
                for c in d.chain[: len(node.design)]
            ]
            == [c.part_id for c in node.design.chain]
        ]
        if below:
            assert node.f <= min(below) + 1e-9, node.design.one_line(tiny_rods)
            checked += 1
    assert checked > 0


def test_relaxed_and_plain_searches_prove_the_same_optimum_on_a_kit_motion(
    hebi: Catalog,
) -> None:
    """Kit A-2085-04's own motion: both searches end optimal at the same cost, and the
    relaxed one generates fewer nodes."""
    design = kit("A-2085-04", hebi)
    rng = np.random.default_rng(0)
    qs = smooth_motion(rng.uniform(-1, 1, 4), rng.uniform(-0.6, 0.6, 4), 24)
    prepared = prepare(parse_task(task_json("gripper", fk_frames(design, hebi, qs))), hebi)
    plain = search(prepared, hebi, SearchOptions(time_limit_s=120, relax_lengths=False))
    relaxed = search(prepared, hebi, SearchOptions(time_limit_s=120, relax_lengths=True))
    assert plain.status == relaxed.status == SearchStatus.OPTIMAL
    assert relaxed.cost == plain.cost
    assert relaxed.progress.generated < plain.progress.generated
    assert plain.acceptance.link_lengths == "each"


def test_fixing_the_slides_gives_each_members_own_chain(hebi: Catalog) -> None:
    """`fix_slides` at every pair of extensions of two sliding links gives the arrays
    the members' own chains have (1e-12), without sliding joints."""
    ids = ["base-plate", "X5-4", "link-150-90", "X8-9", "link-150-0", "X5-1", "gripper"]
    relaxed = _relaxed_chain(hebi, ids)
    first, second = hebi.link_families["link-150-90"], hebi.link_families["link-150-0"]
    picks = [(a, b) for a in range(5) for b in range(5)]
    slides = np.array([[first.extensions_m[a], second.extensions_m[b]] for a, b in picks])
    fixed = fix_slides(relaxed.rows(0), slides)
    assert not fixed.sliding.any() and fixed.fixed.shape == (25, 4, 4, 4)
    for row, (a, b) in enumerate(picks):
        concrete = [*ids]
        concrete[2], concrete[4] = first.members[a], second.members[b]
        design = Design.of(concrete)
        own = chain_arrays([list(zip(design.parts(hebi), design.chain, strict=True))], np.eye(4))
        np.testing.assert_allclose(fixed.fixed[row], own.fixed[0], atol=1e-12)


def test_the_members_beyond_reach_are_those_ik_cannot_bring_to_every_sampled_frame(
    hebi: Catalog,
) -> None:
    """A motion one of the 25 members of a relaxed 3-joint chain with two sliding links
    traces: `beyond_reach` flags every other member, and for each, IK from 256 starts
    misses some sampled frame (it brings the traced one to every one)."""
    ids = ["base-plate", "X5-4", "link-150-90", "X8-9", "link-150-0", "X5-1", "gripper"]
    first, second = hebi.link_families["link-150-90"], hebi.link_families["link-150-0"]
    traced = [*ids]
    traced[2], traced[4] = first.members[2], second.members[3]
    qs = smooth_motion(np.array([0.3, 0.8, -0.6]), np.array([0.4, 0.3, 0.5]), 24)
    frames = fk_frames(Design.of(traced), hebi, qs)
    prepared = prepare(parse_task(task_json("gripper", frames)), hebi)
    settings = score_settings(prepared, SearchOptions().quick)
    picks = [(a, b) for a in range(5) for b in range(5)]
    slides = np.array([[first.extensions_m[a], second.extensions_m[b]] for a, b in picks])
    members = fix_slides(_relaxed_chain(hebi, ids).rows(0), slides)
    flagged = np.flatnonzero(beyond_reach(members, settings))
    (targets,) = settings.trajectories
    sampled = targets.tool_in_world[settings.frames(targets)]
    assert flagged.tolist() == [k for k in range(25) if picks[k] != (2, 3)]
    reached = [
        all(_reached_from_many_starts(members.rows(k), frame, settings) for frame in sampled)
        for k in range(25)
    ]
    assert [k for k in range(25) if reached[k]] == [picks.index((2, 3))]


def test_the_members_screened_from_their_lengths_are_flagged_as_their_chains_are(
    hebi: Catalog,
) -> None:
    """The 25 members of the relaxed 3-joint chain with two sliding links, on a motion
    one of them traces, at 3 cm and 0.3 rad: `members_beyond_reach`, the joint search made from
    their lengths first, flags the members `beyond_reach` flags on their own chains, and
    gives the chains of the others as `fix_slides` makes them."""
    ids = ["base-plate", "X5-4", "link-150-90", "X8-9", "link-150-0", "X5-1", "gripper"]
    first, second = hebi.link_families["link-150-90"], hebi.link_families["link-150-0"]
    traced = [*ids]
    traced[2], traced[4] = first.members[1], second.members[2]
    qs = smooth_motion(np.array([0.3, 0.8, -0.6]), np.array([0.4, 0.3, 0.5]), 24)
    frames = fk_frames(Design.of(traced), hebi, qs)
    tolerance = {"position": 0.03, "orientation": 0.3}
    prepared = prepare(parse_task(task_json("gripper", frames, tolerance=tolerance)), hebi)
    settings = score_settings(prepared, SearchOptions().quick)
    slides = np.array([[a, b] for a in first.extensions_m for b in second.extensions_m])
    relaxed = _relaxed_chain(hebi, ids).rows(0)
    hopeless, chains = members_beyond_reach(relaxed, slides, settings)
    own = beyond_reach(fix_slides(relaxed, slides), settings)
    assert hopeless.tolist() == own.tolist() and 0 < own.sum() < 25
    np.testing.assert_array_equal(chains.fixed, fix_slides(relaxed, slides[~own]).fixed)


def _reached_from_many_starts(
    chain: ChainArrays, frame: np.ndarray, settings: ScoreSettings
) -> bool:
    """Whether IK from 256 random starts brings ``chain`` to ``frame`` within the
    tolerances of ``settings``, with no bound in the way."""
    position_m, orientation_rad, free_axis = settings.tolerance
    solver = BatchIk(
        stack_chains([chain]),
        IkOptions(first_frame_iterations=200),
        position_m,
        orientation_rad,
        free_axis,
    )
    q0 = np.random.default_rng(5).uniform(-np.pi, np.pi, (256, len(chain.lower_rad)))
    sol = solver.solve(np.zeros(256, dtype=np.intp), np.broadcast_to(frame, (256, 4, 4)), q0, 200)
    return bool(
        (
            (sol.position_error_m <= position_m) & (sol.orientation_error_rad <= orientation_rad)
        ).any()
    )


@pytest.mark.parametrize(("joints", "index"), [(5, 9), (5, 11)])
def test_a_member_is_scored_when_its_relaxed_node_reaches_only_the_first_frames(
    hebi: Catalog, joints: int, index: int
) -> None:
    """A generated design whose relaxed node loses the path after the first frame (the
    slides wander) is still admitted with lengths relaxed, and checks out."""
    case = feasible_cases(hebi, joints, 0, 12)[index]
    prepared = prepare(case.task, hebi)
    stem = Design(case.design.chain[:-1])
    quick = SearchOptions().quick
    node = quick_score(relaxed_kind(stem, hebi), prepared, quick, relaxed=True)
    assert node.first_frames_reached and not node.all_reached
    verdict = judge(case, hebi, SearchOptions(relax_lengths=True))
    assert (verdict.stage, verdict.precise) == (Stage.ADMITTED, True)


@pytest.mark.parametrize("objective", ["count", "price"])
def test_members_the_greedy_dive_leaves_are_covered_by_the_proof(
    tiny_rods: Catalog, objective: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """With the dive quick-scoring one member of each relaxed completion (not 256), the
    rest left for the completion's thorough score: on tiny with five rods the search
    still proves exactly the brute-force minimum."""
    monkeypatch.setattr(astar, "GREEDY_MEMBERS", 1)
    prepared = rods_task(
        tiny_rods, ["tbase", "J1", "rod-275", "J1", "rod-425", "J1", "tip"], objective
    )
    result = search(prepared, tiny_rods, ENLARGED)
    assert result.status == SearchStatus.OPTIMAL
    assert result.cost == pytest.approx(brute_force_cost(prepared, ENLARGED))
