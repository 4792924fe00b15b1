"""``armsynth design``: search for the cheapest arm, show progress, write the package."""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
from pathlib import Path

from core.defaults import DEFAULT_CATALOG, DEFAULT_TIME_LIMIT_S
from core.export.package import package_name, write_package
from core.kinematics.prepared import prepare
from core.model.catalog import get_catalog
from core.model.serial import to_json
from core.model.task import parse_task
from core.search import SearchOptions, SearchProgress, search
from core.search.costs import COST_TOLERANCE
from service.cli.common import EXIT_FAILED, EXIT_OK, BadInput, read_json


def _cost(v: float) -> str:
    return "-" if not math.isfinite(v) else f"{v:.4g}"


class ProgressBar:
    """One line on standard error, rewritten at each report (a terminal), or a line per
    report at most every few seconds (a log). The bar shows the gap closing: how much of
    the best design's cost the proven lower bound has reached (full: proven optimal)."""

    def __init__(self, time_limit_s: float) -> None:
        self.time_limit_s = time_limit_s
        self.tty = sys.stderr.isatty()
        self.last_line = -math.inf
        self.last: SearchProgress | None = None

    @staticmethod
    def closed(p: SearchProgress) -> float:
        """The share of the best cost the lower bound has reached (0 with no design)."""
        if not math.isfinite(p.best_cost) or p.best_cost <= 0:
            return 0.0
        return max(0.0, min(1.0, p.lower_bound / p.best_cost))

    def __call__(self, p: SearchProgress) -> bool:
        self.last = p
        width = 20
        filled = int(width * self.closed(p))
        line = (
            f"[{'#' * filled}{'.' * (width - filled)}] best {_cost(p.best_cost)}  "
            f"lower bound {_cost(p.lower_bound)}  {p.elapsed_s:.1f}/{self.time_limit_s:g} s  "
            f"expanded {p.expanded}  evaluations {p.evaluations}"
        )
        if self.tty:
            print("\r" + line, end="", file=sys.stderr, flush=True)
        elif p.elapsed_s - self.last_line >= 5.0:
            self.last_line = p.elapsed_s
            print(line, file=sys.stderr, flush=True)
        return False

    def close(self) -> None:
        """End the bar with a line that says whether the optimum is proven."""
        if self.tty:
            print(file=sys.stderr)
        p = self.last
        if p is None:
            return
        if not math.isfinite(p.best_cost):
            verdict = "no design found"
        elif p.gap <= COST_TOLERANCE:
            verdict = f"proven optimal at cost {_cost(p.best_cost)}"
        else:
            verdict = (
                f"not proven: best {_cost(p.best_cost)}, lower bound {_cost(p.lower_bound)} "
                f"(gap {_cost(p.gap)})"
            )
        print(f"search ended after {p.elapsed_s:.1f} s: {verdict}", file=sys.stderr, flush=True)


def cmd_design(args: argparse.Namespace) -> int:
    """Search for a design; exit 0 when found, 1 when not."""
    catalog = get_catalog(args.catalog)
    task = parse_task(read_json(args.task, "task"))
    options = SearchOptions(
        epsilon=args.epsilon,
        time_limit_s=args.time_limit,
        seed=args.seed,
        relax_lengths=args.relax_lengths,
    )
    out = Path(args.out) if args.out else Path(package_name(task))
    in_use = out.exists() and (not out.is_dir() or any(out.iterdir()))
    if in_use and not args.force:
        raise BadInput(f"--out: {out} exists and is not empty (--force writes over it)")
    name = package_name(task)
    if out.name != name:
        print(
            f"note: the package is named {name!r}, its folder {out.name!r}: its URDF's "
            f"package://{name}/ mesh URIs resolve where the folder is named as the package "
            "(Pinocchio finds them with the folder's parent in package_dirs; ROS once it "
            "is built and installed)",
            file=sys.stderr,
        )
    prepared = prepare(task, catalog)
    bar = ProgressBar(args.time_limit)
    try:
        result = search(prepared, catalog, options, bar)
    finally:
        bar.close()
    p = result.progress
    if result.design is None:
        print(f"no design found in {p.elapsed_s:.1f} s ({p.evaluations} evaluations)")
        print(f"verdict  {result.verdict()}")
        print(result.message)
        return EXIT_FAILED
    assert result.evaluation is not None
    if out.is_dir():
        shutil.rmtree(out)
    elif out.exists():
        out.unlink()
    write_package(
        out,
        result.design,
        catalog,
        task,
        result.evaluation,
        to_json(result.summary()),
        result.placement,
    )
    print(f"design   {result.design.one_line(catalog)}")
    print(f"cost     {result.cost:g} ({_objective(task.objective)})")
    gap = (
        "0 (proven optimal)" if p.gap <= 1e-9 else f"{p.gap:.4g} (lower bound {p.lower_bound:.4g})"
    )
    print(f"gap      {gap}")
    if result.base is not None:
        print(f"base     {result.base.message}")
    motion = result.evaluation.motion
    if motion is not None and len(motion.segments) > 1:
        segments = ", ".join(f"{s.name} {s.duration_s:.2f} s" for s in motion.segments)
        print(f"cycle    {motion.cycle_time_s:.2f} s: {segments}")
    if result.ties is not None:
        print(f"ties     {result.ties.sentence(motion.cycle_time_s if motion else 0.0)}")
    print(f"verdict  {result.verdict()}")
    if result.acceptance is not None:
        print(f"accepted {result.acceptance.describe()}")
    print(
        f"time     {p.elapsed_s:.1f} s, first design after {result.first_found_s:.2f} s, "
        f"{p.evaluations} evaluations"
    )
    print(f"package  {out}")
    for note in result.notes:
        print(f"note     {note.message}")
    return EXIT_OK


def _objective(objective: object) -> str:
    if isinstance(objective, str):
        return objective
    if isinstance(objective, tuple | list):
        return ", then ".join(str(term) for term in objective)
    return "weights " + json.dumps(objective)


def add_design_command(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    d = commands.add_parser("design", help="search for the cheapest arm that does a task")
    d.add_argument("task", help="task JSON file")
    d.add_argument("--catalog", default=DEFAULT_CATALOG, help="catalog name or directory")
    d.add_argument(
        "--out",
        default=None,
        help="the package directory, written exactly there (default: ./<task>_arm)",
    )
    d.add_argument(
        "--force", action="store_true", help="replace --out when it exists and is not empty"
    )
    d.add_argument(
        "--epsilon",
        type=float,
        default=0.0,
        help="accept designs up to (1 + ε) × the optimum (default 0: optimal)",
    )
    d.add_argument(
        "--time-limit",
        type=float,
        default=DEFAULT_TIME_LIMIT_S,
        help=f"seconds (default {DEFAULT_TIME_LIMIT_S:g})",
    )
    d.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    d.add_argument(
        "--relax-lengths",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="branch on link families with their length free in the scoring IK (default); "
        "--no-relax-lengths scores every link length as its own branch",
    )
    d.set_defaults(func=cmd_design)
