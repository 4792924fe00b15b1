"""``python -m bench.budget [--runs N] [--time-limit S]``: the budget contract measured.

On tasks the search was not tuned on (`bench.unseen`) and two kit motions of the bench:
the time limit given, the time to the first valid design and to the proof, the time the
search ended (preparing the task included), why it ended, and the longest wait between
two progress reports; then the cancel latency: a stop asked 3 s into a 60 s search,
the time until the search returned. Medians of ``--runs`` runs, each task in this
process after a warm-up (`worker.main.warm_up`), as a worker runs them.
"""

from __future__ import annotations

import argparse
import itertools
import json
import statistics
import threading
import time
from pathlib import Path
from typing import Any

from bench.figures import median_of_all, seconds
from bench.unseen import tasks as unseen_tasks
from core.defaults import DEFAULT_CATALOG
from core.kinematics.prepared import prepare
from core.model.catalog import get_catalog
from core.model.task import parse_task
from core.search import SearchOptions, SearchProgress, search
from worker.main import warm_up

HERE = Path(__file__).resolve().parent
BENCH_TASKS = ("kit-5dof", "kit-6dof")
CANCEL_TASKS = ("far-seam", "window-918", "enclosure-reach")
CANCEL_AFTER_S = 3.0


def _tasks() -> dict[str, dict[str, Any]]:
    out = dict(unseen_tasks())
    for name in BENCH_TASKS:
        out[name] = json.loads((HERE / "tasks" / f"{name}.json").read_text())
    return out


def run_limited(task: dict[str, Any], limit_s: float) -> dict[str, Any]:
    """One search with a time limit; times in s from before the task is prepared."""
    catalog = get_catalog(DEFAULT_CATALOG)
    started = time.perf_counter()
    reports: list[float] = [started]

    def watch(_: SearchProgress) -> bool:
        reports.append(time.perf_counter())
        return False

    prepared = prepare(parse_task(task), catalog)
    result = search(prepared, catalog, SearchOptions(time_limit_s=limit_s), watch)
    ended = time.perf_counter() - started
    return {
        "first_s": result.first_found_s,
        "proof_s": ended if result.proven else None,
        "ended_s": ended,
        "ended_by": str(result.ended_by),
        "cost": result.cost if result.design is not None else None,
        "report_gap_s": max(b - a for a, b in itertools.pairwise(reports)),
    }


def run_cancelled(task: dict[str, Any]) -> float:
    """The time (s) from a stop asked `CANCEL_AFTER_S` into a 60 s search (a flag set by
    another thread, as the worker's heartbeat sets it) to the search's return."""
    catalog = get_catalog(DEFAULT_CATALOG)
    prepared = prepare(parse_task(task), catalog)
    asked = threading.Event()
    asked_at: list[float] = []

    def ask() -> None:
        asked_at.append(time.perf_counter())
        asked.set()

    timer = threading.Timer(CANCEL_AFTER_S, ask)
    timer.start()
    search(prepared, catalog, SearchOptions(time_limit_s=60.0), lambda _: asked.is_set())
    return time.perf_counter() - asked_at[0]


def budget_benchmark(runs: int, limit_s: float) -> dict[str, Any]:
    """Both tables, as text and figures."""
    warm_up()
    rows: dict[str, list[dict[str, Any]]] = {}
    tasks = _tasks()
    for name, task in tasks.items():
        rows[name] = [run_limited(task, limit_s) for _ in range(runs)]
        print(name, rows[name][-1], flush=True)
    cancels = {name: [run_cancelled(tasks[name]) for _ in range(runs)] for name in CANCEL_TASKS}
    lines = [
        f"Time limit {limit_s:g} s; medians of {runs} runs; '—': not in every run.",
        "",
        "| task | first valid design | proof | search ended after | ended by | cost "
        "| longest wait between progress reports |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, results in rows.items():
        ended_by = sorted({r["ended_by"] for r in results})
        lines.append(
            f"| {name} | {seconds(median_of_all([r['first_s'] for r in results]))} "
            f"| {seconds(median_of_all([r['proof_s'] for r in results]))} "
            f"| {seconds(median_of_all([r['ended_s'] for r in results]))} | {', '.join(ended_by)} "
            f"| {median_of_all([r['cost'] for r in results]) or '—'} "
            f"| {seconds(max(r['report_gap_s'] for r in results))} |"
        )
    lines += [
        "",
        f"A stop asked {CANCEL_AFTER_S:g} s into a 60 s search (median, worst):",
        "",
        "| task | search returned after the stop |",
        "|---|---|",
    ]
    for name, latencies in cancels.items():
        lines.append(f"| {name} | {statistics.median(latencies):.2f} s, {max(latencies):.2f} s |")
    return {"runs": rows, "cancels": cancels, "text": "\n".join(lines) + "\n"}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--time-limit", type=float, default=10.0)
    args = parser.parse_args()
    print(budget_benchmark(args.runs, args.time_limit)["text"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
