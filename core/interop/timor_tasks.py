"""Timor's tasks (the task format of timor-python and the CoBRA benchmark) as armsynth
tasks.

What maps, and how:

- ``header.ID`` names the task; ``header.gravity`` must be armsynth's (0, 0, -9.81).
- ``frames`` (a tree of named frames) resolve each pose's ``nominalParent`` to the world.
- Goals, in the order listed (or the ``allGoalsFulfilledInOrder`` constraint's order;
  without one, any order):
  ``at`` and ``reach``: a reach goal (a trajectory of one frame); ``follow``: a
  trajectory of its poses (timed when Timor's trajectory has ``t``), its external
  force and torque the trajectory's wrench (world frame); ``pause``: the previous
  goal's dwell; ``returnTo`` another goal: a reach goal at that goal's pose again.
- Tolerances: ``r_sph`` [0, r] is armsynth's position tolerance r, ``Theta_R`` [0, θ]
  its orientation tolerance θ (none given: any orientation); armsynth has one
  tolerance a task, so the tightest of the goals' is taken, and said so.
- ``obstacles``: boxes, cylinders, spheres and meshes (STL, or VRML face sets), each
  geometry of a composed one an obstacle of its own.
- ``basePlacement``: the base at its nominal pose; ``x``, ``y``, ``z`` tolerances (in
  a frame with the world's axes) its region, centred on the middle of their ranges.
- ``joint``, ``collisionFree``, ``selfCollisionFree``, ``allGoalsFulfilled``,
  ``goalsBySameRobot``, ``validAssembly``, ``alwaysTrue``: armsynth holds these always.

Everything else is refused by name (the field and what it asked): other tolerance
projections (``x``, ``r_cyl``, ``N_z`` … on a goal), tolerances in frames other than
the nominal one, ``returnTo`` the start (armsynth's cycle starts at a home you give),
the ``endEffector`` constraint, goal-level constraints, other gravity.
"""

from __future__ import annotations

import base64
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from core.errors import FieldProblem, InvalidInput
from core.interop.timor_modules import armsynth_pose, mesh_triangles, timor_matrix
from core.model.stl import write_stl
from core.model.task import parse_task
from core.model.transforms import Matrix

GRAVITY_M_S2 = (0.0, 0.0, -9.81)
MOST_ORIENTATION_RAD = 3.1416  # armsynth's orientation tolerance at its most: any
HELD_ALWAYS = frozenset(
    {
        "joint",
        "collisionFree",
        "selfCollisionFree",
        "allGoalsFulfilled",
        "goalsBySameRobot",
        "validAssembly",
        "alwaysTrue",
    }
)


class TimorTaskUnsupported(InvalidInput):
    """A Timor task, or a part of it, that armsynth cannot express; each problem names
    the field."""

    def __init__(self, problems: Sequence[FieldProblem]) -> None:
        super().__init__("Timor task", problems)


@dataclass(frozen=True, slots=True)
class ConvertedTask:
    """An armsynth task (its JSON, valid) made of a Timor task, and what the conversion
    chose where the formats differ."""

    task: dict[str, Any]
    notes: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class _Tolerance:
    position_m: float
    orientation_rad: float


class _Reader:
    def __init__(self, data: Mapping[str, Any], package_dir: Path) -> None:
        self.data, self.package_dir = data, package_dir
        self.problems: list[FieldProblem] = []
        self.notes: list[str] = []
        self.frames = data.get("frames") or {}
        self._world: dict[str, Matrix] = {}

    def refuse(self, field: str, why: str) -> None:
        self.problems.append(FieldProblem(field, why))

    def frame_in_world(self, name: str, seen: tuple[str, ...] = ()) -> Matrix:
        if name == "world":
            return np.eye(4)
        if name in self._world:
            return self._world[name]
        if name not in self.frames or name in seen:
            why = "a frame the task does not define" if name not in seen else "a loop"
            raise TimorTaskUnsupported([FieldProblem(f"frames.{name}", why)])
        frame = self.frames[name]
        parent = self.frame_in_world(str(frame.get("parent", "world")), (*seen, name))
        found = parent @ timor_matrix(frame["transformation"], f"frames.{name}.transformation")
        self._world[name] = found
        return found

    def tolerated(self, pose: Mapping[str, Any], where: str) -> tuple[Matrix, _Tolerance | None]:
        """A tolerated pose's nominal pose in the world and its tolerance (None when it
        cannot be expressed: the problems say why)."""
        parent = self.frame_in_world(str(pose.get("nominalParent", "world")))
        nominal = parent @ timor_matrix(pose["nominal"], f"{where}.nominal")
        projections = list(pose.get("toleranceProjection", []))
        values = list(pose.get("tolerance", []))
        frames = list(pose.get("toleranceFrame", ["nominal"] * len(projections)))
        position, orientation = None, MOST_ORIENTATION_RAD
        before = len(self.problems)
        for k, (projection, (low, high), frame) in enumerate(
            zip(projections, values, frames, strict=True)
        ):
            at = f"{where}.toleranceProjection.{k}"
            if frame != "nominal":
                self.refuse(
                    f"{where}.toleranceFrame.{k}", f"{frame!r}: tolerances are in the nominal frame"
                )
            elif projection == "r_sph" and low <= 0:
                position = float(high)
            elif projection == "Theta_R" and low <= 0:
                orientation = min(float(high), MOST_ORIENTATION_RAD)
            else:
                why = (
                    f"{projection!r} [{low:g}, {high:g}]: armsynth's tolerances are a sphere "
                    "of positions (r_sph from 0) and an angle of rotation (Theta_R from 0)"
                )
                self.refuse(at, why)
        if position is None and len(self.problems) == before:
            why = "no r_sph: the position is free, which armsynth's tolerance cannot say"
            self.refuse(f"{where}.toleranceProjection", why)
        if len(self.problems) > before or position is None:
            return nominal, None
        if position <= 0:
            self.refuse(f"{where}.tolerance", "a position tolerance of 0: armsynth's is above 0")
            return nominal, None
        return nominal, _Tolerance(position, orientation)

    def shapes(self, geometry: Any, name: str, pose_of: Matrix, where: str) -> list[dict[str, Any]]:
        """armsynth obstacles of a Timor geometry (each of a composed one its own)."""
        listed = geometry if isinstance(geometry, list) else [geometry]
        out = []
        for n, g in enumerate(listed):
            at = f"{where}.{n}" if isinstance(geometry, list) else where
            pose = pose_of @ timor_matrix(g.get("pose", np.eye(4).tolist()), f"{at}.pose")
            p = g.get("parameters", {})
            kind = g.get("type")
            obstacle: dict[str, Any] = {
                "name": name if len(listed) == 1 else f"{name}-{n + 1}",
                "pose": armsynth_pose(pose),
            }
            if kind == "box":
                obstacle["box"] = {"size": [p["x"], p["y"], p["z"]]}
            elif kind == "cylinder":
                obstacle["cylinder"] = {"radius": p["r"], "length": p["z"]}
            elif kind == "sphere":
                obstacle["sphere"] = {"radius": p["r"]}
            elif kind == "mesh":
                mesh = self.mesh(p, at)
                if mesh is None:
                    continue
                obstacle["mesh"] = mesh
            else:
                self.refuse(f"{at}.type", f"{kind!r}: not a shape armsynth has")
                continue
            out.append(obstacle)
        return out

    def mesh(self, p: Mapping[str, Any], where: str) -> dict[str, Any] | None:
        scale = p.get("scale", 1.0)
        scales = scale if isinstance(scale, list) else [scale] * 3
        if not all(math.isclose(float(s), float(scales[0])) for s in scales):
            self.refuse(f"{where}.parameters.scale", f"{scales}: armsynth scales meshes alike")
            return None
        path = self.package_dir / str(p["file"]).removeprefix("package://")
        try:
            triangles = mesh_triangles(path)
        except (OSError, ValueError, UnicodeDecodeError) as exc:
            self.refuse(f"{where}.parameters.file", f"cannot read {p['file']!r}: {exc}")
            return None
        stl = base64.b64encode(write_stl(triangles)).decode("ascii")
        return {"stl_base64": stl, "scale": float(scales[0])}


def _package_dir(path: Path, task_id: str) -> Path:
    """Where a task's asset paths start: its file's path less the task ID (Timor's rule)."""
    parts = path.resolve().with_suffix("").parts
    depth = len(Path(task_id).parts)
    return Path(*parts[:-depth]) if len(parts) > depth else path.resolve().parent


def convert_task(
    task_json: str | Path, end_effector: str, objective: str = "count"
) -> ConvertedTask:
    """The armsynth task of the Timor task in ``task_json`` (its assets beside it, as
    Timor finds them), for a catalog whose end effector is ``end_effector``;
    `TimorTaskUnsupported` names every field armsynth cannot express."""
    source = Path(task_json)
    try:
        data = json.loads(source.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise TimorTaskUnsupported(
            [FieldProblem(source.name, f"cannot read JSON: {exc}")]
        ) from None
    if not isinstance(data, dict) or not isinstance(data.get("header"), dict):
        raise TimorTaskUnsupported([FieldProblem("header", "a Timor task has a header")])
    header = data["header"]
    task_id = str(header.get("ID", source.stem))
    reader = _Reader(data, _package_dir(source, task_id))
    gravity = header.get("gravity", GRAVITY_M_S2)
    if not np.allclose(np.asarray(gravity, float), GRAVITY_M_S2, atol=1e-9):
        reader.refuse("header.gravity", f"{list(gravity)}: armsynth's gravity is (0, 0, -9.81)")
    try:
        task = _task(reader, data, task_id, end_effector, objective)
    except (KeyError, TypeError, ValueError) as exc:
        reader.refuse("", f"not a Timor task: {exc!r}")
        task = {}
    if reader.problems:
        raise TimorTaskUnsupported(reader.problems)
    parse_task(task)  # armsynth's own check: an InvalidTask names what it refuses
    return ConvertedTask(task, tuple(reader.notes))


def _task(
    reader: _Reader, data: Mapping[str, Any], task_id: str, end_effector: str, objective: str
) -> dict[str, Any]:
    goals = list(data.get("goals", []))
    order = _order(reader, data, goals)
    trajectories: dict[str, dict[str, Any]] = {}
    poses: dict[str, Matrix] = {}
    tolerances: list[_Tolerance] = []
    last: str | None = None
    for index, goal in enumerate(goals):
        where = f"goals.{index}"
        goal_id, kind = str(goal["ID"]), goal.get("type")
        if goal.get("constraints"):
            reader.refuse(f"{where}.constraints", "goal constraints: armsynth has none per goal")
        if kind in ("at", "reach", "At", "Reach"):
            nominal, tolerance = reader.tolerated(goal["goalPose"], f"{where}.goalPose")
            poses[goal_id] = nominal
            if tolerance is not None:
                tolerances.append(tolerance)
            trajectories[goal_id] = {"name": goal_id, "frames": [armsynth_pose(nominal)]}
        elif kind == "follow":
            trajectories[goal_id] = _follow(reader, goal, where, tolerances)
        elif kind == "pause":
            if last is None:
                reader.refuse(f"{where}.type", "a pause before any goal: nothing is held yet")
            else:
                held = trajectories[last].get("dwell_s", 0.0) + float(goal["duration"])
                trajectories[last]["dwell_s"] = held
            continue
        elif kind in ("returnTo", "ReturnTo"):
            back = goal.get("returnToGoal")
            if back is None or back not in poses:
                why = (
                    "returnTo the start: armsynth's cycle starts at a home you give"
                    if back is None
                    else f"returnTo {back!r}: no earlier at or reach goal of that ID"
                )
                reader.refuse(f"{where}.returnToGoal", why)
                continue
            trajectories[goal_id] = {"name": goal_id, "frames": [armsynth_pose(poses[back])]}
            reader.notes.append(
                f"goal {goal_id!r} returns to the pose of {back!r}; Timor asks the same joint "
                "values (within 1e-4), which armsynth's cycle gives by planning the same branch"
            )
        else:
            reader.refuse(f"{where}.type", f"{kind!r}: not a goal armsynth knows")
            continue
        last = goal_id
    ordered = (
        [trajectories[g] for g in order if g in trajectories]
        if order
        else list(trajectories.values())
    )
    task: dict[str, Any] = {
        "name": task_id,
        "end_effector": end_effector,
        "trajectories": ordered,
        "obstacles": _obstacles(reader, data),
        "objective": objective,
        "order": "as_listed" if order else "any",
        "base": _base(reader, data),
    }
    if tolerances:
        tight = _Tolerance(
            min(t.position_m for t in tolerances), min(t.orientation_rad for t in tolerances)
        )
        if any(t != tight for t in tolerances):
            reader.notes.append(
                f"the goals' tolerances differ: the tightest is taken ({tight.position_m:g} m, "
                f"{tight.orientation_rad:g} rad)"
            )
        task["tolerance"] = {"position": tight.position_m, "orientation": tight.orientation_rad}
    if len(ordered) == 1:
        task.pop("order")
    return task


def _follow(
    reader: _Reader, goal: Mapping[str, Any], where: str, tolerances: list[_Tolerance]
) -> dict[str, Any]:
    trajectory = goal["trajectory"]
    frames = []
    times = trajectory.get("t")
    for k, pose in enumerate(trajectory["pose"]):
        nominal, tolerance = reader.tolerated(pose, f"{where}.trajectory.pose.{k}")
        if tolerance is not None:
            tolerances.append(tolerance)
        frame = armsynth_pose(nominal)
        if isinstance(times, list):
            frame["t"] = float(times[k]) - float(times[0])
        frames.append(frame)
    out: dict[str, Any] = {"name": str(goal["ID"]), "frames": frames}
    force = [float(v) for v in goal.get("externalForce") or (0.0, 0.0, 0.0)]
    torque = [float(v) for v in goal.get("externalTorque") or (0.0, 0.0, 0.0)]
    if any(force) or any(torque):
        out["wrench"] = {"force_n": force, "torque_nm": torque, "frame": "world"}
    if goal.get("forceTorqueReferenceFrame", "world") != "world":
        reader.refuse(f"{where}.forceTorqueReferenceFrame", "only 'world', as in Timor")
    return out


def _order(reader: _Reader, data: Mapping[str, Any], goals: list[Any]) -> list[str]:
    order: list[str] = []
    ids = {str(g.get("ID")) for g in goals}
    for index, constraint in enumerate(data.get("constraints", [])):
        kind = constraint.get("type")
        where = f"constraints.{index}"
        if kind == "allGoalsFulfilledInOrder":
            order = [str(g) for g in constraint.get("order", [])]
            unknown = [g for g in order if g not in ids]
            if unknown:
                reader.refuse(f"{where}.order", f"goals {unknown} are not in the task")
        elif kind not in HELD_ALWAYS and kind != "basePlacement":
            reader.refuse(f"{where}.type", f"{kind!r}: a constraint armsynth cannot express")
    return order


def _obstacles(reader: _Reader, data: Mapping[str, Any]) -> list[dict[str, Any]]:
    out = []
    for index, obstacle in enumerate(data.get("obstacles", [])):
        name = str(obstacle.get("name") or obstacle["ID"])
        out.extend(
            reader.shapes(obstacle["collision"], name, np.eye(4), f"obstacles.{index}.collision")
        )
    return out


def _base(reader: _Reader, data: Mapping[str, Any]) -> dict[str, Any]:
    """The base at its nominal pose, its region from the x, y, z tolerances."""
    placements = [
        (i, c)
        for i, c in enumerate(data.get("constraints", []))
        if c.get("type") == "basePlacement"
    ]
    if not placements:
        return {}
    index, constraint = placements[-1]
    where = f"constraints.{index}.pose"
    pose = constraint["pose"]
    nominal = reader.frame_in_world(str(pose.get("nominalParent", "world"))) @ timor_matrix(
        pose["nominal"], f"{where}.nominal"
    )
    centre = nominal[:3, 3].copy()
    size = [0.0, 0.0, 0.0]
    projections = list(pose.get("toleranceProjection", []))
    frames = list(pose.get("toleranceFrame", ["nominal"] * len(projections)))
    for k, (projection, (low, high), frame) in enumerate(
        zip(projections, pose.get("tolerance", []), frames, strict=True)
    ):
        axes = np.eye(3) if frame == "world" else nominal[:3, :3]
        if projection in ("x", "y", "z") and np.allclose(axes, np.eye(3), atol=1e-9):
            axis = "xyz".index(projection)
            centre[axis] += (float(low) + float(high)) / 2
            size[axis] = float(high) - float(low)
        else:
            why = (
                f"{projection!r} in the {frame} frame: armsynth's base region is a box along "
                "the world's axes (x, y, z tolerances in a frame with the world's axes)"
            )
            reader.refuse(f"{where}.toleranceProjection.{k}", why)
    placed = nominal.copy()
    placed[:3, 3] = centre
    base = armsynth_pose(placed)
    if any(size):
        base["region"] = {"size_m": size}
    return base
