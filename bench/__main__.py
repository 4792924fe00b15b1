"""``python -m bench [--quick] [--runs N] [--time-limit S]``: the benchmark table.

Every solver runs on every task in the same run, side by side; each figure is the
median of ``--runs`` runs, with the spread (min-max) of the times. Writes
``bench/RESULTS.md`` (the table and the machine), ``bench/results.json`` (raw runs) and
``bench/time_vs_dof.png`` (time to a kit-sized design against DoF, per solver).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from bench.budget import budget_benchmark
from bench.catalog_size import TASKS as SIZE_TASKS
from bench.catalog_size import catalog_size_benchmark
from bench.cycle import cycle_benchmark
from bench.dynamics import dynamics_benchmark
from bench.evaluator import evaluator_benchmark
from bench.figures import median_of_all
from bench.long_paths import long_paths_benchmark
from bench.placement import placement_benchmark
from bench.queue import queue_benchmark
from bench.queue import table as queue_table
from bench.recall import recall_benchmark
from bench.service import service_benchmark
from bench.timor.compare import timor_benchmark
from bench.web import web_benchmark
from core.kinematics.ik import IkOptions
from core.model.catalog import get_catalog
from core.model.task import parse_task
from core.search import SearchOptions, SearchProgress, search

HERE = Path(__file__).resolve().parent
SOLVERS: dict[str, dict[str, Any]] = {
    "armsynth ε=0": {"strategy": "astar", "epsilon": 0.0},
    "armsynth ε=1": {"strategy": "astar", "epsilon": 1.0},
    "method f=g+λ·IK (λ=100/m)": {"strategy": "weighted", "weight": 100.0},
    "uniform cost": {"strategy": "uniform"},
    "greedy IK": {"strategy": "greedy"},
}
QUICK_TASKS = ("arc-1dof", "kit-3dof", "kit-4dof", "weld-seam")
DYNAMICS_TASKS = (
    "arc-1dof",
    "kit-3dof",
    "kit-4dof",
    "kit-5dof",
    "weld-seam",
    "window-seal",
    "pick-place",
)
DYNAMICS_QUICK = ("arc-1dof", "kit-3dof", "weld-seam")
UNBATCHED = "armsynth ε=0, one design at a time"
QUICK_ONLY = "armsynth ε=0, quick acceptance only"
ONE_NODE = "armsynth ε=0, one node a step"
TWO_CORES = "armsynth ε=0, 2 processes"
EACH_LENGTH = "armsynth ε=0, each link length"
# side-by-side baselines of the speed pass, on a few tasks
EXTRA: dict[str, tuple[dict[str, Any], tuple[str, ...]]] = {
    UNBATCHED: (  # children scored one by one by the Pinocchio evaluator
        {
            "strategy": "astar",
            "batched_scoring": False,
            "expansion_batch": 1,
            "quick": dataclasses.replace(SearchOptions().quick, ik=IkOptions(), seeds=2),
            "thorough": None,
        },
        ("arc-1dof", "kit-3dof", "kit-4dof", "weld-seam"),
    ),
    ONE_NODE: (
        {"strategy": "astar", "expansion_batch": 1},
        ("kit-3dof", "kit-4dof", "kit-6dof", "weld-seam"),
    ),
    TWO_CORES: (
        {"strategy": "astar", "processes": 2},
        ("kit-4dof", "kit-5dof", "window-seal"),
    ),
    EACH_LENGTH: (
        {"strategy": "astar", "relax_lengths": False},
        ("kit-3dof", "kit-4dof", "kit-5dof", "kit-6dof", "weld-seam", "window-seal", "pick-place"),
    ),
    QUICK_ONLY: (  # the acceptance test before the thorough score: the quick score gates
        {"strategy": "astar", "thorough": None, "relax_lengths": False},
        ("kit-3dof", "kit-4dof", "kit-5dof", "kit-6dof", "weld-seam", "window-seal", "pick-place"),
    ),
}


def run_one(
    task: dict[str, Any], solver: dict[str, Any], time_limit_s: float, original_parts: int | None
) -> dict[str, Any]:
    """One search; times in s, costs in the task objective's unit."""
    catalog = get_catalog("hebi-x")
    reached_original: list[float] = []
    started = time.perf_counter()

    def watch(p: SearchProgress) -> bool:
        if original_parts is not None and not reached_original and p.best_cost <= original_parts:
            reached_original.append(time.perf_counter() - started)
        return False

    result = search(
        parse_task(task),
        catalog,
        SearchOptions(time_limit_s=time_limit_s, progress_interval_s=0.05, **solver),
        watch,
    )
    total = time.perf_counter() - started
    if original_parts is not None and not reached_original and result.cost <= original_parts:
        reached_original.append(total)
    p = result.progress
    return {
        "found": result.design is not None,
        "valid": bool(result.evaluation and result.evaluation.ok and result.design),
        "cost": result.cost if result.design else None,
        "lower_bound": p.lower_bound if math.isfinite(p.lower_bound) else None,
        "gap": p.gap if result.design and math.isfinite(p.gap) else None,
        "status": str(result.status),
        "first_s": result.first_found_s,
        "original_s": reached_original[0] if reached_original else None,
        "total_s": total,
        "expanded": p.expanded,
        "evaluations": p.evaluations,
        "evals_per_s": p.evaluations / total if total > 0 else 0.0,
        "design": result.design.one_line(catalog) if result.design else None,
    }


def _spread(values: list[float | None]) -> str:
    known = [v for v in values if v is not None]
    if len(known) < 2:
        return ""
    return f" ({min(known):.2f}–{max(known):.2f})"


def _fmt(v: float | None, digits: int = 2) -> str:
    return "—" if v is None else f"{v:.{digits}f}"


def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Medians over runs (a time is known only when every run has it)."""
    out: dict[str, Any] = {
        "found": f"{sum(r['found'] for r in runs)}/{len(runs)}",
        "valid": all(r["valid"] for r in runs if r["found"]),
    }
    for key in (
        "cost",
        "gap",
        "first_s",
        "original_s",
        "total_s",
        "expanded",
        "evaluations",
        "evals_per_s",
    ):
        out[key] = median_of_all([r[key] for r in runs])
    for key in ("first_s", "original_s", "total_s"):
        out[key + "_spread"] = _spread([r[key] for r in runs])
    out["design"] = runs[0]["design"]
    return out


def machine() -> str:
    cpu = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (
        f"{os.cpu_count()} cores ({cpu}), {platform.system()} {platform.release()}, "
        f"Python {platform.python_version()}, numpy {np.__version__}, "
        f"pinocchio {pin.__version__}"
    )


def table(summary: dict[str, dict[str, dict[str, Any]]], index: dict[str, Any]) -> str:
    lines = [
        "| task | DoF | solver | found | cost | gap | first valid s | ≤ original parts s "
        "| total s | expanded | evaluations | evals/s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for task, solvers in summary.items():
        dof = index[task]["dof"]
        for name, s in solvers.items():
            lines.append(
                f"| {task} | {dof if dof is not None else '—'} | {name} | {s['found']} | "
                f"{_fmt(s['cost'], 0)} | {_fmt(s['gap'], 0)} | "
                f"{_fmt(s['first_s'])}{s['first_s_spread']} | "
                f"{_fmt(s['original_s'])}{s['original_s_spread']} | "
                f"{_fmt(s['total_s'])}{s['total_s_spread']} | {_fmt(s['expanded'], 0)} | "
                f"{_fmt(s['evaluations'], 0)} | {_fmt(s['evals_per_s'], 0)} |"
            )
    return "\n".join(lines)


def plot(summary: dict[str, dict[str, dict[str, Any]]], index: dict[str, Any], path: Path) -> None:
    """Time against DoF per solver: to a first valid design, and to a kit-sized one."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
    kits = sorted((t for t in summary if t.startswith("kit-")), key=lambda t: index[t]["dof"])
    for ax, key, title in (
        (axes[0], "first_s", "first valid design"),
        (axes[1], "original_s", "a design with ≤ the kit's parts"),
    ):
        for solver in SOLVERS:
            points = [
                (index[t]["dof"], summary[t][solver][key]) for t in kits if solver in summary[t]
            ]
            ax.plot(
                [d for d, _ in points],
                [v if v is not None else float("nan") for _, v in points],
                marker="o",
                label=solver,
            )
        ax.set_yscale("log")
        ax.set_xticks(sorted({index[t]["dof"] for t in kits}))
        ax.set_xlabel("DoF of the kit the trajectory comes from")
        ax.set_title(f"time to {title}")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("s, median (no point: not within the time limit)")
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def _ratio_lines(
    summary: dict[str, dict[str, dict[str, Any]]], first: str, second: str, key: str
) -> list[str]:
    lines = []
    for task, solvers in summary.items():
        a, b = solvers.get(first), solvers.get(second)
        if a is None or b is None or a[key] is None or b[key] is None or b[key] == 0:
            continue
        lines.append(f"| {task} | {a[key]:.2f} | {b[key]:.2f} | {a[key] / b[key]:.2f}× |")
    return lines


def report(
    raw: dict[str, dict[str, list[dict[str, Any]]]],
    evaluator: dict[str, Any],
    about: str,
    runs: int,
    limit: float,
    quick: bool,
    dynamics: dict[str, Any] | None = None,
    recall: dict[str, Any] | None = None,
    sizes: dict[str, Any] | None = None,
) -> str:
    """RESULTS.md from the raw runs."""
    index = json.loads((HERE / "tasks" / "index.json").read_text())
    summary = {t: {s: summarise(r) for s, r in solvers.items()} for t, solvers in raw.items()}
    speed = {
        key: _ratio_lines(summary, UNBATCHED, "armsynth ε=0", key)
        for key in ("first_s", "original_s", "total_s")
    }
    batching = {
        key: _ratio_lines(summary, ONE_NODE, "armsynth ε=0", key) for key in ("first_s", "total_s")
    }
    cores = _ratio_lines(summary, TWO_CORES, "armsynth ε=0", "evals_per_s")
    thorough = {
        key: _ratio_lines(summary, "armsynth ε=0", QUICK_ONLY, key)
        for key in ("first_s", "total_s")
    }
    text = f"""# Benchmark results{" (quick)" if quick else ""}

Regenerated by `python -m bench{" --quick" if quick else ""}`. Machine and date: {about}. Each
figure is the median of {runs} run(s) (spread min–max in brackets), with a time limit of
{limit:g} s per search. Costs count parts (objective `count`, base excluded); "gap" is
cost minus the proven lower bound; "≤ original parts" is the time to a design with no
more parts than the one the trajectory was made from. One process unless said.

{table(summary, index)}
"""
    if any(speed.values()):
        text += """
## Batched scoring against one design at a time

The search scoring one design at a time (a node's children scored one by one by the
Pinocchio evaluator from q = 0 and one random start, every chain tracked along the
trajectory, the scoring IK run to 1% improvement, one node expanded a step) against the
default (the children of 8 nodes scored in one numpy batch, from q = 0 and their
parent's solution, a chain tracked only once it reaches the first frame, the scoring IK
stopped below 5% improvement), in the same run (s, median); the rest of the search is
the same in both:
"""
        for key, title in (
            ("first_s", "first valid design"),
            ("original_s", "a design no bigger than the original"),
            ("total_s", "the whole search (proven optimal unless at the time limit)"),
        ):
            if speed[key]:
                text += (
                    f"\nTime to {title}:\n\n| task | one at a time s | batched s | speed-up |\n"
                    "|---|---|---|---|\n" + "\n".join(speed[key]) + "\n"
                )
    if any(batching.values()):
        text += """
## Expanding several nodes a step

One node expanded a step, against 8 (their children scored in one batch; same bounds,
same guarantee), s, median; a total near the time limit says only that neither proved
the optimum:
"""
        for key, title in (("first_s", "first valid design"), ("total_s", "the whole search")):
            if batching[key]:
                text += (
                    f"\nTime to {title}:\n\n| task | one node s | 8 nodes s | speed-up |\n"
                    "|---|---|---|---|\n" + "\n".join(batching[key]) + "\n"
                )
    if cores:
        text += (
            """
## One core or two

Evaluations per second of the A* with each batch split over two processes, against one:

| task | 2 processes | 1 process | ratio |
|---|---|---|---|
"""
            + "\n".join(cores)
            + """

A ratio near or below 1 means two cores do not pay at this grain: a batch (the children
of 8 nodes) takes a few milliseconds, mostly per-call numpy overhead, which splitting it
does not halve, plus the round trip to the helper process and, once per search, starting
it (about 0.4 s, which is why the first design comes later with two). The service uses
both cores by running two jobs at once (two workers), which does pay.
"""
        )
    if recall is not None:
        text += f"""
## Recall of the acceptance test

{recall["text"]}
"""
    if any(thorough.values()):
        text += """
## What the thorough score costs the search

The search with the default acceptance test (a completion the quick score turns away
is scored thoroughly before the bound passes its cost) against the quick score alone,
in the same run (s, median; the ratio is with / without):
"""
        for key, title in (("first_s", "first valid design"), ("total_s", "the whole search")):
            if thorough[key]:
                text += (
                    f"\nTime to {title}:\n\n| task | with s | without s | ratio |\n"
                    "|---|---|---|---|\n" + "\n".join(thorough[key]) + "\n"
                )
    text += f"""
## The evaluator alone

{evaluator["text"]}"""
    if dynamics is not None:
        text += f"""

## The dynamic checks

{dynamics["text"]}
"""
    if sizes is not None:
        text += (
            "\n## Catalog size\n\nThe kit tasks on the shipped catalog and on copies with "
            "links in 12 and 24 extensions, lengths relaxed and each link its own branch "
            f"(`python -m bench.catalog_size`; median of {runs}, {limit:g} s a search):\n\n"
            + sizes["text"]
            + "\n"
        )
    return text


# the benchmarks of the whole product beside the search's: title, what it runs, the key
# in results.json
PRODUCT_SECTIONS = (
    (
        "Whole cycles",
        "`python -m bench.cycle`: the two cycle examples, the bench's three reach goals in an "
        "enclosure mesh as listed, in any order and from a home, and the 918-pose window "
        "under count and count-then-cycle-time, searched (30 s limit)",
        "cycle",
    ),
    (
        "Where the base stands",
        "`python -m bench.placement`: kit motions with the base fixed and free in a box of "
        "0.4 m edges (alone, on a 1 cm grid, with a yaw range, the centre preferred), the "
        "box centred where the motion was made and 0.15 m off it along x, y and z",
        "placement",
    ),
    (
        "Long paths",
        "`python -m bench.long_paths`: the window outline (`examples/window-seal`, its "
        "frame a mesh obstacle, the tool axis free) resampled to 62, 230 and 918 poses, "
        "one search each (90 s limit)",
        "long_paths",
    ),
    (
        "A peer: timor-python",
        "`python -m bench.timor --budget 30 --runs 3`: armsynth's A* beside Timor's "
        "exhaustive iterator and genetic algorithm on Timor's IMPROV module set (each "
        "module but the base at a cost of 1), Timor tasks made where IMPROV assemblies "
        "reach, each search in a process of its own",
        "timor",
    ),
    (
        "The queue",
        "`python -m bench.queue`: SQLite (polled every 0.05 s) and PostgreSQL 15 "
        "(LISTEN/NOTIFY) side by side, medians of 3",
        "queue",
    ),
    (
        "The service",
        "`python -m bench.service`: a real server with one worker on loopback",
        "service",
    ),
    (
        "The web app",
        "`python -m bench.web`: each page loaded in headless Chromium on loopback",
        "web",
    ),
)


def product_sections(data: dict[str, Any]) -> str:
    """The sections of RESULTS.md for the long paths, the queue, the service and the web
    app, from their entries in ``data`` (results.json)."""
    text = ""
    for title, how, key in PRODUCT_SECTIONS:
        if data.get(key):
            text += f"\n## {title}\n\n{how}:\n\n{data[key]['text']}\n"
    return text


def budget_section(budget: dict[str, Any]) -> str:
    """The budget benchmark's section of RESULTS.md (`bench.budget`)."""
    return (
        "\n## The time limit and cancel, on tasks the search was not tuned on\n\n"
        "`python -m bench.budget` (`bench/unseen.py`: an unreachable seam, long reach, "
        "reach goals in an enclosure mesh, a 918-pose outline, kit motions on a base "
        "plate).\n\n" + str(budget["text"])
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench")
    parser.add_argument("--quick", action="store_true", help="a subset, one run, under 2 min")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--time-limit", type=float, default=20.0, help="s per search")
    parser.add_argument("--out", default=str(HERE))
    parser.add_argument(
        "--report-only",
        metavar="RESULTS_JSON",
        help="rebuild RESULTS.md from a results JSON without running",
    )
    args = parser.parse_args(argv)
    if args.report_only:
        data = json.loads(Path(args.report_only).read_text())
        quick = Path(args.report_only).name.endswith("-quick.json")
        text = report(
            data["raw"],
            data["evaluator"],
            f"{data['machine']}, {data['date']}" if data.get("date") else data["machine"],
            data["runs"],
            data["time_limit_s"],
            quick,
            data.get("dynamics"),
            data.get("recall"),
            data.get("catalog_size"),
        )
        if data.get("budget"):
            text += budget_section(data["budget"])
        text += product_sections(data)
        (Path(args.out) / f"RESULTS{'-quick' if quick else ''}.md").write_text(text)
        index = json.loads((HERE / "tasks" / "index.json").read_text())
        rebuilt = {
            t: {n: summarise(r) for n, r in solvers.items()} for t, solvers in data["raw"].items()
        }
        plot(rebuilt, index, Path(args.out) / f"time_vs_dof{'-quick' if quick else ''}.png")
        print(text)
        return 0
    index = json.loads((HERE / "tasks" / "index.json").read_text())
    date = time.strftime("%Y-%m-%d", time.gmtime())
    names = list(QUICK_TASKS) if args.quick else list(index)
    runs = 1 if args.quick else args.runs
    limit = min(args.time_limit, 5.0) if args.quick else args.time_limit
    raw: dict[str, dict[str, list[dict[str, Any]]]] = {}
    summary: dict[str, dict[str, dict[str, Any]]] = {}
    for task_name in names:
        task = json.loads((HERE / "tasks" / f"{task_name}.json").read_text())
        raw[task_name] = {}
        summary[task_name] = {}
        solvers = dict(SOLVERS)
        for extra_name, (extra, extra_tasks) in EXTRA.items():
            if task_name in extra_tasks:
                solvers[extra_name] = extra
        for solver_name, solver in solvers.items():
            results = [
                run_one(task, solver, limit, index[task_name]["original_parts"])
                for _ in range(runs)
            ]
            raw[task_name][solver_name] = results
            summary[task_name][solver_name] = summarise(results)
            s = summary[task_name][solver_name]
            print(
                f"{task_name:17s} {solver_name:27s} found {s['found']} cost {_fmt(s['cost'], 0)} "
                f"first {_fmt(s['first_s'])} s total {_fmt(s['total_s'])} s",
                flush=True,
            )
    evaluator = evaluator_benchmark(runs=max(3, runs))
    dynamics = dynamics_benchmark(
        list(DYNAMICS_QUICK if args.quick else DYNAMICS_TASKS), runs, limit
    )
    recall = (
        recall_benchmark(joints=(3, 4, 5, 6), seeds=(0,), per_seed=20, obstacles=(False,))
        if args.quick
        else recall_benchmark()
    )
    print(recall["text"], flush=True)
    sizes = catalog_size_benchmark(
        ("kit-3dof", "kit-4dof") if args.quick else SIZE_TASKS, runs, limit
    )
    print(sizes["text"], flush=True)
    budget = budget_benchmark(1 if args.quick else runs, min(limit, 10.0))
    print(budget["text"], flush=True)
    product: dict[str, Any] = {}
    if not args.quick:  # each starts servers or runs long searches
        product["long_paths"] = long_paths_benchmark()
        rows = queue_benchmark()
        product["queue"] = {"rows": rows, "text": queue_table(rows)}
        product["service"] = service_benchmark()
        product["web"] = web_benchmark()
        product["placement"] = placement_benchmark(runs, 60.0)
        product["cycle"] = cycle_benchmark(runs, 30.0)
        product["timor"] = timor_benchmark(runs, 30.0)
        print(product_sections(product), flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    suffix = "-quick" if args.quick else ""
    (out / f"results{suffix}.json").write_text(
        json.dumps(
            {
                "machine": machine(),
                "date": date,
                "runs": runs,
                "time_limit_s": limit,
                "raw": raw,
                "evaluator": evaluator,
                "dynamics": dynamics,
                "recall": recall,
                "catalog_size": sizes,
                "budget": budget,
                **product,
            },
            indent=1,
        )
        + "\n"
    )
    plot(summary, index, out / f"time_vs_dof{suffix}.png")
    about = f"{machine()}, {date}"
    text = report(raw, evaluator, about, runs, limit, args.quick, dynamics, recall, sizes)
    text += budget_section(budget) + product_sections(product)
    (out / f"RESULTS{suffix}.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
