"""The cycle of a task: the order its trajectories are done in, the IK branch kept at
each, and the transitions planned between them (and from and to the home).

Each trajectory comes with one or more passing branches (distinct first-frame
solutions, followed), the home with its joint values or the IK solutions of its pose.
The order is the task's, or with ``order: any`` the one whose straight joint moves
between trajectories are shortest (every order for up to `EXHAUSTIVE_ORDER`
trajectories, else nearest first). Given the order, the branches are chosen together,
by dynamic programming over the sequence, for the least sum of the moves' lengths
(each move's largest joint change: the slowest joint sets a move's time). The moves the
choice needs are then planned (`core.motion.planning`); a move no planner run joins is
barred, the choice made again, until every move of a choice is planned or none is left
(`MAX_REPLANS`, or ``cycle_limit_s`` of planning): then the cycle fails, naming the two
trajectories whose move failed.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.budget import Budget, check
from core.model.reasons import Reason, ReasonCode
from core.motion.planning import PathChecker, TransitionPath, plan_transition
from core.motion.results import HOME, CyclePlan, Transition

Array = NDArray[np.float64]
EXHAUSTIVE_ORDER = 7  # up to this many trajectories, every order is weighed
MAX_REPLANS = 8  # choices made again after a failed move


@dataclass(frozen=True, slots=True)
class Stop:
    """One place the cycle passes: a trajectory (its passing branches' first and last
    joint values) or the home (its candidate joint values, start and end alike)."""

    name: str
    firsts: tuple[Array, ...]
    lasts: tuple[Array, ...]


def move_cost(a: Array, b: Array) -> float:
    """A move's length for choosing: its largest joint change (rad)."""
    return float(np.abs(b - a).max()) if len(a) else 0.0


def _order(stops: Sequence[Stop], home: Stop | None, any_order: bool) -> list[int]:
    """The trajectories' order (indices into ``stops``)."""
    n = len(stops)
    if not any_order or n <= 1:
        return list(range(n))

    def cost(order: Iterable[int]) -> float:
        sequence = list(order)
        total = 0.0
        if home is not None:
            total += move_cost(home.lasts[0], stops[sequence[0]].firsts[0])
            total += move_cost(stops[sequence[-1]].lasts[0], home.firsts[0])
        for a, b in itertools.pairwise(sequence):
            total += move_cost(stops[a].lasts[0], stops[b].firsts[0])
        return total

    if n <= EXHAUSTIVE_ORDER:
        return list(min(itertools.permutations(range(n)), key=cost))
    best: list[int] | None = None
    for first in range(n):  # nearest first, from each start
        sequence, left = [first], set(range(n)) - {first}
        while left:
            here = stops[sequence[-1]].lasts[0]
            sequence.append(min(left, key=lambda k: move_cost(here, stops[k].firsts[0])))
            left.discard(sequence[-1])
        if best is None or cost(sequence) < cost(best):
            best = sequence
    assert best is not None
    return best


Key = tuple[int, int, int, int]  # (stop from, branch, stop to, branch) in the sequence


def _choose(
    sequence: Sequence[Stop], barred: set[Key], closed: bool
) -> tuple[list[int], float] | None:
    """Branch per stop of ``sequence`` minimising the moves' lengths, no barred move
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
            options = range(len(stop.firsts))
            row, links = [], []
            for b in options:
                if closed and i == len(sequence) - 1 and b != fixed:
                    row.append(math.inf)
                    links.append(0)
                    continue
                scores = [
                    cost[a] + move_cost(before.lasts[a], stop.firsts[b])
                    if (i - 1, a, i, b) not in barred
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
    return best


def plan_cycle(
    checker: PathChecker,
    stops: Sequence[Stop],
    home: Stop | None,
    any_order: bool,
    budget: Budget | None = None,
) -> tuple[CyclePlan | None, list[int], Reason | None]:
    """The cycle through ``stops`` (the task's trajectories, in the task's order) and the
    branch kept at each (indices into their branches, in the task's order); or no plan
    and the reason (see the module)."""
    order = _order(stops, home, any_order)
    sequence = [stops[k] for k in order]
    if home is not None:
        sequence = [home, *sequence, home]
    planned: dict[Key, TransitionPath | None] = {}
    barred: set[Key] = set()
    failed: Key | None = None
    began = time.perf_counter()
    for _ in range(MAX_REPLANS + 1):
        check(budget)
        if failed is not None and time.perf_counter() - began > checker.options.cycle_limit_s:
            break
        chosen = _choose(sequence, barred, home is not None)
        if chosen is None:
            break
        choice, _ = chosen
        moves = []
        ok = True
        for i in range(1, len(sequence)):
            key = (i - 1, choice[i - 1], i, choice[i])
            if key not in planned:
                a = sequence[i - 1].lasts[choice[i - 1]]
                b = sequence[i].firsts[choice[i]]
                planned[key] = plan_transition(checker, a, b, budget)
            path = planned[key]
            if path is None:
                barred.add(key)
                failed = key
                ok = False
                break
            moves.append((sequence[i - 1].name, sequence[i].name, path))
        if not ok:
            continue
        transitions = tuple(
            Transition(
                a,
                b,
                tuple(tuple(float(v) for v in q) for q in path.waypoints_rad),
                path.planned,
                path.planning_s,
            )
            for a, b, path in moves
        )
        home_rad = None
        if home is not None:
            home_rad = tuple(float(v) for v in home.lasts[choice[0]])
        branches = [0] * len(stops)
        offset = 1 if home is not None else 0
        for position, k in enumerate(order):
            branches[k] = choice[position + offset]
        total = sum(p.planning_s for p in planned.values() if p is not None)
        plan = CyclePlan(tuple(stops[k].name for k in order), home_rad, transitions, total)
        return plan, branches, None
    if failed is None:  # (a sequence of one stop has no moves: never here)
        failed = (0, 0, 1, 0)
    start, end = sequence[failed[0]].name, sequence[failed[2]].name
    reason = Reason(
        ReasonCode.NO_TRANSITION,
        f"no collision-free transition from {start!r} to {end!r} was found (straight, then "
        f"{checker.options.attempts} planner runs of {checker.options.time_limit_s:g} s, "
        "for each branch tried)",
        trajectory=end if end != HOME else start,
    )
    return None, [0] * len(stops), reason


def home_stop(candidates: Sequence[Array]) -> Stop:
    """The home as a stop: its candidate joint values, where the cycle starts and ends."""
    values = tuple(np.asarray(q, dtype=np.float64) for q in candidates)
    return Stop(HOME, values, values)
