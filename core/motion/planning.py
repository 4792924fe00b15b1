"""Transitions: collision-free joint paths between two joint values, planned with OMPL.

The straight joint path is tried first (the shortest there is); when it is not clear,
OMPL's RRT-Connect plans in joint space (the joints' limits as the space's bounds; a
joint without limits gets a turn either way of its two ends) and the path is simplified
(shortcuts, smoothing). Validity is the evaluator's collision model: the same coal
geometry, the same pairs and the task's clearance margin (`in_contact`), and the
joints' limits. A path is accepted only after a dense check of its own
(`PathChecker.dense`): at most ``max_joint_step_rad`` of any joint's motion and
``max_tcp_step_m`` of tool-point travel between two checked joint values, whatever
resolution OMPL checked it at (``planner_step_rad`` along each of its motions). When
the dense check finds a contact OMPL's resolution missed, the planner runs again at half
that resolution, up to ``attempts`` runs.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from core.budget import Budget, check
from core.kinematics.arm import ArmModel, in_contact, tcp_pose

Array = NDArray[np.float64]
LIMIT_SLACK_RAD = 1e-9

ou.setLogLevel(ou.LOG_NONE)


@dataclass(frozen=True, slots=True)
class PlanningOptions:
    """Settings of transition planning: ``time_limit_s`` for each planner run,
    ``simplify_s`` for its simplification, ``attempts`` runs per transition (each checked
    densely; after a run that found no path only when ``rerun_unfound``),
    ``cycle_limit_s`` for all the transitions of a cycle (and its choices made again),
    ``more_branches``: whether a cycle that fails with one branch of a trajectory of many
    frames is planned again with more (`core.evaluation.solve`),
    the dense check's steps and OMPL's step along a motion, ``planner_step_rad`` (see
    the module), and ``seed``, OMPL's random seed set before each run (so that a
    transition is planned the same way each time: OMPL's samplers draw their seeds from
    it)."""

    time_limit_s: float = 2.0
    simplify_s: float = 0.3
    attempts: int = 3
    rerun_unfound: bool = True
    cycle_limit_s: float = 20.0
    more_branches: bool = True
    seed: int = 1
    max_joint_step_rad: float = 0.05
    max_tcp_step_m: float = 0.01
    planner_step_rad: float = 0.05


@dataclass(frozen=True, slots=True)
class TransitionPath:
    """A clear joint path: its corners ``waypoints_rad`` (k, nq), the first the start
    and the last the end; ``planned``: False when the straight joint path was clear;
    ``planning_s``: the time it took."""

    waypoints_rad: Array
    planned: bool
    planning_s: float


class PathChecker:
    """Whether joint values, and joint paths checked densely, are clear of contact and
    within the joints' limits (the evaluator's model of ``arm``)."""

    def __init__(self, arm: ArmModel, options: PlanningOptions) -> None:
        self.arm = arm
        self.options = options
        self.checks = 0
        self.lower_rad = np.where(arm.limited, arm.lower_rad - LIMIT_SLACK_RAD, -np.inf)
        self.upper_rad = np.where(arm.limited, arm.upper_rad + LIMIT_SLACK_RAD, np.inf)

    def valid(self, q: Array) -> bool:
        self.checks += 1
        if ((q < self.lower_rad) | (q > self.upper_rad)).any():
            return False
        return not in_contact(self.arm, q)

    def dense(self, waypoints: Array) -> Array:
        """The path through ``waypoints`` subdivided (linearly in joint space) so that no
        joint moves more than ``max_joint_step_rad`` and the tool point no more than
        ``max_tcp_step_m`` between two consecutive joint values."""
        opt = self.options
        path = subdivide(waypoints, opt.max_joint_step_rad)
        for _ in range(6):  # the tool's chord shrinks with the joint step: a few rounds do
            tcp = np.array([tcp_pose(self.arm, q)[:3, 3] for q in path])
            steps = np.linalg.norm(np.diff(tcp, axis=0), axis=1)
            if not len(steps) or float(steps.max()) <= opt.max_tcp_step_m:
                break
            refined = [path[0]]
            for i, step in enumerate(steps.tolist()):
                n = max(1, math.ceil(step / opt.max_tcp_step_m * 1.05))
                a, b = path[i], path[i + 1]
                refined.extend(a + (b - a) * (k / n) for k in range(1, n + 1))
            path = np.array(refined)
        return path

    def first_contact(self, waypoints: Array, budget: Budget | None = None) -> int | None:
        """The index (in `dense`) of the first joint values not clear, or None."""
        for i, q in enumerate(self.dense(waypoints)):
            if i % 64 == 0:
                check(budget)
            if not self.valid(q):
                return i
        return None


def subdivide(waypoints: Array, max_joint_step_rad: float) -> Array:
    """The path through ``waypoints`` (k, nq) with points added, linearly in joint space,
    so that no joint moves more than ``max_joint_step_rad`` between two."""
    points = [waypoints[0]]
    for a, b in itertools.pairwise(waypoints):
        n = max(1, math.ceil(float(np.abs(b - a).max()) / max_joint_step_rad))
        points.extend(a + (b - a) * (k / n) for k in range(1, n + 1))
    return np.array(points)


def _bounds(arm: ArmModel, q_from: Array, q_to: Array) -> tuple[Array, Array]:
    low = np.where(arm.limited, arm.lower_rad, np.minimum(q_from, q_to) - math.pi)
    high = np.where(arm.limited, arm.upper_rad, np.maximum(q_from, q_to) + math.pi)
    return low, high


def _run_planner(
    checker: PathChecker,
    q_from: Array,
    q_to: Array,
    resolution_rad: float,
    options: PlanningOptions,
    budget: Budget | None,
    attempt: int,
) -> Array | None:
    """One RRT-Connect run and its simplification: the path's corners, or None."""
    nq = len(q_from)
    ou.RNG.setSeed(options.seed + attempt)
    low, high = _bounds(checker.arm, q_from, q_to)
    space = ob.RealVectorStateSpace(nq)
    bounds = ob.RealVectorBounds(nq)
    for k in range(nq):
        bounds.setLow(k, float(low[k]))
        bounds.setHigh(k, float(high[k]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)

    def valid(state: object) -> bool:
        return checker.valid(np.array([state[k] for k in range(nq)]))  # type: ignore[index]

    setup.setStateValidityChecker(valid)
    info = setup.getSpaceInformation()
    info.setStateValidityCheckingResolution(
        min(0.5, resolution_rad / max(space.getMaximumExtent(), 1e-9))
    )
    start, goal = space.allocState(), space.allocState()
    for k in range(nq):
        start[k] = float(q_from[k])
        goal[k] = float(q_to[k])
    setup.setStartAndGoalStates(start, goal)
    setup.setPlanner(og.RRTConnect(info))
    began = time.perf_counter()
    limit = options.time_limit_s
    if budget is not None:
        limit = min(limit, max(0.0, budget.remaining_s()))

    def stop() -> bool:
        if budget is not None and budget.exhausted():
            return True
        return time.perf_counter() - began > limit

    done = ob.plannerOrTerminationCondition(
        ob.PlannerTerminationCondition(stop),
        ob.exactSolnPlannerTerminationCondition(setup.getProblemDefinition()),
    )
    setup.solve(done)
    corners = None
    if setup.haveExactSolutionPath():
        setup.simplifySolution(options.simplify_s)
        path = setup.getSolutionPath()
        corners = np.array(
            [[path.getState(i)[k] for k in range(nq)] for i in range(path.getStateCount())]
        )
        corners[0], corners[-1] = q_from, q_to
    return corners


def plan_transition(
    checker: PathChecker,
    q_from: Array,
    q_to: Array,
    budget: Budget | None = None,
) -> TransitionPath | None:
    """A clear joint path from ``q_from`` to ``q_to`` (see the module), or None when
    neither the straight path nor any of the planner's runs is clear (or an end is not
    valid). ``budget`` is checked along the dense checks and stops the planner."""
    began = time.perf_counter()
    q_from = np.asarray(q_from, dtype=np.float64)
    q_to = np.asarray(q_to, dtype=np.float64)
    straight = np.stack([q_from, q_to])
    if checker.first_contact(straight, budget) is None:
        return TransitionPath(straight, False, time.perf_counter() - began)
    if not checker.valid(q_from) or not checker.valid(q_to):
        return None
    resolution = checker.options.planner_step_rad
    for attempt in range(checker.options.attempts):
        check(budget)
        corners = _run_planner(checker, q_from, q_to, resolution, checker.options, budget, attempt)
        check(budget)
        if corners is None and not checker.options.rerun_unfound:
            break
        if corners is not None:
            if checker.first_contact(corners, budget) is None:
                return TransitionPath(corners, True, time.perf_counter() - began)
            resolution /= 2  # OMPL's checks missed a contact between them: check closer
    return None
