"""Helpers shared by tests: designs of the HEBI kits and trajectories made by FK."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from core.catalog import Catalog
from core.design import Design
from core.kinematics import ArmContext, build_arm, tcp_pose
from core.transforms import IDENTITY, Pose
from parts_catalog import CATALOGS_DIR

ROOT = Path(__file__).resolve().parent.parent
KITS = ("A-2085-03", "A-2085-04", "A-2085-05", "A-2085-06")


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


def task_json(end_effector: str, frames: list[dict[str, Any]], **extra: Any) -> dict[str, Any]:
    """A one-trajectory task around ``frames``."""
    task: dict[str, Any] = {
        "name": "test",
        "end_effector": end_effector,
        "trajectories": [{"name": "path", "frames": frames}],
    }
    task.update(extra)
    return task
