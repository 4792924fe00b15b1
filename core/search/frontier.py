"""The search's open list: one set of open nodes, ordered three ways.

By f (the admissible bound: the lowest open f is the lower bound, A* and focal choices
come from it), by IK error (greedy dives), and by the method's weighted key. Nodes are
referred to by index; closed ones are dropped lazily when they reach a heap's top.
Ties break by insertion order, so the search is deterministic.
"""

from __future__ import annotations

import heapq
import itertools
import math

from core.search.costs import COST_TOLERANCE


class Frontier:
    """Open nodes; ``focal_ready`` False keeps new nodes out of the focal queue (during the
    greedy phase) until `start_focal`."""

    def __init__(self) -> None:
        self._counter = itertools.count()
        self._closed: set[int] = set()
        self._score: dict[int, float] = {}
        self._by_f: list[tuple[float, int, int]] = []
        self._by_score: list[tuple[float, float, int, int]] = []
        self._by_key: list[tuple[float, int, int]] = []
        self._pending: list[tuple[float, int, int]] = []
        self._focal: list[tuple[float, float, int, int]] = []
        self.focal_ready = False

    def push(self, index: int, f: float, score: float, key: float | None = None) -> None:
        """Open node ``index`` with bound ``f``, IK error ``score`` and optional key."""
        tie = next(self._counter)
        self._score[index] = score
        heapq.heappush(self._by_f, (f, tie, index))
        heapq.heappush(self._by_score, (score, f, tie, index))
        if key is not None:
            heapq.heappush(self._by_key, (key, tie, index))
        if self.focal_ready:
            heapq.heappush(self._pending, (f, tie, index))

    def close(self, index: int) -> None:
        self._closed.add(index)

    def lowest_f(self) -> float:
        """The least f of an open node (inf when none is open)."""
        while self._by_f and self._by_f[0][2] in self._closed:
            heapq.heappop(self._by_f)
        return self._by_f[0][0] if self._by_f else math.inf

    def least_error(self) -> int | None:
        """The open node of least IK error."""
        while self._by_score:
            _, _, _, index = heapq.heappop(self._by_score)
            if index not in self._closed:
                return index
        return None

    def least_key(self) -> int | None:
        """The open node of least weighted key."""
        while self._by_key:
            _, _, index = heapq.heappop(self._by_key)
            if index not in self._closed:
                return index
        return None

    def start_focal(self) -> None:
        """Let every open node into the focal queue (the end of the greedy phase)."""
        self.focal_ready = True
        for f, tie, index in self._by_f:
            if index not in self._closed:
                heapq.heappush(self._pending, (f, tie, index))

    def focal_choice(self, epsilon: float) -> int | None:
        """Among open nodes with f ≤ (1 + ε)·f_min, the one of least IK error."""
        f_min = self.lowest_f()
        if not math.isfinite(f_min):
            return None
        bound = f_min * (1.0 + epsilon) + COST_TOLERANCE
        while self._pending and self._pending[0][0] <= bound:
            f, tie, index = heapq.heappop(self._pending)
            if index not in self._closed:
                heapq.heappush(self._focal, (self._score[index], f, tie, index))
        while self._focal:
            _, f, tie, index = heapq.heappop(self._focal)
            if index in self._closed:
                continue
            if f > bound:  # the bound fell since it was moved here
                heapq.heappush(self._pending, (f, tie, index))
                continue
            return index
        return None
