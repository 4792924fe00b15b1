"""Settings of the design search, with what each guarantees."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

from core.defaults import DEFAULT_TIME_LIMIT_S
from core.errors import FieldProblem, InvalidOptions
from core.evaluation.solve import EvaluatorOptions
from core.kinematics.ik import IkOptions
from core.motion.planning import PlanningOptions
from core.search.scoring import ThoroughSettings

# a partial design is scored on at most this many frames of a trajectory: on a long path
# every 4th frame would be hundreds (a complete design is still checked on every frame)
QUICK_MAX_FRAMES = 24


class Strategy(StrEnum):
    """The search's order: A* (with focal search for ε > 0), or a baseline."""

    ASTAR = "astar"
    UNIFORM = "uniform"
    WEIGHTED = "weighted"
    GREEDY = "greedy"


def _quick_evaluator() -> EvaluatorOptions:
    # partial designs rarely reach a frame: stop their IK once it improves < 5% a step
    return EvaluatorOptions(
        ik=IkOptions(min_improvement=0.05),
        seeds=1,  # q = 0; with warm_start, the parent's solution is a second start
        branches=1,
        check_collisions=False,
        clearance=False,
        check_torque=False,
        frame_stride=4,
        max_sampled_frames=QUICK_MAX_FRAMES,
        dynamics=None,
    )


def _goal_evaluator() -> EvaluatorOptions:
    # a goal check plans a cycle's transitions briefly: a design whose moves take longer
    # to find is not admitted (the evaluation of a design alone plans them longer)
    planning = PlanningOptions(
        time_limit_s=0.15,
        simplify_s=0.05,
        rerun_unfound=False,
        cycle_limit_s=0.6,
        planner_step_rad=0.1,
        more_branches=False,
    )
    return EvaluatorOptions(
        clearance=False, check_torque=False, stop_at_first_failure=True, planning=planning
    )


@dataclass(frozen=True, slots=True)
class SearchOptions:
    """How the search runs.

    ``epsilon``: the design returned costs at most (1 + ε) times the cheapest design
    the search's acceptance test admits. ε = 0 is A*: the cheapest, proven (gap 0)
    when the search ends before its budget. ε > 0 is focal search: among open designs
    whose f is within (1 + ε) of the lowest, the one with the least IK error goes
    first, which finds good designs much sooner; the (1 + ε) bound still holds.
    In every case the result reports the lowest f still open, so the gap to the
    optimum is known whenever the budget runs out.

    ``strategy``: ``astar`` (the above); the baselines ``uniform`` (h = 0, no dives),
    ``weighted`` (the method's original order f = g + ``weight`` · IK error, m⁻¹) and
    ``greedy`` (IK error alone); the last two stop at their first design. All of them
    track the admissible f of every open node, so each reports a true lower bound.

    ``batched_scoring``: score a node's children together in numpy (`core.kinematics.batch_ik`);
    False scores them one by one with the Pinocchio evaluator (the slower engine this
    replaced, kept as the benchmark's baseline). ``warm_start``: each child's first
    frames are also solved from its parent's solution (the new joints at zero).
    ``expansion_batch``: nodes expanded together, in selection order, so that their
    children are scored in one batch (a batch's cost is mostly per-call overhead: 8
    nodes' children cost about 2.5 times one node's); the bounds and the result's
    guarantee do not depend on it. ``processes``: cores that score a batch (a pool of
    ``processes - 1`` helpers starts on the first large batch).

    ``time_limit_s``, ``max_expansions`` and ``max_nodes`` (nodes kept, about 1 kB each)
    bound the work and the memory. ``max_dof`` and
    ``max_parts`` (base and end effector included) bound the designs considered.
    ``greedy_evaluations``: a greedy dive on IK error first, for an early incumbent,
    for at most this many evaluations; ``dive_share``: after it, while no design is
    known, that share of expansions keeps diving on IK error.
    ``max_connectors_in_row``: passive parts (brackets, links) allowed between two
    actuators in one step of the tree.
    ``quick`` scores partial designs (every 4th frame, first frames from q = 0 and
    from the parent's solution, in batches: `core.kinematics.batch_ik`);
    ``goal`` checks complete ones on every frame, collisions included, stopping at the
    first failing frame. ``thorough``: a completion the quick score misses a frame of is
    scored again thoroughly (`ThoroughSettings`: many starts, every branch, recovery)
    when its cost is the lowest open bound, so that no cheaper design is turned away
    for a branch the quick score did not try; None turns this off (then "optimal" is
    among what the quick score admits). A complete design is accepted when a score and
    the goal evaluation pass and some assignment of actuator variants meets its
    torques, speeds and timed motion (`core.search.acceptance`).
    ``relax_lengths`` (on by default): the tree branches on a family of links that
    differ only in length (`core.model.catalog.LinkFamily`) instead of on each of them, and
    the scoring IK slides the link's length over the family's range. A completion
    whose relaxed score (quick, or thorough when due: every start screens it) reaches
    every trajectory's first frame is then made with each member (cheapest first; among
    equal costs, nearest the length the IK chose), each scored and checked as it would
    be alone (a thorough score screening from more starts,
    `ThoroughSettings.member_screen_starts`); one whose relaxed score misses a first frame
    is turned away with all its members. The bound stays admissible under every
    objective (a family costs as its cheapest member and reaches as its longest; a
    part's cost is its own under count, price, mass and weights). The slide can only
    lower the least error a chain can reach, but the IK, from the same starts, searches
    a wider space; the acceptance test's recall is measured against scoring each length
    on its own (False; `python -m bench.recall`). Needs ``batched_scoring``.
    ``progress_interval_s``: least time between two progress reports.
    ``tie_break_s``: under an objective that breaks ties by the cycle time
    (``["count", "cycle_time"]``), how long the search goes on, once the first term is
    proven, checking designs of the optimal cost for a faster cycle (it stops sooner
    when none is left).
    """

    epsilon: float = 0.0
    strategy: Strategy = Strategy.ASTAR
    weight: float = 100.0
    batched_scoring: bool = True
    warm_start: bool = True
    processes: int = 1
    time_limit_s: float = DEFAULT_TIME_LIMIT_S
    max_expansions: int = 100_000
    max_nodes: int = 2_000_000
    expansion_batch: int = 8
    max_dof: int = 7
    max_parts: int = 16
    greedy_evaluations: int = 1500
    dive_share: float = 0.25
    max_connectors_in_row: int = 2
    seed: int = 0
    quick: EvaluatorOptions = field(default_factory=_quick_evaluator)
    goal: EvaluatorOptions = field(default_factory=_goal_evaluator)
    thorough: ThoroughSettings | None = field(default_factory=ThoroughSettings)
    progress_interval_s: float = 0.25
    relax_lengths: bool = True
    tie_break_s: float = 10.0

    def __post_init__(self) -> None:
        problems = []
        if not self.epsilon >= 0:
            problems.append(FieldProblem("options.epsilon", "must be >= 0"))
        if not self.time_limit_s > 0:
            problems.append(FieldProblem("options.time_limit_s", "must be > 0"))
        if self.max_nodes < 1:
            problems.append(FieldProblem("options.max_nodes", "must be >= 1"))
        if self.expansion_batch < 1:
            problems.append(FieldProblem("options.expansion_batch", "must be >= 1"))
        if self.strategy in tuple(Strategy):  # a plain "astar" becomes Strategy.ASTAR
            object.__setattr__(self, "strategy", Strategy(self.strategy))
        else:
            names = ", ".join(str(s) for s in Strategy)
            problems.append(FieldProblem("options.strategy", f"must be one of {names}"))
        if problems:
            raise InvalidOptions(problems)
