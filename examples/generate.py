"""Writes the example tasks (``python -m examples.generate``); a test checks they match.

- ``arc-1dof``: weld around a 46 mm boss; one turning actuator with the torch does it.
- ``weld-seam``: a straight fillet seam along the top edge of a box fixture on a table.
- ``window-seal``: seal around a window opening, the frame (a mesh) as the obstacle.
- ``pick-place``: carry a part over an arc from one fixture to another, full orientation.
- ``machine-tending``: a cycle from a home pose: reach into a machine's enclosure (a
  mesh, open towards the arm) to its chuck, wait there, place the part on a fixture beside
  the machine, return home.
- ``two-seam-weld``: two fillet seams either side of a tall fixture; the move from the
  first seam to the second must get over it.
"""

from __future__ import annotations

import base64
import json
import math
from pathlib import Path

import numpy as np

from core.model.stl import box_triangles, write_stl
from core.model.transforms import matrix_to_quat, rot_x, rot_y, rot_z

HERE = Path(__file__).resolve().parent

TORCH_TIP_OFFSET_M = 0.06 * math.sin(math.radians(22.5))  # torch tip off the flange axis
TORCH_TILT_RAD = math.radians(22.5)


def _quat(matrix: np.ndarray) -> list[float]:
    return [round(v, 12) for v in matrix_to_quat(matrix)]


def _xyz(v: np.ndarray | list[float]) -> list[float]:
    return [round(float(x), 12) for x in v]


def arc_1dof() -> dict[str, object]:
    base_z = 0.2
    flange_z = base_z + 0.012 + 0.03105  # base plate + X5 output face
    tip_height = 0.15 + 0.06 * math.cos(TORCH_TILT_RAD)
    frames = []
    for k in range(13):
        a = -math.pi / 2 + math.pi * k / 12  # half a turn around the boss
        tool = rot_z(a) @ rot_y(TORCH_TILT_RAD)
        pos = [
            TORCH_TIP_OFFSET_M * math.cos(a),
            TORCH_TIP_OFFSET_M * math.sin(a),
            flange_z + tip_height,
        ]
        frames.append({"xyz": _xyz(pos), "quat_xyzw": _quat(tool)})
    return {
        "name": "arc-1dof",
        "base": {"xyz": [0, 0, base_z]},
        "end_effector": "welding-torch",
        "trajectories": [{"name": "boss-weld", "frames": frames}],
        "tolerance": {"position": 0.002, "orientation": 0.035},
        "objective": "count",
    }


def weld_seam() -> dict[str, object]:
    down = rot_x(math.pi)  # torch axis pointing down at the seam
    start, end = np.array([0.42, -0.12, 0.105]), np.array([0.42, 0.12, 0.105])
    return {
        "name": "weld-seam",
        "base": {"xyz": [0, 0, 0]},
        "end_effector": "welding-torch",
        "trajectories": [
            {
                "name": "seam",
                "samples": 25,
                "frames": [
                    {"xyz": _xyz(start), "quat_xyzw": _quat(down), "t": 0.0},
                    {"xyz": _xyz(end), "quat_xyzw": _quat(down), "t": 12.0},
                ],
            }
        ],
        "tolerance": {"position": 0.002, "orientation": 0.05, "free_axis": "z"},
        "obstacles": [
            {"name": "table", "box": {"size": [1.2, 1.2, 0.04]}, "pose": {"xyz": [0.3, 0, -0.02]}},
            {
                "name": "fixture",
                "box": {"size": [0.12, 0.4, 0.1]},
                "pose": {"xyz": [0.48, 0, 0.05]},
            },
        ],
        "payload": {"mass": 0.0},
        "objective": "count",
    }


def window_frame_stl(width: float, height: float, bar: float, depth: float) -> bytes:
    """A rectangular window frame in the y-z plane, centred on the origin, as STL."""
    parts = []
    for size, centre in (
        ((depth, width + 2 * bar, bar), (0, 0, height / 2 + bar / 2)),
        ((depth, width + 2 * bar, bar), (0, 0, -height / 2 - bar / 2)),
        ((depth, bar, height), (0, width / 2 + bar / 2, 0)),
        ((depth, bar, height), (0, -width / 2 - bar / 2, 0)),
    ):
        parts.append(box_triangles(size) + np.array(centre))
    return write_stl(np.concatenate(parts))


def window_seal() -> dict[str, object]:
    width, height = 0.24, 0.16
    wall_x = 0.42
    centre = np.array([wall_x, 0.0, 0.35])
    into_wall = rot_y(math.pi / 2)  # gun axis (tool z) pointing +x, into the window
    corners = [(-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1)]
    frames = [
        {
            "xyz": _xyz(centre + np.array([-0.003, sy * width / 2, sz * height / 2])),
            "quat_xyzw": _quat(into_wall),
        }
        for sy, sz in corners
    ]
    mesh = window_frame_stl(width, height, 0.04, 0.03)
    return {
        "name": "window-seal",
        "base": {"xyz": [0, 0, 0]},
        "end_effector": "sealing-gun",
        "trajectories": [{"name": "outline", "samples": 40, "frames": frames}],
        "tolerance": {"position": 0.002, "orientation": 0.035, "free_axis": "z"},
        "obstacles": [
            {
                "name": "frame",
                "mesh": {"stl_base64": base64.b64encode(mesh).decode()},
                "pose": {"xyz": _xyz(centre + np.array([0.015, 0, 0]))},
            },
            {"name": "table", "box": {"size": [0.6, 0.6, 0.04]}, "pose": {"xyz": [0, 0, -0.02]}},
        ],
        "payload": {"mass": 0.1, "com": [0, 0, 0.0]},
        "objective": "count",
    }


def pick_place() -> dict[str, object]:
    frames = []
    for k in range(9):
        s = k / 8
        a = -0.6 + 1.2 * s  # sweep across the table in front of the arm
        r = 0.40
        z = 0.12 + 0.1 * math.sin(math.pi * s)
        tool = rot_z(a) @ rot_x(math.pi)  # gripper pointing down, turning with the arc
        frames.append(
            {"xyz": _xyz([r * math.cos(a), r * math.sin(a), z]), "quat_xyzw": _quat(tool)}
        )
    return {
        "name": "pick-place",
        "base": {"xyz": [0, 0, 0]},
        "end_effector": "gripper",
        "trajectories": [{"name": "transfer", "samples": 20, "frames": frames}],
        "tolerance": {"position": 0.003, "orientation": 0.05},
        "obstacles": [
            {"name": "table", "box": {"size": [1.2, 1.2, 0.04]}, "pose": {"xyz": [0.2, 0, -0.02]}},
        ],
        "payload": {"mass": 0.3, "com": [0, 0, 0.02]},
        "objective": "count",
    }


def enclosure_stl(size: tuple[float, float, float], wall: float) -> bytes:
    """A machine's enclosure centred on the origin: a box of outer ``size`` (m) whose walls
    are ``wall`` thick, open on its -x face (towards the arm), as STL."""
    sx, sy, sz = size
    parts = []
    for box, centre in (
        ((sx, sy, wall), (0, 0, -sz / 2 + wall / 2)),  # floor
        ((sx, sy, wall), (0, 0, sz / 2 - wall / 2)),  # roof
        ((wall, sy, sz), (sx / 2 - wall / 2, 0, 0)),  # back
        ((sx, wall, sz), (0, -sy / 2 + wall / 2, 0)),  # sides
        ((sx, wall, sz), (0, sy / 2 - wall / 2, 0)),
    ):
        parts.append(box_triangles(box) + np.array(centre))
    return write_stl(np.concatenate(parts))


def machine_tending() -> dict[str, object]:
    centre = np.array([0.5, 0.0, 0.25])  # the enclosure, its open face at x = 0.35
    mesh = enclosure_stl((0.3, 0.36, 0.3), 0.02)
    into = rot_y(math.pi / 2)  # gripper pointing +x, into the machine
    down = rot_x(math.pi)  # gripper pointing down at the fixture
    chuck = centre + np.array([0.02, 0.0, 0.0])
    approach = centre + np.array([-0.2, 0.0, 0.0])  # in front of the opening
    return {
        "name": "machine-tending",
        "base": {"xyz": [0, 0, 0]},
        "end_effector": "gripper",
        "home": {"pose": {"xyz": [0.25, 0.0, 0.3], "quat_xyzw": _quat(down)}},
        "trajectories": [
            {
                "name": "load",
                "samples": 12,
                "frames": [
                    {"xyz": _xyz(approach), "quat_xyzw": _quat(into)},
                    {"xyz": _xyz(chuck), "quat_xyzw": _quat(into)},
                ],
                "dwell_s": 2.0,
            },
            {
                "name": "place",
                "frames": [{"xyz": [0.05, 0.38, 0.13], "quat_xyzw": _quat(down)}],
                "dwell_s": 0.5,
            },
        ],
        "tolerance": {"position": 0.003, "orientation": 0.05, "free_axis": "z"},
        "obstacles": [
            {
                "name": "machine",
                "mesh": {"stl_base64": base64.b64encode(mesh).decode()},
                "pose": {"xyz": _xyz(centre)},
            },
            {"name": "floor", "box": {"size": [1.4, 1.4, 0.04]}, "pose": {"xyz": [0.2, 0, -0.02]}},
            {
                "name": "fixture",
                "box": {"size": [0.12, 0.12, 0.06]},
                "pose": {"xyz": [0.05, 0.38, 0.03]},
            },
        ],
        "payload": {"mass": 0.3, "com": [0, 0, 0.02]},
        "objective": "count",
    }


def two_seam_weld() -> dict[str, object]:
    down = rot_x(math.pi)  # torch axis pointing down at the seams

    def seam(name: str, x: float) -> dict[str, object]:
        start, end = np.array([x, -0.1, 0.04]), np.array([x, 0.1, 0.04])
        return {
            "name": name,
            "samples": 15,
            "frames": [
                {"xyz": _xyz(start), "quat_xyzw": _quat(down)},
                {"xyz": _xyz(end), "quat_xyzw": _quat(down)},
            ],
            "max_tcp_speed_m_s": 0.05,
        }

    return {
        "name": "two-seam-weld",
        "base": {"xyz": [0, 0, 0]},
        "end_effector": "welding-torch",
        "trajectories": [seam("seam-near", 0.3), seam("seam-far", 0.5)],
        "tolerance": {"position": 0.002, "orientation": 0.05, "free_axis": "z"},
        "obstacles": [
            {"name": "table", "box": {"size": [1.2, 1.2, 0.04]}, "pose": {"xyz": [0.3, 0, -0.02]}},
            {
                "name": "fixture",
                "box": {"size": [0.08, 0.3, 0.18]},
                "pose": {"xyz": [0.4, 0, 0.09]},
            },
        ],
        "payload": {"mass": 0.0},
        "objective": "count",
    }


EXAMPLES = {
    "arc-1dof": arc_1dof,
    "weld-seam": weld_seam,
    "window-seal": window_seal,
    "pick-place": pick_place,
    "machine-tending": machine_tending,
    "two-seam-weld": two_seam_weld,
}


def render() -> dict[Path, str]:
    return {
        HERE / f"{name}.json": json.dumps(make(), indent=1) + "\n"
        for name, make in EXAMPLES.items()
    }


if __name__ == "__main__":
    for path, text in render().items():
        path.write_text(text, encoding="utf-8")
