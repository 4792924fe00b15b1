"""Writes the benchmark's task files (``python -m bench.make_tasks``).

Kit tasks are forward kinematics of smooth joint motions of HEBI kits A-2085-03 to -06
(24 frames, seeded), so a kit-sized design is known to exist; the planar task is a
3-joint SCARA-like arm's motion; the multi-trajectory task asks one arm for two motions.
The examples (arc, weld seam, window seal, pick-and-place) are copied from examples/.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from core.kinematics.arm import ArmContext, build_arm, tcp_pose
from core.model.catalog import get_catalog
from core.model.design import Design
from core.model.transforms import Pose
from parts_catalog import CATALOGS_DIR

HERE = Path(__file__).resolve().parent
TASKS = HERE / "tasks"
ROOT = HERE.parent
KITS = {
    "kit-3dof": "A-2085-03",
    "kit-4dof": "A-2085-04",
    "kit-5dof": "A-2085-05",
    "kit-6dof": "A-2085-06",
}
PLANAR = ["base-plate", "X5-4", "link-325-0", "X5-4", "link-250-0", "X5-1", "flange"]


def _frames(design: Design, qs: list[np.ndarray]) -> list[dict[str, Any]]:
    catalog = get_catalog("hebi-x")
    arm = build_arm(list(zip(design.parts(catalog), design.chain, strict=True)), ArmContext())
    out = []
    for q in qs:
        pose = Pose.from_matrix(tcp_pose(arm, q))
        out.append(
            {
                "xyz": [round(v, 9) for v in pose.xyz_m],
                "quat_xyzw": [round(v, 12) for v in pose.quat_xyzw],
            }
        )
    return out


def _motion(n: int, seed: int, frames: int = 24) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    q0, amp = rng.uniform(-1, 1, n), rng.uniform(-0.6, 0.6, n)
    return [q0 + amp * np.sin(np.pi * k / (frames - 1)) for k in range(frames)]


def kit_design(kit: str) -> Design:
    data = json.loads((CATALOGS_DIR / "hebi-x" / "kits" / f"{kit}.json").read_text())
    return Design.from_json({"parts": data["parts"]}, get_catalog("hebi-x"))


def tasks() -> dict[str, tuple[dict[str, Any], int | None]]:
    """Task name -> (task JSON, DoF of the design the task was made from, or None)."""
    out: dict[str, tuple[dict[str, Any], int | None]] = {}
    for name in ("arc-1dof", "weld-seam", "window-seal", "pick-place"):
        task = json.loads((ROOT / "examples" / f"{name}.json").read_text())
        out[name] = (task, 1 if name == "arc-1dof" else None)
    planar = Design.of(PLANAR)
    out["planar-3dof"] = (
        {
            "name": "planar-3dof",
            "end_effector": "flange",
            "trajectories": [{"name": "path", "frames": _frames(planar, _motion(3, 5))}],
        },
        3,
    )
    for name, kit in KITS.items():
        design = kit_design(kit)
        n = design.dof(get_catalog("hebi-x"))
        out[name] = (
            {
                "name": name,
                "end_effector": "gripper",
                "trajectories": [{"name": "path", "frames": _frames(design, _motion(n, 0))}],
            },
            n,
        )
    kit3 = kit_design("A-2085-03")
    out["multi-trajectory"] = (
        {
            "name": "multi-trajectory",
            "end_effector": "gripper",
            "trajectories": [
                {"name": "first", "frames": _frames(kit3, _motion(3, 11))},
                {"name": "second", "frames": _frames(kit3, _motion(3, 12))},
            ],
        },
        3,
    )
    return out


def original_parts(name: str) -> int | None:
    """Parts (base excluded) of the design a task was made from, when known."""
    if name in KITS:
        return len(kit_design(KITS[name])) - 1
    return {"planar-3dof": len(PLANAR) - 1, "multi-trajectory": 6, "arc-1dof": 2}.get(name)


def main() -> None:
    TASKS.mkdir(exist_ok=True)
    for name, (task, _dof) in tasks().items():
        (TASKS / f"{name}.json").write_text(json.dumps(task, indent=1) + "\n")
    (TASKS / "index.json").write_text(
        json.dumps(
            {
                name: {"dof": dof, "original_parts": original_parts(name)}
                for name, (_, dof) in tasks().items()
            },
            indent=1,
        )
        + "\n"
    )
    shutil.rmtree(TASKS / "__pycache__", ignore_errors=True)


if __name__ == "__main__":
    main()
