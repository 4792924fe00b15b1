"""``python -m bench.cycle [--runs N] [--time-limit S]``: whole cycles, searched.

Tasks with moves between trajectories, none of them tuned on: the two cycle examples
(a machine-tending cycle from a home pose into an enclosure mesh, with dwells; two weld
seams either side of a tall fixture), the bench's three reach goals in an enclosure
mesh (`bench.unseen`) as listed, in any order, and from and back to a home pose, and the
918-pose window outline under ``count`` and ``["count", "cycle_time"]``. Per task: the
time to the first valid design and to the proof (preparing included), the cost, the
result's cycle time and the share of it its transitions take, the transitions planned
(RRT-Connect) and straight, and the time the result's final evaluation spent planning
them. Medians of ``--runs`` runs after a warm-up (`worker.main.warm_up`).
"""

from __future__ import annotations

import argparse
import copy
import json
import time
from pathlib import Path
from typing import Any

from bench.figures import median_of_all, seconds
from bench.unseen import enclosure_reach, window_918
from core.defaults import DEFAULT_CATALOG
from core.kinematics.prepared import prepare
from core.model.catalog import get_catalog
from core.model.task import parse_task
from core.search import SearchOptions, search
from worker.main import warm_up

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
HOME_POSE = {"xyz": [0.1, 0.3, 0.4], "quat_xyzw": [1.0, 0.0, 0.0, 0.0]}  # beside the enclosure


def _example(name: str) -> dict[str, Any]:
    task: dict[str, Any] = json.loads((EXAMPLES / f"{name}.json").read_text())
    return task


def _with(task: dict[str, Any], **fields: Any) -> dict[str, Any]:
    out = copy.deepcopy(task)
    out.update(fields)
    return out


def tasks() -> dict[str, dict[str, Any]]:
    """Task label -> task JSON."""
    enclosure = enclosure_reach()
    window = window_918()
    return {
        "machine-tending": _example("machine-tending"),
        "two-seam-weld": _example("two-seam-weld"),
        "enclosure goals, as listed": enclosure,
        "enclosure goals, any order": _with(enclosure, order="any"),
        "enclosure goals, from home": _with(enclosure, order="any", home={"pose": HOME_POSE}),
        "window-918, count": window,
        "window-918, count then cycle": _with(window, objective=["count", "cycle_time"]),
    }


def run(task: dict[str, Any], limit_s: float) -> dict[str, Any]:
    """One search; times in s from before the task is prepared."""
    catalog = get_catalog(DEFAULT_CATALOG)
    started = time.perf_counter()
    prepared = prepare(parse_task(task), catalog)
    result = search(prepared, catalog, SearchOptions(time_limit_s=limit_s))
    ended = time.perf_counter() - started
    ev = result.evaluation
    motion = ev.motion if ev is not None else None
    cycle = ev.cycle if ev is not None else None
    moving = sum(s.duration_s for s in motion.segments if s.kind == "transition") if motion else 0
    return {
        "first_s": result.first_found_s,
        "proof_s": ended if result.proven else None,
        "ended_by": str(result.ended_by),
        "cost": result.cost if result.design is not None else None,
        "cycle_s": motion.cycle_time_s if motion is not None else None,
        "transition_share": moving / motion.cycle_time_s if motion and motion.cycle_time_s else 0,
        "planned": sum(t.planned for t in cycle.transitions) if cycle else 0,
        "straight": sum(not t.planned for t in cycle.transitions) if cycle else 0,
        "planning_s": cycle.planning_s if cycle else 0.0,
        "ok": bool(ev is not None and ev.ok),
    }


def cycle_benchmark(runs: int, limit_s: float, names: list[str] | None = None) -> dict[str, Any]:
    """The table, as text and figures."""
    warm_up()
    rows: dict[str, list[dict[str, Any]]] = {}
    for name, task in tasks().items():
        if names and name not in names:
            continue
        rows[name] = [run(task, limit_s) for _ in range(runs)]
        print(name, rows[name][-1], flush=True)
    lines = [
        f"Time limit {limit_s:g} s; medians of {runs} runs; '—': not in every run. "
        "'transitions': planned by RRT-Connect / straight joint paths (last run); "
        "'planning': the result's final evaluation planning them.",
        "",
        "| task | first valid design | proof | cost | cycle | transitions' share | "
        "transitions | planning | ended by | valid |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, results in rows.items():
        last = results[-1]
        share = median_of_all([r["transition_share"] for r in results])
        lines.append(
            f"| {name} | {seconds(median_of_all([r['first_s'] for r in results]))} "
            f"| {seconds(median_of_all([r['proof_s'] for r in results]))} "
            f"| {median_of_all([r['cost'] for r in results]) or '—'} "
            f"| {seconds(median_of_all([r['cycle_s'] for r in results]))} "
            f"| {'—' if share is None else f'{share:.0%}'} "
            f"| {last['planned']} / {last['straight']} "
            f"| {seconds(median_of_all([r['planning_s'] for r in results]))} "
            f"| {', '.join(sorted({r['ended_by'] for r in results}))} "
            f"| {sum(r['ok'] for r in results)}/{len(results)} |"
        )
    return {"runs": rows, "text": "\n".join(lines) + "\n"}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--time-limit", type=float, default=60.0)
    parser.add_argument("--tasks", nargs="*", default=None)
    args = parser.parse_args()
    print(cycle_benchmark(args.runs, args.time_limit, args.tasks)["text"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
