"""Helpers shared by tests: designs of the HEBI kits, trajectories made by FK, and the
brute-force oracle of the search on tiny catalogs."""

from __future__ import annotations

import dataclasses
import functools
import itertools
import json
import math
import shutil
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from core.errors import InvalidDesign
from core.kinematics.arm import ArmContext, build_arm, tcp_pose
from core.kinematics.prepared import PreparedTask, prepare
from core.model.catalog import Catalog, Connection, load_catalog
from core.model.design import Design, check_design
from core.model.objective import part_cost
from core.model.parts import PartKind
from core.model.task import Task, parse_task
from core.model.transforms import IDENTITY, Pose
from core.search import SearchOptions
from core.search.acceptance import acceptance_test
from jobs.db import make_engine, sqlite_url
from parts_catalog import CATALOGS_DIR
from worker.main import warm_up, work
from worker.pool import WorkerOptions

ROOT = Path(__file__).resolve().parent.parent
KITS = ("A-2085-03", "A-2085-04", "A-2085-05", "A-2085-06")
PACKAGE_EXAMPLES = ("arc-1dof", "weld-seam", "window-seal", "pick-place")  # examples/*.json


def example_task(example: str) -> Task:
    """The task of ``examples/<example>.json``."""
    return parse_task(json.loads((ROOT / "examples" / f"{example}.json").read_text()))


# a design that does the weld-seam example (a 4-joint arm with the torch)
WELD_SEAM_PARTS = (
    "base-plate",
    "X5-1",
    "link-250-90",
    "X5-4",
    "link-325-180",
    "X5-1",
    "X5LightRight",
    "X5-1",
    "welding-torch",
)


def kit(name: str, catalog: Catalog, end_effector: str | None = None) -> Design:
    """A shipped HEBI kit design, optionally with another end effector."""
    data = json.loads((CATALOGS_DIR / "hebi-x" / "kits" / f"{name}.json").read_text())
    design = Design.from_json({"parts": data["parts"]}, catalog)
    if end_effector is None:
        return design
    return Design((*design.chain[:-1], design.chain[-1].__class__(end_effector)))


def smooth_motion(
    q0: NDArray[np.float64], amplitude: NDArray[np.float64], frames: int
) -> list[NDArray[np.float64]]:
    """Joint values along q0 + amplitude · sin(π s), s in [0, 1]."""
    return [q0 + amplitude * np.sin(np.pi * k / (frames - 1)) for k in range(frames)]


def fk_frames(
    design: Design,
    catalog: Catalog,
    qs: list[NDArray[np.float64]],
    base: Pose = IDENTITY,
    times: list[float] | None = None,
) -> list[dict[str, Any]]:
    """Task frames: the tool poses of ``design`` at each of ``qs``."""
    arm = build_arm(
        list(zip(design.parts(catalog), design.chain, strict=True)),
        ArmContext(base_in_world=base.matrix()),
    )
    frames = []
    for k, q in enumerate(qs):
        pose = Pose.from_matrix(tcp_pose(arm, q))
        frame: dict[str, Any] = {"xyz": list(pose.xyz_m), "quat_xyzw": list(pose.quat_xyzw)}
        if times is not None:
            frame["t"] = times[k]
        frames.append(frame)
    return frames


TINY_3R = ["tbase", "J1", "elbow", "J1", "rod-200", "J1", "tip"]


def tiny_3r_frames(tiny: Catalog, base: Pose | None = None) -> list[dict[str, Any]]:
    """12 frames of a smooth motion of the tiny 3-joint arm `TINY_3R` with its base at
    ``base`` (the world origin by default)."""
    qs = smooth_motion(np.array([0.3, 0.8, -0.6]), np.array([0.4, 0.3, 0.5]), 12)
    return fk_frames(Design.of(TINY_3R), tiny, qs, base or IDENTITY)


def task_json(end_effector: str, frames: list[dict[str, Any]], **extra: Any) -> dict[str, Any]:
    """A one-trajectory task around ``frames``."""
    task: dict[str, Any] = {
        "name": "test",
        "end_effector": end_effector,
        "trajectories": [{"name": "path", "frames": frames}],
    }
    task.update(extra)
    return task


def enumerate_designs(catalog: Catalog, max_dof: int, max_connectors: int) -> list[Design]:
    """Every complete design of a tiny catalog (actuator J1, end effector tip): every
    connector the catalog has, each link of a family on its own."""
    connectors = [
        c
        for c in catalog.children(catalog.part("J1"))
        if catalog.part(c.part_id).kind != PartKind.END_EFFECTOR
    ]
    steps: list[tuple[Connection, ...]] = []
    for k in range(max_connectors + 1):
        for run in itertools.product(connectors, repeat=k):
            steps.append((*run, Connection("J1")))
    out = []
    frontier = [Design.of(["tbase", "J1"])]
    for _ in range(max_dof):
        nxt = []
        for d in frontier:
            out.append(d.append(Connection("tip")))
            for step in steps:
                candidate = Design((*d.chain, *step))
                try:
                    check_design(candidate, catalog)
                except InvalidDesign:
                    continue
                nxt.append(candidate)
        frontier = nxt
    return out


def brute_force_cost(prepared: PreparedTask, options: SearchOptions) -> float:
    """The least cost among the designs of `enumerate_designs` the acceptance test admits."""
    best = math.inf
    for complete in enumerate_designs(
        prepared.catalog, options.max_dof, options.max_connectors_in_row
    ):
        if len(complete) > options.max_parts:
            continue
        best = min(best, accepted_cost(complete, prepared, options))
    return best


def accepted_cost(complete: Design, prepared: PreparedTask, options: SearchOptions) -> float:
    """The design's cost if the search's acceptance test admits it, else inf."""
    objective = prepared.task.objective
    return acceptance_test(
        complete,
        prepared,
        options.quick,
        dataclasses.replace(options.goal, check_speed=False),
        options.thorough,
        lambda p: part_cost(prepared.catalog.part(p), objective),
        options.relax_lengths and options.batched_scoring,
    ).choice.cost


# rods of the enlarged tiny catalog beyond tiny's rod-200 and rod-350: (length m, price)
MORE_RODS = ((0.125, 2.5), (0.275, 3.5), (0.425, 4.5))


def tiny_with_rods(root: Path) -> Catalog:
    """The tiny catalog, in ``root``, with five rod lengths (0.125 to 0.425 m) instead
    of two (`MORE_RODS` beside rod-200 and rod-350)."""
    shutil.copytree(CATALOGS_DIR / "tiny", root, dirs_exist_ok=True)
    data = json.loads((root / "parts.json").read_text())
    rod = next(p for p in data["parts"] if p["id"] == "rod-200")
    for length, price in MORE_RODS:
        extra = json.loads(json.dumps(rod))
        extra["id"] = f"rod-{round(length * 1000)}"
        extra["price"] = price
        extra["mass_kg"] = round(length, 3)
        extra["output"]["pose"]["xyz"] = [length, 0, 0]
        extra["geometry"][0]["cylinder"]["length"] = length - 0.06
        extra["geometry"][0]["pose"]["xyz"] = [length / 2, 0, 0]
        data["parts"].append(extra)
    (root / "parts.json").write_text(json.dumps(data))
    (root / "catalog.json").write_text(
        json.dumps({"name": "tiny-rods", "description": "tiny, five rods", "currency": "USD"})
    )
    return load_catalog(root)


def rods_task(catalog: Catalog, chain: list[str], objective: str) -> PreparedTask:
    """A task the tiny design ``chain`` traces: a smooth 12-frame motion of 3 joints."""
    design = Design.of(chain)
    qs = smooth_motion(np.array([0.3, 0.8, -0.6]), np.array([0.4, 0.3, 0.5]), 12)
    data = task_json("tip", fk_frames(design, catalog, qs), objective=objective)
    return prepare(parse_task(data), catalog)


# one connector in a row keeps brute force small: 8 steps a joint
ENLARGED = SearchOptions(
    max_dof=3, max_parts=8, max_connectors_in_row=1, time_limit_s=120, relax_lengths=True
)


def serve_command(data_dir: Path, port: int, workers: int, *extra: str) -> list[str]:
    """`armsynth serve` on a loopback port with ``workers`` local workers, as a command."""
    return [
        sys.executable,
        "-m",
        "service.cli",
        "serve",
        "--port",
        str(port),
        "--workers",
        str(workers),
        "--data-dir",
        str(data_dir),
        *extra,
    ]


def armsynth(*args: str) -> subprocess.CompletedProcess[str]:
    """Run the armsynth command line from the checkout (output captured, text)."""
    return subprocess.run(
        [sys.executable, "-m", "service.cli", *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
        check=False,
    )


@functools.cache
def _warmed_up() -> float:
    """`warm_up`, once a test process."""
    return warm_up()


def run_queued_jobs(data_dir: Path) -> int:
    """Run the jobs queued in the service at ``data_dir`` here, until none is left, as a
    worker process does: warmed up first (a job's clock then does not pay the kernels'
    compilation, tens of seconds on a clean clone); how many it ran."""
    _warmed_up()
    engine = make_engine(sqlite_url(data_dir))
    return work(engine, "test-worker", threading.Event(), WorkerOptions(burst=True))
