"""timor-python's own configuration search, run in its environment (``.venv-timor``) by
`bench.timor`: a request (JSON) on standard input, the answer (JSON) on standard output.

A design is valid when Timor's IK (``Robot.ik`` with the task: its collision and joint
constraints, self-collisions, each goal's tolerance) solves every reach goal; its cost
is the modules' cost (`bench.timor` gives each module but the base a cost of 1).

Requests (``{"do": ...}``):

- ``search``: ``{"modules_json", "task_json", "algorithm": "exhaustive" | "ga",
  "budget_s", "end_effector", "max_dof", "max_links_between_joints", "seed"}``: with
  the database's other end effectors left out (the task names its tool), the
  assemblies of Timor's exhaustive iterator (``Science2019``, in its order) or of its
  genetic algorithm (``GA``, fitness: minus the cost of a valid assembly, else minus a
  penalty and the goals missed), each checked, until the budget is spent. The answer:
  the time to the first valid assembly, the best one (its modules, cost and joint
  values at each goal), how many were checked, and whether the iterator was exhausted.
- ``validate``: ``{"modules_json", "task_json", "modules", "q": {goal: [...]}}``: whether
  the assembly at those joint values meets each goal and every constraint of the task.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from offline import offline

PENALTY = 1000.0  # the GA's fitness of an invalid assembly, less one a goal missed


def _load(request: dict[str, Any]) -> tuple[Any, Any]:
    from timor.Module import ModulesDB
    from timor.task.Task import Task

    db = ModulesDB.from_json_file(Path(request["modules_json"]))
    return db, Task.from_json_file(Path(request["task_json"]))


def _reach_goals(task: Any) -> list[Any]:
    return [g for g in task.goals if type(g).__name__ in ("At", "Reach")]


def _cost(assembly: Any, costs: dict[str, float]) -> float:
    """The modules' cost, each module as often as the assembly has it (the assembly's
    module instances are a set: a module used twice is one there)."""
    return float(sum(costs[m] for m in assembly.original_module_ids))


def _attempt(assembly: Any, task: Any) -> tuple[int, dict[str, list[float]]]:
    """How many reach goals Timor's IK solves (stopping at the first it cannot), and the
    joint values of those it does."""
    robot = assembly.robot
    solved: dict[str, list[float]] = {}
    for goal in _reach_goals(task):
        q, ok = robot.ik(goal.goal_pose, task=task, max_iter=300)
        if not ok:
            break
        solved[goal.id] = [float(v) for v in q]
    return len(solved), solved


def _ends_with(assembly: Any, end_effector: str) -> bool:
    return bool(assembly.original_module_ids and assembly.original_module_ids[-1] == end_effector)


def _modules(assembly: Any) -> list[str]:
    ids: list[str] = list(assembly.original_module_ids)
    return ids


def _only_end_effector(db: Any, end_effector: str) -> Any:
    """The database without the end effectors other than ``end_effector`` (the task
    names its tool: Timor's searches then assemble only designs that end with it)."""
    from timor.Module import ModulesDB
    from timor.utilities.module_classification import divide_db_in_types

    eefs = {m.id for m in divide_db_in_types(db, strict=False)[3]}
    kept = [m for m in db if m.id not in eefs or m.id == end_effector]
    # (with the database's collision rule: rigid_via_joint for IMPROV)
    return ModulesDB(kept, name=db.name, **getattr(db, "_model_generation_kwargs", {}))


def _search(request: dict[str, Any]) -> dict[str, Any]:
    import numpy as np

    whole, task = _load(request)
    db = _only_end_effector(whole, request["end_effector"])
    costs = {m.id: float(m.header.cost) for m in whole}
    started = time.perf_counter()
    deadline = started + float(request["budget_s"])
    goals = len(_reach_goals(task))
    state: dict[str, Any] = {"first_s": None, "best": None, "checked": 0, "exhausted": False}

    def check(assembly: Any) -> int:
        state["checked"] += 1
        solved, qs = _attempt(assembly, task)
        if solved == goals:
            cost = _cost(assembly, costs)
            if state["first_s"] is None:
                state["first_s"] = time.perf_counter() - started
            if state["best"] is None or cost < state["best"]["cost"]:
                state["best"] = {"modules": _modules(assembly), "cost": cost, "q": qs}
        return solved

    if request["algorithm"] == "exhaustive":
        from timor.configuration_search.LiuIterator import Science2019

        assemblies = Science2019(
            db,
            max_dof=int(request["max_dof"]),
            max_links_between_joints=int(request["max_links_between_joints"]),
        )
        state["exhausted"] = True
        for assembly in assemblies:
            if time.perf_counter() > deadline:
                state["exhausted"] = False
                break
            if _ends_with(assembly, request["end_effector"]):
                check(assembly)
    else:
        from timor.configuration_search.GA import GA

        def fitness(assembly: Any, *_: Any) -> float:
            if time.perf_counter() > deadline or not _ends_with(assembly, request["end_effector"]):
                return -2 * PENALTY
            solved = check(assembly)
            return -_cost(assembly, costs) if solved == goals else -PENALTY - (goals - solved)

        ga = GA(db, rng=np.random.default_rng(int(request["seed"])))
        hp = {"num_generations": 10_000, "population_size": 20, "num_parents_mating": 10}
        ga.optimize(fitness, hp=hp, progress_bar=False, timeout=float(request["budget_s"]))
    state["elapsed_s"] = time.perf_counter() - started
    return state


def _validate(request: dict[str, Any]) -> dict[str, Any]:
    import numpy as np
    from timor.Module import ModuleAssembly
    from timor.task.Constraints import RobotConstraint, SelfCollisionFree

    db, task = _load(request)
    robot = ModuleAssembly.from_serial_modules(db, request["modules"]).robot
    constraints = [c for c in task.constraints if isinstance(c, RobotConstraint)]
    constraints.append(SelfCollisionFree())
    out: dict[str, Any] = {}
    for goal in _reach_goals(task):
        q = np.array(request["q"][goal.id], dtype=float)
        robot.update_configuration(q)
        met = [c.check_single_state(task, robot, q, np.zeros_like(q)) for c in constraints]
        out[goal.id] = {
            "pose": bool(goal.goal_pose.valid(robot.fk(q))),
            "constraints": bool(all(met)),
        }
    return out


def main() -> int:
    request = json.load(sys.stdin)
    offline()
    if request["do"] == "search":
        answer = _search(request)
    elif request["do"] == "validate":
        answer = _validate(request)
    else:
        raise SystemExit(f"unknown request {request['do']!r}")
    json.dump(answer, sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
