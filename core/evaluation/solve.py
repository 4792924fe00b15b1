"""The evaluator: can this design do this task, and if not, why?

For each trajectory: solve the first frame from seeded starts, follow the trajectory
warm-starting frame to frame from each distinct first-frame solution (a *branch*) until
one branch passes, then check collisions, joint steps and speeds on it. A solution in
contact at the first frame cannot pass: its branch is followed only when no other
passes, to report the best failure. Static torques
are checked over every chosen frame, with the payload at the tool. Deterministic: the
seeds come from ``options.seed``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from core.budget import Budget, check
from core.evaluation.cycle import Stop, home_stop, plan_cycle
from core.evaluation.judge import Branch, static_loads, trajectory_reasons, trajectory_result
from core.evaluation.result import Evaluation, FrameResult, TrajectoryResult
from core.kinematics.arm import ArmModel, build_arm, colliding_pairs, least_distances
from core.kinematics.batch_ik import ChainArrays, ChainIk, chain_transforms
from core.kinematics.ik import IkOptions, IkResult, IkSolver, orientation_weight
from core.kinematics.prepared import PreparedTask
from core.model.catalog import Connection
from core.model.design import Design
from core.model.parts import Part
from core.model.reasons import Reason, ReasonCode
from core.model.targets import Targets, ToolLoad, between, sampled_frames
from core.model.transforms import wrap_rad
from core.motion.dynamics import DynamicsOptions, check_motion
from core.motion.planning import PathChecker, PlanningOptions
from core.motion.results import CyclePlan


@dataclass(frozen=True, slots=True)
class EvaluatorOptions:
    """Settings of an evaluation.

    ``seeds``: first-frame starts tried per trajectory (the first is q = 0, the others
    uniform in [-π, π] from ``seed``); ``branches``: distinct first-frame solutions
    followed before giving up. ``max_joint_step_rad``: the largest joint change allowed
    between consecutive frames (a larger one means the arm flips branch). ``clearance``:
    compute distances (m) to obstacles, not only contact. ``frame_stride``: solve every
    n-th frame only (a cheap score for search), at most about ``max_sampled_frames`` of a
    trajectory (`core.model.targets.sampled_frames`). ``stop_at_first_failure``: give up a
    branch at its first failing frame (only for a goal check: it ruins the score).
    ``recovery_substeps``: when a frame fails from the previous frame's solution, it is
    solved again through that many poses interpolated between the two targets, each
    warm-started from the last (the arm's own continuous branch, where the direct step
    was too long for the solver); 1 turns recovery off. ``planning``: how the transitions
    of a task with a cycle are planned (`core.motion.planning`); ``cycle_branches``: the
    passing branches of a trajectory weighed for the cycle (`core.evaluation.cycle`).
    """

    ik: IkOptions = field(default_factory=IkOptions)
    seeds: int = 8
    branches: int = 3
    seed: int = 0
    max_joint_step_rad: float = 0.5
    check_collisions: bool = True
    clearance: bool = True
    check_torque: bool = True
    check_speed: bool = True
    frame_stride: int = 1
    max_sampled_frames: int | None = None
    stop_at_first_failure: bool = False
    distinct_solution_rad: float = 0.2
    recovery_substeps: int = 4
    dynamics: DynamicsOptions | None = field(default_factory=DynamicsOptions)
    planning: PlanningOptions = field(default_factory=PlanningOptions)
    cycle_branches: int = 4


class _Run:
    """One evaluation's state: the built arm, the solver, and counters."""

    def __init__(
        self,
        arm: ArmModel,
        chain: ChainArrays,
        prepared: PreparedTask,
        parts: Sequence[Part],
        options: EvaluatorOptions,
        starts: Sequence[Sequence[NDArray[np.float64]]] = (),
        budget: Budget | None = None,
    ) -> None:
        tol = prepared.task.tolerance
        self.budget = budget
        self.starts = starts
        self.arm = arm
        self.parts = parts
        self.options = options
        self.prepared = prepared
        self.errors = IkSolver(arm, options.ik, tol.position, tol.orientation, tol.free_axis)
        self.solver = ChainIk(chain, options.ik, tol.position, tol.orientation, tol.free_axis)
        # a solution in contact is refined to these (tighter) settings before it fails:
        # within the tolerances, a solution may drift into a contact the path avoids
        fine = dataclasses.replace(options.ik, converged_fraction=0.02, min_improvement=1e-3)
        self.fine = ChainIk(chain, fine, tol.position, tol.orientation, tol.free_axis)
        self.tol_p = tol.position
        self.tol_o = tol.orientation
        self.w = orientation_weight(options.ik, tol.orientation)
        self.lowest_rad = arm.lower_rad - 1e-9  # the joint limits, as a frame checks them
        self.highest_rad = arm.upper_rad + 1e-9
        self.iterations = 0
        self.branches = 0  # branches followed, over all trajectories
        self.rng = np.random.default_rng(options.seed)

    # -- one frame ----------------------------------------------------------------------
    def contacts(self, q: NDArray[np.float64]) -> tuple[str, ...]:
        arm = self.arm
        if not self.options.check_collisions or not arm.geometry.collisionPairs:
            return ()
        gm = arm.geometry
        hits: list[str] = []
        pairs = gm.collisionPairs
        n_arm = arm.arm_geometry_count
        for k in colliding_pairs(arm, q):
            first, second = pairs[k].first, pairs[k].second
            if second >= n_arm:
                tag = arm.obstacle_names[second - n_arm]
            else:
                a = self.parts[arm.geometry_parts[first]].id
                b = self.parts[arm.geometry_parts[second]].id
                tag = f"self:{a}/{b}"
            if tag not in hits:
                hits.append(tag)
        return tuple(hits)

    def clearances(self, q: tuple[float, ...]) -> tuple[tuple[str, float], ...]:
        """Least distance (m) to each obstacle and to the arm itself at ``q``."""
        arm = self.arm
        if not self.options.clearance or not arm.geometry.collisionPairs:
            return ()
        pairs = arm.geometry.collisionPairs
        n_arm = arm.arm_geometry_count
        groups: dict[str, list[int]] = {name: [] for name in arm.obstacle_names}
        for k in arm.obstacle_pairs:
            groups[arm.obstacle_names[pairs[k].second - n_arm]].append(k)
        if arm.self_pairs:
            groups["self"] = list(arm.self_pairs)
        return tuple(least_distances(arm, np.array(q), groups).items())

    def frame(self, q: NDArray[np.float64], p_err: float, o_err: float) -> FrameResult:
        reached = p_err <= self.tol_p and o_err <= self.tol_o
        hits = self.contacts(q) if reached else ()
        within = bool(((q >= self.lowest_rad) & (q <= self.highest_rad)).all())
        return FrameResult(tuple(q.tolist()), p_err, o_err, reached, hits, (), within)

    # -- one trajectory -----------------------------------------------------------------
    def first_frame_starts(self, trajectory: int) -> list[NDArray[np.float64]]:
        n = self.arm.nq
        given = self.starts[trajectory] if trajectory < len(self.starts) else ()
        starts = [np.asarray(q, dtype=np.float64).reshape(n) for q in given] + [np.zeros(n)]
        for _ in range(self.options.seeds - 1):
            lo = np.where(self.arm.limited, self.arm.lower_rad, -math.pi)
            hi = np.where(self.arm.limited, self.arm.upper_rad, math.pi)
            starts.append(self.rng.uniform(lo, hi))
        return starts

    def follow(self, targets: Targets, q0: NDArray[np.float64], first_frame: FrameResult) -> Branch:
        """The branch from ``q0``, the first frame's solution, checked as ``first_frame``."""
        self.branches += 1
        opt = self.options
        base = self.prepared.context.base_in_world[:3, 3]
        indices = sampled_frames(targets, opt.frame_stride, opt.max_sampled_frames, base)
        frames = [first_frame]
        failed = 0 if self._frame_ok(first_frame, None) else 1
        error = first_frame.position_error_m + self.w * first_frame.orientation_error_rad
        q = q0
        for pos in range(1, len(indices)):
            if failed and opt.stop_at_first_failure:
                break
            check(self.budget)
            result = self.solver.solve(
                targets.tool_in_world[indices[pos]], q, opt.ik.max_iterations
            )
            self.iterations += result.iterations
            fr = self.frame(result.q_rad, result.position_error_m, result.orientation_error_rad)
            if not self._frame_ok(fr, frames[-1]) and opt.recovery_substeps > 1:
                again = self.recover(targets, indices[pos - 1], indices[pos], q)
                recovered = self.frame(
                    again.q_rad, again.position_error_m, again.orientation_error_rad
                )
                if self._frame_ok(recovered, frames[-1]):  # else the direct step's failure
                    result, fr = again, recovered
            if fr.collisions:
                target = targets.tool_in_world[indices[pos]]
                result = self.fine.solve(target, result.q_rad, opt.ik.max_iterations)
                self.iterations += result.iterations
                fr = self.frame(result.q_rad, result.position_error_m, result.orientation_error_rad)
            frames.append(fr)
            error += result.position_error_m + self.w * result.orientation_error_rad
            if not self._frame_ok(fr, frames[-2]):
                failed += 1
            q = result.q_rad
        return Branch(frames, indices[: len(frames)], failed, error)

    def recover(
        self, targets: Targets, before: int, index: int, q: NDArray[np.float64]
    ) -> IkResult:
        """Frame ``index`` solved through poses interpolated from the target of frame
        ``before`` (solved at ``q``), each from the last solution."""
        steps = self.options.recovery_substeps
        start, end = targets.tool_in_world[before], targets.tool_in_world[index]
        result = None
        for k in range(1, steps + 1):
            target = between(start, end, k / steps)
            result = self.solver.solve(target, q, self.options.ik.max_iterations)
            self.iterations += result.iterations
            q = result.q_rad
        assert result is not None
        return result

    def _first_frame(
        self, first: NDArray[np.float64], start: NDArray[np.float64], given: bool
    ) -> IkResult:
        """The first frame solved from ``start``; a ``given`` start that is already a
        solution is kept as it is (the solver would move it on towards no error at all,
        maybe into a contact the branch it came from avoids: the result's evaluation would
        then not find the branch its goal check passed on)."""
        if given:
            p, o = self.errors.errors(start, first)
            if p <= self.tol_p and o <= self.tol_o:
                return IkResult(start, p, o, 0)
        return self.solver.solve(first, start, self.options.ik.first_frame_iterations)

    def _frame_ok(self, fr: FrameResult, previous: FrameResult | None) -> bool:
        if not fr.reached or fr.collisions or not fr.within_limits:
            return False
        if previous is None or not self.arm.nq:
            return True
        step = max(abs(a - b) for a, b in zip(fr.q_rad, previous.q_rad, strict=True))
        return step <= self.options.max_joint_step_rad

    def trajectory(self, targets: Targets, trajectory: int, want: int = 1) -> list[Branch]:
        """Up to ``want`` passing branches of the trajectory (of distinct first-frame
        solutions, in the order found); when none passes, the best failing one alone."""
        opt = self.options
        first = targets.tool_in_world[0]
        solutions: list[NDArray[np.float64]] = []
        best: Branch | None = None
        # solutions in contact at the first frame: their branches cannot pass, so they
        # are followed only when no other branch passes (to report the best failure)
        in_contact: list[tuple[NDArray[np.float64], FrameResult]] = []
        # every given start's branch is followed, then up to ``branches`` of the seeds'
        passing: list[Branch] = []
        given = self.starts[trajectory] if trajectory < len(self.starts) else ()
        branches = max(opt.branches, want) + len(given)
        for number, start in enumerate(self.first_frame_starts(trajectory)):
            check(self.budget)
            if self.arm.nq == 0:
                p, o = self.errors.errors(start, first)
                return [self.follow(targets, start, self.frame(start, p, o))]
            result = self._first_frame(first, start, number < len(given))
            self.iterations += result.iterations
            p, o = result.position_error_m, result.orientation_error_rad
            if p <= self.tol_p and o <= self.tol_o:
                wrapped = wrap_rad(result.q_rad)
                if any(
                    float(np.abs(wrap_rad(wrapped - s)).max()) < opt.distinct_solution_rad
                    for s in solutions
                ):
                    continue
                solutions.append(wrapped)
            elif solutions or (best is not None and best.frames[0].reached):
                continue
            first_frame = self.frame(result.q_rad, p, o)
            if first_frame.collisions:
                in_contact.append((result.q_rad, first_frame))
                if len(solutions) >= branches:
                    break
                continue
            branch = self.follow(targets, result.q_rad, first_frame)
            if branch.failed == 0:
                passing.append(branch)
            if best is None or (branch.failed, branch.error) < (best.failed, best.error):
                best = branch
            if len(passing) >= want or len(solutions) >= branches:
                break
        if passing:
            return passing
        if best is None or best.failed:
            for q, first_frame in in_contact:
                check(self.budget)
                branch = self.follow(targets, q, first_frame)
                if best is None or (branch.failed, branch.error) < (best.failed, best.error):
                    best = branch
        assert best is not None
        return [best]


def evaluate(
    design: Design,
    prepared: PreparedTask,
    options: EvaluatorOptions | None = None,
    starts: Sequence[Sequence[NDArray[np.float64]]] = (),
    budget: Budget | None = None,
    cycle: CyclePlan | None = None,
) -> Evaluation:
    """Evaluate ``design`` on the prepared task. Never raises for a design that fails:
    the verdict says why. Raises `InvalidDesign` for parts unknown to the catalog, and
    `core.budget.OutOfBudget` when ``budget`` runs out before the verdict (checked at
    every frame, clearance and dynamics step).

    ``starts``: per trajectory, first-frame joint values (rad) tried before the seeded
    starts (such as the branches the search's thorough score found). ``cycle``: a cycle
    planned before (the goal check's), replayed where it still holds
    (`core.evaluation.cycle.replay_cycle`).
    """
    options = options or EvaluatorOptions()
    started = time.perf_counter()
    catalog = prepared.catalog
    parts = design.parts(catalog)
    complete = design.is_complete(catalog)
    virtual = None if complete else prepared.end_effector
    arm = build_arm(
        list(zip(parts, design.chain, strict=True)),
        prepared.context,
        virtual,
        with_geometry=options.check_collisions,
    )
    all_parts: list[Part] = list(parts) + ([virtual] if virtual else [])
    chain = list(zip(parts, design.chain, strict=True))
    if virtual is not None:
        chain.append((virtual, Connection(virtual.id)))
    run = _Run(
        arm,
        chain_transforms(chain, prepared.context.base_in_world),
        prepared,
        all_parts,
        options,
        starts,
        budget,
    )
    built = time.perf_counter()
    reasons: list[Reason] = []
    if not complete:
        reasons.append(
            Reason(
                ReasonCode.INCOMPLETE,
                "the design has no end effector (scored with a virtual "
                f"{prepared.end_effector.id})",
            )
        )
    elif parts[-1].id != prepared.end_effector.id:
        reasons.append(
            Reason(
                ReasonCode.WRONG_END_EFFECTOR,
                f"the design ends in {parts[-1].id}, the task needs {prepared.end_effector.id}",
            )
        )
    task = prepared.task
    cyclic = complete and task.has_cycle and arm.nq > 0
    candidates = [
        run.trajectory(targets, number, options.cycle_branches if cyclic else 1)
        for number, targets in enumerate(prepared.targets)
    ]
    known, cycle = cycle, None
    if cyclic and not reasons and all(c[0].failed == 0 for c in candidates):
        cycle, kept, why = _cycle(run, candidates, budget, known)
        if why is not None:
            reasons.append(why)
        candidates = [[c[k]] for c, k in zip(candidates, kept, strict=True)]
    trajectories: list[TrajectoryResult] = []
    chosen: list[tuple[Targets, Branch]] = []
    error_sum, evaluated, reached_total = 0.0, 0, 0
    for targets, (branch, *_) in zip(prepared.targets, candidates, strict=True):
        if options.clearance:
            measured = []
            for f in branch.frames:
                check(budget)
                measured.append(
                    dataclasses.replace(f, clearance_m=run.clearances(f.q_rad)) if f.reached else f
                )
            branch.frames = measured
        chosen.append((targets, branch))
        error_sum += branch.error
        evaluated += len(branch.frames)
        reached_total += sum(1 for f in branch.frames if f.reached)
        trajectories.append(trajectory_result(targets, branch, arm))
        reasons.extend(
            trajectory_reasons(
                targets,
                branch,
                arm,
                all_parts,
                trajectories[-1],
                options.max_joint_step_rad,
                options.check_speed,
            )
        )
    on_tool = [ToolLoad.of(t) for t in task.trajectories]
    loads = static_loads(arm, chosen, all_parts, on_tool) if options.check_torque and arm.nq else ()
    for load in loads:
        if not load.ok:
            reasons.append(
                Reason(
                    ReasonCode.OVER_TORQUE,
                    f"joint_{load.joint} ({load.part_id}) needs {load.max_torque_nm:.2f} N·m "
                    f"static torque, above its continuous rating {load.continuous_torque_nm:g} N·m "
                    f"({load.trajectory} frame {load.frame})",
                    trajectory=load.trajectory,
                    frames=(load.frame,),
                    joint=load.joint,
                )
            )
    motion = None
    if options.dynamics is not None and complete and not reasons:
        paths = [np.array([f.q_rad for f in t.frames]).reshape(-1, arm.nq) for t in trajectories]
        motion = check_motion(design, prepared, paths, options.dynamics, budget, cycle)
        reasons.extend(motion.reasons)
    finished = time.perf_counter()
    return Evaluation(
        ok=not reasons,
        reasons=tuple(reasons),
        trajectories=tuple(trajectories),
        loads=loads,
        ik_error=error_sum / max(1, evaluated),
        frames_reached=reached_total,
        frames_total=prepared.frame_count,
        design=design.one_line(catalog),
        frames_evaluated=evaluated,
        stats={
            "build_s": built - started,
            "solve_s": finished - built,
            "ik_iterations": float(run.iterations),
            "branches_followed": float(run.branches),
        },
        motion=motion,
        cycle=cycle,
    )


def _home(run: _Run, checker: PathChecker, index: int) -> Stop | Reason:
    """The task's home as a stop of the cycle (its joint values, or its pose's IK
    solutions, solved as trajectory ``index`` of the starts), or why the design cannot
    use it."""
    home = run.prepared.task.home
    assert home is not None
    if home.joints is not None:
        q = np.array(home.joints, dtype=np.float64)
        if len(q) != run.arm.nq:
            text = f"the home gives {len(q)} joint values, the design has {run.arm.nq} joints"
            return Reason(ReasonCode.HOME, text)
        if not checker.valid(q):
            hits = ", ".join(run.contacts(q)) or "its joint limits"
            return Reason(ReasonCode.HOME, f"the home joint values are not clear ({hits})")
        return home_stop([q])
    found = run.trajectory(run.prepared.home_targets, index, run.options.cycle_branches)
    if found[0].failed:
        fr = found[0].frames[0]
        contact = f", in contact with {', '.join(fr.collisions)}" if fr.collisions else ""
        text = (
            f"the home pose is not reached: {fr.position_error_m * 1000:.1f} mm, "
            f"{fr.orientation_error_rad:.3f} rad{contact}"
        )
        return Reason(ReasonCode.HOME, text)
    return home_stop([np.array(b.frames[0].q_rad) for b in found])


def _cycle(
    run: _Run, candidates: list[list[Branch]], budget: Budget | None, known: CyclePlan | None
) -> tuple[CyclePlan | None, list[int], Reason | None]:
    """The task's cycle through the passing branches (`core.evaluation.cycle`), the home
    solved or checked first; when it fails with a single branch of a trajectory of many
    frames, such trajectories get more branches and it is planned again, within what is
    left of the cycle's planning limit (`PlanningOptions.cycle_limit_s`; unless
    `PlanningOptions.more_branches` is off)."""
    prepared, arm, options = run.prepared, run.arm, run.options
    task = prepared.task
    checker = PathChecker(arm, options.planning)
    home = _home(run, checker, len(candidates)) if task.home is not None else None
    if isinstance(home, Reason):
        return None, [0] * len(candidates), home

    def stops() -> list[Stop]:
        return [
            Stop(
                targets.name,
                tuple(np.array(b.frames[0].q_rad) for b in found),
                tuple(np.array(b.frames[-1].q_rad) for b in found),
            )
            for targets, found in zip(prepared.targets, candidates, strict=True)
        ]

    any_order = task.order == "any"
    speeds = np.array(
        [
            part.actuator.max_speed_rad_s if part.actuator is not None else 1.0
            for part in (run.parts[i] for i in arm.joint_parts)
        ]
    )
    began = time.perf_counter()
    plan, kept, why = plan_cycle(checker, stops(), home, any_order, speeds, budget, known, began)
    few = [
        k
        for k, (targets, found) in enumerate(zip(prepared.targets, candidates, strict=True))
        if len(targets) > 1 and len(found) < options.cycle_branches
    ]
    again = few and options.planning.more_branches
    if plan is None and again and why is not None and why.code == ReasonCode.NO_TRANSITION:
        for k in few:
            more = run.trajectory(prepared.targets[k], k, options.cycle_branches)
            candidates[k] = more if more[0].failed == 0 else candidates[k]
        plan, kept, why = plan_cycle(checker, stops(), home, any_order, speeds, budget, None, began)
    return plan, kept, why
