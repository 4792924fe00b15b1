"""``python -m bench.placement [--runs N] [--time-limit S]``: the base placed by the search.

Kit motions of the bench, each with its base fixed (the pose the motion was made at) and
with the base free in a box of 0.4 m edges around it (alone, on a 1 cm grid, with a yaw
range of ±0.5 rad, and with the centre preferred), then the same with the box's centre
moved 0.15 m along x, y and z from where the motion was made, so that the base must
move: the time to the first valid design and to the proof (preparing the task
included), the cost, how the search ended and where it stood the base. Medians of
``--runs`` runs after a warm-up (`worker.main.warm_up`), as a worker runs them.
"""

from __future__ import annotations

import argparse
import copy
import json
import time
from pathlib import Path
from typing import Any

from bench.figures import median_of_all, seconds
from core.defaults import DEFAULT_CATALOG
from core.kinematics.prepared import prepare
from core.model.catalog import get_catalog
from core.model.task import parse_task
from core.search import SearchOptions, search
from worker.main import warm_up

HERE = Path(__file__).resolve().parent
TASKS = ("kit-4dof", "kit-5dof")
BOX_M = 0.4
SHIFT_M = 0.15
REGIONS: dict[str, dict[str, Any] | None] = {
    "fixed": None,
    "box": {"size_m": [BOX_M] * 3},
    "box, 1 cm grid": {"size_m": [BOX_M] * 3, "step_m": 0.01},
    "box, yaw ±0.5": {"size_m": [BOX_M] * 3, "yaw_rad": [-0.5, 0.5]},
    "box, centre preferred": {"size_m": [BOX_M] * 3, "prefer": "centre"},
}


def variant(task: dict[str, Any], region: dict[str, Any] | None, shift_m: float) -> Any:
    """The task with its base's region (None: fixed) centred ``shift_m`` along x, y, z
    from the base the motion was made at."""
    out = copy.deepcopy(task)
    base = out.setdefault("base", {})
    base["xyz"] = [v + shift_m for v in base.get("xyz", [0.0, 0.0, 0.0])]
    if region is not None:
        base["region"] = region
    return out


def run(task: dict[str, Any], limit_s: float) -> dict[str, Any]:
    """One search; times in s from before the task is prepared."""
    catalog = get_catalog(DEFAULT_CATALOG)
    started = time.perf_counter()
    prepared = prepare(parse_task(task), catalog)
    result = search(prepared, catalog, SearchOptions(time_limit_s=limit_s))
    ended = time.perf_counter() - started
    return {
        "first_s": result.first_found_s,
        "proof_s": ended if result.proven else None,
        "ended_by": str(result.ended_by),
        "cost": result.cost if result.design is not None else None,
        "offset_m": list(result.placement.offset_m) if result.placement else None,
        "yaw_rad": result.placement.yaw_rad if result.placement else None,
    }


def _where(row: dict[str, Any]) -> str:
    if row["offset_m"] is None:
        return "—"
    x, y, z = row["offset_m"]
    return f"({x:.3f}, {y:.3f}, {z:.3f}) m, {row['yaw_rad']:.2f} rad"


def placement_benchmark(
    runs: int, limit_s: float, tasks: tuple[str, ...] = TASKS
) -> dict[str, Any]:
    """The table, as text and figures."""
    warm_up()
    rows: dict[str, list[dict[str, Any]]] = {}
    for name in tasks:
        task = json.loads((HERE / "tasks" / f"{name}.json").read_text())
        for shift in (0.0, SHIFT_M):
            for label, region in REGIONS.items():
                key = f"{name} | {shift:g} m | {label}"
                rows[key] = [run(variant(task, region, shift), limit_s) for _ in range(runs)]
                print(key, rows[key][-1], flush=True)
    lines = [
        f"Time limit {limit_s:g} s; medians of {runs} runs; '—': not in every run. The base "
        f"is offset from the pose the motion was made at by the shift along x, y and z; "
        "'where': the chosen base's offset from the region's centre (last run).",
        "",
        "| task | shift | base | first valid design | proof | first ratio | proof ratio "
        "| cost | ended by | where |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for key, results in rows.items():
        name, moved, _ = key.split(" | ")
        fixed = rows[f"{name} | {moved} | fixed"]
        first = median_of_all([r["first_s"] for r in results])
        proof = median_of_all([r["proof_s"] for r in results])
        first0 = median_of_all([r["first_s"] for r in fixed])
        proof0 = median_of_all([r["proof_s"] for r in fixed])
        ratio = [
            f"{a / b:.1f}×" if a is not None and b else "—"
            for a, b in ((first, first0), (proof, proof0))
        ]
        lines.append(
            f"| {key} | {seconds(first)} | {seconds(proof)} | {ratio[0]} | {ratio[1]} "
            f"| {median_of_all([r['cost'] for r in results]) or '—'} "
            f"| {', '.join(sorted({r['ended_by'] for r in results}))} | {_where(results[-1])} |"
        )
    return {"runs": rows, "text": "\n".join(lines) + "\n"}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--time-limit", type=float, default=60.0)
    parser.add_argument("--tasks", nargs="*", default=list(TASKS))
    args = parser.parse_args()
    print(placement_benchmark(args.runs, args.time_limit, tuple(args.tasks))["text"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
