"""The search's scoring policy on the batched IK: which frames a partial design is scored
on, from which starts, what counts as reached, and the score that orders the search.

`score_arrays` scores stacked chains of one joint count (the children of several
nodes) with `core.kinematics.batch_ik.BatchIk`: every ``frame_stride``-th frame, first frames from
q = 0 and the chain's parent's solution (`warm_starts`), a chain that misses a
trajectory's first frame not tracked along it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.stats import qmc

from core.budget import Budget, check
from core.errors import FieldProblem, InvalidOptions
from core.kinematics.batch_ik import Array, BatchIk, ChainArrays, fix_slides
from core.kinematics.ik import IkOptions, orientation_weight
from core.kinematics.reach import (
    Flags,
    may_reach_few_joints,
    members_may_reach_few_joints,
    within_reach,
)
from core.model.targets import Targets, between, sampled_frames
from core.model.transforms import wrap_rad


@dataclass(frozen=True, slots=True)
class QuickScore:
    """A chain's score on the sampled frames: mean weighted error (m, with rad weighed
    by the orientation weight), and how many sampled frames are within tolerance."""

    ik_error: float
    frames_reached: int
    frames_evaluated: int
    first_q_rad: tuple[Array, ...] = field(default=(), compare=False)  # rad, per trajectory
    first_frames_reached: bool = False  # every trajectory's first frame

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
    max_frames: int | None = None  # per trajectory, on long paths (`sampled_frames`)
    base_xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # how far (m) the base may move either way along each world axis: position error up
    # to that much costs nothing (`core.kinematics.batch_ik.BatchIk`)
    base_slack_m: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def frames(self, targets: Targets) -> list[int]:
        """The frames of a trajectory this scoring samples."""
        return sampled_frames(
            targets, self.frame_stride, self.max_frames, np.array(self.base_xyz_m)
        )


def score_arrays(
    chains: ChainArrays,
    settings: ScoreSettings,
    warm_q: Array | None = None,
    budget: Budget | None = None,
) -> list[QuickScore]:
    """Quick scores of stacked chains; each chain's score is independent of the others.
    ``budget`` is checked at every frame (`core.budget`).

    ``warm_q`` (trajectories, B, n), rad: one more start for each chain's first frames,
    such as its parent's solution with the new joints at zero. A chain is tracked along
    a trajectory only when it reaches the first frame; otherwise that trajectory scores
    its first-frame error on each sampled frame (it cannot reach them all, so it is
    never goal-checked; most partial designs are such chains, and tracking them was
    half the work).
    """
    options = settings.options
    fixed, lower, upper = chains.fixed, chains.lower_rad, chains.upper_rad
    n = fixed.shape[1] - 1
    solver = BatchIk(chains, options, *settings.tolerance, settings.base_slack_m)
    w = orientation_weight(options, settings.tolerance[1])
    count = len(fixed)
    error_sum = np.zeros(count)
    reached = np.zeros(count, dtype=np.int64)
    evaluated = 0
    rng = np.random.default_rng(settings.seed)
    starts = [np.zeros(n)] + [rng.uniform(-math.pi, math.pi, n) for _ in range(settings.seeds - 1)]
    first_q: list[Array] = []
    first_hit = np.ones(count, dtype=bool)
    for t, targets in enumerate(settings.trajectories):
        frames = settings.frames(targets)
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
        first_hit &= hit
        # a chain that misses the first frame cannot reach them all: it is not tracked,
        # and scores its first-frame error on every frame
        rows = np.flatnonzero(hit)
        missed = ~hit
        error_sum[missed] += (len(frames) - 1) * (p_err[missed] + w * o_err[missed])
        q = q[rows]
        for position in range(1, len(frames)):
            if not len(rows):
                break
            check(budget)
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
            bool(first_hit[i]),
        )
        for i in range(count)
    ]


@dataclass(frozen=True, slots=True)
class ThoroughSettings:
    """The thorough score of a design close to a goal whose quick score missed a frame.

    Each trajectory's first frame is solved from ``starts`` starts (spread evenly within
    the joint limits, seeded from the scorer's seed, and q = 0; a chain the first
    ``screen_starts`` of them do not bring there gets no more); up to ``branches`` distinct
    solutions (``distinct_rad`` apart, angles wrapped) are each followed along the sampled
    frames. Where a branch misses a sampled frame, or steps more than
    ``max_joint_step_rad`` a frame to reach it, the stretch from the last sampled frame
    is tracked again frame by frame, each frame through ``substeps`` interpolated poses,
    and a frame lost so through twice as many (recovery; finer steps everywhere hold
    some branches and lose others); a branch still missing a frame, or stepping more than
    ``max_joint_step_rad`` between two of them, is dropped. The search scores up to
    ``batch`` such designs together, cheapest first, when the cheapest is due (its cost
    is the lowest bound still open).

    With link lengths relaxed (`SearchOptions.relax_lengths`), a relaxed chain (a tree
    node standing for a link family's lengths) is screened from
    ``relaxed_screen_starts`` starts, and each of its designs from
    ``member_screen_starts``: the slides make the space wider than a few starts cover,
    and a design is only tried once its relaxed node passed.
    """

    starts: int = 64
    screen_starts: int = 12
    branches: int = 32
    distinct_rad: float = 0.2
    max_joint_step_rad: float = 0.5
    substeps: int = 2
    batch: int = 512
    relaxed_screen_starts: int = 64
    member_screen_starts: int = 24

    def __post_init__(self) -> None:
        least = {
            "screen_starts": 1,
            "branches": 1,
            "substeps": 1,
            "batch": 1,
            "relaxed_screen_starts": 1,
            "member_screen_starts": 1,
        }
        problems = [
            FieldProblem(f"options.thorough.{name}", f"must be >= {low}")
            for name, low in least.items()
            if getattr(self, name) < low
        ]
        if self.starts < self.screen_starts:
            problems.append(FieldProblem("options.thorough.starts", "must be >= screen_starts"))
        if problems:
            raise InvalidOptions(problems)


def relaxed_screen(thorough: ThoroughSettings) -> ThoroughSettings:
    """The thorough score of a relaxed chain (see `ThoroughSettings`)."""
    return dataclasses.replace(
        thorough, screen_starts=min(thorough.starts, thorough.relaxed_screen_starts)
    )


def member_screen(thorough: ThoroughSettings) -> ThoroughSettings:
    """The thorough score of a design in a search with link lengths relaxed."""
    return dataclasses.replace(
        thorough, screen_starts=min(thorough.starts, thorough.member_screen_starts)
    )


@dataclass(frozen=True, slots=True)
class ThoroughScore:
    """A chain's thorough score: whether, on every trajectory, some branch reaches every
    sampled frame, and the first-frame solutions (rad) of those branches, per trajectory
    (starts for the goal evaluation). ``first_frame_missed``: on a trajectory it was
    tried on, no start reached the first frame, or a sampled frame is out of the chain's
    reach (`core.kinematics.reach`: no joint values reach it; for a chain whose links
    slide, no member of their families does either). A chain that failed one trajectory
    is not tried on the next."""

    all_reached: bool
    first_q_rad: tuple[tuple[Array, ...], ...]
    first_frame_missed: bool = False


def member_starts(
    branches: Sequence[Sequence[Array]], quick_first_q: Sequence[Array]
) -> tuple[Array, ...]:
    """Per trajectory, the first-frame solution a relaxed chain's members start from:
    its thorough score's first passing branch (``branches``, per trajectory), else its
    quick score's solution."""
    return tuple(
        mine[0] if mine else quick
        for mine, quick in zip(branches or [()] * len(quick_first_q), quick_first_q, strict=True)
    )


def _distinct_branches(
    rows: NDArray[np.intp], q: Array, ok: NDArray[np.bool_], count: int, thorough: ThoroughSettings
) -> tuple[NDArray[np.intp], Array]:
    """The chains and first-frame solutions of the distinct reached solutions, in the
    order of the starts, at most ``thorough.branches`` per chain."""
    kept: list[list[Array]] = [[] for _ in range(count)]
    out_rows: list[int] = []
    out_q: list[Array] = []
    for k in np.flatnonzero(ok):
        chain = int(rows[k])
        mine = kept[chain]
        if len(mine) >= thorough.branches:
            continue
        wrapped = wrap_rad(q[k])
        if any(
            float(np.abs(wrap_rad(wrapped - other)).max()) < thorough.distinct_rad for other in mine
        ):
            continue
        mine.append(wrapped)
        out_rows.append(chain)
        out_q.append(q[k])
    return np.array(out_rows, dtype=np.intp), np.array(out_q).reshape(len(out_q), q.shape[1])


def thorough_arrays(
    stacked: ChainArrays,
    settings: ScoreSettings,
    thorough: ThoroughSettings,
    warm_q: Array | None = None,
    budget: Budget | None = None,
    in_reach: bool = False,
) -> list[ThoroughScore]:
    """Thorough scores of stacked chains (see `ThoroughSettings`); ``warm_q`` and
    ``budget`` as in `score_arrays`, the warm start tried after the screen. Each chain's
    result is independent of the others (the starts are the same for every chain,
    scaled to its limits). ``in_reach``: the chains have passed the reach bounds
    (`beyond_reach`), which are not tried again."""
    options = settings.options
    fixed, lower, upper = stacked.fixed, stacked.lower_rad, stacked.upper_rad
    n = fixed.shape[1] - 1
    count = len(fixed)
    solver = BatchIk(stacked, options, *settings.tolerance, settings.base_slack_m)
    # the same starts for every chain (scaled to its limits), so that a chain's result
    # does not depend on the batch it is scored in
    unit = _spread_starts(n, thorough.starts - 1, settings.seed)
    low = np.where(np.isfinite(lower), lower, -math.pi)
    high = np.where(np.isfinite(upper), upper, math.pi)
    passing: list[list[list[Array]]] = [[[] for _ in settings.trajectories] for _ in range(count)]
    limit = thorough.max_joint_step_rad
    spread = [np.clip(low + u * (high - low), lower, upper) for u in unit]
    chains = np.arange(count)  # those that passed every trajectory so far
    missed = np.zeros(count, dtype=bool)
    for t, targets in enumerate(settings.trajectories):
        check(budget)
        frames = settings.frames(targets)
        # chains that provably cannot reach a sampled frame are not solved at all
        hopeless = (
            np.zeros(len(chains), dtype=np.bool_)
            if in_reach
            else out_of_reach(stacked.rows(chains), settings, targets)
        )
        first = targets.tool_in_world[frames[0]]
        missed[chains[hopeless]] = True
        chains = chains[~hopeless]
        # the screen: the first ``screen_starts`` spread starts (q = 0 and the warm start
        # were the quick score's); a chain none of them brings to the first frame gets
        # no more (most designs due are too short or too stiff for the task)
        screen = spread[: thorough.screen_starts]
        rows, q_first, ok = _solve_first(solver, first, screen, chains, options)
        more = np.unique(rows[ok])
        rest = [np.zeros((count, n)), *spread[thorough.screen_starts :]]
        if warm_q is not None:
            rest.insert(0, np.clip(warm_q[t], lower, upper))
        if len(more):
            rows2, q2, ok2 = _solve_first(solver, first, rest, more, options)
            rows = np.concatenate([rows, rows2])
            q_first = np.concatenate([q_first, q2])
            ok = np.concatenate([ok, ok2])
        missed[np.setdiff1d(chains, rows[ok])] = True
        branch_rows, q = _distinct_branches(rows, q_first, ok, count, thorough)
        first_q = q.copy()
        alive = np.ones(len(branch_rows), dtype=bool)
        for position in range(1, len(frames)):
            idx = np.flatnonzero(alive)
            if not len(idx):
                break
            check(budget)
            before, index = frames[position - 1], frames[position]
            target = np.broadcast_to(targets.tool_in_world[index], (len(idx), 4, 4))
            sol = solver.solve(branch_rows[idx], target, q[idx], options.max_iterations)
            good = (sol.position_error_m <= solver.tol_p) & (
                sol.orientation_error_rad <= solver.tol_o
            )
            if n:
                good &= np.abs(sol.q_rad - q[idx]).max(axis=1) <= limit * (index - before)
            q[idx[good]] = sol.q_rad[good]
            lost = idx[~good]
            if len(lost):
                recovered, q_lost = _track(
                    solver, branch_rows[lost], q[lost], targets, before, index, thorough, options
                )
                q[lost] = q_lost
                alive[lost[~recovered]] = False
        for b in np.flatnonzero(alive):
            passing[int(branch_rows[b])][t].append(first_q[b])
        chains = np.array([i for i in chains if passing[i][t]], dtype=np.intp)
    return [
        ThoroughScore(all(len(p) for p in mine), tuple(tuple(p) for p in mine), bool(missed[i]))
        for i, mine in enumerate(passing)
    ]


def out_of_reach(chains: ChainArrays, settings: ScoreSettings, targets: Targets) -> Flags:
    """(B,): which stacked chains provably cannot reach a frame of ``targets`` that
    ``settings`` samples: by their reach at every sampled frame (`within_reach`), and
    by the joint search (`may_reach_few_joints`, on the others alone) at some of them
    in turn (`JOINT_SEARCH_FRAMES`)."""
    reach = ~_wrist_out(chains, settings, targets)
    near = np.flatnonzero(reach)
    slides = int(chains.sliding[near].sum(axis=1).max()) if len(near) else 0
    frames = settings.frames(targets)
    for index in _searched_frames(frames, JOINT_SEARCH_FRAMES[min(slides, 2)]):
        frame = targets.tool_in_world[index]
        ok = may_reach_few_joints(chains.rows(near), frame, *_within(settings))
        reach[near[~ok]] = False
        near = near[ok]
    return ~reach


def _wrist_out(chains: ChainArrays, settings: ScoreSettings, targets: Targets) -> Flags:
    """(B,): which stacked chains some sampled frame of ``targets`` is beyond the reach
    of (`within_reach`)."""
    frames = targets.tool_in_world[settings.frames(targets)]
    return ~np.asarray(within_reach(chains, frames, *_within(settings)).all(axis=1))


def _within(
    settings: ScoreSettings,
) -> tuple[tuple[float, float, str | None], tuple[float, float, float]]:
    """The tolerance and base slack the reach bounds are held to."""
    return settings.tolerance, settings.base_slack_m


# the sampled frames the joint search is put to, by a chain's slides (0, 1, 2 or more):
# on the kit-5dof proof on the 12-extension catalog, three frames leave 1,405 of the
# 7,121 members the first leaves for IK; a chain with two slides searches at 235 µs a
# frame, more than IK would save it
JOINT_SEARCH_FRAMES = (3, 3, 1)


def _searched_frames(frames: Sequence[int], most: int) -> list[int]:
    """Up to ``most`` of the sampled ``frames``, spread: the first, then the one halfway,
    then those a quarter and three quarters of the way, and so on."""
    picked = [frames[0]]
    parts = 2
    while len(picked) < min(most, len(frames)):
        for k in range(1, parts, 2):
            picked.append(frames[k * (len(frames) - 1) // parts])
        parts *= 2
    return list(dict.fromkeys(picked))[:most]


def beyond_reach(chains: ChainArrays, settings: ScoreSettings) -> Flags:
    """(B,): which stacked chains provably cannot reach some trajectory's sampled
    frames (`out_of_reach`). Their thorough scores would fail: their IK is saved."""
    hopeless = np.zeros(len(chains.fixed), dtype=np.bool_)
    for targets in settings.trajectories:
        left = np.flatnonzero(~hopeless)
        hopeless[left] = out_of_reach(chains.rows(left), settings, targets)
    return hopeless


def members_beyond_reach(
    relaxed: ChainArrays, lengths_m: Array, settings: ScoreSettings
) -> tuple[Flags, ChainArrays]:
    """`beyond_reach` of the members of one chain with slides (``relaxed``), each its
    slides fixed at a row of ``lengths_m`` (P, s); and the chains of those not flagged
    (`fix_slides`). The joint search comes first, made once for all the members
    (`members_may_reach_few_joints`) from their lengths alone: it turns most away, and
    only the others' chains are made and put to their reach at every sampled frame.
    The same flags as `beyond_reach` of the members' chains."""
    hopeless = np.zeros(len(lengths_m), dtype=np.bool_)
    for targets in settings.trajectories:
        frames = settings.frames(targets)
        for index in _searched_frames(frames, JOINT_SEARCH_FRAMES[0]):
            near = np.flatnonzero(~hopeless)
            frame = targets.tool_in_world[index]
            ok = members_may_reach_few_joints(relaxed, lengths_m[near], frame, *_within(settings))
            hopeless[near[~ok]] = True
    near = np.flatnonzero(~hopeless)
    chains = fix_slides(relaxed, lengths_m[near])
    out = np.zeros(len(near), dtype=np.bool_)
    for targets in settings.trajectories:
        out |= _wrist_out(chains, settings, targets)
    hopeless[near[out]] = True
    return hopeless, chains.rows(np.flatnonzero(~out))


def _spread_starts(n: int, count: int, seed: int) -> Array:
    """``count`` points of the unit cube [0, 1)^n, spread evenly (a scrambled Halton
    sequence: any first k of them cover the joint space better than k uniform draws)."""
    if n == 0:
        return np.zeros((count, 0))
    return np.asarray(qmc.Halton(d=n, seed=np.random.default_rng([seed, 1, n])).random(count))


def _solve_first(
    solver: BatchIk, pose: Array, starts: list[Array], chains: NDArray[np.intp], options: IkOptions
) -> tuple[NDArray[np.intp], Array, NDArray[np.bool_]]:
    """The first frame (``pose``) solved for ``chains`` from each of ``starts`` (each
    (count, n)): rows (chain indices), solutions, reached; in the order of the starts."""
    rows = np.tile(chains, len(starts))
    q0 = np.concatenate([start[chains] for start in starts])
    sol = solver.solve(
        rows, np.broadcast_to(pose, (len(rows), 4, 4)), q0, options.first_frame_iterations
    )
    ok = (sol.position_error_m <= solver.tol_p) & (sol.orientation_error_rad <= solver.tol_o)
    return rows, sol.q_rad, ok


def _track(
    solver: BatchIk,
    rows: NDArray[np.intp],
    q: Array,
    targets: Targets,
    before: int,
    index: int,
    thorough: ThoroughSettings,
    options: IkOptions,
) -> tuple[NDArray[np.bool_], Array]:
    """Recovery: branches at ``q`` (frame ``before``) tracked frame by frame to frame
    ``index``, each frame through ``thorough.substeps`` interpolated poses; a branch that
    loses a frame (or steps too far to it) so tries that frame again through twice as
    many, and is dropped if it loses it still. Which kept every frame and step, and
    where they got (a dropped branch's joint values are those it had when dropped)."""
    ok = np.ones(len(rows), dtype=bool)
    q = q.copy()
    for frame in range(before + 1, index + 1):
        live = np.flatnonzero(ok)
        if not len(live):
            break
        pair = (targets.tool_in_world[frame - 1], targets.tool_in_world[frame])
        held, reached = _to_frame(solver, rows[live], q[live], pair, thorough, options, 1)
        lost = ~held
        if lost.any():
            again, q_again = _to_frame(
                solver, rows[live[lost]], q[live[lost]], pair, thorough, options, 2
            )
            reached[lost] = q_again
            held[lost] = again
        q[live] = reached
        ok[live] = held
    return ok, q


def _to_frame(
    solver: BatchIk,
    rows: NDArray[np.intp],
    q: Array,
    pair: tuple[Array, Array],
    thorough: ThoroughSettings,
    options: IkOptions,
    finer: int,
) -> tuple[NDArray[np.bool_], Array]:
    """Branches at ``q`` moved from one frame's pose to the next's (``pair``) through
    ``finer`` · ``thorough.substeps`` interpolated poses: which reach it within the
    tolerances and the joint step, and their joint values there."""
    substeps = finer * thorough.substeps
    start = q
    for k in range(1, substeps + 1):
        pose = between(pair[0], pair[1], k / substeps)
        sol = solver.solve(
            rows, np.broadcast_to(pose, (len(rows), 4, 4)), q, options.max_iterations
        )
        q = sol.q_rad
    ok = (sol.position_error_m <= solver.tol_p) & (sol.orientation_error_rad <= solver.tol_o)
    if q.shape[1]:
        ok &= np.abs(q - start).max(axis=1) <= thorough.max_joint_step_rad
    return ok, q
