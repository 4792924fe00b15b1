"""What the dynamic checks cost, and what they find: per task, the search with and
without them side by side, one dynamic check (timing and torques; the simulated run)
on the design found, and that design's cycle time, limiting joint and tracking error."""

from __future__ import annotations

import dataclasses
import json
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np

from core.evaluation.solve import EvaluatorOptions, evaluate
from core.kinematics.prepared import prepare
from core.model.catalog import get_catalog
from core.model.task import parse_task
from core.motion.dynamics import DynamicsOptions, check_motion
from core.search import SearchOptions, search

HERE = Path(__file__).resolve().parent


def _check_s(
    design: Any, prepared: Any, paths: list[Any], options: DynamicsOptions, runs: int
) -> float:
    """The median time (s) of one dynamic check of ``design``."""
    times = []
    for _ in range(runs):
        started = time.perf_counter()
        check_motion(design, prepared, paths, options)
        times.append(time.perf_counter() - started)
    return statistics.median(times)


def _search(task: Any, limit: float, dynamics: bool) -> tuple[Any, float]:
    options = SearchOptions(time_limit_s=limit)
    if not dynamics:
        options = dataclasses.replace(
            options, goal=dataclasses.replace(options.goal, dynamics=None)
        )
    started = time.perf_counter()
    result = search(task, get_catalog("hebi-x"), options)
    return result, time.perf_counter() - started


def dynamics_benchmark(tasks: list[str], runs: int, limit: float) -> dict[str, Any]:
    """Rows per task and a Markdown table of them."""
    catalog = get_catalog("hebi-x")
    rows = []
    for name in tasks:
        task = parse_task(json.loads((HERE / "tasks" / f"{name}.json").read_text()))
        with_dyn = [_search(task, limit, True) for _ in range(runs)]
        without = [_search(task, limit, False) for _ in range(runs)]
        result = with_dyn[0][0]
        row: dict[str, Any] = {
            "task": name,
            "search_s": statistics.median(t for _, t in with_dyn),
            "search_without_s": statistics.median(t for _, t in without),
            "cost": result.cost if result.design is not None else None,
            "cost_without": without[0][0].cost if without[0][0].design is not None else None,
        }
        if result.design is not None and result.evaluation is not None:
            prepared = prepare(task, catalog)
            kinematic = evaluate(result.design, prepared, EvaluatorOptions(dynamics=None))
            paths = [
                np.array([f.q_rad for f in t.frames]).reshape(len(t.frames), -1)
                for t in kinematic.trajectories
            ]
            no_sim = DynamicsOptions(simulation=None)
            row["timing_s"] = _check_s(result.design, prepared, paths, no_sim, 5)
            row["check_s"] = _check_s(result.design, prepared, paths, DynamicsOptions(), 3)
            motion = result.evaluation.motion
            row["cycle_s"] = motion.cycle_time_s if motion is not None else None
            row["limiting"] = (
                f"joint_{motion.limiting_joint} {motion.joints[motion.limiting_joint - 1].part_id}"
                if motion is not None and motion.limiting_joint
                else "—"
            )
            sim = motion.simulation if motion is not None else None
            row["tracking_mm"] = sim.max_position_error_m * 1000 if sim is not None else None
        rows.append(row)
    return {"rows": rows, "text": dynamics_table(rows, runs)}


def _f(value: Any, digits: int = 2) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def dynamics_table(rows: list[dict[str, Any]], runs: int) -> str:
    """The Markdown table of `dynamics_benchmark`'s rows."""
    lines = [
        f"Medians of {runs} search(es) each way; one dynamic check: median of 5 (timing and "
        "torques) and 3 (with the simulated run) on the design found.",
        "",
        "| task | search s, with dynamics | without | cost with / without | one check: timing "
        "+ torques s | with simulation s | cycle s | limiting joint | simulated tcp error mm |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['task']} | {_f(r['search_s'])} | {_f(r['search_without_s'])} | "
            f"{_f(r['cost'], 0)} / {_f(r['cost_without'], 0)} | {_f(r.get('timing_s'), 3)} | "
            f"{_f(r.get('check_s'), 3)} | {_f(r.get('cycle_s'))} | {r.get('limiting', '—')} | "
            f"{_f(r.get('tracking_mm'))} |"
        )
    return "\n".join(lines)
