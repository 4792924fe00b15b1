"""``python -m bench.timor [--budget S] [--runs N]``: armsynth's search beside timor-python's
own configuration search, on the same module set and tasks.

The module set is Timor's IMPROV (it ships in Timor's wheel), each module but the base
given a cost of 1, so that both tools minimise the number of modules; armsynth searches
its conversion (`core.interop.timor_modules`) with the objective ``price``. The tasks
are Timor tasks (reach goals made where known IMPROV assemblies reach, one with a box
in the way, one with the tool's orientation held), converted for armsynth by
`core.interop.timor_tasks`. Each search runs in a process of its own with the same
budget: armsynth's A* (its time limit), Timor's exhaustive assembly iterator
(``Science2019``, at most 6 joints and 2 links between joints: armsynth's 3 parts in a
row, as a module's last body is a part) and its genetic algorithm, each assembly
checked by Timor's IK with the task's constraints. Each result is checked by the other
tool: armsynth's design, at its joint values, by Timor (every goal's tolerance and the
task's constraints); Timor's assembly by armsynth's evaluator.

Timor runs in ``.venv-timor`` (``./scripts/test.sh`` makes it); `bench/timor/peer.py`
is its side.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import shutil
import subprocess
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from bench.figures import median_of_all, seconds
from core.interop.timor_modules import ConvertedCatalog, convert_modules
from core.interop.timor_tasks import convert_task
from core.kinematics.arm import ArmContext, build_arm, tcp_pose
from core.model.catalog import load_catalog
from core.model.design import Design

ROOT = Path(__file__).resolve().parents[2]
PEER = Path(__file__).resolve().parent / "peer.py"
ORACLE = ROOT / "tests" / "oracles" / "timor_oracle.py"
MAX_DOF = 6
MAX_LINKS_BETWEEN_JOINTS = 2

# name: (the assembly the goals are made with, its joint values at each goal, the end
# effector, tolerances (r_sph m, Theta_R rad or None), a box obstacle (centre, size) or None)
TASKS: dict[str, tuple[list[str], list[list[float]], str, tuple[float, float | None], Any]] = {
    "two reach goals": (
        ["1", "21", "14", "22", "16"],
        [[0.3, 0.6, -0.5, 0.8], [-0.8, 0.4, 0.3, -0.6]],
        "16",
        (0.01, None),
        None,
    ),
    "three reach goals, a box in the way": (
        ["1", "23", "5", "29", "7", "12"],
        [[0.5, 0.5, -0.6, 0.7], [1.2, 0.3, -0.5, 0.4], [-0.6, 0.4, -0.6, 0.6]],
        "12",
        (0.01, None),
        ([0.5, -0.3, 0.2], [0.15, 0.15, 0.4]),
    ),
    "two poses, orientation held": (
        ["1", "21", "14", "22", "15", "23", "16"],
        [[0.2, 0.5, -0.3, 0.9, 0.4, -0.2], [-0.6, 0.3, 0.6, 0.5, -0.7, 0.3]],
        "16",
        (0.01, 0.1),
        None,
    ),
}


def timor_python() -> Path:
    """The interpreter of ``.venv-timor``."""
    path = Path(os.environ.get("ARMSYNTH_TIMOR_PYTHON", ROOT / ".venv-timor" / "bin" / "python"))
    if not path.exists():
        raise SystemExit(f"no timor-python environment at {path}: ./scripts/test.sh makes it")
    return path


def _timor(script: Path, request: dict[str, Any], timeout_s: float) -> Any:
    done = subprocess.run(
        [str(timor_python()), str(script)],
        input=json.dumps(request),
        capture_output=True,
        text=True,
        timeout=timeout_s,
        check=False,
    )
    if done.returncode != 0:
        raise RuntimeError(f"timor-python failed: {done.stderr[-2000:]}")
    return json.loads(done.stdout)


def improv_with_costs(out: Path) -> Path:
    """A copy of Timor's IMPROV (its meshes beside it) with each module but the base at
    a cost of 1; its modules.json."""
    source = Path(_timor(ORACLE, {"do": "module_dbs"}, 300)["IMPROV"]).parent
    shutil.copytree(source, out / "IMPROV")
    path = out / "IMPROV" / "modules.json"
    data = json.loads(path.read_text())
    for module in data["modules"]:
        module["header"]["cost"] = 0.0 if module["header"]["ID"] == "1" else 1.0
    path.write_text(json.dumps(data))
    return path


def _pose_rows(m: np.ndarray) -> list[list[float]]:
    return [[float(v) for v in row] for row in m]


def timor_task(name: str, converted: ConvertedCatalog) -> dict[str, Any]:
    """The Timor task ``name`` of `TASKS`: its goals where the assembly's tcp is."""
    modules, qs, _, (radius, angle), box = TASKS[name]
    catalog = load_catalog(converted.directory)
    design = Design.of(converted.chain(modules))
    arm = build_arm(list(zip(design.parts(catalog), design.chain, strict=True)), ArmContext())
    goals = []
    for k, q in enumerate(qs):
        projections, tolerances = ["r_sph"], [[0.0, radius]]
        if angle is not None:
            projections.append("Theta_R")
            tolerances.append([0.0, angle])
        pose = tcp_pose(arm, np.array(q, dtype=float))
        goals.append(
            {
                "ID": f"goal_{k + 1}",
                "type": "reach",
                "goalPose": {
                    "nominal": _pose_rows(pose),
                    "toleranceProjection": projections,
                    "tolerance": tolerances,
                },
            }
        )
    obstacles = []
    if box is not None:
        centre, size = box
        obstacles.append(
            {
                "ID": "box",
                "collision": {
                    "type": "box",
                    "parameters": dict(zip("xyz", size, strict=True)),
                    "pose": _pose_rows(np.block([[np.eye(3), np.c_[centre]], [0, 0, 0, 1]])),
                },
            }
        )
    ident = name.replace(" ", "_").replace(",", "")
    return {
        "header": {"ID": ident, "taskName": name},
        "obstacles": obstacles,
        "goals": goals,
        "constraints": [
            {"type": "joint", "parts": ["q", "dq", "tau"]},
            {"type": "collisionFree"},
        ],
    }


def _armsynth_search(task: dict[str, Any], catalog_dir: str, budget_s: float) -> dict[str, Any]:
    """One armsynth search (in a process of its own); times in s from before preparing."""
    from core.kinematics.prepared import prepare
    from core.model.catalog import get_catalog
    from core.model.task import parse_task
    from core.search import SearchOptions, search

    catalog = get_catalog(catalog_dir)
    started = time.perf_counter()
    prepared = prepare(parse_task(task), catalog)
    options = SearchOptions(time_limit_s=budget_s, max_dof=MAX_DOF, max_connectors_in_row=3)
    result = search(prepared, catalog, options)
    elapsed = time.perf_counter() - started
    out: dict[str, Any] = {
        "first_s": result.first_found_s,
        "elapsed_s": elapsed,
        "cost": result.cost if result.design is not None else None,
        "proven": bool(result.proven),
        "design": list(result.design.part_ids) if result.design is not None else None,
        "q": {},
    }
    if result.design is not None and result.evaluation is not None:
        for trajectory in result.evaluation.trajectories:
            out["q"][trajectory.name] = list(trajectory.frames[0].q_rad)
    return out


def _armsynth_verdict(
    modules: list[str], task: dict[str, Any], converted: ConvertedCatalog
) -> tuple[bool, list[str]]:
    """armsynth's evaluator's verdict on a Timor assembly, and its reasons."""
    from core.evaluation.solve import evaluate
    from core.kinematics.prepared import prepare
    from core.model.catalog import get_catalog
    from core.model.task import parse_task

    catalog = get_catalog(str(converted.directory))
    design = Design.of(converted.chain(modules))
    evaluation = evaluate(design, prepare(parse_task(task), catalog))
    return bool(evaluation.ok), [r.message for r in evaluation.reasons]


def _modules_of(part_ids: list[str], converted: ConvertedCatalog) -> list[str]:
    module_of = {p: m for m, parts in converted.parts_of.items() for p in parts}
    out: list[str] = []
    for pid in part_ids:
        module = module_of[pid]
        if pid == converted.parts_of[module][0]:
            out.append(module)
    return out


def run_task(
    name: str,
    converted: ConvertedCatalog,
    modules_json: Path,
    work: Path,
    budget_s: float,
    seed: int,
    algorithms: tuple[str, ...] = ("exhaustive", "ga"),
) -> dict[str, Any]:
    """armsynth's search and Timor's (``algorithms``) on one task, each result checked by
    the other tool."""
    timor = timor_task(name, converted)
    task_path = work / f"{timor['header']['ID']}.json"
    task_path.write_text(json.dumps(timor))
    ours = convert_task(task_path, TASKS[name][2], objective="price").task
    with ProcessPoolExecutor(1, mp_context=mp.get_context("spawn")) as pool:
        mine = pool.submit(_armsynth_search, ours, str(converted.directory), budget_s).result()
    row: dict[str, Any] = {"armsynth": mine}
    if mine["design"] is not None:
        modules = _modules_of(mine["design"], converted)
        checked = _timor(
            PEER,
            {"do": "validate", "modules_json": str(modules_json), "task_json": str(task_path),
             "modules": modules, "q": mine["q"]},
            600,
        )  # fmt: skip
        mine["modules"] = modules
        mine["timor_accepts"] = all(g["pose"] and g["constraints"] for g in checked.values())
        mine["timor_verdict"] = checked
    for algorithm in algorithms:
        found = _timor(
            PEER,
            {"do": "search", "modules_json": str(modules_json), "task_json": str(task_path),
             "algorithm": algorithm, "budget_s": budget_s, "end_effector": TASKS[name][2],
             "max_dof": MAX_DOF, "max_links_between_joints": MAX_LINKS_BETWEEN_JOINTS,
             "seed": seed},
            budget_s * 4 + 600,
        )  # fmt: skip
        best = found["best"]
        if best is not None:
            ok, reasons = _armsynth_verdict(best["modules"], ours, converted)
            found["armsynth_accepts"], found["armsynth_reasons"] = ok, reasons
        row[algorithm] = found
    return row


def _cell(values: list[Any]) -> str:
    found = [v for v in values if v is not None]
    return "—" if not found else f"{median_of_all(found):g}"


def _checked(values: list[bool | None]) -> str:
    said = [v for v in values if v is not None]
    return "—" if not said else f"{sum(said)}/{len(said)}"


def timor_benchmark(runs: int, budget_s: float) -> dict[str, Any]:
    """The table, as text and figures."""
    rows: dict[str, list[dict[str, Any]]] = {}
    with tempfile.TemporaryDirectory(prefix="bench-timor-") as tmp:
        work = Path(tmp)
        modules_json = improv_with_costs(work)
        converted = convert_modules(modules_json, work / "catalog", name="improv")
        for name in TASKS:
            rows[name] = [
                run_task(name, converted, modules_json, work, budget_s, seed)
                for seed in range(runs)
            ]
            print(name, json.dumps(rows[name][-1], default=str)[:800], flush=True)
    lines = [
        f"Budget {budget_s:g} s a search, each in a process of its own; {runs} run(s), "
        "medians. Cost: modules but the base. 'checked by the other': armsynth's design "
        "at its joint values accepted by Timor (each goal's tolerance, the task's "
        "constraints), Timor's assembly accepted by armsynth's evaluator.",
        "",
        "| task | search | first valid | best cost | proven | ended after | checked by the other |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, results in rows.items():
        for tool, label in (
            ("armsynth", "armsynth A*"),
            ("exhaustive", "Timor, exhaustive (Science2019)"),
            ("ga", "Timor, genetic algorithm"),
        ):
            runs_of = [r[tool] for r in results]
            first = median_of_all([r["first_s"] for r in runs_of])
            if tool == "armsynth":
                costs = [r["cost"] for r in runs_of]
                proven = [r["proven"] for r in runs_of]
                checks = [r.get("timor_accepts") for r in runs_of]
            else:
                costs = [r["best"]["cost"] if r["best"] else None for r in runs_of]
                proven = [r["exhausted"] for r in runs_of]
                checks = [r.get("armsynth_accepts") for r in runs_of]
            lines.append(
                f"| {name} | {label} | {seconds(first)} | {_cell(costs)} "
                f"| {sum(proven)}/{len(proven)} "
                f"| {seconds(median_of_all([r['elapsed_s'] for r in runs_of]))} "
                f"| {_checked(checks)} |"
            )
    return {"rows": rows, "text": "\n".join(lines) + "\n"}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=1)
    parser.add_argument("--budget", type=float, default=60.0, help="s a search")
    parser.add_argument("--json", help="also write the runs and the table here")
    args = parser.parse_args()
    result = timor_benchmark(args.runs, args.budget)
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1, default=str) + "\n")
    print(result["text"])
    return 0
