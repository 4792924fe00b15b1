"""Scoring a batch of chains on several cores: a process pool fed stacked arrays.

Each chain's score is independent of the rest of its batch, so splitting a batch gives
exactly the scores one process would. The pool starts on first use and lives as long
as its owner; the owning process scores one share itself.
"""

from __future__ import annotations

import multiprocessing as mp
from multiprocessing.pool import Pool

import numpy as np

from core.budget import Budget
from core.kinematics.batch_ik import Array, ChainArrays
from core.search.scoring import QuickScore, ScoreSettings, score_arrays

_SETTINGS: ScoreSettings | None = None


def _init(settings: ScoreSettings) -> None:
    global _SETTINGS
    _SETTINGS = settings


def _score(args: tuple[ChainArrays, Array | None]) -> list[QuickScore]:
    assert _SETTINGS is not None
    chains, warm = args
    return score_arrays(chains, _SETTINGS, warm)


class ParallelScorer:
    """Scores stacked chains with ``processes`` cores (the caller's included)."""

    MIN_SPLIT = 16  # smaller batches are not worth the round trip

    def __init__(self, settings: ScoreSettings, processes: int) -> None:
        self.settings = settings
        self.processes = processes
        self._pool: Pool | None = None

    def score(
        self, chains: ChainArrays, warm_q: Array | None = None, budget: Budget | None = None
    ) -> list[QuickScore]:
        """Quick scores of stacked chains (`score_arrays`), split over the cores; this
        process's share checks ``budget``."""
        if self.processes <= 1 or len(chains.fixed) < self.MIN_SPLIT:
            return score_arrays(chains, self.settings, warm_q, budget)
        if self._pool is None:
            self._pool = mp.get_context("spawn").Pool(
                self.processes - 1, initializer=_init, initargs=(self.settings,)
            )
        parts = np.array_split(np.arange(len(chains.fixed)), self.processes)
        warm = [None if warm_q is None else warm_q[:, p] for p in parts]
        jobs = [(chains.rows(p), w) for p, w in zip(parts, warm, strict=True)]
        pending = self._pool.map_async(_score, jobs[1:])
        mine = score_arrays(jobs[0][0], self.settings, warm[0], budget)
        return mine + [s for chunk in pending.get() for s in chunk]

    def close(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None
