"""The search's result, assembled when it stops: the best design's final evaluation
(clearances, static loads, the timed motion and the simulated run) in the time the
search kept for it, or, without a design, the closest one's; the message and verdict
say why it ended."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from core.budget import Budget, OutOfBudget, StopCause
from core.evaluation.notes import DesignNote, design_notes
from core.evaluation.result import Evaluation
from core.evaluation.solve import EvaluatorOptions, evaluate
from core.kinematics.batch_ik import Array
from core.kinematics.prepared import PreparedTask
from core.model.design import Design
from core.model.placement import BasePlacement, PlacedBase
from core.search.result import (
    AcceptanceTest,
    CycleTies,
    EndCause,
    SearchProgress,
    SearchResult,
    SearchStatus,
    found_message,
    not_found_message,
)
from core.search.tree import DesignTree

EVERY_FRAME_UP_TO = 48  # a closest design out of time is still checked at every frame up to this
CUT_NOTE = (
    "; its final evaluation did not fit in the time limit: the evaluation shown is the "
    "one it was accepted by (no clearances or static loads)"
)


@dataclass(frozen=True, slots=True)
class Incumbent:
    """The best design accepted so far, its cost (objective units), and per trajectory
    the first frame (rad) of the path its evaluation passed on, then the starts that
    evaluation was given (`Acceptance.starts`); the goal evaluation it passed, with its
    timed motion (`Acceptance.evaluation`), and how long its acceptance took (s)."""

    design: Design
    cost: float
    starts: tuple[tuple[Array, ...], ...] = ()
    evaluation: Evaluation | None = None
    accepted_in_s: float = 0.0
    placement: BasePlacement | None = None  # where its base stands (a base region's task)


@dataclass(frozen=True, slots=True)
class SearchEnd:
    """What the search hands over when it stops: its status when it knows it (None:
    decided by the final evaluation), why it ended, its last progress, the incumbent,
    the closest design when there is none (a partial one, or a complete one that failed
    only its dynamic checks), the incumbents' history ((s, cost)), when the first was
    found (s) and the acceptance test's settings (`acceptance_settings`)."""

    status: SearchStatus | None
    ended: EndCause
    progress: SearchProgress
    best: Incumbent | None
    closest: Design | None
    history: tuple[tuple[float, float], ...]
    first_found_s: float | None
    acceptance: AcceptanceTest
    ties: CycleTies | None = None  # an objective breaking ties by the cycle time


@dataclass(frozen=True, slots=True)
class Finishing:
    """How the result is assembled: the task, the goal check's and the quick score's
    evaluator options, the search's ε and part limit, its tree and its budget (whose
    deadline is the time limit by now)."""

    prepared: PreparedTask
    goal: EvaluatorOptions
    quick: EvaluatorOptions
    epsilon: float
    max_parts: int
    tree: DesignTree
    budget: Budget

    @property
    def final(self) -> EvaluatorOptions:
        """The final evaluation's options: every frame's verdict, clearances, static
        loads and the timed motion."""
        return dataclasses.replace(
            self.goal,
            stop_at_first_failure=False,
            clearance=True,
            check_torque=True,
            check_speed=True,
        )


def assemble(end: SearchEnd, how: Finishing) -> SearchResult:
    """The result of a search that ended as ``end`` says."""
    if end.best is not None:
        return _found(end, end.best, how)
    return _not_found(end, how)


def _found(end: SearchEnd, best: Incumbent, how: Finishing) -> SearchResult:
    status, ended = end.status, end.ended
    # cancelled, or out of time: the evaluation it was accepted by stands
    evaluation, cut = best.evaluation, False
    prepared = how.prepared if best.placement is None else how.prepared.placed(best.placement)
    if status != SearchStatus.CANCELLED:
        known = None if evaluation is None else evaluation.cycle
        try:
            evaluation = evaluate(best.design, prepared, how.final, best.starts, how.budget)
            if not evaluation.ok and known is not None:
                # its own cycle planned other moves than the goal check's, and failed: the
                # goal check's cycle, which the design passed with, replayed
                replayed = evaluate(
                    best.design, prepared, how.final, best.starts, how.budget, known
                )
                evaluation = replayed if replayed.ok else evaluation
        except OutOfBudget as exc:
            if exc.cause == StopCause.STOPPED:
                status, ended = SearchStatus.CANCELLED, EndCause.CANCELLED
            else:
                cut = True
    if status is None:
        status = SearchStatus.FOUND
    catalog = how.prepared.catalog
    notes: tuple[DesignNote, ...] = ()
    if evaluation is not None:
        task = prepared.task
        notes = design_notes(best.design, catalog, evaluation, prepared.context, task.objective)
    message = found_message(
        best.design.one_line(catalog),
        best.cost,
        end.progress.gap,
        status == SearchStatus.OPTIMAL,
        how.epsilon,
        ended,
    )
    if cut:
        message += CUT_NOTE
    if end.ties is not None and evaluation is not None and evaluation.motion is not None:
        message += " " + end.ties.sentence(evaluation.motion.cycle_time_s)
    return SearchResult(
        status=status,
        design=best.design,
        cost=best.cost,
        lower_bound=end.progress.lower_bound,
        evaluation=evaluation,
        closest=None,
        message=message,
        progress=end.progress,
        first_found_s=end.first_found_s,
        history=end.history,
        acceptance=end.acceptance,
        ended_by=ended,
        final_evaluation_cut=cut,
        notes=notes,
        placement=best.placement,
        base=None if best.placement is None else PlacedBase.of(how.prepared.task, best.placement),
        ties=end.ties,
    )


def _not_found(end: SearchEnd, how: Finishing) -> SearchResult:
    status, ended, closest = end.status, end.ended, end.closest
    evaluation = None
    if closest is not None and status != SearchStatus.CANCELLED:
        evaluation = closest_evaluation(closest, how)
    if evaluation is None and how.budget.stopped:
        status, ended = SearchStatus.CANCELLED, EndCause.CANCELLED
    if status is None:
        status = SearchStatus.NOT_FOUND
    beyond = how.tree.beyond_reach(how.prepared)
    catalog = how.prepared.catalog
    message = not_found_message(
        ended,
        beyond,
        how.max_parts,
        closest.one_line(catalog) if closest is not None else None,
        evaluation,
    )
    return SearchResult(
        status=status,
        design=None,
        cost=math.inf,
        lower_bound=end.progress.lower_bound,
        evaluation=evaluation,
        closest=closest,
        message=message,
        progress=end.progress,
        first_found_s=None,
        history=end.history,
        beyond_reach=beyond,
        acceptance=end.acceptance,
        ended_by=ended,
    )


def closest_evaluation(closest: Design, how: Finishing) -> Evaluation | None:
    """The closest design's evaluation with the final options, or (when that does not
    fit in the time left) with the quick score's (one start; a frame in four, at most
    `core.search.options.QUICK_MAX_FRAMES` of a trajectory, but every frame of a task
    of at most `EVERY_FRAME_UP_TO` frames, so that the frames it misses are all said);
    None when a stop was asked."""
    try:
        return evaluate(closest, how.prepared, how.final, budget=how.budget)
    except OutOfBudget as exc:
        if exc.cause == StopCause.STOPPED:
            return None
    quick = how.quick
    if how.prepared.frame_count <= EVERY_FRAME_UP_TO:
        quick = dataclasses.replace(quick, frame_stride=1)
    return evaluate(closest, how.prepared, quick)
