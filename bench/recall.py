"""Recall and precision of the search's acceptance test, on designs that can do their task.

`feasible_cases` makes, per seed, random designs of a catalog's tree (random walks of
macro steps, a flange end effector) and for each a task it can do by construction: the
tool poses of a smooth two-sine joint motion (24 frames, 3 mm / 0.05 rad), checked to
stay clear of itself and above the floor, with some assignment of actuator variants
carrying its static loads and its timed motion within every joint's envelope and
rating; with ``obstacles``, a sphere placed near the path at least 3 cm from the arm at
every frame. `recall_benchmark` runs the acceptance test as the search runs it on each
case (`core.search.acceptance.acceptance_test`): with the quick score alone, the
default (with the thorough score and link lengths relaxed), and with each link length
scored on its own (`SearchOptions.relax_lengths` False), and tallies what it admits and, by
stage and cause, what it turns away; every admitted design is checked again by
`independent_check` (many starts, every frame, the path's poses, contacts at the frames
and between them).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from core.evaluation.solve import EvaluatorOptions, evaluate
from core.kinematics.arm import (
    ArmContext,
    ArmModel,
    build_arm,
    colliding_pairs,
    least_distances,
    tcp_pose,
)
from core.kinematics.prepared import PreparedTask, prepare
from core.model.catalog import Catalog, Connection, get_catalog
from core.model.design import Design
from core.model.objective import part_cost
from core.model.parts import Part, PartKind
from core.model.task import Task, parse_task
from core.model.transforms import IDENTITY, Pose
from core.motion.dynamics import DynamicsOptions, check_motion
from core.search import SearchOptions
from core.search.acceptance import Stage, acceptance_test
from core.search.tree import DesignTree, MacroStep, TreeLimits
from core.search.variants import assign_variants

FRAMES = 24
TOLERANCE = {"position": 0.003, "orientation": 0.05}
END_EFFECTOR = "flange"
CLEARANCE_M = 0.03
SELF_CLEARANCE_M = 0.005
FLOOR_M = 0.02  # every joint and the tool at least this high (m)


@dataclass(frozen=True, slots=True)
class RecallCase:
    """A design (representative actuators, as the search sees it), a task it can do,
    and the joint path (rad, frames × joints) that does it."""

    design: Design
    task: Task
    joints: int
    seed: int
    index: int
    path_rad: NDArray[np.float64]


def _random_design(
    catalog: Catalog, tree: DesignTree, rng: np.random.Generator, joints: int
) -> Design | None:
    """A random walk of ``joints`` macro steps from a random base, then the flange."""
    bases = catalog.of_kind(PartKind.BASE)
    design = Design((Connection(bases[int(rng.integers(len(bases)))].id),))
    for dof in range(joints):
        steps: list[MacroStep] = []
        tree.collect(design, 0.0, 0.0, dof, 0, steps, lambda _: 0.0)
        steps = [s for s in steps if s.dof == dof + 1]
        if not steps:
            return None
        design = steps[int(rng.integers(len(steps)))].design
    if not tree.takes_end_effector(design.chain[-1].part_id):
        return None
    return design.append(Connection(END_EFFECTOR))


def _joint_path(arm: ArmModel, rng: np.random.Generator) -> NDArray[np.float64]:
    """q(s) = q0 + a·sin(2πs + φ) + b·sin(4πs + ψ), s in [0, 1], within the limits."""
    n = arm.nq
    s = np.linspace(0.0, 1.0, FRAMES)[:, None]
    lo = np.where(arm.limited, arm.lower_rad, -math.pi)
    hi = np.where(arm.limited, arm.upper_rad, math.pi)
    q0 = rng.uniform(lo, hi)
    a, b = rng.uniform(0.15, 0.5, n), rng.uniform(0.0, 0.2, n)
    phase, phase2 = rng.uniform(0, 2 * math.pi, n), rng.uniform(0, 2 * math.pi, n)
    path = q0 + a * np.sin(2 * math.pi * s + phase) + b * np.sin(4 * math.pi * s + phase2)
    return np.asarray(np.clip(path, lo, hi))


def _clear(arm: ArmModel, path: NDArray[np.float64]) -> bool:
    """No contact (self or obstacle) at the frames and halfway between them."""
    between = (path[1:] + path[:-1]) / 2.0
    return not any(colliding_pairs(arm, q) for q in np.concatenate([path, between]))


def _self_clear(arm: ArmModel, path: NDArray[np.float64]) -> bool:
    """At least `SELF_CLEARANCE_M` between the arm's parts at the frames and between them:
    a solution within the tolerances must not touch where the construction only grazes."""
    groups = {"self": list(arm.self_pairs)}
    between = (path[1:] + path[:-1]) / 2.0
    return all(
        least_distances(arm, q, groups)["self"] >= SELF_CLEARANCE_M
        for q in np.concatenate([path, between])
    )


def _above_floor(arm: ArmModel, path: NDArray[np.float64]) -> bool:
    for q in path:
        pin.framesForwardKinematics(arm.model, arm.data, q)
        heights = [arm.data.oMi[j].translation[2] for j in range(1, arm.model.njoints)]
        heights.append(arm.data.oMf[arm.tcp_frame].translation[2])
        if min(heights) < FLOOR_M:
            return False
    return True


def _task(frames: list[Pose], obstacle: dict[str, Any] | None) -> Task:
    data: dict[str, Any] = {
        "name": "recall",
        "end_effector": END_EFFECTOR,
        "trajectories": [
            {
                "name": "path",
                "frames": [{"xyz": list(p.xyz_m), "quat_xyzw": list(p.quat_xyzw)} for p in frames],
            }
        ],
        "tolerance": TOLERANCE,
        "obstacles": [obstacle] if obstacle else [],
    }
    return parse_task(data)


def _sphere_near(
    catalog: Catalog,
    parts: list[tuple[Part, Connection]],
    path: NDArray[np.float64],
    tool_m: NDArray[np.float64],
    rng: np.random.Generator,
) -> dict[str, Any] | None:
    """A sphere near the tool path, at least `CLEARANCE_M` from the arm everywhere."""
    lo, hi = tool_m.min(axis=0) - 0.15, tool_m.max(axis=0) + 0.15
    for _ in range(20):
        radius = float(rng.uniform(0.03, 0.08))
        centre = rng.uniform(lo, hi)
        centre[2] = max(centre[2], radius + FLOOR_M)
        obstacle = {
            "name": "ball",
            "sphere": {"radius": radius},
            "pose": {"xyz": [float(v) for v in centre]},
        }
        with_ball = build_arm(parts, prepare(_task([IDENTITY], obstacle), catalog).context)
        pairs = list(with_ball.obstacle_pairs)
        if all(
            least_distances(with_ball, q, {"ball": pairs})["ball"] >= CLEARANCE_M
            for q in np.concatenate([path, (path[1:] + path[:-1]) / 2.0])
        ):
            return obstacle
    return None


def feasible_cases(
    catalog: Catalog, joints: int, seed: int, count: int, obstacles: bool = False
) -> list[RecallCase]:
    """``count`` designs of ``joints`` joints, each with a task it can do; deterministic
    per (catalog, joints, seed, obstacles)."""
    rng = np.random.default_rng([seed, joints, int(obstacles)])
    limits = SearchOptions()
    tree = DesignTree(
        catalog,
        catalog.part(END_EFFECTOR),
        TreeLimits(limits.max_dof, limits.max_parts, limits.max_connectors_in_row),
    )
    cases: list[RecallCase] = []
    attempts = 0
    while len(cases) < count:
        attempts += 1
        if attempts > 200 * count:
            raise RuntimeError(f"could not make {count} feasible {joints}-joint cases")
        design = _random_design(catalog, tree, rng, joints)
        if design is None:
            continue
        parts = list(zip(design.parts(catalog), design.chain, strict=True))
        arm = build_arm(parts, ArmContext())
        path = _joint_path(arm, rng)
        if not _self_clear(arm, path) or not _above_floor(arm, path):
            continue
        tool = np.array([tcp_pose(arm, q) for q in path])
        obstacle = None
        if obstacles:
            obstacle = _sphere_near(catalog, parts, path, tool[:, :3, 3], rng)
            if obstacle is None:
                continue
        task = _task([Pose.from_matrix(m) for m in tool], obstacle)
        prepared = prepare(task, catalog)
        if not _carries(design, prepared, path):
            continue
        cases.append(RecallCase(design, task, joints, seed, len(cases), path))
    return cases


def _carries(design: Design, prepared: PreparedTask, path: NDArray[np.float64]) -> bool:
    """Some variant assignment carries the static loads along ``path`` and times it."""
    catalog = prepared.catalog
    choice = assign_variants(
        design,
        catalog,
        prepared.context,
        [path],
        None,
        lambda p: part_cost(catalog.part(p), "count"),
    )
    return any(
        check_motion(candidate, prepared, [path], DynamicsOptions()).ok
        for candidate, _ in choice.ranked[:2]
    )


# -- measuring -------------------------------------------------------------------------------
# the oracle for designs turned away: the evaluator with many starts and branches
THOROUGH = EvaluatorOptions(
    seeds=64, branches=8, clearance=False, check_torque=False, dynamics=None
)


@dataclass(frozen=True, slots=True)
class Verdict:
    """What the acceptance test said of one case: the stage it ended at, the first
    reason, and whether an admitted design passed `independent_check`."""

    case: RecallCase
    stage: Stage
    cause: str
    precise: bool | None
    seconds: float


def _cause_of(reason: str) -> str:
    """A short cause for a table: the reason's kind, without its figures."""
    for key, cause in (
        ("thorough score", "no branch reaches every frame"),
        ("quick score", "quick score misses a frame"),
        ("collide", "contact"),
        ("hits obstacle", "contact"),
        ("out of reach", "a frame not reached"),
        ("jump", "a joint jumps between frames"),
        ("limit", "joint limit"),
        ("static torque", "static torque"),
        ("misses frame", "simulated tracking"),
    ):
        if key in reason:
            return cause
    return reason.split(":")[0][:40]


def judge(case: RecallCase, catalog: Catalog, options: SearchOptions | None = None) -> Verdict:
    """Run the search's acceptance test on one case, with the search's options."""
    options = options or SearchOptions()
    prepared = prepare(case.task, catalog)
    started = time.perf_counter()
    acceptance = acceptance_test(
        case.design,
        prepared,
        dataclasses.replace(options.quick, seed=options.seed),
        dataclasses.replace(options.goal, seed=options.seed, check_speed=False),
        options.thorough,
        lambda p: part_cost(catalog.part(p), case.task.objective),
        options.relax_lengths,
    )
    seconds = time.perf_counter() - started
    choice = acceptance.choice
    if choice.design is None:
        return Verdict(case, acceptance.stage, _cause_of(choice.reason), None, seconds)
    precise = independent_check(choice.design, prepared, acceptance.starts)
    return Verdict(case, acceptance.stage, "", precise, seconds)


def independent_check(
    design: Design, prepared: PreparedTask, starts: Sequence[Sequence[NDArray[np.float64]]] = ()
) -> bool:
    """The design does the task: an evaluation with many starts (and the branches the
    acceptance passed from) passes, and its joint path, checked afresh, puts the tool
    within tolerance at every frame (Pinocchio's forward kinematics), stays within the
    limits and clear of contact at the frames and halfway between them."""
    evaluation = evaluate(design, prepared, THOROUGH, starts)
    if not evaluation.ok:
        return False
    catalog = prepared.catalog
    arm = build_arm(list(zip(design.parts(catalog), design.chain, strict=True)), prepared.context)
    tol = prepared.task.tolerance
    for targets, trajectory in zip(prepared.targets, evaluation.trajectories, strict=True):
        path = np.array([f.q_rad for f in trajectory.frames])
        if len(path) != len(targets):
            return False
        for q, target in zip(path, targets.tool_in_world, strict=True):
            tool = tcp_pose(arm, q)
            if np.linalg.norm(tool[:3, 3] - target[:3, 3]) > tol.position + 1e-9:
                return False
            cos = (np.trace(tool[:3, :3].T @ target[:3, :3]) - 1.0) / 2.0
            if math.acos(max(-1.0, min(1.0, cos))) > tol.orientation + 1e-9:
                return False
        if np.any(path < arm.lower_rad - 1e-9) or np.any(path > arm.upper_rad + 1e-9):
            return False
        if not _clear(arm, path):
            return False
    return True


def passed_thorough(verdict: Verdict, catalog: Catalog) -> bool:
    """Whether the thorough evaluator accepts a case the acceptance test turned away."""
    return evaluate(verdict.case.design, prepare(verdict.case.task, catalog), THOROUGH).ok


def _tally(verdicts: list[Verdict], catalog: Catalog, oracle: bool) -> dict[str, Any]:
    admitted = [v for v in verdicts if v.stage == Stage.ADMITTED]
    rejected = [v for v in verdicts if v.stage != Stage.ADMITTED]
    return {
        "admitted": len(admitted),
        "precise": sum(1 for v in admitted if v.precise),
        "causes": dict(Counter(f"{v.stage}: {v.cause}" for v in rejected).most_common()),
        "thorough_passed": sum(1 for v in rejected if passed_thorough(v, catalog))
        if oracle
        else None,
        "median_ms": 1e3 * float(np.median([v.seconds for v in verdicts])),
    }


def recall_benchmark(
    joints: Sequence[int] = (3, 4, 5, 6, 7),
    seeds: Sequence[int] = (0, 1),
    per_seed: int = 40,
    obstacles: Sequence[bool] = (False, True),
    catalog_name: str = "hebi-x",
) -> dict[str, Any]:
    """Rows per joint count and obstacle setting: the acceptance test with the quick score
    alone, the default (the thorough score too, link lengths relaxed) and each link
    length its own branch, on the same cases, and a table."""
    catalog = get_catalog(catalog_name)
    default = SearchOptions()
    quick = dataclasses.replace(default, thorough=None, relax_lengths=False)
    each = dataclasses.replace(default, relax_lengths=False)
    rows = []
    for with_obstacle in obstacles:
        for n in joints:
            cases = [
                c
                for seed in seeds
                for c in feasible_cases(catalog, n, seed, per_seed, with_obstacle)
            ]
            rows.append(
                {
                    "joints": n,
                    "obstacles": with_obstacle,
                    "feasible": len(cases),
                    "quick": _tally([judge(c, catalog, quick) for c in cases], catalog, False),
                    "default": _tally([judge(c, catalog, default) for c in cases], catalog, True),
                    "each": _tally([judge(c, catalog, each) for c in cases], catalog, False),
                }
            )
    return {"rows": rows, "text": recall_table(rows, seeds, per_seed)}


def recall_table(rows: list[dict[str, Any]], seeds: Sequence[int], per_seed: int) -> str:
    """The Markdown table of `recall_benchmark`'s rows."""
    lines = [
        f"{per_seed} random designs per seed (seeds {', '.join(str(s) for s in seeds)}), each "
        f"with a task it can do by construction ({FRAMES} frames, 3 mm / 0.05 rad; with "
        "obstacles, a sphere near the path); the acceptance test as the search runs it: with "
        "the quick score alone gating the goal check, the default (a completion the quick "
        "score turns away is scored thoroughly; link lengths relaxed), and the default with "
        "each link length its own branch (`relax_lengths=False`); precision: admitted "
        "designs that "
        "pass the independent check (many starts, every frame, poses and contacts checked "
        "afresh, halfway between frames too); the last column counts the rejected designs "
        "the evaluator with 64 starts and 8 branches accepts.",
        "",
        "| joints | obstacle | feasible | admitted, quick alone | recall, quick alone | "
        "admitted | recall | precision | turned away, by stage: cause | ms per design, "
        "quick alone / default | rejected, accepted by 64 starts | recall, each length | "
        "precision, each length |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        b, n, x = r["quick"], r["default"], r["each"]
        causes = "; ".join(f"{k} ({v})" for k, v in n["causes"].items()) or "—"
        precision = f"{n['precise']}/{n['admitted']}"
        lines.append(
            f"| {r['joints']} | {'yes' if r['obstacles'] else 'no'} | {r['feasible']} | "
            f"{b['admitted']} | {100 * b['admitted'] / r['feasible']:.1f} % | {n['admitted']} | "
            f"{100 * n['admitted'] / r['feasible']:.1f} % | {precision} | {causes} | "
            f"{b['median_ms']:.0f} / {n['median_ms']:.0f} | {n['thorough_passed']} | "
            f"{100 * x['admitted'] / r['feasible']:.1f} % | {x['precise']}/{x['admitted']} |"
        )
    return "\n".join(lines)


def main() -> int:
    """``python -m bench.recall [--joints 3,4,5,6,7] [--per-seed 40] [--seeds 0,1]``: the
    recall table alone (`python -m bench` also runs it)."""
    import argparse

    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--joints", default="3,4,5,6,7")
    parser.add_argument("--per-seed", type=int, default=40)
    parser.add_argument("--seeds", default="0,1")
    parser.add_argument("--no-obstacles", action="store_true")
    args = parser.parse_args()
    result = recall_benchmark(
        joints=tuple(int(j) for j in args.joints.split(",")),
        seeds=tuple(int(s) for s in args.seeds.split(",")),
        per_seed=args.per_seed,
        obstacles=(False,) if args.no_obstacles else (False, True),
    )
    print(result["text"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
