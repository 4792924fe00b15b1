"""The batched IK: kinematics against Pinocchio, Jacobians by finite differences, and
scores that do not depend on how a batch is split."""

from __future__ import annotations

import json

import numpy as np
import pytest

from core.evaluation.solve import evaluate
from core.kinematics.arm import ArmContext, build_arm, tcp_pose
from core.kinematics.batch_ik import ChainIk, chain_arrays, chain_transforms, forward
from core.kinematics.ik import IkSolver
from core.kinematics.prepared import PreparedTask, prepare
from core.model.catalog import Catalog, Connection
from core.model.design import Design
from core.model.parts import PartKind
from core.model.task import parse_task
from core.model.transforms import Pose
from core.search.acceptance import score_settings
from core.search.options import SearchOptions
from core.search.parallel import ParallelScorer
from core.search.scoring import ScoreSettings, score_arrays
from tests.helpers import fk_frames, kit, smooth_motion, task_json

BASE = Pose.from_xyz_rpy((0.1, 0.0, 0.2), (0.0, 0.3, 0.5)).matrix()


def _children(hebi: Catalog, prefix: Design) -> list[Design]:
    """Every connector-then-actuator step below a design, as the search makes them."""
    out = []
    for conn in hebi.children(hebi.part(prefix.chain[-1].part_id)):
        if hebi.part(conn.part_id).kind == PartKind.END_EFFECTOR:
            continue
        for actuator in ("X5-1", "X8-3"):
            out.append(Design((*prefix.chain, conn, Connection(actuator))))
    return out


def _chains(designs: list[Design], hebi: Catalog, ee: str = "gripper") -> list[list]:  # type: ignore[type-arg]
    return [
        [*zip(d.parts(hebi), d.chain, strict=True), (hebi.part(ee), Connection(ee))]
        for d in designs
    ]


def test_batched_forward_kinematics_equals_pinocchio(hebi: Catalog) -> None:
    """Tool frames of 52 chains at random joint values equal Pinocchio's (1e-12)."""
    designs = _children(hebi, Design(kit("A-2085-04", hebi).chain[:4]))
    chains = _chains(designs, hebi)
    stacked = chain_arrays(chains, BASE)
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, stacked.lower_rad.shape)
    tools, _, _ = forward(stacked, q)
    for chain, qi, tool in zip(chains, q, tools, strict=True):
        arm = build_arm(chain, ArmContext(base_in_world=BASE))
        np.testing.assert_allclose(tool, tcp_pose(arm, qi), atol=1e-12)


def test_batched_jacobian_matches_finite_differences(hebi: Catalog) -> None:
    """Each joint's column (z_k × (p - o_k), z_k) matches central differences (1e-6)."""
    design = kit("A-2085-05", hebi)
    chain = chain_arrays([list(zip(design.parts(hebi), design.chain, strict=True))], BASE)
    q = np.random.default_rng(1).uniform(-1, 1, chain.lower_rad.shape)
    tool, axes, origins = forward(chain, q)
    h = 1e-6
    for k in range(q.shape[1]):
        dq = np.zeros_like(q)
        dq[0, k] = h
        plus, _, _ = forward(chain, q + dq)
        minus, _, _ = forward(chain, q - dq)
        velocity = (plus[0, :3, 3] - minus[0, :3, 3]) / (2 * h)
        np.testing.assert_allclose(
            velocity, np.cross(axes[0, k], tool[0, :3, 3] - origins[0, k]), atol=1e-6
        )
        spin = (plus[0, :3, :3] - minus[0, :3, :3]) / (2 * h) @ tool[0, :3, :3].T
        np.testing.assert_allclose([spin[2, 1], spin[0, 2], spin[1, 0]], axes[0, k], atol=1e-6)


def _kit4_task(hebi: Catalog) -> PreparedTask:
    design = kit("A-2085-04", hebi)
    rng = np.random.default_rng(0)
    qs = smooth_motion(rng.uniform(-1, 1, 4), rng.uniform(-0.6, 0.6, 4), 24)
    return prepare(parse_task(task_json("gripper", fk_frames(design, hebi, qs))), hebi)


def _settings(prepared: PreparedTask) -> ScoreSettings:
    return score_settings(prepared, SearchOptions().quick)


def test_a_chain_scores_the_same_alone_in_a_batch_or_on_two_cores(hebi: Catalog) -> None:
    """Scores of 52 children: batched, one by one, and split over 2 processes agree."""
    prepared = _kit4_task(hebi)
    designs = _children(hebi, Design(kit("A-2085-04", hebi).chain[:6]))
    chains = chain_arrays(_chains(designs, hebi), np.eye(4))
    settings = _settings(prepared)
    together = score_arrays(chains, settings)
    alone = [score_arrays(chains.rows(slice(i, i + 1)), settings)[0] for i in range(len(designs))]
    scorer = ParallelScorer(settings, processes=2)
    try:
        split = scorer.score(chains)
    finally:
        scorer.close()
    assert together == split
    assert [s.frames_reached for s in together] == [s.frames_reached for s in alone]
    np.testing.assert_allclose(
        [s.ik_error for s in together], [s.ik_error for s in alone], rtol=1e-9
    )


def test_batched_verdicts_agree_with_the_pinocchio_evaluator(hebi: Catalog) -> None:
    """On the 52 last steps toward kit A-2085-04, both say the same designs reach all."""
    prepared = _kit4_task(hebi)
    designs = _children(hebi, Design(kit("A-2085-04", hebi).chain[:6]))
    chains = chain_arrays(_chains(designs, hebi), np.eye(4))
    batched = [s.all_reached for s in score_arrays(chains, _settings(prepared))]
    scalar = [
        (e.frames_reached == e.frames_evaluated)
        for e in (evaluate(d, prepared, SearchOptions().quick) for d in designs)
    ]
    assert batched == scalar and sum(batched) > 0


def test_bench_task_files_are_what_the_generator_writes() -> None:
    """bench/tasks/*.json equal bench/make_tasks.py's output."""
    from bench.make_tasks import TASKS, tasks

    for name, (task, _) in tasks().items():
        assert json.loads((TASKS / f"{name}.json").read_text()) == json.loads(json.dumps(task))


def test_at_joint_limits_the_compiled_solver_gives_the_pinocchio_solvers_results(
    tiny: Catalog, monkeypatch: pytest.MonkeyPatch
) -> None:
    """tiny's joints stop at ±2.8 rad: solving to poses near the limits from the other
    side, the compiled solver and `core.kinematics.ik.IkSolver` mend the steps that pass a limit
    alike (same joint values 1e-7 rad, errors 1e-9, iterations), and some steps do."""
    import core.kinematics.ik

    mended = []
    bound_step = core.kinematics.ik._bound_step

    def counted(*args: np.ndarray | float) -> np.ndarray:
        out = bound_step(*args)  # type: ignore[arg-type]
        mended.append(not np.array_equal(out, args[4]))
        return out

    monkeypatch.setattr(core.kinematics.ik, "_bound_step", counted)
    design = Design.of(["tbase", "J1", "elbow", "J1", "rod-200", "J1", "tip"])
    chain = list(zip(design.parts(tiny), design.chain, strict=True))
    arm = build_arm(chain, ArmContext(base_in_world=BASE))
    compiled = ChainIk(chain_transforms(chain, BASE), SearchOptions().goal.ik, 0.003, 0.05, None)
    rng = np.random.default_rng(11)
    for _ in range(30):
        goal = rng.choice([-1.0, 1.0], 3) * rng.uniform(2.3, 2.8, 3)
        start = -goal * rng.uniform(0.5, 1.0, 3)
        target = tcp_pose(arm, goal)
        scalar = IkSolver(arm, SearchOptions().goal.ik, 0.003, 0.05, None).solve(target, start, 50)
        fast = compiled.solve(target, start, 50)
        np.testing.assert_allclose(fast.q_rad, scalar.q_rad, atol=1e-7)
        assert fast.position_error_m == pytest.approx(scalar.position_error_m, abs=1e-9)
        assert fast.iterations == scalar.iterations
    assert any(mended)


@pytest.mark.slow
def test_a_slide_stopped_at_its_limit_leaves_the_joints_the_rest(hebi: Catalog) -> None:
    """Generated 5-joint designs beside an obstacle whose relaxed node's IK, clipping its
    slides at the family's lengths, missed the first frame from 64 starts: with the
    step mended at the limits, the acceptance test with lengths relaxed admits them."""
    from bench.recall import feasible_cases, judge
    from core.search.acceptance import Stage

    cases = [feasible_cases(hebi, 5, seed, i + 1, True)[i] for seed, i in ((0, 7), (1, 27))]
    verdicts = [judge(c, hebi, SearchOptions(relax_lengths=True)) for c in cases]
    assert [(v.stage, v.precise) for v in verdicts] == [(Stage.ADMITTED, True)] * 2


@pytest.mark.parametrize("free_axis", [None, "z"])
def test_the_compiled_solver_gives_the_pinocchio_solvers_results(
    hebi: Catalog, free_axis: str | None
) -> None:
    """On 20 of the 52 chains, solving to a reachable pose from a distant start: the
    compiled single-chain solver and `core.kinematics.ik.IkSolver` return the same joint values
    (1e-7 rad), errors (1e-9) and iteration counts."""
    designs = _children(hebi, Design(kit("A-2085-04", hebi).chain[:4]))[:20]
    rng = np.random.default_rng(5)
    for design, chain in zip(designs, _chains(designs, hebi), strict=True):
        arm = build_arm(chain, ArmContext(base_in_world=BASE))
        goal = rng.uniform(-np.pi, np.pi, arm.nq)
        target = tcp_pose(arm, goal)
        start = goal + rng.uniform(-0.4, 0.4, arm.nq)
        options = SearchOptions().goal.ik
        scalar = IkSolver(arm, options, 0.003, 0.05, free_axis).solve(target, start, 50)
        compiled = ChainIk(chain_transforms(chain, BASE), options, 0.003, 0.05, free_axis)
        fast = compiled.solve(target, start, 50)
        np.testing.assert_allclose(fast.q_rad, scalar.q_rad, atol=1e-7)
        assert fast.position_error_m == pytest.approx(scalar.position_error_m, abs=1e-9)
        assert fast.orientation_error_rad == pytest.approx(scalar.orientation_error_rad, abs=1e-9)
        assert fast.iterations == scalar.iterations, design.one_line(hebi)
