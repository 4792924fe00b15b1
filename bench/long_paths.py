"""``python -m bench.long_paths [--runs N]``: the search on a long path: the window
outline (``examples/window-seal``: a rounded-rectangle window's outline, its frame a
mesh obstacle, the tool axis free) resampled to 62, 230 and 918 poses, side by side:
time to the first valid design and to the proof, nodes expanded, the cost, and the
found design's cycle time. Medians over ``--runs`` runs (default 1: each takes about
half a minute per size)."""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

from core.kinematics.prepared import prepare
from core.model.catalog import get_catalog
from core.model.task import parse_task
from core.search import SearchOptions, search
from examples.generate import window_seal

SIZES = (62, 230, 918)


def run(samples: int, time_limit_s: float) -> dict[str, Any]:
    catalog = get_catalog("hebi-x")
    raw: dict[str, Any] = window_seal()
    raw["trajectories"][0]["samples"] = samples
    started = time.perf_counter()
    result = search(
        prepare(parse_task(raw), catalog), catalog, SearchOptions(time_limit_s=time_limit_s)
    )
    motion = result.evaluation.motion if result.evaluation is not None else None
    return {
        "first_valid_s": result.first_found_s,
        "total_s": time.perf_counter() - started,
        "status": str(result.status),
        "cost": result.cost,
        "expanded": result.progress.expanded,
        "cycle_s": motion.cycle_time_s if motion is not None else None,
    }


def long_paths_benchmark(runs: int = 1, time_limit_s: float = 90.0) -> dict[str, Any]:
    """Each size's runs (medians in ``text``, the table)."""
    rows = {n: [run(n, time_limit_s) for _ in range(runs)] for n in SIZES}
    lines = [
        "| poses | first valid | search ends | status | cost | expanded | cycle time |",
        "|---|---|---|---|---|---|---|",
    ]
    for n, done in rows.items():
        first = [r["first_valid_s"] for r in done if r["first_valid_s"] is not None]
        cycle = [r["cycle_s"] for r in done if r["cycle_s"] is not None]
        lines.append(
            f"| {n} | "
            + (f"{statistics.median(first):.2f} s" if first else "—")
            + f" | {statistics.median(r['total_s'] for r in done):.1f} s | {done[0]['status']} | "
            f"{done[0]['cost']:g} | {done[0]['expanded']} | "
            + (f"{statistics.median(cycle):.2f} s |" if cycle else "— |")
        )
    return {"runs": {str(n): r for n, r in rows.items()}, "text": "\n".join(lines)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=1)
    parser.add_argument("--time-limit", type=float, default=90.0)
    args = parser.parse_args()
    print(long_paths_benchmark(args.runs, args.time_limit)["text"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
