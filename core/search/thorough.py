"""The thorough-score queue: a completion whose quick score missed a frame waits here,
cheapest first, until no open node's bound is below its cost; then it is scored
thoroughly (many starts, every branch, recovery: `ThoroughSettings`) with the others
due, and those that reach every frame go on to their goal check."""

from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass

from core.budget import Budget
from core.kinematics.batch_ik import Array, ChainArrays, stack_chains
from core.model.design import Design
from core.search.costs import COST_TOLERANCE
from core.search.scoring import (
    ScoreSettings,
    ThoroughSettings,
    member_screen,
    relaxed_screen,
    thorough_arrays,
    warm_starts,
)

Branches = tuple[tuple[Array, ...], ...]  # per trajectory, first-frame solutions (rad)


@dataclass(frozen=True, slots=True)
class Due:
    """A completion to score thoroughly when its cost is the lowest open bound: the
    design without its end effector, and its quick score's first-frame solutions.
    ``relaxed``: its link families slide (its cost is then its cheapest members')."""

    design: Design
    cost: float  # of the completion, objective units
    first_q_rad: tuple[Array, ...]
    tool: ChainArrays  # the chain with the end effector, as the batched IK takes it
    relaxed: bool = False
    in_reach: bool = False  # the reach bounds have passed it (it needs them no more)


class DueQueue:
    """The completions due for a thorough score, by cost (ties in the order queued)."""

    def __init__(self) -> None:
        self._heap: list[tuple[float, int, Due]] = []
        self._ties = itertools.count()

    def __bool__(self) -> bool:
        return bool(self._heap)

    def lowest_cost(self) -> float:
        """The cheapest completion's cost (objective units); infinite when none is due."""
        return self._heap[0][0] if self._heap else math.inf

    def push(self, due: Due) -> None:
        heapq.heappush(self._heap, (due.cost, next(self._ties), due))

    def clear(self) -> None:
        self._heap.clear()

    def take(self, below: float, best: float, most: int) -> list[Due]:
        """Up to ``most`` completions costing less than ``below``, cheapest first; those
        no cheaper than ``best`` (the incumbent's cost) are dropped on the way."""
        batch: list[Due] = []
        while self._heap and self._heap[0][0] < below and len(batch) < most:
            cost, _, due = heapq.heappop(self._heap)
            if cost < best - COST_TOLERANCE:
                batch.append(due)
        return batch


def score_thorough(
    batch: list[Due],
    quick: ScoreSettings,
    thorough: ThoroughSettings,
    families: bool,
    budget: Budget,
) -> list[tuple[Due, Branches]]:
    """Thorough scores of ``batch``, stacked by joint count and relaxation: those that
    pass (a relaxed one: reached every first frame) with the first-frame solutions of
    their passing branches, cheapest first. ``families``: the tree has link families
    (a concrete design then screens from `ThoroughSettings.member_screen_starts`)."""
    groups: dict[tuple[int, bool, bool], list[Due]] = {}
    for due in batch:
        groups.setdefault((len(due.tool.lower_rad), due.relaxed, due.in_reach), []).append(due)
    passed: list[tuple[Due, Branches]] = []
    for (_, relaxed, in_reach), group in groups.items():
        chains = stack_chains([d.tool for d in group])
        warm = warm_starts([d.first_q_rad for d in group], chains.lower_rad.shape[1])
        if relaxed:
            settings = relaxed_screen(thorough)
        else:
            settings = member_screen(thorough) if families else thorough
        scored = thorough_arrays(chains, quick, settings, warm, budget, in_reach)
        for due, result in zip(group, scored, strict=True):
            if result.all_reached or (due.relaxed and not result.first_frame_missed):
                passed.append((due, result.first_q_rad))
    return sorted(passed, key=lambda p: p[0].cost)
