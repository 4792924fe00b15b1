"""Evaluator speed: a 6-DoF design on a 20-frame trajectory, against a floor.

The floor is Pinocchio's forward kinematics plus frame Jacobian, called from Python as
many times as the evaluation's solver iterated: no IK could do less work in Python.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np
import pinocchio as pin

from bench.make_tasks import kit_design
from core.evaluation.solve import EvaluatorOptions, evaluate
from core.kinematics.arm import ArmContext, build_arm, tcp_pose
from core.kinematics.batch_ik import chain_arrays
from core.kinematics.prepared import prepare
from core.model.catalog import get_catalog
from core.model.task import parse_task
from core.model.transforms import Pose
from core.search.acceptance import score_settings
from core.search.scoring import score_arrays


def _task(design: Any) -> Any:
    catalog = get_catalog("hebi-x")
    arm = build_arm(list(zip(design.parts(catalog), design.chain, strict=True)), ArmContext())
    rng = np.random.default_rng(4)
    q0, amp = rng.uniform(-1, 1, 6), rng.uniform(-0.4, 0.4, 6)
    frames = []
    for k in range(20):
        pose = Pose.from_matrix(tcp_pose(arm, q0 + amp * np.sin(np.pi * k / 19)))
        frames.append({"xyz": list(pose.xyz_m), "quat_xyzw": list(pose.quat_xyzw)})
    task = {"end_effector": "gripper", "trajectories": [{"frames": frames}]}
    return prepare(parse_task(task), catalog)


def _rate(fn: Any, seconds: float = 1.0) -> float:
    count, started = 0, time.perf_counter()
    while time.perf_counter() - started < seconds:
        fn()
        count += 1
    return count / (time.perf_counter() - started)


def evaluator_benchmark(runs: int = 3) -> dict[str, Any]:
    catalog = get_catalog("hebi-x")
    design = kit_design("A-2085-06")
    prepared = _task(design)
    full = EvaluatorOptions(dynamics=None)
    with_dynamics = EvaluatorOptions()
    ik_only = EvaluatorOptions(
        check_collisions=False, clearance=False, check_torque=False, dynamics=None
    )
    iterations = int(evaluate(design, prepared, ik_only).stats["ik_iterations"])
    arm = build_arm(list(zip(design.parts(catalog), design.chain, strict=True)), ArmContext())
    tool = arm.tcp_frame
    q = np.zeros(arm.nq)

    def floor() -> None:
        for _ in range(iterations):
            pin.computeFrameJacobian(arm.model, arm.data, q, tool, pin.LOCAL_WORLD_ALIGNED)

    chain = [*zip(design.parts(catalog), design.chain, strict=True)]
    batch = [chain] * 52
    settings = score_settings(prepared, EvaluatorOptions(seeds=1, frame_stride=1))

    stacked = chain_arrays(batch, prepared.context.base_in_world)
    eight = stacked.rows(np.tile(np.arange(len(batch)), 8))

    def batched() -> None:
        score_arrays(chain_arrays(batch, prepared.context.base_in_world), settings)

    def batched_eight() -> None:
        score_arrays(eight, settings)

    dynamic_ran = evaluate(design, prepared, with_dynamics).motion is not None
    rows: dict[str, list[float]] = {
        "dynamics": [],
        "full": [],
        "ik": [],
        "batched": [],
        "batched8": [],
        "floor": [],
    }
    for _ in range(runs):
        rows["dynamics"].append(_rate(lambda: evaluate(design, prepared, with_dynamics)))
        rows["full"].append(_rate(lambda: evaluate(design, prepared, full)))
        rows["ik"].append(_rate(lambda: evaluate(design, prepared, ik_only)))
        rows["batched"].append(52 * _rate(batched))
        rows["batched8"].append(416 * _rate(batched_eight))
        rows["floor"].append(_rate(floor))
    med = {k: statistics.median(v) for k, v in rows.items()}
    spread = {k: f"{min(v):.0f}–{max(v):.0f}" for k, v in rows.items()}
    dynamics_label = (
        "full, then the dynamic checks (timing, torques along the motion, simulated run)"
        if dynamic_ran
        else "full, dynamic checks asked for (not run: a static check fails first)"
    )
    rows_text = [
        (dynamics_label, "dynamics"),
        ("full (IK, collisions with clearance, static torques)", "full"),
        ("IK only (the evaluator: one chain, compiled LM)", "ik"),
        ("IK only, batched, compiled LM (52 designs at once: one node's children)", "batched"),
        ("IK only, batched, compiled LM (416 at once: 8 nodes' children)", "batched8"),
        (f"floor: Pinocchio FK + frame Jacobian × {iterations} calls from Python", "floor"),
    ]
    lines = [
        f"| {label} | {med[k]:.0f} ({spread[k]}) | {1000 / med[k]:.2f} | "
        f"{med[k] / med['floor']:.3f} |"
        for label, k in rows_text
    ]
    text = (
        f"A-2085-06 (6 DoF) on a 20-frame full-orientation trajectory, {iterations} solver\n"
        f"iterations per evaluation; evaluations per second on one core, median of {runs}"
        " (spread):\n\n| evaluator | evaluations/s | ms each | ratio to the floor |\n"
        "|---|---|---|---|\n" + "\n".join(lines) + "\n"
    )
    return {"iterations": iterations, "rates": rows, "median": med, "text": text}
