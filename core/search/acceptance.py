"""The search's acceptance test for a complete design, usable on its own.

A complete design is accepted when (1) its quick score (every 4th frame, batched IK,
first frames also from its tree parent's solution) reaches every sampled frame, or,
where it misses one, its thorough score does (`core.search.scoring.ThoroughSettings`:
many first-frame starts, every distinct branch followed, recovery where tracking
breaks; the branches that pass start the goal evaluation), (2)
the evaluator with the goal options passes on every frame (collisions included), and
(3) some assignment of actuator variants meets its static torques and joint speeds,
and (4) the cheapest such assignment (of the `MAX_RANKED` cheapest) whose timed motion
keeps every joint within its torque-speed envelope and rating, meets the task's
durations and cycle time, and tracks the frames within tolerance in simulation
(`core.motion.dynamics`). The search returns the cheapest accepted design.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import NDArray

from core.budget import Budget, check
from core.evaluation.notes import SELF
from core.evaluation.result import Evaluation
from core.evaluation.solve import EvaluatorOptions, evaluate
from core.kinematics.arm import base_sunk_into
from core.kinematics.batch_ik import (
    Array,
    BatchIk,
    ChainArrays,
    chain_transforms,
    forward,
    stack_chains,
)
from core.kinematics.ik import orientation_weight
from core.kinematics.prepared import PreparedTask
from core.model.catalog import Catalog, Connection, LinkFamily
from core.model.design import Design
from core.model.objective import by_cycle_time
from core.model.placement import BasePlacement, BaseRegion, base_matrices
from core.model.reasons import ReasonCode
from core.model.task import BaseIn
from core.motion.dynamics import check_motion
from core.motion.results import MotionResult
from core.search.costs import COST_TOLERANCE
from core.search.result import (
    AcceptanceTest,
    ContactRetry,
    GoalTerms,
    PlacementTerms,
    QuickTerms,
    ThoroughTerms,
    TransitionTerms,
)
from core.search.scoring import (
    QuickScore,
    ScoreSettings,
    ThoroughScore,
    ThoroughSettings,
    member_screen,
    member_starts,
    relaxed_screen,
    score_arrays,
    thorough_arrays,
    warm_starts,
)
from core.search.variants import MAX_RANKED, VariantChoice, assign_variants

RETRIED_BRANCHES = 4  # branches tried one by one when the kept one fails past the evaluation
# a goal evaluation whose branches all end in contact is run again from this many starts,
# following this many distinct branches: the path may run on a branch its starts missed
CONTACT_RETRY_STARTS = 64
CONTACT_RETRY_BRANCHES = 16
_CONTACT = (ReasonCode.COLLISION, ReasonCode.SELF_COLLISION)
# a free base: a grid this small is quick-scored whole, and of the placements whose quick
# score passes this many are goal-evaluated (`placements`)
MAX_PLACEMENTS = 27
MAX_EVALUATED_PLACEMENTS = 4
PLACEMENT_ROUNDS = 4  # of the pattern search over placements
PLACEMENT_SEEDS = 3  # starts per frame of the relaxed solve the pattern search starts from
RELAXED_FRAMES = 64  # at most, of that solve
PREFER_STEPS = 8  # placements on the line to the region's centre the tie-breaker scores


class Stage(StrEnum):
    """Where the acceptance test admitted a design, or turned it away."""

    ADMITTED = "admitted"
    SCORE = "score"  # neither the quick nor the thorough score reached every frame
    EVALUATION = "evaluation"  # the goal evaluation failed (a frame, a contact, a limit)
    VARIANTS = "variants"  # no variant assignment carries the static loads or speeds
    DYNAMICS = "dynamics"  # no timed motion of the cheapest assignments passes


@dataclass(frozen=True, slots=True)
class Acceptance:
    """The test's answer for a complete design: the stage it ended at, and the variant
    choice (the concrete design and its cost, or why not)."""

    stage: Stage
    choice: VariantChoice
    # per trajectory, the first frame of the path it passed on, then the starts it was given
    starts: tuple[tuple[Array, ...], ...] = ()
    code: ReasonCode | None = None  # the first reason's, when turned away
    # when admitted: the goal evaluation it passed, of the concrete design, with its
    # timed motion (no clearances or static loads: the goal options compute neither)
    evaluation: Evaluation | None = None
    # where the base stands (a task with a base region; None: the task's base pose)
    placement: BasePlacement | None = None
    # a brief test stopped before the dynamic checks of every assignment: a full one may
    # still admit the design (or, ties broken by the cycle time, time a faster one)
    cut_short: bool = False

    @property
    def admitted(self) -> bool:
        return self.stage == Stage.ADMITTED

    @property
    def retry_thorough(self) -> bool:
        """Whether a thorough score's branches might pass where this failed: the goal
        evaluation, the variant assignment or the simulated tracking failed on the
        branch the evaluation kept (the timing limits, which another branch rarely
        changes, are not retried)."""
        return self.stage in (Stage.EVALUATION, Stage.VARIANTS) or (
            self.stage == Stage.DYNAMICS and self.code == ReasonCode.TRACKING
        )


TIED_VARIANTS = 6  # variant assignments of the same cost timed, ties broken by the cycle
# a brief test (the search's first goal check of a completion) times this many assignments
# before it gives up on the rest for now (`Acceptance.cut_short`): a timed and simulated
# cycle costs 0.1-0.5 s, and assignments of one design mostly pass or fail together; its
# first that passes stands (with ties broken by the cycle time, the rest are timed later)
BRIEF_VARIANTS = 1


def base_xyz(prepared: PreparedTask) -> tuple[float, float, float]:
    """Where the arm stands (m, world)."""
    x, y, z = (float(v) for v in prepared.context.base_in_world[:3, 3])
    return x, y, z


def score_settings(prepared: PreparedTask, options: EvaluatorOptions) -> ScoreSettings:
    """What the batched scorer needs of a task, with the quick evaluator's settings."""
    tol = prepared.task.tolerance
    return ScoreSettings(
        prepared.reach_targets,
        options.ik,
        (tol.position, tol.orientation, tol.free_axis),
        options.seeds,
        options.seed,
        options.frame_stride,
        options.max_sampled_frames,
        base_xyz(prepared),
        prepared.base_slack_m,
    )


def tree_parent(design: Design, catalog: Catalog) -> Design | None:
    """The design's parent in the search tree: without its last macro step (connectors
    then an actuator), or without its trailing connectors; None for a bare base."""
    chain = design.chain
    i = len(chain) - 1
    if i > 0 and catalog.part(chain[i].part_id).actuator is not None:
        i -= 1
    while i > 0 and catalog.part(chain[i].part_id).actuator is None:
        i -= 1
    return Design(chain[: i + 1]) if len(chain) > 1 else None


def relaxed_kind(design: Design, catalog: Catalog, relax_lengths: bool = True) -> Design:
    """The design as the search's tree has it: each link of a family that slides
    (`Catalog.sliding_families`) replaced by the family's shortest member (which stands
    for the family)."""
    sliding = catalog.sliding_families(relax_lengths)
    chain = []
    for c in design.chain:
        family = catalog.family(c.part_id)
        if family is not None and family.members[0] in sliding:
            c = Connection(family.members[0], c.orientation_deg)
        chain.append(c)
    return Design(tuple(chain))


def _chain(
    design: Design, prepared: PreparedTask, sliding: dict[str, LinkFamily] | None = None
) -> ChainArrays:
    """The design's chain (stacked, one row) with the task's end effector appended to a
    partial design; ``sliding``: the families whose shortest member slides, as in the
    tree (`Catalog.sliding_families`)."""
    catalog = prepared.catalog
    parts = list(zip(design.parts(catalog), design.chain, strict=True))
    if not design.is_complete(catalog):
        parts.append((prepared.end_effector, Connection(prepared.end_effector.id)))
    return stack_chains(
        [chain_transforms(parts, prepared.context.base_in_world, sliding, prepared.base_yaw_rad)]
    )


def quick_score(
    design: Design, prepared: PreparedTask, options: EvaluatorOptions, relaxed: bool = False
) -> QuickScore:
    """The quick score of a design (partial ones with the task's end effector appended),
    as the search computes it: each first frame is also solved from the tree parent's
    solution (scored the same way), the new joints at zero. ``relaxed``: the design is
    a tree node with link lengths relaxed (`relaxed_kind`), scored with them sliding;
    a cut link's listed id always slides over its cuts, as in the tree."""
    catalog = prepared.catalog
    complete = design.is_complete(catalog)
    chains = _chain(design, prepared, catalog.sliding_families(relaxed))
    parent = tree_parent(Design(design.chain[:-1]) if complete else design, catalog)
    warm = None
    if parent is not None:
        first = quick_score(parent, prepared, options, relaxed).first_q_rad
        warm = warm_starts([first], chains.lower_rad.shape[1])
    (score,) = score_arrays(chains, score_settings(prepared, options), warm)
    return score


def _thorough(
    chains: ChainArrays,
    prepared: PreparedTask,
    options: EvaluatorOptions,
    thorough_settings: ThoroughSettings,
    first_q_rad: tuple[Array, ...],
) -> ThoroughScore:
    warm = warm_starts([first_q_rad], chains.lower_rad.shape[1])
    (result,) = thorough_arrays(chains, score_settings(prepared, options), thorough_settings, warm)
    return result


def _turned_away(why: str) -> Acceptance:
    return Acceptance(Stage.SCORE, VariantChoice(None, np.inf, reason=why))


def acceptance_test(
    design: Design,
    prepared: PreparedTask,
    quick: EvaluatorOptions,
    goal: EvaluatorOptions,
    thorough_settings: ThoroughSettings | None,
    cost_of: Callable[[str], float],
    relax_lengths: bool = False,
) -> Acceptance:
    """The whole test for a complete design, stage by stage, as the search runs it (the
    search batches the scores and defers the thorough ones; the answers are the same).

    A design whose quick score misses a frame, or whose goal evaluation or variant
    assignment fails after a quick score that passed, is scored thoroughly; when that
    reaches every frame, `accept_thorough` decides.

    ``relax_lengths`` (`SearchOptions.relax_lengths`): a design with family links is
    first scored as the tree node that stands for it (`relaxed_kind`, lengths sliding).
    When that reaches every trajectory's first frame, the design's own quick score
    starts from its solution (the slides left out) and the test goes on as above; when
    it does not, the node's thorough score must reach them, and then the design's own
    thorough score starts from the node's first passing branch (or its quick solution).
    """
    stem = Design(design.chain[:-1])
    own = _chain(stem, prepared)
    sliding = prepared.catalog.sliding_families(relax_lengths)
    relax = bool(sliding)  # as the tree: lengths are relaxed where families slide
    kind = relaxed_kind(stem, prepared.catalog, relax_lengths) if relax else stem
    relaxed = _chain(kind, prepared, sliding) if relax else own
    slides = relaxed.sliding[0]
    if not slides.any():
        score = quick_score(stem, prepared, quick)
    else:
        node = quick_score(kind, prepared, quick, relaxed=relax_lengths)
        if not (node.all_reached or node.first_frames_reached):
            if thorough_settings is None:
                return _turned_away("quick score")
            scored = _thorough(
                relaxed, prepared, quick, relaxed_screen(thorough_settings), node.first_q_rad
            )
            if not scored.all_reached and scored.first_frame_missed:
                return _turned_away("thorough score, lengths relaxed: no first frame")
            starts = member_starts(scored.first_q_rad, node.first_q_rad)
            mine = _thorough(
                own,
                prepared,
                quick,
                member_screen(thorough_settings),
                tuple(q[~slides] for q in starts),
            )
            if not mine.all_reached:
                return _turned_away("thorough score")
            return accept_thorough(design, prepared, goal, cost_of, mine.first_q_rad)
        warm = warm_starts([tuple(q[~slides] for q in node.first_q_rad)], int((~slides).sum()))
        (score,) = score_arrays(own, score_settings(prepared, quick), warm)
    first_try: Acceptance | None = None
    if score.all_reached:
        first_try = accept_complete(design, prepared, goal, cost_of)
        if thorough_settings is None or not first_try.retry_thorough:
            return first_try
    elif thorough_settings is None:
        return _turned_away("quick score")
    screen = member_screen(thorough_settings) if relax else thorough_settings
    scored = _thorough(own, prepared, quick, screen, score.first_q_rad)
    if not scored.all_reached:
        return first_try if first_try is not None else _turned_away("thorough score")
    return accept_thorough(design, prepared, goal, cost_of, scored.first_q_rad)


def accept_thorough(
    design: Design,
    prepared: PreparedTask,
    goal: EvaluatorOptions,
    cost_of: Callable[[str], float],
    branches: Sequence[Sequence[Array]],
    budget: Budget | None = None,
    brief: bool = False,
) -> Acceptance:
    """Stages (2) to (4) from the first-frame solutions of the branches a thorough score
    passed (per trajectory): all of them first; when the branch the evaluation keeps
    fails the variant assignment (another branch loads the joints otherwise) or the
    simulated tracking, each of the next `RETRIED_BRANCHES` branches on its own (not
    in a ``brief`` test, which is `cut_short` then)."""
    result = accept_complete(design, prepared, goal, cost_of, branches, budget, brief)
    if result.stage not in (Stage.VARIANTS, Stage.DYNAMICS) or not result.retry_thorough:
        return result
    others = range(1, min(RETRIED_BRANCHES + 1, max(len(b) for b in branches)))
    if brief:
        return dataclasses.replace(result, cut_short=result.cut_short or bool(others))
    for k in others:
        alone = tuple((b[min(k, len(b) - 1)],) for b in branches)
        other = accept_complete(design, prepared, goal, cost_of, alone, budget)
        if other.admitted:
            return other
    return result


def _in_contact_again(goal: EvaluatorOptions) -> EvaluatorOptions:
    """The goal evaluation run again when its branches all end in contact."""
    return dataclasses.replace(
        goal,
        seeds=max(goal.seeds, CONTACT_RETRY_STARTS),
        branches=max(goal.branches, CONTACT_RETRY_BRANCHES),
    )


def accept_complete(
    design: Design,
    prepared: PreparedTask,
    goal: EvaluatorOptions,
    cost_of: Callable[[str], float],
    starts: Sequence[Sequence[Array]] = (),
    budget: Budget | None = None,
    brief: bool = False,
    placed: list[BasePlacement] | None = None,
) -> Acceptance:
    """Stages (2) to (4) of the test: the goal evaluation (first frames also from
    ``starts``, per trajectory; when it fails in contact, again from
    `CONTACT_RETRY_STARTS` starts), the variant assignment and the dynamic checks, all
    checking ``budget`` (`core.budget.OutOfBudget` leaves the test unfinished). A
    ``brief`` test times at most `BRIEF_VARIANTS` assignments that fail.

    Returns the concrete design and its cost, or ``design=None`` with the reason.

    A task whose base the search places (`PreparedTask.base_free`) is tested with the
    base fixed at each of its `placements` in turn (``placed``, where they were found
    already); the first admitted stands.
    """
    if prepared.base_free:
        return _accept_placed(design, prepared, goal, cost_of, starts, budget, brief, placed)
    kinematic = dataclasses.replace(goal, dynamics=None)
    ev = evaluate(design, prepared, kinematic, starts, budget)
    if goal.check_collisions and not ev.ok and any(r.code in _CONTACT for r in ev.reasons):
        ev = evaluate(design, prepared, _in_contact_again(kinematic), starts, budget)
    if not ev.ok:
        reason = "; ".join(r.message for r in ev.reasons)
        failed = VariantChoice(None, np.inf, reason=reason)
        return Acceptance(Stage.EVALUATION, failed, code=ev.reasons[0].code)
    paths = [np.array([f.q_rad for f in t.frames]) for t in ev.trajectories]
    timed = [t.max_joint_speed_rad_s for t in ev.trajectories if t.max_joint_speed_rad_s]
    speeds = np.max(np.array(timed), axis=0) if timed else None
    choice = assign_variants(design, prepared.catalog, prepared.context, paths, speeds, cost_of)
    if choice.design is None:
        return Acceptance(Stage.VARIANTS, choice)
    # the path's own first frames lead a later evaluation (the result's, a check) to it
    # (the scores' starts may end with the home's: the trajectories' lead)
    own = list(starts)[: len(paths)] or [()] * len(paths)
    given = tuple((path[0], *b) for path, b in zip(paths, own, strict=True))
    if ev.cycle is not None and ev.cycle.home_rad is not None:  # the home's, after them
        given = (*given, (np.array(ev.cycle.home_rad),))
    if goal.dynamics is None:
        passed = dataclasses.replace(ev, design=choice.design.one_line(prepared.catalog))
        return Acceptance(Stage.ADMITTED, choice, given, evaluation=passed)
    failures = []
    quickest: tuple[float, Design, float, MotionResult] | None = None
    by_cycle = by_cycle_time(prepared.task.objective)
    tried = 0
    for candidate, cost in choice.ranked:
        if quickest is not None and (not by_cycle or cost > quickest[2] + COST_TOLERANCE):
            break  # (with ties broken by the cycle: the variants of the same cost are timed)
        if quickest is not None and (brief or tried >= TIED_VARIANTS):
            break  # (a brief test's first that passes stands for now)
        if quickest is None and brief and tried >= BRIEF_VARIANTS:
            break
        tried += 1
        check(budget)
        motion = check_motion(candidate, prepared, paths, goal.dynamics, budget, ev.cycle)
        if motion.ok:
            if quickest is None or motion.cycle_time_s < quickest[0]:
                quickest = (motion.cycle_time_s, candidate, cost, motion)
            continue
        failures.append((motion.cycle_time_s, candidate, motion.reasons[0]))
    if quickest is not None:
        _, chosen, cost, motion = quickest
        admitted = VariantChoice(chosen, cost, choice.max_torque_nm)
        passed = dataclasses.replace(ev, design=chosen.one_line(prepared.catalog), motion=motion)
        untried = by_cycle and brief and tried < min(TIED_VARIANTS, len(choice.ranked))
        return Acceptance(Stage.ADMITTED, admitted, given, evaluation=passed, cut_short=untried)
    cycle, fastest, _ = min(failures, key=lambda f: f[0])
    first = failures[0][2]
    rejected = VariantChoice(
        None,
        np.inf,
        reason=first.message,
        joint=first.joint,
        rejected=fastest,
        rejected_cycle_s=cycle,
    )
    untried = tried < len(choice.ranked)
    return Acceptance(Stage.DYNAMICS, rejected, code=first.code, cut_short=untried)


def _accept_placed(
    design: Design,
    prepared: PreparedTask,
    goal: EvaluatorOptions,
    cost_of: Callable[[str], float],
    starts: Sequence[Sequence[Array]],
    budget: Budget | None,
    brief: bool,
    placed: list[BasePlacement] | None,
) -> Acceptance:
    yaw = prepared.base_yaw_rad is not None  # the starts lead with the base's yaw then
    own = [[q[1:] if yaw else q for q in t] for t in starts]
    passing = placed if placed is not None else placements(design, prepared, goal, starts, budget)
    answer: Acceptance | None = None
    cut_short = False  # at some placement
    for placement in passing:
        check(budget)
        result = _accept_at(placement, design, prepared, goal, cost_of, own, budget, brief)
        if result.admitted:
            if prepared.region is not None and prepared.region.prefer is not None:
                return _preferred(design, prepared, goal, cost_of, own, budget, result, passing)
            return result
        answer = answer or result
        cut_short = cut_short or result.cut_short
    if answer is not None:
        return dataclasses.replace(answer, cut_short=cut_short)
    return _turned_away(
        "quick score at every base placement tried (or the base in an obstacle there)"
    )


def _accept_at(
    placement: BasePlacement,
    design: Design,
    prepared: PreparedTask,
    goal: EvaluatorOptions,
    cost_of: Callable[[str], float],
    starts: Sequence[Sequence[Array]],
    budget: Budget | None,
    brief: bool = False,
) -> Acceptance:
    """Stages (2) to (4) with the base fixed at ``placement`` (``starts`` without the
    base's yaw), the answer saying where it stood."""
    prepared_there = prepared.placed(placement)
    result = accept_complete(design, prepared_there, goal, cost_of, starts, budget, brief)
    return dataclasses.replace(result, placement=placement)


def _preferred(
    design: Design,
    prepared: PreparedTask,
    goal: EvaluatorOptions,
    cost_of: Callable[[str], float],
    starts: Sequence[Sequence[Array]],
    budget: Budget | None,
    admitted: Acceptance,
    passing: Sequence[BasePlacement],
) -> Acceptance:
    """The region's tie-breaker (`RegionIn.prefer`) among placements the design is
    admitted at: on the line from the admitted placement to the region's centre
    (`PREFER_STEPS` points, quick-scored in one batch) and, for clearance, the design's
    other ``passing`` placements (`placements`), the admitted one nearest the centre
    (tried nearest first), or farthest from the obstacles (the least clearance of its
    goal evaluation, clearances on)."""
    region = prepared.region
    assert region is not None and admitted.placement is not None
    here, centre = admitted.placement.row, region.centre_row
    line = centre + np.linspace(0.0, 1.0, PREFER_STEPS, endpoint=False)[:, None] * (here - centre)
    scores = _FixedBase.of(design, prepared, goal).scores(line, budget=budget)
    others = [
        np.array(p)
        for p, s in scores.items()
        if s.all_reached and base_stands(design, prepared, region.placement(np.array(p)))
    ]
    if region.prefer == "clearance":
        others += [p.row for p in passing]
    nearness = {tuple(p): region.off_centre(p) for p in others}
    best, best_key = admitted, _preference(region.prefer, admitted, prepared, design, goal, here)
    for row in sorted(nearness, key=nearness.__getitem__):
        if region.prefer == "centre" and nearness[row] >= best_key:
            break
        check(budget)
        placement = region.placement(np.array(row))
        if placement == admitted.placement:
            continue
        result = _accept_at(placement, design, prepared, goal, cost_of, starts, budget)
        if not result.admitted:
            continue
        key = _preference(region.prefer, result, prepared, design, goal, np.array(row))
        if key < best_key:
            best, best_key = result, key
            if region.prefer == "centre":
                break
    return best


def _preference(
    prefer: str | None,
    result: Acceptance,
    prepared: PreparedTask,
    design: Design,
    goal: EvaluatorOptions,
    row: Array,
) -> float:
    """What the tie-breaker minimises: the distance from the region's centre (in half
    extents), or the least clearance to an obstacle, negated."""
    region = prepared.region
    assert region is not None and result.placement is not None
    if prefer == "centre":
        return region.off_centre(row)
    options = dataclasses.replace(goal, clearance=True, dynamics=None)
    ev = evaluate(design, prepared.placed(result.placement), options)
    distances = [
        d
        for trajectory in ev.trajectories
        for frame in trajectory.frames
        for name, d in frame.clearance_m
        if name != SELF
    ]
    return -min(distances, default=math.inf)


def placements(
    design: Design,
    prepared: PreparedTask,
    options: EvaluatorOptions,
    starts: Sequence[Sequence[Array]] = (),
    budget: Budget | None = None,
) -> list[BasePlacement]:
    """Where a complete design's base may stand: the placements in the region at which
    its quick score with the base fixed reaches every sampled frame, least error first
    (at most `MAX_EVALUATED_PLACEMENTS`).

    They are looked for by a pattern search on the quick score, one batch a round,
    from where the relaxed IK puts the base (`_relaxed_placements`) and the region's
    centre (and, on a grid of at most `MAX_PLACEMENTS` points, every point): each round
    scores the placements one scale away, either way, along one free coordinate at a
    time (the position axes with extent, the yaw when it is free: a compass search, 7
    placements a round in 3-D where every diagonal is 27, and as good on the bench) and
    moves to the best placement scored so far
    (most frames reached, then least error); the scale starts at half the region and is
    a third of the last each round (`PLACEMENT_ROUNDS`; on a grid never under its step).
    """
    return placements_of([design], prepared, options, [starts], budget)[0]


def placements_of(
    designs: Sequence[Design],
    prepared: PreparedTask,
    options: EvaluatorOptions,
    starts: Sequence[Sequence[Sequence[Array]]],
    budget: Budget | None = None,
) -> list[list[BasePlacement]]:
    """`placements` of complete designs of one joint count (``starts`` per design), their
    pattern searches run in step: each round's placements of them all are scored in one
    batch. Each design's are those it has alone (a chain's quick score does not depend
    on the batch); a batch of many costs a fraction of as many batches of one."""
    if not designs:
        return []
    region = prepared.region
    assert region is not None
    firsts = _relaxed_placements(designs, prepared, options, starts)
    fixed_bases = [_FixedBase.of(d, prepared, options) for d in designs]
    at_origin = stack_chains([f.at_origin.rows(0) for f in fixed_bases])
    searches = [_PatternSearch.start(region, first) for first in firsts]
    for _ in range(PLACEMENT_ROUNDS):
        check(budget)
        candidates = [s.candidates() for s in searches]
        snapped = iter(map(tuple, region.snap_rows(np.concatenate(candidates))))
        fresh = [
            s.fresh([next(snapped) for _ in c]) for s, c in zip(searches, candidates, strict=True)
        ]
        owner = np.repeat(np.arange(len(designs)), [len(rows) for rows in fresh])
        if not len(owner):
            for search in searches:
                search.advance({})
            continue
        bases = base_matrices(prepared.task.base, np.array([r for rows in fresh for r in rows]))
        chains = _placed(at_origin, bases, owner)
        scored = iter(score_arrays(chains, fixed_bases[0].settings, budget=budget))
        for search, rows in zip(searches, fresh, strict=True):
            search.advance({row: next(scored) for row in rows})
    return [s.passing(d, prepared) for s, d in zip(searches, designs, strict=True)]


@dataclass(slots=True)
class _PatternSearch:
    """One design's pattern search over base placements (`placements`), round by round:
    the placements it scored, the next round's centre and scale, and the rows it adds."""

    directions: Array  # (D, 4): stay, or one step either way along one free coordinate
    floor: Array  # (4,): the least step (the grid's)
    seen: dict[tuple[float, ...], QuickScore]
    centre: Array
    scale: Array
    first_rows: list[Array]

    @staticmethod
    def start(region: BaseRegion, first: BasePlacement) -> _PatternSearch:
        """The search from ``first`` (`_relaxed_placements`) and the region's centre."""
        half = region.extent_row
        free = np.flatnonzero(half > 0.0)
        directions = np.zeros((1 + 2 * len(free), 4))
        for k, axis in enumerate(free):
            directions[1 + 2 * k, axis], directions[2 + 2 * k, axis] = -1.0, 1.0
        rows = [first.row[None], np.array([[0.0, 0.0, 0.0, first.yaw_rad]])]
        if (region.grid_size() or MAX_PLACEMENTS + 1) <= MAX_PLACEMENTS:
            grid = _grid(region)
            rows.append(np.column_stack([grid, np.full(len(grid), first.yaw_rad)]))
        return _PatternSearch(
            directions,
            np.array([region.step_m or 0.0] * 3 + [0.0]),
            {},
            first.row,
            half / 2,
            rows,
        )

    def candidates(self) -> Array:
        """This round's placements ((P, 4), before they are snapped into the region): one
        scale away from the centre either way along each free coordinate (in the first
        round, also the starting rows)."""
        rows = [
            *self.first_rows,
            self.centre + self.directions * np.maximum(self.scale, self.floor),
        ]
        self.first_rows = []
        return np.concatenate(rows)

    def fresh(self, snapped: list[tuple[float, ...]]) -> list[tuple[float, ...]]:
        """The ``snapped`` candidates not scored yet, once each."""
        return [r for r in dict.fromkeys(snapped) if r not in self.seen]

    def advance(self, scores: dict[tuple[float, ...], QuickScore]) -> None:
        """Take this round's ``scores``; move to the best placement so far (most frames
        reached, then least error) and a third of the scale."""
        self.seen.update(scores)
        seen = self.seen
        self.centre = np.array(min(seen, key=lambda p: (-seen[p].frames_reached, seen[p].ik_error)))
        self.scale = self.scale / 3

    def passing(self, design: Design, prepared: PreparedTask) -> list[BasePlacement]:
        """The placements that reached every sampled frame, least error first, where the
        base stands (at most `MAX_EVALUATED_PLACEMENTS`)."""
        region = prepared.region
        assert region is not None
        seen = self.seen
        passing = sorted((p for p in seen if seen[p].all_reached), key=lambda p: seen[p].ik_error)
        out: list[BasePlacement] = []
        for row in passing:
            placement = region.placement(np.array(row))
            if len(out) < MAX_EVALUATED_PLACEMENTS and base_stands(design, prepared, placement):
                out.append(placement)
        return out


def base_stands(design: Design, prepared: PreparedTask, placement: BasePlacement) -> bool:
    """Whether the design's base may stand at ``placement``: it goes into no obstacle
    (`core.kinematics.arm.base_sunk_into`; it may rest on the surface under it)."""
    base = prepared.catalog.part(design.chain[0].part_id)
    frame = base_matrices(prepared.task.base, placement.row[None])
    return not base_sunk_into(base, frame[0], prepared.context.obstacles)


@dataclass(frozen=True, slots=True)
class _FixedBase:
    """A complete design's quick score with its base fixed, at any placements: its chain
    built once with the base at the origin (A_0 then carries the base), the quick
    score's settings without the region's slack."""

    region: BaseRegion
    base: BaseIn
    at_origin: ChainArrays
    settings: ScoreSettings

    @staticmethod
    def of(design: Design, prepared: PreparedTask, options: EvaluatorOptions) -> _FixedBase:
        assert prepared.region is not None
        parts = list(zip(design.parts(prepared.catalog), design.chain, strict=True))
        settings = score_settings(prepared, options)
        return _FixedBase(
            prepared.region,
            prepared.task.base,
            stack_chains([chain_transforms(parts, np.eye(4))]),
            dataclasses.replace(settings, base_slack_m=(0.0, 0.0, 0.0)),
        )

    def scores(
        self, rows: Array, budget: Budget | None = None
    ) -> dict[tuple[float, ...], QuickScore]:
        """The quick scores at each placement of ``rows`` ((P, 4): offset m, yaw rad;
        snapped into the region first), in one batch, by snapped row."""
        fresh = list(dict.fromkeys(map(tuple, self.region.snap_rows(rows))))
        if not fresh:
            return {}
        chains = _placed(self.at_origin, base_matrices(self.base, np.array(fresh)))
        scored = score_arrays(chains, self.settings, budget=budget)
        return dict(zip(fresh, scored, strict=True))


def _placed(
    at_origin: ChainArrays, bases: Array, owner: NDArray[np.intp] | None = None
) -> ChainArrays:
    """Chains built with their bases at the origin (stacked), one per base frame
    ((P, 4, 4), world): chain ``owner[p]`` (the first, by default) on base p, its first
    fixed transform carried by it."""
    picked = at_origin.rows(np.zeros(len(bases), dtype=np.intp) if owner is None else owner)
    fixed = picked.fixed.copy()
    fixed[:, 0] = bases @ fixed[:, 0]
    return picked._replace(fixed=fixed)


def _relaxed_placements(
    designs: Sequence[Design],
    prepared: PreparedTask,
    options: EvaluatorOptions,
    starts: Sequence[Sequence[Sequence[Array]]],
) -> list[BasePlacement]:
    """Where the relaxed IK puts each design's base: each sampled frame (at most
    `RELAXED_FRAMES`) solved with the base free in its region, from q = 0, the first of
    the design's ``starts`` and random starts, says how far the base would move (the
    position error its region took up, and its yaw joint); the median over the frames it
    reached (all, when none), snapped into the region. The designs (of one joint count)
    are solved in one batch; each one's placement is the one it has alone."""
    region = prepared.region
    assert region is not None
    settings = score_settings(prepared, options)
    chains = stack_chains([_chain(design, prepared).rows(0) for design in designs])
    n = chains.lower_rad.shape[1]
    frames = np.concatenate([t.tool_in_world[settings.frames(t)] for t in settings.trajectories])
    keep = np.unique(np.linspace(0, len(frames) - 1, RELAXED_FRAMES).round().astype(int))
    frames = frames[keep]
    f = len(frames)
    seeds_of: list[int] = []  # per design, its starts
    q_from: list[Array] = []
    for own in starts:
        rng = np.random.default_rng(options.seed)
        given = [np.zeros(n), *(q for t in own for q in t[:1])]
        seeds = np.concatenate([given, rng.uniform(-np.pi, np.pi, (PLACEMENT_SEEDS - 1, n))])
        seeds_of.append(len(seeds))
        q_from.append(np.repeat(seeds, f, axis=0))
    rows = np.repeat(np.arange(len(designs), dtype=np.intp), np.array(seeds_of) * f)
    q0 = np.clip(np.concatenate(q_from), chains.lower_rad[rows], chains.upper_rad[rows])
    targets = np.tile(frames, (len(rows) // f, 1, 1))
    solver = BatchIk(chains, options.ik, *settings.tolerance, settings.base_slack_m)
    sol = solver.solve(rows, targets, q0, options.ik.first_frame_iterations)
    w = orientation_weight(options.ik, settings.tolerance[1])
    weighted = sol.position_error_m + w * sol.orientation_error_rad
    half = np.asarray(region.half_m)
    out = []
    at = 0  # the design's first row
    for count in seeds_of:
        mine = slice(at, at + count * f)
        pick = np.argmin(weighted[mine].reshape(count, f), axis=0) * f + np.arange(f) + at
        at += count * f
        tools, _, _ = forward(chains.rows(rows[pick]), sol.q_rad[pick])
        moved = np.clip(frames[:, :3, 3] - tools[:, :3, 3], -half, half)  # (F, 3)
        reached = (sol.position_error_m[pick] <= solver.tol_p) & (
            sol.orientation_error_rad[pick] <= solver.tol_o
        )
        use = reached if reached.any() else np.ones(f, dtype=bool)
        yaw = float(np.median(sol.q_rad[pick][use, 0])) if region.yaw_free else region.yaw_rad[0]
        out.append(region.snap(np.median(moved[use], axis=0), yaw))
    return out


def _grid(region: BaseRegion) -> Array:
    """Every position of the region's grid, (P, 3) m."""
    axes = [region.axis_values(a) or (0.0,) for a in range(3)]
    grid: Array = np.array(np.meshgrid(*axes, indexing="ij")).reshape(3, -1).T
    return grid


def acceptance_settings(
    quick: EvaluatorOptions,
    goal: EvaluatorOptions,
    thorough: ThoroughSettings | None,
    relax_lengths: bool = False,
    region: BaseRegion | None = None,
    cycle: bool = False,
) -> AcceptanceTest:
    """The settings of the acceptance test: what "optimal" is proven among; ``region``:
    the task's base region when the search places the base; ``cycle``: whether the task
    has transitions to plan (`core.model.task.Task.has_cycle`)."""
    again = _in_contact_again(goal)
    return AcceptanceTest(
        quick_score=QuickTerms(
            quick.frame_stride,
            quick.max_sampled_frames,
            quick.seeds + 1,  # and the tree parent's solution
        ),
        thorough_score=None
        if thorough is None
        else ThoroughTerms(
            thorough.starts,
            thorough.screen_starts,
            thorough.branches,
            thorough.max_joint_step_rad,
            thorough.substeps,
            thorough.relaxed_screen_starts,
            thorough.member_screen_starts,
        ),
        goal_evaluation=GoalTerms(
            goal.frame_stride,
            goal.seeds,
            goal.branches,
            goal.recovery_substeps,
            goal.check_collisions,
            goal.max_joint_step_rad,
            ContactRetry(again.seeds, again.branches),
        ),
        variants_ranked=MAX_RANKED,
        dynamics=goal.dynamics is not None,
        link_lengths="relaxed" if relax_lengths else "each",
        base_placement=None
        if region is None or not region.free
        else PlacementTerms(
            PLACEMENT_ROUNDS,
            RELAXED_FRAMES,
            MAX_PLACEMENTS,
            MAX_EVALUATED_PLACEMENTS,
            region.prefer,
        ),
        transitions=TransitionTerms(
            goal.planning.time_limit_s,
            goal.planning.attempts,
            goal.planning.cycle_limit_s,
            goal.cycle_branches,
        )
        if cycle
        else None,
    )
