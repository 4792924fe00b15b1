"""The design search: a greedy dive for an early design, then focal A* below its cost.

The tree: the root is a base; a child appends parts by the connection rules. Each edge
is a *macro step* of up to ``max_connectors_in_row`` passive parts (brackets, links)
and then one actuator, so that every scored node has a joint more than its parent: a
bracket alone adds no motion, and its IK error says nothing of its worth. The designs
at the leaves are the same as with one part per edge, and costs add up the same way.
Actuators are represented by one member of their variant group (see
`core.search.variants`). When a design can take the task's end effector directly, that
completion is goal-checked at once; the design's f then bounds the rest of its subtree
(at least one more part).

Nodes are expanded ``expansion_batch`` at a time, in selection order, and all their
children are scored in one numpy batch, each warm-started from its parent's solution
at the first frames: the order of expansions, not the bounds, is what batching changes.
"""

from __future__ import annotations

import dataclasses
import heapq
import itertools
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from core.budget import Budget, OutOfBudget, StopCause
from core.errors import FieldProblem, InvalidOptions
from core.evaluation.result import Evaluation
from core.evaluation.solve import EvaluatorOptions, evaluate
from core.kinematics.batch_ik import Array, ChainArrays, ChainPrefix, stack_chains
from core.kinematics.prepared import PreparedTask, prepare
from core.model.catalog import Catalog, Connection
from core.model.design import Design
from core.model.objective import by_cycle_time, part_cost
from core.model.parts import PartKind
from core.model.placement import BasePlacement
from core.model.reasons import ReasonCode
from core.model.task import Task
from core.search.acceptance import (
    Acceptance,
    accept_complete,
    accept_thorough,
    acceptance_settings,
    placements_of,
    score_settings,
)
from core.search.assembly import Finishing, Incumbent, SearchEnd, assemble
from core.search.costs import COST_TOLERANCE, CostModel, build_cost_model
from core.search.frontier import Frontier
from core.search.members import (
    GREEDY_MEMBERS,
    MEMBER_BATCH,
    SCREEN_BATCH,
    MemberRanking,
    Members,
)
from core.search.options import SearchOptions, Strategy
from core.search.parallel import ParallelScorer
from core.search.result import (
    CycleTies,
    EndCause,
    SearchNode,
    SearchProgress,
    SearchResult,
    SearchStatus,
)
from core.search.scoring import (
    QuickScore,
    member_starts,
    members_beyond_reach,
    warm_starts,
)
from core.search.thorough import Due, DueQueue, score_thorough
from core.search.tree import DesignTree, MacroStep, TreeLimits, reach_bound

log = logging.getLogger(__name__)

ProgressCallback = Callable[[SearchProgress], bool | None]
NodeObserver = Callable[[SearchNode], None]


@dataclass(frozen=True, slots=True)
class _Node:
    """A partial design and its figures; the search's sets refer to nodes by index."""

    design: Design
    g: float
    f: float
    score: float
    reach_m: float
    dof: int
    frames_reached: int


# Time kept from the search for the final evaluation of its best design (clearances,
# static loads, the timed motion and the simulated run; the package is written after
# it): a share of the limit and at least a floor, or FINAL_RESERVE_FACTOR times what the
# incumbent's acceptance took when that is more, never above FINAL_RESERVE_MOST of it
FINAL_RESERVE_SHARE = 0.03
FINAL_RESERVE_FLOOR_S = 0.2
FINAL_RESERVE_FACTOR = 2.0
FINAL_RESERVE_MOST = 0.5


@dataclass(slots=True)
class _Ties:
    """The search of designs of the incumbent's cost for a faster cycle: how many were
    admitted, since when (s) the cost is proven (the designs of that cost met before
    wait till then), and whether `tie_break_s` stopped it."""

    checked: int = 0
    since_s: float | None = None
    stopped: bool = False
    # completions of the incumbent's cost met before it was proven, checked after
    deferred: list[tuple[Design, float, tuple[Array, ...], tuple[tuple[Array, ...], ...]]] = field(
        default_factory=list
    )


def cycle_time_s(evaluation: Evaluation | None) -> float:
    """The timed cycle of an evaluation (s; infinite without a timed motion)."""
    if evaluation is None or evaluation.motion is None:
        return math.inf
    return evaluation.motion.cycle_time_s


class _Search:
    def __init__(
        self,
        prepared: PreparedTask,
        options: SearchOptions,
        progress: ProgressCallback | None,
        observer: NodeObserver | None = None,
    ) -> None:
        self.prepared = prepared
        self.observer = observer
        self.catalog: Catalog = prepared.catalog
        self.options = options
        if not options.batched_scoring and self.catalog.sliding_families(False):
            why = "a catalog with links cut to length is searched with batched scoring only"
            raise InvalidOptions([FieldProblem("options.batched_scoring", why)])
        self.report = progress
        self.quick_options = dataclasses.replace(options.quick, seed=options.seed)
        self.settings = score_settings(prepared, self.quick_options)
        self.scorer = ParallelScorer(self.settings, options.processes)
        self.goal = dataclasses.replace(options.goal, seed=options.seed, check_speed=False)
        self.ee = prepared.end_effector
        self.objective = prepared.task.objective
        self.tree = DesignTree(
            self.catalog,
            self.ee,
            TreeLimits(options.max_dof, options.max_parts, options.max_connectors_in_row),
            relax_lengths=options.relax_lengths and options.batched_scoring,
        )
        # lengths are relaxed where the tree has families to relax
        self.acceptance = acceptance_settings(
            self.quick_options,
            self.goal,
            options.thorough,
            bool(self.tree.families),
            prepared.region,
            prepared.task.has_cycle,
        )
        self.costs: CostModel = build_cost_model(
            self.catalog, self.objective, self.ee, self.tree.members, self.tree.lengths()
        )
        self.started = time.perf_counter()
        # the least bound of the nodes (or completions due) taken from the open sets and
        # not yet replaced by their children: part of the lower bound while they are out
        # (at the start, the whole tree: nothing is bounded before the bases are scored)
        self.in_flight = 0.0
        self.nodes: list[_Node] = []
        self.frontier = Frontier()
        self.strategy = options.strategy
        self.greedy = options.greedy_evaluations > 0 and self.strategy == Strategy.ASTAR
        self.frontier.focal_ready = not self.greedy
        self.turn = 0
        self.expanded = 0
        self.evaluations = 0
        self.fastest_rejected: tuple[Design, float] | None = None  # (design, cycle time s)
        self.best: Incumbent | None = None
        self.first_found_s: float | None = None
        self.history: list[tuple[float, float]] = []
        self.by_cycle = by_cycle_time(prepared.task.objective)
        self.ties = _Ties()
        # completions the goal check's brief form turned away, cheapest first: it planned
        # their transitions briefly, or timed only their first variant assignments
        self.recheck_due: list[
            tuple[float, int, Design, tuple[Array, ...], tuple[tuple[Array, ...], ...]]
        ] = []
        self.recheck_count = itertools.count()
        full = EvaluatorOptions().planning  # an evaluation's own planning
        self.goal_full = dataclasses.replace(self.goal, planning=full)
        self.closest: int | None = None
        self.last_report = -math.inf
        # the one deadline and stop flag every long loop checks (`core.budget`); the
        # search's own ends the final reserve before the limit
        self.budget = Budget(self.search_deadline_s(), self.maybe_report)
        self.due = DueQueue()  # completions whose quick score missed a frame
        self.thorough_scored = 0
        self.members = MemberRanking(self.catalog, self.objective, self.costs, self.tree)
        # open nodes' solutions (rad) at each trajectory's first frame, to warm-start
        # their children
        self.first_q: dict[int, tuple[np.ndarray, ...]] = {}
        points = np.concatenate([t.tool_in_world[:, :3, 3] for t in prepared.reach_targets])
        self.farthest_m = {  # from each base's output to the farthest target, at least
            base.id: float(self.tree.distances_m(base.id, prepared, points).max())
            for base in self.catalog.of_kind(PartKind.BASE)
        }

    # -- bookkeeping ----------------------------------------------------------------------
    def elapsed(self) -> float:
        return time.perf_counter() - self.started

    def lowest_open_f(self) -> float:
        """The least bound still open: of the open nodes, the completions due and those
        being expanded or scored."""
        return min(self.frontier.lowest_f(), self.due.lowest_cost(), self.in_flight)

    def search_deadline_s(self) -> float:
        """When the search stops (`time.perf_counter` s): the time limit less the final
        reserve, which grows with the incumbent's acceptance time."""
        return self.started + self.options.time_limit_s - self.final_reserve_s()

    def final_reserve_s(self) -> float:
        """Time kept for the final evaluation (see `FINAL_RESERVE_SHARE`), s."""
        limit = self.options.time_limit_s
        measured = FINAL_RESERVE_FACTOR * self.best.accepted_in_s if self.best else 0.0
        least = max(FINAL_RESERVE_FLOOR_S, FINAL_RESERVE_SHARE * limit, measured)
        return min(FINAL_RESERVE_MOST * limit, least)

    def best_cost(self) -> float:
        """The incumbent's cost (objective units); infinite before the first design."""
        return self.best.cost if self.best else math.inf

    def cheaper(self, cost: float) -> bool:
        """Whether ``cost`` is below the incumbent's (or there is none)."""
        return self.best is None or cost < self.best.cost - COST_TOLERANCE

    def cutoff(self) -> float:
        """What a node's bound or a completion's cost must stay below to be worth
        pursuing: below the incumbent's cost, or, when the objective breaks ties by the
        cycle time (``["count", "cycle_time"]``), up to it (a design of equal cost may
        have a faster cycle)."""
        if self.best is None:
            return math.inf
        if self.by_cycle:
            return self.best.cost + COST_TOLERANCE
        return self.best.cost - COST_TOLERANCE

    def lower_bound(self) -> float:
        return min(self.best_cost(), self.lowest_open_f())

    def progress(self) -> SearchProgress:
        best = self.best.cost if self.best else math.inf
        lower = self.lower_bound()
        return SearchProgress(
            expanded=self.expanded,
            generated=len(self.nodes),
            evaluations=self.evaluations,
            lower_bound=lower,
            best_cost=best,
            gap=best - lower if self.best else math.inf,
            elapsed_s=self.elapsed(),
            best_design=self.best.design.one_line(self.catalog) if self.best else "",
        )

    def maybe_report(self) -> bool:
        """Report progress at a bounded rate; True when the callback asks to stop."""
        now = self.elapsed()
        if self.report is None or (now - self.last_report < self.options.progress_interval_s):
            return False
        self.last_report = now
        return bool(self.report(self.progress()))

    # -- the tree -----------------------------------------------------------------------------
    # -- evaluations ----------------------------------------------------------------------
    def goal_check(
        self,
        complete: Design,
        cost: float,
        first_q_rad: tuple[Array, ...],
        passed_branches: tuple[tuple[Array, ...], ...] = (),
        fully: bool = False,
        placed: list[BasePlacement] | None = None,
    ) -> None:
        """Accept or reject a completion of cost ``cost``; one that fails its evaluation or
        variants on the branch the evaluator kept is due for a thorough score (its quick
        score's first-frame solutions ``first_q_rad`` warm-start it). ``passed_branches``: the
        branches a thorough score passed, tried instead. ``placed``: where a free base
        may stand (`placements`), found already. The check is brief (planning
        briefly, timing the first variant assignments alone) unless ``fully``: a
        completion it turned away for a transition it did not find, or with assignments
        untimed, is due for a full check before a bound passes its cost; one it admitted
        with assignments untimed (ties broken by the cycle time) is weighed as a tie."""
        if self.tie_put_off(complete, cost, first_q_rad, passed_branches):
            return
        self.evaluations += 1
        checked_from = time.perf_counter()

        def cost_of(part_id: str) -> float:
            return part_cost(self.catalog.part(part_id), self.objective)

        goal = self.goal_full if fully else self.goal
        brief = not fully
        if passed_branches:
            acceptance = accept_thorough(
                complete, self.prepared, goal, cost_of, passed_branches, self.budget, brief
            )
        else:
            acceptance = accept_complete(
                complete, self.prepared, goal, cost_of, (), self.budget, brief, placed
            )
            if acceptance.retry_thorough and self.options.thorough is not None:
                design = Design(complete.chain[:-1])
                tool = self.prefix(design, relaxed=False).tool(self.ee)
                self.make_due(design, cost, first_q_rad, tool)
        if brief and (acceptance.code == ReasonCode.NO_TRANSITION or acceptance.cut_short):
            item = (cost, next(self.recheck_count), complete, first_q_rad, passed_branches)
            heapq.heappush(self.recheck_due, item)
        choice = acceptance.choice
        if choice.design is None:
            log.debug("variants", extra={"action": "variants_infeasible", "why": choice.reason})
            if choice.rejected is not None and (
                self.fastest_rejected is None or choice.rejected_cycle_s < self.fastest_rejected[1]
            ):
                self.fastest_rejected = (choice.rejected, choice.rejected_cycle_s)
            return
        if acceptance.admitted and acceptance.cut_short:  # its other variants: weighed as a tie
            self.ties.deferred.append((complete, cost, first_q_rad, passed_branches))
        if self.best is not None and self.by_cycle and not self.cheaper(choice.cost):
            self.weigh_tie(choice.design, acceptance)
            return
        if self.cheaper(choice.cost):
            self.ties.checked = 1
            now = self.elapsed()
            self.best = Incumbent(
                choice.design,
                choice.cost,
                acceptance.starts,
                acceptance.evaluation,
                time.perf_counter() - checked_from,
                acceptance.placement,
            )
            self.budget.deadline_s = self.search_deadline_s()
            self.history.append((now, choice.cost))
            if self.first_found_s is None:
                self.first_found_s = now
            log.info(
                "incumbent %s cost %.4g",
                choice.design.one_line(self.catalog),
                choice.cost,
                extra={"action": "incumbent", "cost": choice.cost},
            )

    def tie_put_off(
        self,
        complete: Design,
        cost: float,
        first_q_rad: tuple[Array, ...],
        passed_branches: tuple[tuple[Array, ...], ...],
    ) -> bool:
        """Whether the goal check of a completion of the incumbent's cost (ties broken by
        the cycle time) waits, the cost not proven yet, or is skipped, the ties' time
        (`SearchOptions.tie_break_s`) spent."""
        if not self.by_cycle or self.best is None or self.cheaper(cost):
            return False
        since = self.ties.since_s
        if since is None:  # weighed once the cost is proven
            self.ties.deferred.append((complete, cost, first_q_rad, passed_branches))
            return True
        if self.elapsed() - since >= self.options.tie_break_s:
            self.ties.stopped = True
            return True
        return False

    def weigh_tie(self, design: Design, acceptance: Acceptance) -> None:
        """An admitted design of the incumbent's cost (a costlier one is never checked):
        the faster cycle stands."""
        assert self.best is not None
        self.ties.checked += 1
        if cycle_time_s(acceptance.evaluation) < cycle_time_s(self.best.evaluation):
            self.best = dataclasses.replace(
                self.best,
                design=design,
                starts=acceptance.starts,
                evaluation=acceptance.evaluation,
                placement=acceptance.placement,
            )
            log.info(
                "faster cycle %s %.3f s",
                design.one_line(self.catalog),
                cycle_time_s(acceptance.evaluation),
                extra={"action": "incumbent", "cost": self.best.cost},
            )

    def members_in_reach(
        self, members: Members, start: int, count: int = SCREEN_BATCH
    ) -> tuple[NDArray[np.intp], list[Design], ChainArrays]:
        """Of the ``count`` members from rank ``start``, those the reach bounds do not
        turn away (`members_beyond_reach`): their ranks, designs and chains. Most members
        of a relaxed chain are out of reach where it is not (it reached with a length in
        between); those are counted as thoroughly scored (their thorough scores would
        turn them away at the same bounds) and get no IK."""
        lengths_m = members.slides_m[start : start + count]
        hopeless, chains = members_beyond_reach(members.tool, lengths_m, self.settings)
        self.evaluations += int(hopeless.sum())
        self.thorough_scored += int(hopeless.sum())
        rows = start + np.flatnonzero(~hopeless)
        return rows, members.designs(rows), chains

    def make_due(
        self,
        design: Design,
        cost: float,
        first_q_rad: tuple[Array, ...],
        tool: ChainArrays,
        relaxed: bool = False,
        in_reach: bool = False,
    ) -> None:
        """Queue ``design``'s completion (of cost ``cost``) for a thorough score;
        ``in_reach``: the reach bounds have passed it (a member: `members_in_reach`)."""
        self.due.push(Due(design, cost, first_q_rad, tool, relaxed, in_reach))

    def prefix(self, design: Design, relaxed: bool = True) -> ChainPrefix:
        """The design's kinematics, part by part (cheap: only expanded nodes need it);
        ``relaxed``: its link families slide (the tree's nodes are so scored)."""
        chain = ChainPrefix.start(self.prepared.context.base_in_world, self.prepared.base_yaw_rad)
        for conn in design.chain:
            family = self.tree.family(conn.part_id) if relaxed else None
            chain = chain.then(self.catalog.part(conn.part_id), conn, family)
        return chain

    def complete_members(
        self, design: Design, cost: float, first_q_rad: tuple[Array, ...], tool: ChainArrays
    ) -> None:
        """Goal-check the designs a relaxed completion that reached every first frame
        stands for, cheapest first, each scored as it would be alone (one that misses a
        frame is due for a thorough score), until one is accepted: the rest cost no
        less. A completion without slides is goal-checked as it is. During the greedy
        dive only the first `GREEDY_MEMBERS` are (the nearest the lengths its IK slid
        to); the completion is then due for a thorough score, which queues them all
        (`due_members`)."""
        if not tool.sliding.any():
            self.goal_check(design.append(Connection(self.ee.id)), cost, first_q_rad)
            return
        members = self.members.rank(design, cost, tool, first_q_rad, self.cutoff() + COST_TOLERANCE)
        warm = tuple(q[~tool.sliding] for q in first_q_rad)
        diving = self.greedy and self.options.thorough is not None
        size = GREEDY_MEMBERS if diving else SCREEN_BATCH
        for block in range(0, len(members.costs), size):
            if members.costs[block] >= self.cutoff():
                return
            if diving and block >= GREEDY_MEMBERS:  # the rest wait for the proof
                self.make_due(design, cost, first_q_rad, tool, relaxed=True)
                return
            self.budget.check()
            in_reach, in_block, chains = self.members_in_reach(members, block, size)
            for start in range(0, len(in_reach), MEMBER_BATCH):
                ranks = in_reach[start : start + MEMBER_BATCH]
                if members.costs[ranks[0]] >= self.cutoff():
                    return
                self.budget.check()
                designs = in_block[start : start + MEMBER_BATCH]
                chunk = chains.rows(slice(start, start + MEMBER_BATCH))
                self.quick_members(members, ranks, designs, chunk, warm)

    def quick_members(
        self,
        members: Members,
        ranks: NDArray[np.intp],
        designs: list[Design],
        chains: ChainArrays,
        warm: tuple[Array, ...],
    ) -> None:
        """Quick-score members (of rank ``ranks``) together, cheapest first, and goal-check
        each that reaches every sampled frame, until one is accepted (the rest cost no
        less); one that misses a frame is due for a thorough score."""
        scores = self.quick_stacked(chains, [warm] * len(designs))
        placed = self.placements_of(designs, scores)
        for k, score in enumerate(scores):
            member, member_cost = designs[k], float(members.costs[ranks[k]])
            if member_cost >= self.cutoff():
                return
            if score.all_reached:
                complete = member.append(Connection(self.ee.id))
                self.goal_check(complete, member_cost, score.first_q_rad, placed=placed.get(k))
            elif self.options.thorough is not None:
                self.make_due(member, member_cost, score.first_q_rad, chains.rows(k), in_reach=True)

    def placements_of(
        self, designs: list[Design], scores: list[QuickScore]
    ) -> dict[int, list[BasePlacement]]:
        """With a free base, where each of ``designs`` that reached every sampled frame
        (by index) may stand, their pattern searches in one batch (`placements_of`);
        nothing with a fixed base."""
        if not self.prepared.base_free:
            return {}
        passed = [k for k, score in enumerate(scores) if score.all_reached]
        completes = [designs[k].append(Connection(self.ee.id)) for k in passed]
        found = placements_of(completes, self.prepared, self.goal, [()] * len(passed), self.budget)
        return dict(zip(passed, found, strict=True))

    def due_members(self, due: Due, starts: tuple[tuple[Array, ...], ...]) -> None:
        """Queue for thorough scores the designs a relaxed completion due stands for,
        once its own thorough score reached every first frame (``starts``: the
        first-frame solutions of its branches that passed, per trajectory; the first
        warm-starts them, else its quick score's solution)."""
        first = member_starts(starts, due.first_q_rad)
        members = self.members.rank(
            due.design, due.cost, due.tool, first, self.cutoff() + COST_TOLERANCE
        )
        warm = tuple(q[~due.tool.sliding] for q in first)
        for start in range(0, len(members.costs), SCREEN_BATCH):
            self.budget.check()
            ranks, designs, chains = self.members_in_reach(members, start)
            for k, member in enumerate(designs):
                cost = float(members.costs[ranks[k]])
                self.make_due(member, cost, warm, chains.rows(k), in_reach=True)

    def quick(
        self,
        designs: list[Design],
        tools: list[ChainArrays],
        parents_q: list[tuple[np.ndarray, ...]] | None = None,
    ) -> list[QuickScore]:
        """Quick scores of designs of one joint count, in one batch: ``tools``, their
        chains with the (virtual) end effector.

        ``parents_q``: each design's parent solutions at the first frames, a warm start.
        """
        if not designs:
            return []
        if not self.options.batched_scoring:
            self.evaluations += len(designs)
            scored = [
                evaluate(d, self.prepared, self.quick_options, budget=self.budget) for d in designs
            ]
            return [QuickScore(e.ik_error, e.frames_reached, e.frames_evaluated) for e in scored]
        return self.quick_stacked(stack_chains(tools), parents_q)

    def quick_stacked(
        self, chains: ChainArrays, parents_q: list[tuple[np.ndarray, ...]] | None = None
    ) -> list[QuickScore]:
        """`quick` on chains already stacked."""
        self.evaluations += len(chains.fixed)
        warm = None
        if parents_q is not None and self.options.warm_start:
            warm = warm_starts(parents_q, chains.lower_rad.shape[1])
        return self.scorer.score(chains, warm, self.budget)

    def admit(
        self,
        design: Design,
        tool: ChainArrays,
        score: QuickScore,
        g: float,
        reach_m: float,
        dof: int,
    ) -> None:
        """Goal-check a design's direct completion, bound its subtree, and open it."""
        last = design.chain[-1].part_id
        direct = self.tree.takes_end_effector(last)
        c = self.costs
        h_reach, parts_reach = reach_bound(
            self.farthest_m[design.chain[0].part_id],
            reach_m,
            c.tool_length_m,
            c.cost_per_m,
            c.parts_per_m,
        )
        completion = g + c.end_effector_cost
        if (
            direct and len(design) + 1 <= self.options.max_parts and completion < self.cutoff()
        ):  # a completion no cheaper than the incumbent cannot improve on it
            relaxed = bool(tool.sliding.any())
            if score.all_reached or (relaxed and score.first_frames_reached and h_reach == 0.0):
                # a relaxed completion that gets to the first frames has its members
                # scored on their own: the slides lose paths that members follow
                self.complete_members(design, completion, score.first_q_rad, tool)
            elif self.options.thorough is not None and h_reach == 0.0:
                self.make_due(design, completion, score.first_q_rad, tool, bool(tool.sliding.any()))
        if self.catalog.part(last).actuator is None and len(design) > 1:
            return  # a connector-ending prefix: checked for completion only
        extra = 1 if direct else 0
        h_struct = self.costs.finish[(last, extra)]
        parts_struct = self.costs.finish_parts[(last, extra)]
        h = (
            0.0
            if self.strategy == Strategy.UNIFORM
            else max(h_struct, self.costs.end_effector_cost + h_reach)
        )
        node = _Node(design, g, g + h, score.ik_error, reach_m, dof, score.frames_reached)
        index = len(self.nodes)
        self.nodes.append(node)
        if self.observer is not None:
            self.observer(
                SearchNode(
                    design, g, node.f, score.ik_error, score.frames_reached, score.frames_evaluated
                )
            )
        if self.closest is None or (node.frames_reached, -node.score) > (
            self.nodes[self.closest].frames_reached,
            -self.nodes[self.closest].score,
        ):
            self.closest = index
        if len(design) + max(parts_struct, parts_reach + 1) > self.options.max_parts:
            self.frontier.close(index)
            return
        if not math.isfinite(node.f) or node.f >= self.cutoff():
            self.frontier.close(index)
            return
        key = (
            node.g + self.options.weight * node.score
            if self.strategy == Strategy.WEIGHTED
            else None
        )
        self.frontier.push(index, node.f, node.score, key)
        self.first_q[index] = score.first_q_rad

    def expand(self, indices: list[int]) -> None:
        """Expand nodes (closed by `select_batch`) together: their children are scored in
        batches by joint count.

        A batch's cost is mostly per-call numpy overhead, so scoring the children of
        several nodes at once costs little more than scoring one node's.
        """
        steps: list[MacroStep] = []
        tools: list[ChainArrays] = []
        parents_q: list[tuple[np.ndarray, ...]] = []
        self.in_flight = min((self.nodes[i].f for i in indices), default=math.inf)
        for index in indices:
            node = self.nodes[index]
            self.expanded += 1
            parent = self.prefix(node.design)
            parent_q = self.first_q.pop(index)
            start = len(steps)
            self.tree.collect(
                node.design, node.g, node.reach_m, node.dof, 0, steps, self.costs.cost
            )
            for step in steps[start:]:
                chain = parent
                for conn in step.design.chain[len(node.design) :]:
                    family = self.tree.family(conn.part_id)
                    chain = chain.then(self.catalog.part(conn.part_id), conn, family)
                tools.append(chain.tool(self.ee))
                parents_q.append(parent_q)
        by_dof: dict[int, list[int]] = {}  # by the chains' joint count, slides included
        for position, tool in enumerate(tools):
            by_dof.setdefault(len(tool.lower_rad), []).append(position)
        scores: dict[int, QuickScore] = {}
        for group in by_dof.values():
            self.budget.check()
            batch = self.quick(
                [steps[i].design for i in group],
                [tools[i] for i in group],
                [parents_q[i] for i in group],
            )
            for position, score in zip(group, batch, strict=True):
                scores[position] = score
        for position, step in enumerate(steps):
            self.admit(
                step.design, tools[position], scores[position], step.g, step.reach_m, step.dof
            )
        self.in_flight = math.inf

    def score_due(self) -> bool:
        """Score thoroughly the completions due (cost below every open node's f, up to a
        batch, cheapest first) and goal-check those that reach every frame; False when
        none is due."""
        thorough = self.options.thorough
        if thorough is None or not self.due or self.greedy:
            return False  # (the greedy dive looks for a first design; this is proof work)
        best = self.cutoff() + COST_TOLERANCE
        if self.due.lowest_cost() >= best - COST_TOLERANCE:
            self.due.clear()  # none of them can improve on the incumbent
        # due once every open node's bound is above its cost (ties go to the nodes: they
        # may find designs; the completions due only close the proof)
        bound = self.frontier.lowest_f() - COST_TOLERANCE
        if self.due.lowest_cost() >= bound:
            return False
        batch = self.due.take(bound, best, thorough.batch)
        self.in_flight = min((d.cost for d in batch), default=math.inf)
        self.evaluations += len(batch)
        self.thorough_scored += len(batch)
        families = bool(self.tree.families)
        passed = score_thorough(batch, self.settings, thorough, families, self.budget)
        for due, starts in passed:
            if due.cost >= self.cutoff():
                continue
            if due.relaxed:
                self.due_members(due, starts)
            else:
                complete = due.design.append(Connection(self.ee.id))
                self.goal_check(complete, due.cost, due.first_q_rad, starts)
        self.in_flight = math.inf
        return True

    # -- selection --------------------------------------------------------------------------
    def select(self) -> int | None:
        """The next node to expand, or None when no open node remains.

        In the greedy phase, and for a share ``dive_share`` of expansions after it, the
        open node of least IK error (dives find designs early); otherwise the focal
        choice (which raises the lower bound). The result's guarantee rests only on the
        f order, so dives cost time, never optimality.
        """
        if self.greedy or self.strategy == Strategy.GREEDY:
            return self.frontier.least_error()
        if self.strategy == Strategy.WEIGHTED:
            return self.frontier.least_key()
        self.turn += 1
        share = self.options.dive_share if self.strategy == Strategy.ASTAR else 0.0
        if (
            share > 0
            and self.best is None
            and int(self.turn * share) != int((self.turn - 1) * share)
        ):
            index = self.frontier.least_error()
            if index is not None:
                return index
        return self.frontier.focal_choice(self.options.epsilon)

    def select_batch(self) -> list[int]:
        """Up to ``expansion_batch`` nodes in selection order, none costlier than the
        incumbent; each is closed as it is chosen, so the next choice sees the rest."""
        picked: list[int] = []
        while len(picked) < self.options.expansion_batch:
            index = self.select()
            if index is None:
                break
            self.frontier.close(index)
            if self.nodes[index].f >= self.cutoff():
                del self.first_q[index]
                continue
            picked.append(index)
        return picked

    def recheck(self, lower: float) -> bool:
        """Check again, fully, the cheapest completion the brief goal check turned away
        once every open bound is up to its cost (it can still improve on the
        incumbent); whether one was checked."""
        while self.recheck_due and self.recheck_due[0][0] >= self.cutoff():
            heapq.heappop(self.recheck_due)  # no cheaper than the incumbent
        if not self.recheck_due or self.recheck_due[0][0] > lower + COST_TOLERANCE:
            return False
        cost, _, complete, first_q, branches = heapq.heappop(self.recheck_due)
        self.goal_check(complete, cost, first_q, branches, fully=True)
        return True

    def ties_settled(self, lower: float) -> bool:
        """Once the incumbent's cost is proven: whether the search of designs of that cost
        for a faster cycle is over (no open node of that cost left, or `tie_break_s`
        spent on it); always, unless the objective breaks ties by the cycle time."""
        best = self.best
        assert best is not None
        if not self.by_cycle:
            return True
        now = self.elapsed()
        ties = self.ties
        if ties.since_s is None:
            ties.since_s = now
            ties.deferred = [d for d in ties.deferred if d[1] <= best.cost + COST_TOLERANCE]
        if now - ties.since_s >= self.options.tie_break_s:
            ties.stopped = bool(ties.deferred) or lower <= best.cost + COST_TOLERANCE
            return True
        if ties.deferred:  # checked fully: every variant of the tie timed
            self.goal_check(*ties.deferred.pop(0), fully=True)
            return False
        return lower > best.cost + COST_TOLERANCE

    def end_greedy(self) -> None:
        self.greedy = False
        self.frontier.start_focal()

    # -- the loop ----------------------------------------------------------------------------
    def run(self) -> SearchResult:
        status: SearchStatus | None = None
        try:
            status, ended = self.loop()
        except OutOfBudget as exc:
            stopped = exc.cause == StopCause.STOPPED
            status = SearchStatus.CANCELLED if stopped else None
            ended = EndCause.CANCELLED if stopped else EndCause.TIME_LIMIT
        return self.finish(status, ended)

    def finish(self, status: SearchStatus | None, ended: EndCause) -> SearchResult:
        """The result, its best design evaluated in the time kept for it."""
        self.budget.deadline_s = self.started + self.options.time_limit_s  # the reserve
        progress = self.progress()
        if self.report is not None:
            self.report(progress)
        closest = self.nodes[self.closest].design if self.closest is not None else None
        if self.fastest_rejected is not None:  # complete, failed only its dynamic checks
            closest = self.fastest_rejected[0]
        end = SearchEnd(
            status,
            ended,
            progress,
            self.best,
            closest,
            tuple(self.history),
            self.first_found_s,
            self.acceptance,
            CycleTies(self.ties.checked, ended == EndCause.PROOF and not self.ties.stopped)
            if self.by_cycle and self.best is not None
            else None,
        )
        how = Finishing(
            self.prepared,
            self.goal,
            self.quick_options,
            self.options.epsilon,
            self.options.max_parts,
            self.tree,
            self.budget,
        )
        return assemble(end, how)

    def loop(self) -> tuple[SearchStatus | None, EndCause]:
        """Expand until the proof closes or a limit is reached; `OutOfBudget` ends it
        at the deadline or a stop."""
        opt = self.options
        for base in self.catalog.of_kind(PartKind.BASE):
            self.budget.check()
            design = Design((Connection(base.id),))
            tool = self.prefix(design).tool(self.ee)
            (score,) = self.quick([design], [tool])
            self.admit(design, tool, score, 0.0, self.tree.length_m(base.id), 0)
        self.in_flight = math.inf
        while True:
            if self.greedy and (
                self.best is not None or self.evaluations >= opt.greedy_evaluations
            ):
                self.end_greedy()
            self.budget.check()
            # a batch of thorough scores, when due, then a batch of expansions: the nodes
            # past the bound go on meanwhile (finding designs), the proof waits for both
            self.score_due()
            lower = self.lowest_open_f()
            if self.recheck(lower):
                continue
            if (
                self.best is not None
                and self.best.cost <= lower * (1 + opt.epsilon) + COST_TOLERANCE
                and self.ties_settled(lower)
            ):
                return SearchStatus.OPTIMAL, EndCause.PROOF
            if self.best is not None and self.strategy in (Strategy.WEIGHTED, Strategy.GREEDY):
                return None, EndCause.FIRST_DESIGN  # these baselines return their first design
            if self.expanded >= opt.max_expansions:
                return None, EndCause.MAX_EXPANSIONS
            if len(self.nodes) >= opt.max_nodes:
                return None, EndCause.MAX_NODES
            batch = self.select_batch()
            if not batch:
                if self.greedy:
                    self.end_greedy()
                    continue
                if self.due and self.score_due():
                    continue
                if self.recheck(math.inf):
                    continue
                if self.best:
                    if not self.ties_settled(math.inf):
                        continue
                    return SearchStatus.OPTIMAL, EndCause.PROOF
                return SearchStatus.NOT_FOUND, EndCause.EXHAUSTED
            self.expand(batch)


def search(
    task: Task | PreparedTask,
    catalog: Catalog,
    options: SearchOptions | None = None,
    progress: ProgressCallback | None = None,
    observer: NodeObserver | None = None,
) -> SearchResult:
    """Find the cheapest design (under the task's objective) that does the task.

    ``progress`` is called at most every ``options.progress_interval_s`` with a
    `SearchProgress`; returning True stops the search, which returns what it has.
    ``observer`` is called with every node the search generates (a `SearchNode`: its
    design, g, f and quick score), for tests and tools that look inside a search.
    """
    prepared = task if isinstance(task, PreparedTask) else prepare(task, catalog)
    run = _Search(prepared, options or SearchOptions(), progress, observer)
    try:
        return run.run()
    finally:
        run.scorer.close()
