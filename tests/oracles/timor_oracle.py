"""timor-python as an oracle, run in its own environment (.venv-timor: it pins
Pinocchio below 3): reads a request (JSON) on standard input, answers JSON on standard
output. Offline by construction (`bench/timor/offline.py`: nothing reaches the network).

Requests (``{"do": ...}``):

- ``module_dbs``: the module sets in Timor's wheel, ``{name: modules.json path}``.
- ``assemblies``: ``{"modules_json", "assemblies": [{"modules": [ids], "q": [[...]],
  "base": 4x4}]}``: for each assembly (its base placed at ``base``) its joint count,
  mass and, at each q, the tcp pose (4x4, world), the gravity torques (N·m) and whether
  it is in self-collision.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench" / "timor"))
from offline import offline


def _module_dbs() -> dict[str, str]:
    from timor.utilities import file_locations

    return {name: str(path / "modules.json") for name, path in file_locations.robots.items()}


def _assemblies(request: dict[str, Any]) -> list[dict[str, Any]]:
    import numpy as np
    from timor.Module import ModuleAssembly, ModulesDB

    db = ModulesDB.from_json_file(Path(request["modules_json"]))
    out = []
    for asked in request["assemblies"]:
        robot = ModuleAssembly.from_serial_modules(db, asked["modules"]).robot
        robot.set_base_placement(np.array(asked.get("base", np.eye(4)), dtype=float))
        samples = []
        for q in asked["q"]:
            q = np.array(q, dtype=float)
            tcp = robot.fk(q).homogeneous
            samples.append(
                {
                    "tcp": tcp.tolist(),
                    "gravity_nm": robot.static_torque(q).tolist(),
                    "self_collision": bool(robot.has_self_collision(q)),
                }
            )
        out.append({"dof": robot.dof, "mass_kg": robot.mass, "samples": samples})
    return out


def _tasks(request: dict[str, Any]) -> list[dict[str, Any]]:
    """Each task file loaded by Timor (checked by its task schema): its goals (type, the
    nominal pose in the world of each at or reach goal and each follow goal's poses, and
    whether each probe pose meets the goal's tolerance), the base placement's nominal
    pose and whether each base probe meets it, and how many obstacle geometries."""
    import numpy as np
    from timor.task.Task import Task
    from timor.utilities.transformation import Transformation

    out = []
    for asked in request["tasks"]:
        task = Task.from_json_file(Path(asked["file"]))
        goals = []
        for goal in task.goals:
            entry: dict[str, Any] = {"ID": goal.id, "type": type(goal).__name__}
            tolerated = getattr(goal, "goal_pose", None)
            if tolerated is not None:
                entry["nominal"] = tolerated.nominal.in_world_coordinates().homogeneous.tolist()
                probes = asked.get("probes", {}).get(goal.id, [])
                entry["valid"] = [
                    bool(tolerated.valid(Transformation(np.array(p)))) for p in probes
                ]
            if type(goal).__name__ == "Follow":
                entry["poses"] = [
                    p.nominal.in_world_coordinates().homogeneous.tolist()
                    for p in goal.trajectory.pose
                ]
            goals.append(entry)
        placement = None
        try:
            base = task.base_constraint
        except AttributeError:  # none
            base = None
        if base is not None:
            pose = base.base_pose
            placement = {
                "nominal": pose.nominal.in_world_coordinates().homogeneous.tolist(),
                "valid": [
                    bool(pose.valid(Transformation(np.array(p))))
                    for p in asked.get("base_probes", [])
                ],
            }
        count = sum(
            len(getattr(o.collision, "composing_geometries", [o.collision])) for o in task.obstacles
        )
        out.append({"goals": goals, "base": placement, "obstacle_geometries": count})
    return out


def main() -> int:
    request = json.load(sys.stdin)
    offline()
    if request["do"] == "module_dbs":
        answer: Any = _module_dbs()
    elif request["do"] == "assemblies":
        answer = _assemblies(request)
    elif request["do"] == "tasks":
        answer = _tasks(request)
    else:
        raise SystemExit(f"unknown request {request['do']!r}")
    json.dump(answer, sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
