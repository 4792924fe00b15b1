"""``python -m bench.proofs [--runs N] [--time-limit S] [--tasks a,b]``: armsynth at ε = 0
alone on the bench's tasks, the main table's first rows without the baselines: found,
cost, gap, the first valid design and the whole search (its proof, where it closes),
medians of ``--runs`` with the spread. Minutes, where `python -m bench` takes hours."""

from __future__ import annotations

import argparse
import json
import statistics
from typing import Any

from bench.__main__ import HERE, SOLVERS, run_one
from worker.main import warm_up

SOLVER = "armsynth ε=0"


def _median(runs: list[dict[str, Any]], key: str) -> float | None:
    values = [r[key] for r in runs]
    return None if any(v is None for v in values) else float(statistics.median(values))


def _seconds(runs: list[dict[str, Any]], key: str) -> str:
    middle = _median(runs, key)
    if middle is None:
        return "—"
    values = [r[key] for r in runs]
    return f"{middle:.2f} ({min(values):.2f}–{max(values):.2f})"


def proofs_table(names: list[str], runs: int, limit_s: float) -> str:
    """The table, as markdown (printed as each task ends)."""
    index = json.loads((HERE / "tasks" / "index.json").read_text())
    lines = [
        f"armsynth ε=0, time limit {limit_s:g} s, medians of {runs} (spread):",
        "",
        "| task | found | cost | gap | first valid s | total s | status |",
        "|---|---|---|---|---|---|---|",
    ]
    print("\n".join(lines), flush=True)
    for name in names:
        task = json.loads((HERE / "tasks" / f"{name}.json").read_text())
        done = [
            run_one(task, SOLVERS[SOLVER], limit_s, index[name]["original_parts"])
            for _ in range(runs)
        ]
        statuses = ", ".join(sorted({r["status"] for r in done}))
        line = (
            f"| {name} | {sum(r['found'] for r in done)}/{runs} | {_median(done, 'cost')} "
            f"| {_median(done, 'gap')} | {_seconds(done, 'first_s')} "
            f"| {_seconds(done, 'total_s')} | {statuses} |"
        )
        print(line, flush=True)
        lines.append(line)
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--time-limit", type=float, default=20.0)
    parser.add_argument("--tasks", default="", help="comma-separated; default: every task")
    args = parser.parse_args(argv)
    index = json.loads((HERE / "tasks" / "index.json").read_text())
    names = [n for n in args.tasks.split(",") if n] or list(index)
    warm_up()
    proofs_table(names, args.runs, args.time_limit)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
