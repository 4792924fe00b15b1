"""The search against the catalog's size:
``python -m bench.catalog_size [--runs N] [--time-limit S] [--tasks A,B] [--catalogs C,D]``.
The shipped ``hebi-x`` (links in 5 extensions: 20 links)
beside copies whose links come in 12 and in 24 extensions (48 and 96 links; each
includes the shipped five, so the kits stay valid), and ``hebi-x-cut`` (4 links cut to
any length from 0.1 to 0.6 m), on the kit tasks, side by side, with link lengths relaxed
(the search's default) and, as the baseline, each link its own branch
(``relax_lengths=False``; not for the cut links, which always slide).

Per row: time to the first valid design, to a design no larger than the kit, and to the
end (proof or time limit), the cost and gap, nodes generated and the search process's
peak memory. Medians over ``--runs`` runs (default 3), each search in a process of its
own (so that the memory is its own).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import resource
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from parts_catalog import CATALOGS_DIR
from parts_catalog.generate import LINK_EXTENSIONS_M, write_hebi_with_extensions

HERE = Path(__file__).resolve().parent
TASKS = ("kit-3dof", "kit-4dof", "kit-5dof", "kit-6dof")
EXTENSIONS_M: dict[str, tuple[float, ...]] = {
    "shipped (5)": LINK_EXTENSIONS_M,
    "12 extensions": (0.1, 0.15, 0.2, 0.25, 0.3, 0.325, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6),
    "24 extensions": tuple(round(0.075 + 0.025 * k, 3) for k in range(24)),  # 0.075-0.65
}
MODES = {"relaxed": True, "each link": False}
CUT = "cut to length"  # the shipped hebi-x-cut, searched relaxed only


def _search(catalog_dir: str, task_name: str, relax: bool, time_limit_s: float) -> dict[str, Any]:
    """One search in this (fresh) process: its figures and the process's peak memory."""
    from core.model.catalog import load_catalog
    from core.model.task import parse_task
    from core.search import SearchOptions, search

    catalog = load_catalog(catalog_dir)
    task = parse_task(json.loads((HERE / "tasks" / f"{task_name}.json").read_text()))
    kit_cost = json.loads((HERE / "tasks" / "index.json").read_text())[task_name]["original_parts"]
    started = time.perf_counter()
    result = search(task, catalog, SearchOptions(time_limit_s=time_limit_s, relax_lengths=relax))
    elapsed = time.perf_counter() - started
    to_kit = next((t for t, cost in result.history if kit_cost and cost <= kit_cost), None)
    return {
        "first_s": result.first_found_s,
        "kit_s": to_kit,
        "end_s": elapsed,
        "status": str(result.status),
        "cost": result.cost,
        "gap": result.progress.gap,
        "generated": result.progress.generated,
        "peak_mib": _peak_mib(),
    }


def _peak_mib() -> float:
    """This process's peak resident memory (MiB): its own address space's high-water
    mark (VmHWM). Not getrusage's ru_maxrss, which on Linux keeps the high-water mark of
    the parent the process was forked from, across the exec of a spawned process."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024  # kB
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # (no procfs)


def _in_own_process(*args: Any) -> dict[str, Any]:
    with mp.get_context("spawn").Pool(1) as pool:
        return pool.apply(_search, args)


def _median(runs: list[dict[str, Any]], key: str) -> float | None:
    values = [r[key] for r in runs if r[key] is not None]
    return statistics.median(values) if len(values) == len(runs) else None


def _seconds(value: float | None) -> str:
    return "—" if value is None else f"{value:.2f} s"


HEADER = (
    "| task | catalog | links | search | first valid | kit size | ends | status | cost "
    "| gap | nodes | peak memory |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
)


def catalog_size_benchmark(
    tasks: tuple[str, ...] = TASKS,
    runs: int = 3,
    time_limit_s: float = 60.0,
    echo: bool = False,
    catalogs: tuple[str, ...] = (*EXTENSIONS_M, CUT),
) -> dict[str, Any]:
    """Every task on every catalog of ``catalogs`` (names of `EXTENSIONS_M`, and `CUT`),
    relaxed and not: rows and a Markdown table (printed row by row with ``echo``)."""
    rows: list[dict[str, Any]] = []
    lines = [HEADER]
    if echo:
        print(HEADER, flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        dirs = {
            name: (str(write_hebi_with_extensions(Path(tmp) / f"c{len(ext)}", ext)), 4 * len(ext))
            for name, ext in EXTENSIONS_M.items()
            if name in catalogs
        }
        if CUT in catalogs:
            dirs[CUT] = (str(CATALOGS_DIR / "hebi-x-cut"), 4)
        for task in tasks:
            for name, (directory, links) in dirs.items():
                for mode, relax in MODES.items():
                    if name == CUT and not relax:
                        continue
                    found = [
                        _in_own_process(directory, task, relax, time_limit_s) for _ in range(runs)
                    ]
                    rows.append({"task": task, "catalog": name, "search": mode, "runs": found})
                    gap = _median(found, "gap")
                    line = (
                        f"| {task} | {name} | {links} | {mode} "
                        f"| {_seconds(_median(found, 'first_s'))} "
                        f"| {_seconds(_median(found, 'kit_s'))} "
                        f"| {_seconds(_median(found, 'end_s'))} | {found[0]['status']} "
                        f"| {statistics.median(r['cost'] for r in found):g} "
                        f"| {'—' if gap is None else f'{gap:g}'} "
                        f"| {statistics.median(r['generated'] for r in found):,.0f} "
                        f"| {statistics.median(r['peak_mib'] for r in found):.0f} MiB |"
                    )
                    lines.append(line)
                    if echo:
                        print(line, flush=True)
    return {"rows": rows, "text": "\n".join(lines)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--time-limit", type=float, default=60.0)
    parser.add_argument("--tasks", default=",".join(TASKS))
    parser.add_argument("--catalogs", default=",".join((*EXTENSIONS_M, CUT)))
    args = parser.parse_args()
    catalog_size_benchmark(
        tuple(args.tasks.split(",")),
        args.runs,
        args.time_limit,
        echo=True,
        catalogs=tuple(args.catalogs.split(",")),
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
