"""The reach bounds (`core.kinematics.reach`): they never turn away a frame a chain
reaches, and they do turn away frames beyond the wrist's reach, and poses a chain of
three or four joints cannot take."""

from __future__ import annotations

import numpy as np
import pytest

from core.kinematics.batch_ik import (
    BatchIk,
    ChainArrays,
    chain_transforms,
    fix_slides,
    forward,
    stack_chains,
)
from core.kinematics.ik import IkOptions
from core.kinematics.prepared import prepare
from core.kinematics.reach import (
    may_reach_few_joints,
    members_may_reach_few_joints,
    within_reach,
)
from core.model.catalog import Catalog, Connection
from core.model.task import parse_task
from core.model.transforms import Pose, rot_x, rot_y, rot_z
from core.search import SearchOptions
from core.search.acceptance import score_settings
from core.search.scoring import ScoreSettings, beyond_reach
from tests.helpers import KITS, enumerate_designs, kit, task_json


def _chains(hebi: Catalog, base: np.ndarray, relaxed: bool = False) -> list[ChainArrays]:
    """The kits' chains; ``relaxed``: their links sliding over their families' lengths."""
    sliding = hebi.sliding_families(True) if relaxed else None
    chains = []
    for name in KITS:
        design = kit(name, hebi)
        parts = list(zip(design.parts(hebi), design.chain, strict=True))
        chains.append(chain_transforms(parts, base, sliding))
    return chains


@pytest.mark.parametrize(("free_axis", "relaxed"), [(None, False), ("z", False), ("x", True)])
def test_every_frame_a_chain_reaches_is_within_its_bound(
    hebi: Catalog, free_axis: str | None, relaxed: bool
) -> None:
    """Kit chains (their links also sliding over their families' lengths) on a base
    turned and raised, at 200 random joint values within limits each: the tcp frames
    they reach, and the same frames moved by up to the tolerance, all pass."""
    rng = np.random.default_rng(7)
    base = np.eye(4)
    base[:3, :3] = rot_z(0.7) @ rot_x(0.2)
    base[:3, 3] = (0.3, -0.2, 0.5)
    tolerance = (0.01, 0.1, free_axis)
    for chain in _chains(hebi, base, relaxed):
        n = len(chain.lower_rad)
        low = np.where(np.isfinite(chain.lower_rad), chain.lower_rad, -np.pi)
        high = np.where(np.isfinite(chain.upper_rad), chain.upper_rad, np.pi)
        q = rng.uniform(low, high, (200, n))
        stacked = stack_chains([chain] * 200)
        tool, _, _ = forward(stacked, q)
        moved = tool.copy()
        moved[:, :3, 3] += rng.normal(size=(200, 3)) * 0.005  # within 1 cm
        moved[:, :3, :3] = moved[:, :3, :3] @ rot_x(0.09)  # within 0.1 rad
        frames = np.concatenate([tool, moved])
        ok = within_reach(stack_chains([chain]), frames, tolerance)
        assert ok.all()


def _turning(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The rotation taking unit vector ``a`` to unit vector ``b`` (not opposite)."""
    axis = np.cross(a, b)
    s, c = float(np.linalg.norm(axis)), float(a @ b)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + k + k @ k * ((1 - c) / s**2)


def test_a_frame_whose_wrist_is_beyond_the_links_is_turned_away(hebi: Catalog) -> None:
    """Kit A-2085-03: a frame 2 m out is beyond reach, one by the base within it; and a
    frame whose tcp is within the links' and tool's length of joint 1 (the plain distance
    bound passes it) but whose tool points at the base, so that its wrist lies beyond
    the links, is turned away; the same point with the tool pointing outward is not."""
    (chain,) = [stack_chains([c]) for c in _chains(hebi, np.eye(4))[:1]]
    fixed = chain.fixed[0]
    n = len(chain.lower_rad[0])
    links = float(np.linalg.norm(fixed[1:n, :3, 3], axis=1).sum())
    v = fixed[n, :3, :3].T @ fixed[n, :3, 3]
    out = np.array([1.0, 0.0, 0.0])
    o_1 = fixed[0, :3, 3]
    frames = np.repeat(np.eye(4)[None], 4, axis=0)
    frames[0, :3, 3] = o_1 + 2.0 * out
    frames[1, :3, 3] = o_1 + 0.1 * out
    for k, direction in ((2, -out), (3, out)):  # wrist = tcp - R* v: beyond it, then before
        frames[k, :3, :3] = _turning(v / np.linalg.norm(v), direction)
        frames[k, :3, 3] = o_1 + (links + 0.5 * float(np.linalg.norm(v))) * out
    ok = within_reach(chain, frames, (0.002, 0.02, None))
    assert ok.tolist() == [[False, True, False, True]]


def _rotation(rng: np.random.Generator, angle_rad: float) -> np.ndarray:
    """A rotation of ``angle_rad`` about a random axis."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle_rad) * k + (1 - np.cos(angle_rad)) * k @ k


@pytest.mark.parametrize("slack_m", [(0.0, 0.0, 0.0), (0.05, 0.02, 0.1)])
def test_every_pose_a_three_or_four_joint_kit_takes_passes_the_joint_search(
    hebi: Catalog, slack_m: tuple[float, float, float]
) -> None:
    """Kits A-2085-03 and -04 on a base turned and raised, at 300 random joint values
    each: the tcp frames they reach, moved by up to the tolerance (9 mm, 0.099 rad) and,
    with a base free to move, shifted within its box, all pass."""
    rng = np.random.default_rng(11)
    base = np.eye(4)
    base[:3, :3] = rot_z(-0.4) @ rot_y(0.3)
    base[:3, 3] = (0.2, 0.1, 0.4)
    chains = [c for c in _chains(hebi, base) if len(c.lower_rad) in (3, 4)]
    assert len(chains) == 2
    for chain in chains:
        q = rng.uniform(-np.pi, np.pi, (300, len(chain.lower_rad)))
        tool, _, _ = forward(stack_chains([chain] * 300), q)
        shift = rng.uniform(-1.0, 1.0, (300, 3)) * np.array(slack_m)
        passed = []
        for k in range(300):
            frame = tool[k].copy()
            frame[:3, 3] += rng.normal(size=3) * 0.003 + shift[k]  # 9 mm at 3 sigma
            frame[:3, :3] = _rotation(rng, 0.099) @ frame[:3, :3]
            ok = may_reach_few_joints(stack_chains([chain]), frame, (0.01, 0.1, None), slack_m)
            passed.append(bool(ok[0]))
        assert all(passed)


def _with_slide(chain: ChainArrays, joint: int, range_m: float) -> ChainArrays:
    """``chain`` with a sliding joint (0 to ``range_m``, along z) inserted before joint
    ``joint`` (its count: after the last joint), right after that joint's fixed
    transform."""
    fixed = np.insert(chain.fixed, joint + 1, np.eye(4), axis=0)
    return ChainArrays(
        fixed,
        np.insert(chain.lower_rad, joint, 0.0),
        np.insert(chain.upper_rad, joint, range_m),
        np.insert(chain.sliding, joint, True),
    )


@pytest.mark.parametrize("joint", [0, 2, 4])
def test_every_pose_a_four_joint_kit_with_a_slide_takes_passes_the_joint_search(
    hebi: Catalog, joint: int
) -> None:
    """Kit A-2085-04 with a 0.3 m slide before joint 1, between joints 2 and 3, or after
    joint 4, at 300 random joint values and slides each: the tcp frames it reaches pass
    at a tolerance of 0.5 mm and 0.002 rad, and moved by up to 9 mm and 0.099 rad at
    1 cm and 0.1 rad; and the search decides such chains (it turns away some frames)."""
    rng = np.random.default_rng(17 + joint)
    (four,) = [c for c in _chains(hebi, np.eye(4)) if len(c.lower_rad) == 4]
    failed, turned = _reached_poses_failing(_with_slide(four, joint, 0.3), rng)
    assert failed == [] and turned > 0


def _reached_poses_failing(chain: ChainArrays, rng: np.random.Generator) -> tuple[list[int], int]:
    """``chain`` (its slides from 0 to 0.3 m) at 300 random joint values: those whose tcp
    frame fails the joint search at 0.5 mm and 0.002 rad, or moved by up to 9 mm and
    0.099 rad fails it at 1 cm and 0.1 rad; and how many of the moved frames, turned
    0.6 rad more, it turns away at 2 mm and 0.02 rad."""
    q = rng.uniform(-np.pi, np.pi, (300, len(chain.lower_rad)))
    q[:, chain.sliding] = rng.uniform(0.0, 0.3, (300, int(chain.sliding.sum())))
    tool, _, _ = forward(stack_chains([chain] * 300), q)
    failed, turned = [], 0
    for k in range(300):
        exact = may_reach_few_joints(stack_chains([chain]), tool[k], (0.0005, 0.002, None))
        frame = tool[k].copy()
        frame[:3, 3] += rng.normal(size=3) * 0.003
        frame[:3, :3] = _rotation(rng, 0.099) @ frame[:3, :3]
        moved = may_reach_few_joints(stack_chains([chain]), frame, (0.01, 0.1, None))
        if not (exact[0] and moved[0]):
            failed.append(k)
        away = frame.copy()
        away[:3, :3] = _rotation(rng, 0.6) @ away[:3, :3]
        turned += not may_reach_few_joints(stack_chains([chain]), away, (0.002, 0.02, None))[0]
    return failed, turned


def _with_slides(chain: ChainArrays, joints: tuple[int, int], range_m: float) -> ChainArrays:
    """``chain`` with two sliding joints (`_with_slide`), before joints ``joints`` of
    ``chain`` (a count past the last: after it)."""
    for joint in sorted(joints, reverse=True):
        chain = _with_slide(chain, joint, range_m)
    return chain


TWO_SLIDES = [(0, 4), (1, 2), (2, 4), (0, 3)]  # before, between, after joints 1 to 4


@pytest.mark.parametrize("joints", TWO_SLIDES)
def test_every_pose_a_four_joint_kit_with_two_slides_takes_passes_the_joint_search(
    hebi: Catalog, joints: tuple[int, int]
) -> None:
    """Kit A-2085-04 with two 0.3 m slides, before, between or after its joints, at 300
    random joint values and slides each: the tcp frames it reaches pass at 0.5 mm and
    0.002 rad, and moved by up to 9 mm and 0.099 rad at 1 cm and 0.1 rad; and the
    search decides such chains (it turns away some frames)."""
    rng = np.random.default_rng(23 + 5 * joints[0] + joints[1])
    (four,) = [c for c in _chains(hebi, np.eye(4)) if len(c.lower_rad) == 4]
    failed, turned = _reached_poses_failing(_with_slides(four, joints, 0.3), rng)
    assert failed == [] and turned > 0


@pytest.mark.parametrize("joints", TWO_SLIDES)
def test_a_kit_with_two_slides_cannot_take_the_poses_the_joint_search_turns_away(
    hebi: Catalog, joints: tuple[int, int]
) -> None:
    """Kit A-2085-04 with two 0.3 m slides: of its tcp frames at 30 random joint values,
    each turned 0.4 rad about a random axis, the joint search turns some away, and IK
    from 256 starts (slides included) reaches none of those."""
    rng = np.random.default_rng(29 + 5 * joints[0] + joints[1])
    (four,) = [c for c in _chains(hebi, np.eye(4)) if len(c.lower_rad) == 4]
    chain = _with_slides(four, joints, 0.3)
    q = rng.uniform(-np.pi, np.pi, (30, 6))
    q[:, chain.sliding] = rng.uniform(0.0, 0.3, (30, 2))
    away = _turned_away(chain, q, rng)
    assert len(away) > 0
    assert [k for k, frame in enumerate(away) if _reached_from_many_starts(chain, frame, 256)] == []


def _turned_away(chain: ChainArrays, q: np.ndarray, rng: np.random.Generator) -> list[np.ndarray]:
    """The tcp frames of ``chain`` at joint values ``q``, each turned 0.4 rad about a
    random axis, that the joint search turns away at 2 mm and 0.02 rad."""
    tool, _, _ = forward(stack_chains([chain] * len(q)), q)
    away = []
    for k in range(len(q)):
        frame = tool[k].copy()
        frame[:3, :3] = _rotation(rng, 0.4) @ frame[:3, :3]
        if not may_reach_few_joints(stack_chains([chain]), frame, (0.002, 0.02, None))[0]:
            away.append(frame)
    return away


def _reached_from_many_starts(chain: ChainArrays, frame: np.ndarray, starts: int) -> bool:
    """Whether IK from ``starts`` random starts brings ``chain`` to ``frame`` (2 mm, 0.02
    rad), with no bound in the way."""
    stacked = stack_chains([chain])
    solver = BatchIk(stacked, IkOptions(first_frame_iterations=200), 0.002, 0.02, None)
    rng = np.random.default_rng(5)
    q0 = rng.uniform(-np.pi, np.pi, (starts, len(chain.lower_rad)))
    q0 = np.clip(q0, chain.lower_rad, chain.upper_rad)  # (slides within their range)
    sol = solver.solve(
        np.zeros(starts, dtype=np.intp), np.broadcast_to(frame, (starts, 4, 4)), q0, 200
    )
    return bool(((sol.position_error_m <= 0.002) & (sol.orientation_error_rad <= 0.02)).any())


def test_the_four_joint_kit_cannot_take_the_poses_the_joint_search_turns_away(
    hebi: Catalog,
) -> None:
    """Kit A-2085-04's tcp positions at 40 random joint values, each with its tool turned
    0.4 rad about a random axis: the joint search turns most away (over 30), and IK from
    256 starts reaches none of those."""
    rng = np.random.default_rng(13)
    (chain,) = [c for c in _chains(hebi, np.eye(4)) if len(c.lower_rad) == 4]
    away = _turned_away(chain, rng.uniform(-np.pi, np.pi, (40, 4)), rng)
    assert len(away) > 30
    assert [k for k, frame in enumerate(away) if _reached_from_many_starts(chain, frame, 256)] == []


def test_no_tiny_design_the_joint_search_turns_away_reaches_the_frame(tiny: Catalog) -> None:
    """Every 3-joint design of the tiny catalog (brute force over its connectors) against
    a frame one of them reaches: those the joint search turns away, IK from 256 starts
    does not bring there; some are turned away, and the one made from is not."""
    designs = [d for d in enumerate_designs(tiny, 3, 1) if d.dof(tiny) == 3]
    chains = [
        chain_transforms(list(zip(d.parts(tiny), d.chain, strict=True)), np.eye(4)) for d in designs
    ]
    made_from = 0
    tool, _, _ = forward(stack_chains([chains[made_from]]), np.array([[0.3, 0.8, -0.6]]))
    frame = tool[0]
    ok = may_reach_few_joints(stack_chains(chains), frame, (0.002, 0.02, None))
    away = np.flatnonzero(~ok)
    assert ok[made_from] and len(away) > 0
    assert [int(k) for k in away if _reached_from_many_starts(chains[k], frame, 256)] == []


@pytest.mark.parametrize(
    ("joints", "slack_m"),
    [((0,), 0.0), ((2,), 0.0), ((4,), 0.05), ((1, 2), 0.0), ((0, 4), 0.05), ((0, 2, 4), 0.0)],
)
def test_the_members_of_a_chain_with_slides_get_the_decisions_of_their_own_searches(
    hebi: Catalog, joints: tuple[int, ...], slack_m: float
) -> None:
    """Kit A-2085-04 with 0.3 m slides before, between or after its joints: at 10 of its
    tcp frames (at random joint values and slides, turned up to 0.3 rad), the search made
    once for 64 members of random lengths decides each as `may_reach_few_joints` decides
    the member's own chain (`fix_slides`), and some are turned away and some not."""
    rng = np.random.default_rng(31 + sum(4**j for j in joints))
    (four,) = [c for c in _chains(hebi, np.eye(4)) if len(c.lower_rad) == 4]
    chain = _with_slides(four, joints, 0.3)
    q = rng.uniform(-np.pi, np.pi, (10, len(chain.lower_rad)))
    q[:, chain.sliding] = rng.uniform(0.0, 0.3, (10, len(joints)))
    tool, _, _ = forward(stack_chains([chain] * 10), q)
    slack = (slack_m, slack_m, 0.0)
    together, alone = [], []
    for k in range(10):
        frame = tool[k].copy()
        frame[:3, :3] = _rotation(rng, 0.03 * k) @ frame[:3, :3]
        lengths_m = rng.uniform(0.0, 0.3, (64, len(joints)))
        members = fix_slides(chain, lengths_m)
        together += list(
            members_may_reach_few_joints(chain, lengths_m, frame, (0.002, 0.02, None), slack)
        )
        alone += list(may_reach_few_joints(members, frame, (0.002, 0.02, None), slack))
    assert together == alone and 0 < sum(alone) < len(alone)


def test_a_grid_of_members_gets_the_decisions_of_their_own_searches(hebi: Catalog) -> None:
    """Kit A-2085-04 with its two links sliding over their family's range, its members on
    a grid of 24 lengths a link (576, as a 24-length catalog makes them), at ten of its
    tcp frames (at random joint values and lengths, moved about 1 cm and turned up to
    0.09 rad): the search made once, through its tree of boxes of lengths, decides each
    member as `may_reach_few_joints` decides its own chain, and some are turned away
    and some not."""
    rng = np.random.default_rng(41)
    families = hebi.sliding_families(True)
    shortest = {member: f.members[0] for f in families.values() for member in f.members}
    parts = []
    for conn in kit("A-2085-04", hebi).chain:
        part_id = shortest.get(conn.part_id, conn.part_id)
        parts.append((hebi.part(part_id), Connection(part_id, conn.orientation_deg)))
    chain = chain_transforms(parts, np.eye(4), families)
    slid = np.flatnonzero(chain.sliding)
    q = rng.uniform(-np.pi, np.pi, (10, len(chain.lower_rad)))
    q[:, slid] = rng.uniform(0.0, chain.upper_rad[slid], (10, len(slid)))
    tool, _, _ = forward(stack_chains([chain] * 10), q)
    grid = np.meshgrid(*(np.linspace(0.0, chain.upper_rad[j], 24) for j in slid), indexing="ij")
    lengths_m = np.stack(grid, axis=-1).reshape(-1, len(slid))
    members = fix_slides(chain, lengths_m)
    together, alone = [], []
    for k in range(10):
        frame = tool[k].copy()
        frame[:3, :3] = _rotation(rng, 0.01 * k) @ frame[:3, :3]
        frame[:3, 3] += rng.normal(size=3) * 0.006
        together += list(members_may_reach_few_joints(chain, lengths_m, frame, (0.002, 0.02, None)))
        alone += list(may_reach_few_joints(members, frame, (0.002, 0.02, None)))
    assert together == alone and 0 < sum(alone) < len(alone)


def _settings(hebi: Catalog, end_effector: str, frames: list[np.ndarray]) -> ScoreSettings:
    """The search's quick-score settings on a one-trajectory task through ``frames``."""
    poses = [Pose.from_matrix(f) for f in frames]
    listed = [{"xyz": list(p.xyz_m), "quat_xyzw": list(p.quat_xyzw)} for p in poses]
    prepared = prepare(parse_task(task_json(end_effector, listed)), hebi)
    return score_settings(prepared, SearchOptions().quick)


def test_a_chain_that_takes_the_first_frame_but_not_the_halfway_one_is_beyond_reach(
    hebi: Catalog,
) -> None:
    """Kit A-2085-04 on nine of its tcp frames (three sampled), the halfway one turned
    0.4 rad, which the joint search turns away and the wrist's reach does not:
    `beyond_reach` flags the chain; with the halfway frame as it was, it does not."""
    rng = np.random.default_rng(37)
    design = kit("A-2085-04", hebi)
    (chain,) = [c for c in _chains(hebi, np.eye(4)) if len(c.lower_rad) == 4]
    stacked = stack_chains([chain])
    tool, _, _ = forward(stack_chains([chain] * 9), rng.uniform(-np.pi, np.pi, (9, 4)))
    own = _settings(hebi, design.chain[-1].part_id, list(tool))
    turned = [tool[4].copy() for _ in range(10)]
    for frame in turned:
        frame[:3, :3] = _rotation(rng, 0.4) @ frame[:3, :3]
    away = next(f for f in turned if not may_reach_few_joints(stacked, f, own.tolerance)[0])
    settings = _settings(hebi, design.chain[-1].part_id, [*tool[:4], away, *tool[5:]])
    (targets,) = settings.trajectories
    sampled = targets.tool_in_world[settings.frames(targets)]
    assert len(sampled) == 3 and within_reach(stacked, sampled, settings.tolerance).all()
    assert beyond_reach(stacked, settings).tolist() == [True]
    assert beyond_reach(stacked, own).tolist() == [False]
