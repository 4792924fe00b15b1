"""One deadline and one stop flag for work that may run long.

A `Budget` is handed down through the search, the evaluator, the timing and the
simulated run; every loop that can run long calls `Budget.check` once a step. The
check is cheap (a clock read), and at most every ``poll_interval_s`` it also calls the
owner's ``poll`` (which reports progress and says whether to stop). When the deadline
has passed or ``poll`` said stop, `check` raises `OutOfBudget`, which the owner of the
budget catches by name: the work is abandoned where it stood, and nothing it was
building is kept.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from enum import StrEnum

from core.errors import ArmsynthError


class StopCause(StrEnum):
    """Why a budget ran out."""

    TIME_LIMIT = "time_limit"  # the deadline passed
    STOPPED = "stopped"  # the owner's poll asked to stop (a cancel, a worker stopping)


class OutOfBudget(ArmsynthError):
    """The work's budget ran out (``cause``); raised by `Budget.check`."""

    def __init__(self, cause: StopCause) -> None:
        self.cause = cause
        super().__init__(f"out of budget: {cause}")


class Budget:
    """A deadline (``time.perf_counter`` seconds; inf: none) and a ``poll`` called at
    most every ``poll_interval_s`` (s) by `check`, True meaning stop.

    The deadline may be moved while the work runs (the search moves its own as it
    learns how long the final evaluation of its best design will take)."""

    def __init__(
        self,
        deadline_s: float = math.inf,
        poll: Callable[[], bool] | None = None,
        poll_interval_s: float = 0.05,
    ) -> None:
        self.deadline_s = deadline_s
        self.poll = poll
        self.poll_interval_s = poll_interval_s
        self._last_poll = -math.inf
        self.stopped = False

    @classmethod
    def after(
        cls,
        seconds: float,
        poll: Callable[[], bool] | None = None,
        poll_interval_s: float = 0.05,
    ) -> Budget:
        """A budget whose deadline is ``seconds`` from now."""
        return cls(time.perf_counter() + seconds, poll, poll_interval_s)

    def remaining_s(self) -> float:
        return self.deadline_s - time.perf_counter()

    def check(self) -> None:
        """Raise `OutOfBudget` when the deadline has passed or a stop was asked."""
        now = time.perf_counter()
        if self.stopped:
            raise OutOfBudget(StopCause.STOPPED)
        if self.poll is not None and now - self._last_poll >= self.poll_interval_s:
            self._last_poll = now
            if self.poll():
                self.stopped = True
                raise OutOfBudget(StopCause.STOPPED)
        if now >= self.deadline_s:
            raise OutOfBudget(StopCause.TIME_LIMIT)

    def exhausted(self) -> bool:
        """Whether `check` would raise now (for code that cannot raise through, such as a
        planner's termination callback; a stop asked is remembered for the next check)."""
        try:
            self.check()
        except OutOfBudget:
            return True
        return False


def check(budget: Budget | None) -> None:
    """`Budget.check` for an optional budget."""
    if budget is not None:
        budget.check()
