"""The search's scoring policy on the batched IK: which frames a partial design is scored
on, from which starts, what counts as reached, and the score that orders the search.

`score_arrays` scores stacked chains of one joint count (the children of several
nodes) with `core.batch_ik.BatchIk`: every ``frame_stride``-th frame, first frames from
q = 0 and the chain's parent's solution (`warm_starts`), a chain that misses a
trajectory's first frame not tracked along it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from core.batch_ik import Array, BatchIk
from core.ik import IkOptions
from core.targets import Targets


@dataclass(frozen=True, slots=True)
class QuickScore:
    """A chain's score on the sampled frames: mean weighted error (m, with rad weighed
    by the orientation weight), and how many sampled frames are within tolerance."""

    ik_error: float
    frames_reached: int
    frames_evaluated: int
    first_q_rad: tuple[Array, ...] = field(default=(), compare=False)  # rad, per trajectory

    @property
    def all_reached(self) -> bool:
        return self.frames_reached == self.frames_evaluated


def warm_starts(parents_q: Sequence[tuple[Array, ...]], n: int) -> Array:
    """``warm_q`` for `score_arrays` (trajectories, B, n): each chain's parent solutions at
    the first frames (one array per trajectory), the chain's new joints at zero."""
    trajectories = len(parents_q[0]) if parents_q else 0
    warm = np.zeros((trajectories, len(parents_q), n))
    for i, first in enumerate(parents_q):
        for t, q in enumerate(first):
            warm[t, i, : len(q)] = q
    return warm


@dataclass(frozen=True, slots=True)
class ScoreSettings:
    """What scoring needs besides the chains: targets, IK settings, tolerances, starts."""

    trajectories: tuple[Targets, ...]
    options: IkOptions
    tolerance: tuple[float, float, str | None]
    seeds: int = 2
    seed: int = 0
    frame_stride: int = 4


def score_arrays(
    fixed: Array,
    lower: Array,
    upper: Array,
    settings: ScoreSettings,
    warm_q: Array | None = None,
) -> list[QuickScore]:
    """Quick scores of stacked chains; each chain's score is independent of the others.

    ``warm_q`` (trajectories, B, n), rad: one more start for each chain's first frames,
    such as its parent's solution with the new joints at zero. A chain is tracked along
    a trajectory only when it reaches the first frame; otherwise that trajectory scores
    its first-frame error on each sampled frame (it cannot reach them all, so it is
    never goal-checked; most partial designs are such chains, and tracking them was
    half the work).
    """
    options = settings.options
    n = fixed.shape[1] - 1
    solver = BatchIk(fixed, lower, upper, options, *settings.tolerance)
    w = options.orientation_weight_m_per_rad
    count = len(fixed)
    error_sum = np.zeros(count)
    reached = np.zeros(count, dtype=np.int64)
    evaluated = 0
    rng = np.random.default_rng(settings.seed)
    starts = [np.zeros(n)] + [rng.uniform(-math.pi, math.pi, n) for _ in range(settings.seeds - 1)]
    first_q: list[Array] = []
    for t, targets in enumerate(settings.trajectories):
        frames = list(range(0, len(targets), settings.frame_stride))
        if frames[-1] != len(targets) - 1:
            frames.append(len(targets) - 1)
        evaluated += len(frames)
        first = targets.tool_in_world[frames[0]]
        tries = len(starts) + (warm_q is not None)
        rows = np.tile(np.arange(count), tries)
        q0 = np.repeat(np.array(starts).reshape(len(starts), n), count, axis=0)
        if warm_q is not None:
            q0 = np.concatenate([warm_q[t], q0])
        q0 = np.clip(q0, lower[rows], upper[rows])
        sol = solver.solve(
            rows, np.broadcast_to(first, (len(rows), 4, 4)), q0, options.first_frame_iterations
        )
        ok = (sol.position_error_m <= solver.tol_p) & (sol.orientation_error_rad <= solver.tol_o)
        rank = sol.position_error_m + w * sol.orientation_error_rad - ok * 1e6
        pick = np.argmin(rank.reshape(tries, count), axis=0) * count + np.arange(count)
        q = sol.q_rad[pick]
        first_q.append(q)
        p_err, o_err = sol.position_error_m[pick], sol.orientation_error_rad[pick]
        error_sum += p_err + w * o_err
        hit = (p_err <= solver.tol_p) & (o_err <= solver.tol_o)
        reached += hit
        # a chain that misses the first frame cannot reach them all: it is not tracked,
        # and scores its first-frame error on every frame
        rows = np.flatnonzero(hit)
        missed = ~hit
        error_sum[missed] += (len(frames) - 1) * (p_err[missed] + w * o_err[missed])
        q = q[rows]
        for position in range(1, len(frames)):
            if not len(rows):
                break
            target = np.broadcast_to(targets.tool_in_world[frames[position]], (len(rows), 4, 4))
            sol = solver.solve(rows, target, q, options.max_iterations)
            q = sol.q_rad
            error_sum[rows] += sol.position_error_m + w * sol.orientation_error_rad
            reached[rows] += (sol.position_error_m <= solver.tol_p) & (
                sol.orientation_error_rad <= solver.tol_o
            )
    return [
        QuickScore(
            float(error_sum[i] / evaluated),
            int(reached[i]),
            evaluated,
            tuple(solutions[i] for solutions in first_q),
        )
        for i in range(count)
    ]
