"""The cycle of a task: the order its trajectories are done in, the IK branch kept at
each, and the transitions planned between them (and from and to the home).

Each trajectory comes with one or more passing branches (distinct first-frame
solutions, followed), the home with its joint values or the IK solutions of its pose.
The order is the task's; with ``order: any`` the `ORDERS_WEIGHED` orders whose
straight joint moves between trajectories are quickest (of every order for up to
`EXHAUSTIVE_ORDER` trajectories, else of nearest-first orders from each start) are each
planned (and the task's own), and the one whose planned moves are quickest is kept.
Given an order, the branches are chosen together, by dynamic programming over the
sequence, for the least sum of the moves' times (each move's longest joint change at
that joint's top speed: the slowest joint sets a move's time). The moves the choice
needs are then planned (`core.motion.planning`); a move no planner run joins is barred
(in every order), the choice made again, until every move of a choice is planned or
none is left (`MAX_REPLANS`, or ``cycle_limit_s`` of planning): then the cycle fails,
naming the two trajectories whose move failed.

A cycle planned before (an earlier evaluation's, such as the goal check's) is replayed
when its order, branches and home are among this evaluation's and each of its moves
passes this evaluation's dense check: planned again, a move could take another path,
and the cycle another time or another simulated run than the one already checked.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.budget import Budget, check
from core.model.reasons import Reason, ReasonCode
from core.motion.planning import PathChecker, PlanningOptions, TransitionPath, plan_transition
from core.motion.results import HOME, CyclePlan, Transition

Array = NDArray[np.float64]
EXHAUSTIVE_ORDER = 7  # up to this many trajectories, every order is weighed
ORDERS_WEIGHED = 3  # orders of shortest straight moves planned, the shortest planned kept
MAX_REPLANS = 8  # choices made again after a failed move
SAME_JOINTS_RAD = 1e-9  # a replayed move joins joint values this close (rad, every joint)


@dataclass(frozen=True, slots=True)
class Stop:
    """One place the cycle passes: a trajectory (its passing branches' first and last
    joint values) or the home (its candidate joint values, start and end alike)."""

    name: str
    firsts: tuple[Array, ...]
    lasts: tuple[Array, ...]


def move_cost(a: Array, b: Array, speeds_rad_s: Array) -> float:
    """A straight move's time for choosing (s, unit acceleration aside): the longest any
    joint takes at its top speed."""
    return float((np.abs(b - a) / speeds_rad_s).max()) if len(a) else 0.0


def _orders(
    stops: Sequence[Stop], home: Stop | None, any_order: bool, speeds_rad_s: Array
) -> list[list[int]]:
    """The trajectories' orders to weigh (indices into ``stops``): the task's, and with
    ``any_order`` the `ORDERS_WEIGHED` of quickest straight moves (of every order for up
    to `EXHAUSTIVE_ORDER` trajectories, else nearest first from each start)."""
    n = len(stops)
    listed = list(range(n))
    if not any_order or n <= 1:
        return [listed]

    def move(a: Array, b: Array) -> float:
        return move_cost(a, b, speeds_rad_s)

    def cost(order: Iterable[int]) -> float:
        sequence = list(order)
        total = 0.0
        if home is not None:
            total += move(home.lasts[0], stops[sequence[0]].firsts[0])
            total += move(stops[sequence[-1]].lasts[0], home.firsts[0])
        for a, b in itertools.pairwise(sequence):
            total += move(stops[a].lasts[0], stops[b].firsts[0])
        return total

    if n <= EXHAUSTIVE_ORDER:
        candidates = [list(p) for p in itertools.permutations(range(n))]
    else:
        candidates = []
        for first in range(n):  # nearest first, from each start
            sequence, left = [first], set(range(n)) - {first}
            while left:
                here = stops[sequence[-1]].lasts[0]
                sequence.append(min(left, key=lambda k: move(here, stops[k].firsts[0])))
                left.discard(sequence[-1])
            candidates.append(sequence)
    weighed = sorted(candidates, key=cost)[:ORDERS_WEIGHED]
    return weighed if listed in weighed else [*weighed, listed]


Move = tuple[str, int, str, int]  # (stop from, its branch, stop to, its branch)


def _choose(
    sequence: Sequence[Stop], barred: set[Move], closed: bool, speeds_rad_s: Array
) -> list[int] | None:
    """Branch per stop of ``sequence`` minimising the moves' times, no barred move
    used; ``closed``: the first and last stops are the home, which must be the same
    joint values. None when every choice uses a barred move."""
    starts = range(len(sequence[0].lasts)) if closed else [None]
    best: tuple[list[int], float] | None = None
    for fixed in starts:
        first = sequence[0]
        cost = [0.0 if fixed in (None, b) else math.inf for b in range(len(first.lasts))]
        back: list[list[int]] = []
        for i in range(1, len(sequence)):
            stop, before = sequence[i], sequence[i - 1]
            row, links = [], []
            for b in range(len(stop.firsts)):
                if closed and i == len(sequence) - 1 and b != fixed:
                    row.append(math.inf)
                    links.append(0)
                    continue
                scores = [
                    cost[a] + move_cost(before.lasts[a], stop.firsts[b], speeds_rad_s)
                    if (before.name, a, stop.name, b) not in barred
                    else math.inf
                    for a in range(len(before.lasts))
                ]
                a = int(np.argmin(scores))
                row.append(scores[a])
                links.append(a)
            cost = row
            back.append(links)
        end = int(np.argmin(cost))
        if not math.isfinite(cost[end]):
            continue
        choice = [end]
        for links in reversed(back):
            choice.append(links[choice[-1]])
        choice.reverse()
        if best is None or cost[end] < best[1]:
            best = (choice, cost[end])
    return None if best is None else best[0]


class _Planner:
    """The moves planned so far (by stops and branches, for every order weighed), those
    barred, and the last that failed."""

    def __init__(
        self, checker: PathChecker, speeds_rad_s: Array, budget: Budget | None, began: float
    ) -> None:
        self.checker = checker
        self.speeds_rad_s = speeds_rad_s
        self.budget = budget
        self.planned: dict[Move, TransitionPath | None] = {}
        self.barred: set[Move] = set()
        self.failed: Move | None = None
        self.began = began

    def move(
        self, sequence: Sequence[Stop], choice: Sequence[int], i: int
    ) -> TransitionPath | None:
        before, stop = sequence[i - 1], sequence[i]
        key = (before.name, choice[i - 1], stop.name, choice[i])
        if key not in self.planned:
            a, b = before.lasts[choice[i - 1]], stop.firsts[choice[i]]
            self.planned[key] = plan_transition(self.checker, a, b, self.budget)
        path = self.planned[key]
        if path is None:
            self.barred.add(key)
            self.failed = key
        return path

    def out_of_time(self) -> bool:
        spent = time.perf_counter() - self.began
        return self.failed is not None and spent > self.checker.options.cycle_limit_s

    def cycle(
        self, sequence: Sequence[Stop], closed: bool
    ) -> tuple[list[int], list[Transition]] | None:
        """The branches and moves of ``sequence``: chosen, planned, barred and chosen
        again until every move is planned (see the module), or None."""
        for _ in range(MAX_REPLANS + 1):
            check(self.budget)
            if self.out_of_time():
                return None
            choice = _choose(sequence, self.barred, closed, self.speeds_rad_s)
            if choice is None:
                return None
            moves = []
            for i in range(1, len(sequence)):
                path = self.move(sequence, choice, i)
                if path is None:
                    break
                moves.append(
                    Transition(
                        sequence[i - 1].name,
                        sequence[i].name,
                        tuple(tuple(float(v) for v in q) for q in path.waypoints_rad),
                        path.planned,
                        path.planning_s,
                    )
                )
            else:
                return choice, moves
        return None


def _moves_time(transitions: Sequence[Transition], speeds_rad_s: Array) -> float:
    """The planned moves' time for comparing cycles (s): each corner-to-corner piece as
    `move_cost` has a straight move, summed."""
    return sum(
        move_cost(np.array(a), np.array(b), speeds_rad_s)
        for t in transitions
        for a, b in itertools.pairwise(t.waypoints_rad)
    )


def _branch(candidates: Sequence[Array], q: Sequence[float]) -> int | None:
    """The index of the candidate joint values equal to ``q`` (`SAME_JOINTS_RAD`)."""
    for k, c in enumerate(candidates):
        if (
            len(c) == len(q)
            and float(np.abs(c - np.asarray(q)).max(initial=0.0)) <= SAME_JOINTS_RAD
        ):
            return k
    return None


def replay_cycle(
    checker: PathChecker,
    stops: Sequence[Stop],
    home: Stop | None,
    known: CyclePlan,
    budget: Budget | None = None,
) -> tuple[CyclePlan, list[int]] | None:
    """``known`` (a cycle planned before) through ``stops`` and ``home`` as they are now,
    and the branch it keeps at each stop (in the task's order); None when its order,
    home or a branch is not among them, or a move fails the dense check."""
    began = time.perf_counter()
    by_name = {s.name: s for s in stops}
    if sorted(known.order) != sorted(by_name) or (home is None) != (known.home_rad is None):
        return None
    chosen: dict[str, int] = {}
    if home is not None and known.home_rad is not None:
        at_home = _branch(home.lasts, known.home_rad)
        if at_home is None:
            return None
        chosen[HOME] = at_home
        by_name[HOME] = home
    for move in known.transitions:
        start, end = by_name.get(move.start), by_name.get(move.end)
        if start is None or end is None:
            return None
        a, b = (
            _branch(start.lasts, move.waypoints_rad[0]),
            _branch(end.firsts, move.waypoints_rad[-1]),
        )
        if a is None or b is None or chosen.setdefault(start.name, a) != a:
            return None
        if chosen.setdefault(end.name, b) != b:
            return None
    if any(s.name not in chosen for s in stops) and known.transitions:
        return None
    for move in known.transitions:
        if checker.first_contact(np.array(move.waypoints_rad), budget) is not None:
            return None
    spent = time.perf_counter() - began
    branches = [chosen.get(s.name, 0) for s in stops]
    return dataclasses.replace(known, planning_s=spent), branches


def _runs(options: PlanningOptions) -> str:
    """The planner runs a transition not found had (`PlanningOptions.rerun_unfound`)."""
    runs = options.attempts if options.rerun_unfound else 1
    return f"{runs} planner run" + ("s" if runs != 1 else "")


def plan_cycle(
    checker: PathChecker,
    stops: Sequence[Stop],
    home: Stop | None,
    any_order: bool,
    speeds_rad_s: Array,
    budget: Budget | None = None,
    known: CyclePlan | None = None,
    began: float | None = None,
) -> tuple[CyclePlan | None, list[int], Reason | None]:
    """The cycle through ``stops`` (the task's trajectories, in the task's order) and the
    branch kept at each (indices into their branches, in the task's order); or no plan
    and the reason (see the module). ``speeds_rad_s``: each joint's top speed, which
    weighs the moves. With ``any_order`` the orders weighed are each planned, and the one
    whose planned moves are quickest kept. ``known``: a cycle planned before, replayed
    when it still holds (`replay_cycle`). ``began``: when the cycle's planning began
    (`time.perf_counter`; now by default), which `PlanningOptions.cycle_limit_s` counts
    from, so that planning it again (with more branches) shares the limit."""
    began = time.perf_counter() if began is None else began
    if known is not None:
        replayed = replay_cycle(checker, stops, home, known, budget)
        if replayed is not None:
            return replayed[0], replayed[1], None
    planner = _Planner(checker, speeds_rad_s, budget, began)
    best: tuple[float, CyclePlan, list[int]] | None = None
    for order in _orders(stops, home, any_order, speeds_rad_s):
        sequence = [stops[k] for k in order]
        if home is not None:
            sequence = [home, *sequence, home]
        found = planner.cycle(sequence, home is not None)
        if found is None:
            continue
        choice, transitions = found
        offset = 1 if home is not None else 0
        branches = [0] * len(stops)
        for position, k in enumerate(order):
            branches[k] = choice[position + offset]
        home_rad = None if home is None else tuple(float(v) for v in home.lasts[choice[0]])
        length = _moves_time(transitions, speeds_rad_s)
        if best is None or length < best[0]:
            names = tuple(stops[k].name for k in order)
            best = (length, CyclePlan(names, home_rad, tuple(transitions), 0.0), branches)
    if best is not None:
        spent = sum(p.planning_s for p in planner.planned.values() if p is not None)
        _, plan, branches = best
        return dataclasses.replace(plan, planning_s=spent), branches, None
    start, _, end, _ = planner.failed or (stops[0].name, 0, stops[-1].name, 0)
    reason = Reason(
        ReasonCode.NO_TRANSITION,
        f"no collision-free transition from {start!r} to {end!r} was found (straight, then "
        f"{_runs(checker.options)} of {checker.options.time_limit_s:g} s, "
        "for each branch tried)",
        trajectory=end if end != HOME else start,
    )
    return None, [0] * len(stops), reason


def home_stop(candidates: Sequence[Array]) -> Stop:
    """The home as a stop: its candidate joint values, where the cycle starts and ends."""
    values = tuple(np.asarray(q, dtype=np.float64) for q in candidates)
    return Stop(HOME, values, values)
