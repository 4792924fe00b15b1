"""Search times of this checkout against a baseline checkout, side by side:
``python -m bench.side_by_side --baseline DIR [--runs N] [--tasks A,B]``.

Each search runs in a fresh process of its own, with the checkout's code on its path,
baseline and this one interleaved run by run, so that a busy machine weighs on both
alike. Each checkout is warmed up first, untimed: a checkout new to this machine
compiles its kernels (tens of seconds) in its first process, which would otherwise be
its first timed run. A task is a file of ``bench/tasks`` or ``examples`` (without ``.json``), read
from each checkout. Prints medians over ``--runs`` (default 3) and their ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent.parent
TASKS = ("kit-5dof", "kit-6dof", "window-seal", "pick-place")

# run in the checkout measured: only what every checkout of the project has (the engine's
# modules moved into rooms: core.model.catalog was core.catalog; told by the checkout's
# files, since an editable install's finder may resolve a module the checkout lacks)
_ONE_SEARCH = """
import json, sys, time
from pathlib import Path
if Path("core/model/catalog.py").is_file():
    from core.model.catalog import get_catalog
    from core.model.task import parse_task
else:
    from core.catalog import get_catalog
    from core.task import parse_task
from core.search import SearchOptions, search
name = sys.argv[1]
path = next(p for p in (Path("bench/tasks") / f"{name}.json", Path("examples") / f"{name}.json")
            if p.is_file())
task = parse_task(json.loads(path.read_text()))
catalog = get_catalog("hebi-x")
started = time.perf_counter()
result = search(task, catalog, SearchOptions(time_limit_s=float(sys.argv[2])))
print(json.dumps({"s": time.perf_counter() - started, "status": str(result.status),
                  "cost": result.cost}))
"""

# untimed, before a checkout's first run: its kernels compiled into numba's cache
_WARM_UP = """
try:
    from worker.main import warm_up
except ImportError:  # a checkout from before the warm-up
    raise SystemExit(3)
warm_up()
"""
_NO_WARM_UP = 3


def warm_checkout(checkout: Path, task: str) -> None:
    """Compile ``checkout``'s kernels (or find them in numba's cache) in a process of its
    own: its `worker.main.warm_up`, or in a checkout without one, a 2 s search of
    ``task``."""
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    done = subprocess.run(
        [sys.executable, "-c", _WARM_UP], cwd=checkout, env=env, capture_output=True, timeout=600
    )
    if done.returncode == _NO_WARM_UP:
        one_search(checkout, task, 2.0)
    else:
        done.check_returncode()


def one_search(checkout: Path, task: str, time_limit_s: float) -> dict[str, Any]:
    """One search of ``task`` by the code of ``checkout``, in a process of its own."""
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    done = subprocess.run(
        [sys.executable, "-c", _ONE_SEARCH, task, str(time_limit_s)],
        cwd=checkout,
        env=env,
        capture_output=True,
        text=True,
        timeout=time_limit_s * 3 + 120,
        check=True,
    )
    out: dict[str, Any] = json.loads(done.stdout.strip().splitlines()[-1])
    return out


def side_by_side(
    baseline: Path,
    tasks: tuple[str, ...] = TASKS,
    runs: int = 3,
    time_limit_s: float = 120.0,
    this: Path = HERE,
) -> dict[str, Any]:
    """Per task, the runs of both checkouts, their medians and ratio, and a table."""
    found: dict[str, dict[str, list[dict[str, Any]]]] = {
        t: {"baseline": [], "this": []} for t in tasks
    }
    for checkout in (baseline, this):
        warm_checkout(checkout, tasks[0])
    for _ in range(runs):
        for task in tasks:
            for side, checkout in (("baseline", baseline), ("this", this)):
                found[task][side].append(one_search(checkout, task, time_limit_s))
    lines = [
        "| task | baseline | this checkout | ratio | status, cost |",
        "|---|---|---|---|---|",
    ]
    rows = []
    for task, sides in found.items():
        before = statistics.median(r["s"] for r in sides["baseline"])
        now = statistics.median(r["s"] for r in sides["this"])
        outcome = sorted({f"{r['status']} {r['cost']:g}" for r in sides["this"]})
        rows.append({"task": task, "baseline_s": before, "this_s": now, "runs": sides})
        lines.append(
            f"| {task} | {before:.2f} s | {now:.2f} s | {now / before:.2f}× | "
            f"{', '.join(outcome)} |"
        )
    return {"rows": rows, "text": "\n".join(lines)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--baseline", required=True, help="a checkout of the project")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--tasks", default=",".join(TASKS))
    parser.add_argument("--time-limit", type=float, default=120.0)
    args = parser.parse_args()
    result = side_by_side(
        Path(args.baseline).resolve(), tuple(args.tasks.split(",")), args.runs, args.time_limit
    )
    print(result["text"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
