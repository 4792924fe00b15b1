"""Tasks the search was not tuned on, made as a new user would write them.

- ``far-seam``: the examples' weld seam, 0.4 m long, 2.5 m from the base: out of reach
  of any design (the search must say so within its budget);
- ``long-reach-up``: two reach goals 1 m from the base (10 cm above its plane), the
  tool pointing up, no obstacles, 1 cm / 0.1 rad;
- ``enclosure-reach``: three reach goals inside a machine enclosure given as a mesh of
  about 26,000 triangles (1.3 MB of STL), reached through its open front;
- ``window-918``: the examples' window outline resampled to 918 poses, the frame a
  mesh, the tool axis free;
- ``kit-5dof-plate``, ``kit-6dof-plate``: the motions of HEBI kits A-2085-05 and -06 on
  their 12 mm base plate at 3 mm / 0.05 rad.

`tasks()` makes them (the mesh is generated, not stored).
"""

from __future__ import annotations

import base64
import math
from typing import Any

import numpy as np

from bench.make_tasks import KITS, _frames, _motion, kit_design
from core.model.catalog import get_catalog
from core.model.stl import write_stl
from core.model.transforms import matrix_to_quat, rot_x, rot_y
from examples.generate import weld_seam, window_seal


def _quat(matrix: np.ndarray) -> list[float]:
    return [round(float(v), 12) for v in matrix_to_quat(matrix)]


def far_seam() -> dict[str, Any]:
    """The weld seam 0.4 m long, moved 2.5 m out along x, welded at 2 cm/s."""
    task: dict[str, Any] = weld_seam()
    down = rot_x(math.pi)
    frames = [{"xyz": [2.5, y, 0.105], "quat_xyzw": _quat(down)} for y in (-0.2, 0.2)]
    task["name"] = "far-seam"
    task["trajectories"] = [
        {"name": "seam", "samples": 25, "frames": frames, "max_tcp_speed_m_s": 0.02}
    ]
    task["obstacles"] = [
        {"name": "fixture", "box": {"size": [0.12, 0.5, 0.1]}, "pose": {"xyz": [2.56, 0, 0.05]}}
    ]
    return task


def long_reach_up() -> dict[str, Any]:
    """Two reach goals 1 m from the base, the tool's z pointing up."""
    up = np.eye(3)
    goals = ((1.0, 0.0, 0.1), (0.0, 1.0, 0.1))
    return {
        "name": "long-reach-up",
        "end_effector": "gripper",
        "trajectories": [
            {"name": f"goal-{k}", "frames": [{"xyz": list(xyz), "quat_xyzw": _quat(up)}]}
            for k, xyz in enumerate(goals, start=1)
        ],
        "tolerance": {"position": 0.01, "orientation": 0.1},
        "objective": "count",
    }


def _grid_rectangle(corner: np.ndarray, u: np.ndarray, v: np.ndarray, n: int) -> np.ndarray:
    """A rectangle (corner, edges ``u`` and ``v``) as 2·n² triangles."""
    tris: list[list[np.ndarray]] = []
    for i in range(n):
        for j in range(n):
            a = corner + u * i / n + v * j / n
            b, c, d = a + u / n, a + u / n + v / n, a + v / n
            tris.extend(([a, b, c], [a, c, d]))
    return np.array(tris)


def _slab(lo: np.ndarray, hi: np.ndarray, n: int) -> np.ndarray:
    """A closed box from ``lo`` to ``hi`` (m), each face a grid of n × n squares."""
    sx, sy, sz = hi - lo
    ex, ey, ez = np.array([sx, 0, 0]), np.array([0, sy, 0]), np.array([0, 0, sz])
    faces = [
        _grid_rectangle(lo, ey, ex, n),
        _grid_rectangle(lo + ez, ex, ey, n),
        _grid_rectangle(lo, ex, ez, n),
        _grid_rectangle(lo + ey, ez, ex, n),
        _grid_rectangle(lo, ez, ey, n),
        _grid_rectangle(lo + ex, ey, ez, n),
    ]
    return np.concatenate(faces)


def enclosure_stl(n: int = 19) -> bytes:
    """A machine enclosure 0.8 × 0.8 × 0.7 m (x from 0 to 0.8, centred on y, z from 0),
    walls 2 cm thick, open towards -x (its front), a spindle block hanging from the
    roof; every face a grid of n × n squares."""
    w = 0.02
    slabs = [
        (np.array([0.0, -0.4, 0.0]), np.array([0.8, 0.4, w])),  # floor
        (np.array([0.0, -0.4, 0.7 - w]), np.array([0.8, 0.4, 0.7])),  # roof
        (np.array([0.8 - w, -0.4, 0.0]), np.array([0.8, 0.4, 0.7])),  # back wall
        (np.array([0.0, -0.4, 0.0]), np.array([0.8, -0.4 + w, 0.7])),  # side walls
        (np.array([0.0, 0.4 - w, 0.0]), np.array([0.8, 0.4, 0.7])),
        (np.array([0.0, -0.4, 0.55]), np.array([0.04, 0.4, 0.7])),  # the front's lintel
        (np.array([0.45, -0.08, 0.45]), np.array([0.6, 0.08, 0.7 - w])),  # spindle
    ]
    return write_stl(np.concatenate([_slab(lo, hi, n) for lo, hi in slabs]))


def enclosure_reach() -> dict[str, Any]:
    """Three reach goals inside the enclosure, which stands 0.25 m in front of the base;
    the gripper points into the enclosure (along +x), then down onto its table."""
    into = rot_y(math.pi / 2)
    down = rot_x(math.pi)
    mesh = enclosure_stl()
    goals = (
        ((0.45, 0.15, 0.25), into),
        ((0.50, -0.15, 0.20), down),
        ((0.40, 0.0, 0.30), into),
    )
    return {
        "name": "enclosure-reach",
        "base": {"xyz": [0, 0, 0]},
        "end_effector": "gripper",
        "trajectories": [
            {"name": f"goal-{k}", "frames": [{"xyz": list(xyz), "quat_xyzw": _quat(r)}]}
            for k, (xyz, r) in enumerate(goals, start=1)
        ],
        "tolerance": {"position": 0.005, "orientation": 0.05},
        "obstacles": [
            {
                "name": "enclosure",
                "mesh": {"stl_base64": base64.b64encode(mesh).decode()},
                "pose": {"xyz": [0.25, 0.0, 0.0]},
            },
            {"name": "floor", "box": {"size": [2.0, 2.0, 0.04]}, "pose": {"xyz": [0, 0, -0.02]}},
        ],
        "objective": "count",
    }


def window_918() -> dict[str, Any]:
    task: dict[str, Any] = window_seal()
    task["name"] = "window-918"
    task["trajectories"][0]["samples"] = 918
    return task


def kit_plate(name: str) -> dict[str, Any]:
    """A kit's motion (`bench.make_tasks`), on its base plate, at 3 mm / 0.05 rad."""
    design = kit_design(KITS[name])
    n = design.dof(get_catalog("hebi-x"))
    return {
        "name": f"{name}-plate",
        "end_effector": "gripper",
        "trajectories": [{"name": "path", "frames": _frames(design, _motion(n, 3))}],
        "tolerance": {"position": 0.003, "orientation": 0.05},
        "objective": "count",
    }


def tasks() -> dict[str, dict[str, Any]]:
    """Task name -> task JSON."""
    return {
        "far-seam": far_seam(),
        "long-reach-up": long_reach_up(),
        "enclosure-reach": enclosure_reach(),
        "window-918": window_918(),
        "kit-5dof-plate": kit_plate("kit-5dof"),
        "kit-6dof-plate": kit_plate("kit-6dof"),
    }
