"""The task's clearance: the arm (but its end effector, which works at the obstacles)
closer than it to an obstacle is in contact with it, in the evaluator (the one collision
rule) and so in the search."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from core.evaluation.solve import EvaluatorOptions, evaluate
from core.kinematics.arm import ArmContext, ArmModel, build_arm
from core.kinematics.prepared import prepare
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.parts import Part, PartKind
from core.model.reasons import ReasonCode
from core.model.task import parse_task
from core.search import SearchOptions, search
from tests.helpers import WELD_SEAM_PARTS, example_task, fk_frames, smooth_motion, task_json

Q0 = np.array([0.3, 0.8, -1.2, 0.4])
AMPLITUDE = np.array([0.2, 0.15, 0.25, 0.3])
QS = smooth_motion(Q0, AMPLITUDE, 12)
BOX = {"name": "box", "box": {"size": [0.1, 0.1, 0.1]}, "pose": {"xyz": [0.0, 0.45, 0.2]}}
MEASURE = EvaluatorOptions(clearance=True, check_torque=False, stop_at_first_failure=False)


def _moving_pairs(arm: ArmModel, parts: list[Part]) -> list[int]:
    """The obstacle pairs of the parts the clearance holds for: on a moving body, not the
    end effector."""
    objects = arm.geometry.geometryObjects
    return [
        k
        for k in arm.obstacle_pairs
        if objects[arm.geometry.collisionPairs[k].first].parentJoint > 0
        and parts[arm.geometry_parts[arm.geometry.collisionPairs[k].first]].kind
        != PartKind.END_EFFECTOR
    ]


def _least_distance(arm: ArmModel, pairs: list[int], q: np.ndarray) -> float:
    """coal's least distance (m) over ``pairs`` at ``q``."""
    pin.framesForwardKinematics(arm.model, arm.data, q)
    pin.updateGeometryPlacements(arm.model, arm.data, arm.geometry, arm.geometry_data)
    return min(
        (
            float(pin.computeDistance(arm.geometry, arm.geometry_data, k).min_distance)
            for k in pairs
        ),
        default=math.inf,
    )


def _task(hebi: Catalog, clearance_m: float) -> dict:
    design = Design.of(list(WELD_SEAM_PARTS))
    task = task_json("welding-torch", fk_frames(design, hebi, QS), obstacles=[BOX])
    if clearance_m:
        task["clearance_m"] = clearance_m
    return task


def prepare_box(hebi: Catalog):
    return prepare(parse_task(_task(hebi, 0.0)), hebi)


def _evaluate(hebi: Catalog, clearance_m: float):
    design = Design.of(list(WELD_SEAM_PARTS))
    return evaluate(design, prepare(parse_task(_task(hebi, clearance_m)), hebi), MEASURE, [[QS[0]]])


def test_frames_closer_than_the_clearance_are_in_contact_and_the_others_not(
    hebi: Catalog,
) -> None:
    """With the clearance between the least and the largest distance from the moving
    parts but the torch to the box over the motion, exactly the frames nearer than it are
    in contact with the box, and the reason says the arm comes within the clearance."""
    measured = _evaluate(hebi, 0.0)
    design = Design.of(list(WELD_SEAM_PARTS))
    parts = list(design.parts(hebi))
    context = ArmContext(obstacles=prepare_box(hebi).context.obstacles)
    arm = build_arm(list(zip(parts, design.chain, strict=True)), context)
    pairs = _moving_pairs(arm, parts)
    distances = [
        _least_distance(arm, pairs, np.array(f.q_rad)) for f in measured.trajectories[0].frames
    ]
    assert measured.ok and min(distances) > 0
    clearance = float(np.median(distances))
    guarded = _evaluate(hebi, clearance)
    near = [k for k, d in enumerate(distances) if d < clearance]
    touching = [k for k, f in enumerate(guarded.trajectories[0].frames) if "box" in f.collisions]
    assert touching == near and 0 < len(near) < len(distances)
    (reason,) = [r for r in guarded.reasons if r.code == ReasonCode.COLLISION]
    assert reason.message.startswith(
        f"the arm comes within {clearance * 1000:g} mm of obstacle 'box'"
    )


def test_no_clearance_keeps_the_old_rule(hebi: Catalog) -> None:
    """clearance_m 0 (the default): only touching counts, as before."""
    assert _evaluate(hebi, 0.0).ok


@pytest.mark.slow
def test_the_search_keeps_the_clearance_it_is_given_but_at_the_tool(hebi: Catalog) -> None:
    """The weld-seam example (its torch works 5 mm over the fixture) with a 3 cm
    clearance: in the design found, every moving part but the torch keeps at least 3 cm
    from every obstacle at every frame (coal's distances, pair by pair)."""
    task = example_task("weld-seam").model_copy(update={"clearance_m": 0.03})
    prepared = prepare(task, hebi)
    result = search(prepared, hebi, SearchOptions(time_limit_s=20))
    assert result.design is not None and result.evaluation is not None
    parts = list(result.design.parts(hebi))
    arm = build_arm(list(zip(parts, result.design.chain, strict=True)), prepared.context)
    pairs = _moving_pairs(arm, parts)
    least = min(
        _least_distance(arm, pairs, np.array(f.q_rad))
        for t in result.evaluation.trajectories
        for f in t.frames
    )
    assert 0.03 <= least < math.inf
