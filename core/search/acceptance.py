"""The search's acceptance test for a complete design, usable on its own.

A complete design is accepted when (1) its quick score (every 4th frame, batched IK,
first frames also from its tree parent's solution) reaches every sampled frame, (2)
the evaluator with the goal options passes on every frame (collisions included), and
(3) some assignment of actuator variants meets its static torques and joint speeds,
and (4) the cheapest such assignment (of the `MAX_RANKED` cheapest) whose timed motion
keeps every joint within its torque-speed envelope and rating, meets the task's
durations and cycle time, and tracks the frames within tolerance in simulation
(`core.dynamics`). The search returns the cheapest accepted design.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from core.batch_ik import chain_arrays
from core.catalog import Catalog, Connection
from core.design import Design
from core.dynamics import check_motion
from core.evaluator import EvaluatorOptions, evaluate
from core.prepared import PreparedTask
from core.search.scoring import QuickScore, ScoreSettings, score_arrays, warm_starts
from core.search.variants import VariantChoice, assign_variants


def score_settings(prepared: PreparedTask, options: EvaluatorOptions) -> ScoreSettings:
    """What the batched scorer needs of a task, with the quick evaluator's settings."""
    tol = prepared.task.tolerance
    return ScoreSettings(
        prepared.targets,
        options.ik,
        (tol.position, tol.orientation, tol.free_axis),
        options.seeds,
        options.seed,
        options.frame_stride,
    )


def tree_parent(design: Design, catalog: Catalog) -> Design | None:
    """The design's parent in the search tree: without its last macro step (connectors
    then an actuator), or without its trailing connectors; None for a bare base."""
    chain = design.chain
    i = len(chain) - 1
    if i > 0 and catalog.part(chain[i].part_id).actuator is not None:
        i -= 1
    while i > 0 and catalog.part(chain[i].part_id).actuator is None:
        i -= 1
    return Design(chain[: i + 1]) if len(chain) > 1 else None


def quick_score(design: Design, prepared: PreparedTask, options: EvaluatorOptions) -> QuickScore:
    """The quick score of a design (partial ones with the task's end effector appended),
    as the search computes it: each first frame is also solved from the tree parent's
    solution (scored the same way), the new joints at zero."""
    catalog = prepared.catalog
    chain = list(zip(design.parts(catalog), design.chain, strict=True))
    complete = design.is_complete(catalog)
    if not complete:
        chain.append((prepared.end_effector, Connection(prepared.end_effector.id)))
    fixed, lower, upper = chain_arrays([chain], prepared.context.base_in_world)
    parent = tree_parent(Design(design.chain[:-1]) if complete else design, catalog)
    warm = None
    if parent is not None:
        warm = warm_starts([quick_score(parent, prepared, options).first_q_rad], lower.shape[1])
    (score,) = score_arrays(fixed, lower, upper, score_settings(prepared, options), warm)
    return score


def accept_complete(
    design: Design, prepared: PreparedTask, goal: EvaluatorOptions, cost_of: Callable[[str], float]
) -> VariantChoice:
    """Stages (2) and (3) of the test: the goal evaluation and the variant assignment.

    Returns the concrete design and its cost, or ``design=None`` with the reason.
    """
    ev = evaluate(design, prepared, dataclasses.replace(goal, dynamics=None))
    if not ev.ok:
        return VariantChoice(None, np.inf, reason="; ".join(r.message for r in ev.reasons))
    paths = [np.array([f.q_rad for f in t.frames]) for t in ev.trajectories]
    timed = [t.max_joint_speed_rad_s for t in ev.trajectories if t.max_joint_speed_rad_s]
    speeds = np.max(np.array(timed), axis=0) if timed else None
    choice = assign_variants(design, prepared.catalog, prepared.context, paths, speeds, cost_of)
    if choice.design is None or goal.dynamics is None:
        return choice
    failures = []
    for candidate, cost in choice.ranked:
        motion = check_motion(candidate, prepared, paths, goal.dynamics)
        if motion.ok:
            return VariantChoice(candidate, cost, choice.max_torque_nm)
        failures.append((motion.cycle_time_s, candidate, motion.reasons[0]))
    cycle, fastest, _ = min(failures, key=lambda f: f[0])
    first = failures[0][2]
    return VariantChoice(
        None,
        np.inf,
        reason=first.message,
        joint=first.joint,
        rejected=fastest,
        rejected_cycle_s=cycle,
    )
