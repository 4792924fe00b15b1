"""What a search reports while it runs and when it ends."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from core.evaluation.notes import DesignNote
from core.evaluation.result import Evaluation
from core.model.design import Design
from core.model.placement import BasePlacement, PlacedBase
from core.model.serial import Num6, Num9
from core.search.costs import COST_TOLERANCE


class SearchStatus(StrEnum):
    """How a search ended."""

    OPTIMAL = "optimal"  # found, and no open design can be cheaper (gap within ε)
    FOUND = "found"  # found, but a budget ran out before the gap closed
    NOT_FOUND = "not_found"  # the tree was searched, or the budget ran out, with no design
    CANCELLED = "cancelled"  # the progress callback asked to stop


class EndCause(StrEnum):
    """Why a search ended."""

    PROOF = "proof"  # no open design can be cheaper than the one found (within ε)
    EXHAUSTED = "exhausted"  # no open design is left: none exists within the limits
    FIRST_DESIGN = "first_design"  # a baseline strategy, which stops at its first design
    TIME_LIMIT = "time_limit"
    CANCELLED = "cancelled"  # asked to stop (a cancel, a worker stopping)
    MAX_EXPANSIONS = "max_expansions"
    MAX_NODES = "max_nodes"

    def describe(self) -> str:
        """Why the search ended, in words."""
        return {
            EndCause.PROOF: "the proof closed",
            EndCause.EXHAUSTED: "the search space is exhausted",
            EndCause.FIRST_DESIGN: "this strategy stops at its first design",
            EndCause.TIME_LIMIT: "the time limit ran out",
            EndCause.CANCELLED: "it was cancelled",
            EndCause.MAX_EXPANSIONS: "the expansion limit was reached",
            EndCause.MAX_NODES: "the node limit was reached",
        }[self]


@dataclass(frozen=True, slots=True)
class QuickTerms:
    """The quick score every node gets: a frame in ``frame_stride``, from ``starts``
    starts (the tree parent's solution among them)."""

    frame_stride: int
    max_frames: Annotated[
        int | None,
        Field(description="of a trajectory, on long paths (the binding ones and evenly)"),
    ]
    starts: int


@dataclass(frozen=True, slots=True)
class ThoroughTerms:
    """The thorough score of a completion the quick score missed a frame of
    (`ThoroughSettings`)."""

    starts: int
    screen_starts: int
    branches: int
    max_joint_step_rad: float
    recovery_substeps: int
    relaxed_screen_starts: int  # with link lengths relaxed
    member_screen_starts: int


@dataclass(frozen=True, slots=True)
class PlacementTerms:
    """Where the goal check of a task with a base region looks for the base
    (`core.search.acceptance.placements`): a pattern search of ``rounds`` rounds on the
    quick score with the base fixed, from the relaxed IK's placement (at most
    ``relaxed_frames`` frames) and the centre; a grid of at most ``whole_grid`` points is
    scored whole; the ``evaluated`` best placements the quick score passes are
    goal-evaluated; ``prefer`` the tie-breaker."""

    rounds: int
    relaxed_frames: int
    whole_grid: int
    evaluated: int
    prefer: str | None = None


@dataclass(frozen=True, slots=True)
class ContactRetry:
    """An evaluation whose branches all end in contact is run again from ``starts``
    starts, following up to ``branches`` branches."""

    starts: int
    branches: int


@dataclass(frozen=True, slots=True)
class GoalTerms:
    """The goal evaluation of a completion: every ``frame_stride``-th frame (1: all)."""

    frame_stride: int
    starts: int
    branches: int
    recovery_substeps: int
    collisions: bool
    max_joint_step_rad: float
    in_contact_again_from: ContactRetry | None


@dataclass(frozen=True, slots=True)
class TransitionTerms:
    """A cycle's transitions in the goal check: ``time_limit_s`` a planner run,
    ``attempts`` runs a move, ``cycle_limit_s`` for the whole cycle, ``branches`` passing
    branches weighed per reach goal (`core.motion.planning`, `core.evaluation.cycle`)."""

    time_limit_s: float
    attempts: int
    cycle_limit_s: float
    branches: int


@dataclass(frozen=True, slots=True)
class AcceptanceTest:
    """The acceptance test a result's design passed, and "optimal" is proven under.

    ``link_lengths``: ``relaxed`` when a design's links of a family were first scored
    with their length free over the family's range (`SearchOptions.relax_lengths`),
    ``each`` when every design was scored as it is."""

    quick_score: QuickTerms
    thorough_score: ThoroughTerms | None
    goal_evaluation: GoalTerms
    variants_ranked: int
    dynamics: bool
    link_lengths: Literal["relaxed", "each"] = "each"
    base_placement: PlacementTerms | None = None  # a task with a base region
    transitions: TransitionTerms | None = None  # a task with a cycle

    def describe(self) -> str:
        """The test in a line."""
        quick, goal = self.quick_score, self.goal_evaluation
        cap = f", at most {quick.max_frames} frames" if quick.max_frames else ""
        relaxed = ", link lengths relaxed" if self.link_lengths == "relaxed" else ""
        parts = [
            f"quick score (frame stride {quick.frame_stride}{cap}, {quick.starts} starts{relaxed})"
        ]
        if self.thorough_score is not None:
            thorough = self.thorough_score
            parts.append(
                f"or thorough score ({thorough.starts} starts, {thorough.branches} "
                "branches, recovery)"
            )
        parts.append(
            f"goal evaluation (every frame, {goal.starts} starts"
            + (", collisions" if goal.collisions else "")
            + ")"
        )
        moves = self.transitions
        if moves is not None:
            parts.append(
                f"transitions planned (RRT-Connect, {moves.time_limit_s:g} s a run, "
                f"{moves.attempts} runs a move, {moves.cycle_limit_s:g} s a cycle, "
                f"{moves.branches} branches a reach goal)"
            )
        parts.append("variants")
        if self.dynamics:
            parts.append("dynamics")
        placed = self.base_placement
        if placed is not None:
            parts.append(
                f"at the base placements a {placed.rounds}-round pattern search on the quick score "
                f"finds (grids of up to {placed.whole_grid} points whole), the best "
                f"{placed.evaluated} evaluated"
            )
        return ", ".join(parts)


@dataclass(frozen=True, slots=True)
class SearchProgress:
    """A progress report. Costs are in the task objective's unit.

    ``lower_bound``: no design the search can still find costs less. ``gap``: best
    cost minus lower bound (0 when proven optimal; inf before a design is found).
    """

    expanded: int
    generated: int
    evaluations: int
    lower_bound: Num9
    best_cost: Num9
    gap: Num9
    elapsed_s: Num6
    best_design: str = ""


@dataclass(frozen=True, slots=True)
class SearchNode:
    """A node the search generated, as an observer sees it: the partial design, its cost
    so far ``g`` and bound ``f`` (objective units), and its quick score (IK error, m,
    and frames reached of those sampled)."""

    design: Design
    g: float
    f: float
    ik_error: float
    frames_reached: int
    frames_evaluated: int


@dataclass(frozen=True, slots=True)
class CycleTies:
    """Under ``["count", "cycle_time"]`` (or price or mass first): how many designs of
    the optimal cost the search admitted, of which the result's cycle is the fastest, and
    whether every design of that cost in the tree was reached (``complete``), or the
    search of them stopped at `SearchOptions.tie_break_s`."""

    checked: int
    complete: bool

    def sentence(self, cycle_s: float) -> str:
        which = (
            "every design of that cost the tree has was checked"
            if self.complete
            else "the search of designs of that cost stopped at its time (tie_break_s)"
        )
        return (
            f"Its cycle ({cycle_s:.2f} s) is the fastest of {self.checked} design"
            f"{'s' if self.checked != 1 else ''} of that cost the search admitted: {which}."
        )


@dataclass(frozen=True, kw_only=True)
class SearchResult:
    """The end of a search.

    With a design: ``design`` (actuator variants chosen), ``cost``, ``evaluation`` (the
    full evaluation of it: joint trajectories, clearances, loads). Without one:
    ``closest`` (the partial design that came nearest) and its ``evaluation``, whose
    reasons say which frames fail and why; ``beyond_reach`` lists frames farther from
    the base than any design of at most ``max_parts`` parts can reach. ``message``
    says it in a sentence. ``acceptance``: the acceptance test's settings
    (`core.search.acceptance.acceptance_settings`), which "optimal" is proven under.
    """

    status: SearchStatus
    design: Design | None
    cost: float
    lower_bound: float
    evaluation: Evaluation | None
    closest: Design | None
    message: str
    progress: SearchProgress
    first_found_s: float | None = None
    history: tuple[tuple[float, float], ...] = field(default=())  # (elapsed s, best cost)
    beyond_reach: tuple[tuple[str, tuple[int, ...]], ...] = ()  # (trajectory, frames)
    acceptance: AcceptanceTest | None = None  # what the design passed
    ended_by: EndCause = EndCause.EXHAUSTED
    # the final evaluation of the design found ran out of time: ``evaluation`` is then
    # the goal evaluation it was accepted by (with its timed motion; without
    # clearances and static loads)
    final_evaluation_cut: bool = False
    notes: tuple[DesignNote, ...] = ()  # on the design found (`core.evaluation.notes`)
    # where the base stands, for a task with a base region (None: its base pose)
    placement: BasePlacement | None = None
    base: PlacedBase | None = None
    ties: CycleTies | None = None  # an objective that breaks ties by the cycle time

    @property
    def proven(self) -> bool:
        """Whether the design returned is proven optimal (within ε)."""
        return self.status == SearchStatus.OPTIMAL

    def verdict(self) -> str:
        """ "proven optimal", "not proven (gap N)" or "no design", and why it ended."""
        if self.design is None:
            head = "no design"
        elif self.proven:
            head = "proven optimal" if self.progress.gap <= COST_TOLERANCE else "proven within ε"
        else:
            gap = self.progress.gap
            head = f"not proven (gap {gap:.4g})" if math.isfinite(gap) else "not proven"
        return f"{head}: {self.ended_by.describe()}"

    def summary(self) -> SearchSummary:
        """The search's figures, as report.json and the job's result record them."""
        return SearchSummary(
            status=self.status,
            ended_by=self.ended_by,
            verdict=self.verdict(),
            proven_optimal=self.proven,
            final_evaluation_cut=self.final_evaluation_cut,
            message=self.message,
            cost=self.cost if math.isfinite(self.cost) else None,
            lower_bound=self.lower_bound if math.isfinite(self.lower_bound) else None,
            first_found_s=self.first_found_s,
            progress=self.progress,
            history=self.history,
            acceptance=self.acceptance,
            notes=self.notes,
            base=self.base,
            cycle_ties=self.ties,
        )


class SearchSummary(BaseModel):
    """A search's figures once it has ended: how and why it ended, its verdict, the
    cost found and the proven lower bound (objective units; None: none), when the first
    design came (s), the last progress, the incumbents' history ((s, cost)) and the
    acceptance test the design passed."""

    model_config = ConfigDict(frozen=True)

    status: SearchStatus
    ended_by: EndCause = Field(description="why the search ended")
    verdict: str = Field(
        description="'proven optimal', 'not proven (gap N)' or 'no design', and why it ended"
    )
    proven_optimal: bool = Field(
        default=False, description="no design the search admits is cheaper (within ε)"
    )
    final_evaluation_cut: bool = Field(
        default=False,
        description="the design's final evaluation did not fit in the time limit: the "
        "evaluation shown is the goal evaluation it was accepted by",
    )
    message: str
    cost: float | None = None
    lower_bound: float | None = None
    first_found_s: float | None = None
    progress: SearchProgress | None = None
    history: tuple[tuple[float, float], ...] = ()
    acceptance: AcceptanceTest | None = None
    notes: tuple[DesignNote, ...] = Field(
        default=(),
        description="what the design's cost does not show: joints that never move, links "
        "folded back, the least clearance to each obstacle, the count objective's ties",
    )
    base: PlacedBase | None = Field(
        default=None,
        description="where the search stood the base (a task with a base region; none: "
        "the task's base pose)",
    )
    cycle_ties: CycleTies | None = Field(
        default=None,
        description="an objective that breaks ties by the cycle time: how many designs of "
        "the optimal cost were admitted (the result's cycle is the fastest of them) and "
        "whether every one in the tree was reached",
    )


def found_message(
    design: str,
    cost: float,
    gap: float,
    within_epsilon: bool,
    epsilon: float,
    ended_by: EndCause = EndCause.PROOF,
) -> str:
    """One sentence on a found design: its cost, what is proven of it, and (when not
    proven) why the search ended."""
    if gap <= COST_TOLERANCE:
        return f"found {design} at cost {cost:.4g}, proven optimal"
    if within_epsilon:
        return f"found {design} at cost {cost:.4g}, within {1 + epsilon:g}× of the optimum"
    how = f"not proven (gap {gap:.4g} to the lower bound)" if math.isfinite(gap) else "not proven"
    return f"found {design} at cost {cost:.4g}, {how}: {ended_by.describe()}"


def not_found_message(
    ended_by: EndCause,
    beyond: tuple[tuple[str, tuple[int, ...]], ...],
    max_parts: int,
    closest: str | None,
    closest_evaluation: Evaluation | None,
) -> str:
    """Why no design was found: the budget or the space, frames beyond any reach, and
    what the closest partial design fails."""
    message = f"no design found ({ended_by.describe()})"
    for name, frames in beyond:
        shown = ", ".join(str(i) for i in frames[:10]) + (" …" if len(frames) > 10 else "")
        message += (
            f"; frames {shown} of {name!r} are beyond the reach of any design of "
            f"at most {max_parts} parts"
        )
    if closest is not None and closest_evaluation is not None:
        why = "; ".join(r.message for r in closest_evaluation.reasons if r.code != "incomplete")
        message += f"; closest: {closest}: {why}"
    elif closest is not None:  # (cancelled: no time was taken to score it)
        message += f"; the closest design so far, {closest}, was not scored"
    return message
