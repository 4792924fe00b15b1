"""A task prepared once for many evaluations: targets, coal obstacles, tool, payload."""

from __future__ import annotations

from dataclasses import dataclass

from core.catalog import Catalog
from core.errors import FieldProblem, InvalidTask
from core.kinematics import ArmContext, Obstacle, coal_shape, mesh_obstacle
from core.parts import Box, Cylinder, Part, PartKind, Sphere
from core.targets import Targets, resolve_task
from core.task import Task


@dataclass(frozen=True)
class PreparedTask:
    """Everything an evaluation needs from a task, computed once.

    ``end_effector``: the task's real end effector part (also the virtual end
    effector's tool point and geometry).
    """

    task: Task
    catalog: Catalog
    targets: tuple[Targets, ...]
    context: ArmContext
    end_effector: Part

    @property
    def frame_count(self) -> int:
        return sum(len(t) for t in self.targets)


def _obstacles(task: Task) -> tuple[Obstacle, ...]:
    out = []
    for o in task.obstacles:
        pose = o.pose.to_pose().matrix()
        if o.box is not None:
            shape = coal_shape(Box(tuple(float(v) for v in o.box.size)))  # type: ignore[arg-type]
        elif o.cylinder is not None:
            shape = coal_shape(Cylinder(o.cylinder.radius, o.cylinder.length))
        elif o.sphere is not None:
            shape = coal_shape(Sphere(o.sphere.radius))
        else:
            assert o.mesh is not None
            out.append(mesh_obstacle(o.name, o.mesh.triangles(), pose))
            continue
        out.append(Obstacle(o.name, shape, pose))
    return tuple(out)


def prepare(task: Task, catalog: Catalog) -> PreparedTask:
    """Prepare ``task`` for evaluations with parts of ``catalog``.

    Raises `InvalidTask` when the end effector is not an end effector of the catalog.
    """
    part = catalog.parts.get(task.end_effector)
    if part is None or part.kind != PartKind.END_EFFECTOR:
        known = ", ".join(p.id for p in catalog.of_kind(PartKind.END_EFFECTOR))
        raise InvalidTask(
            [
                FieldProblem(
                    "end_effector",
                    f"{task.end_effector!r} is not an end effector of catalog {catalog.name!r} "
                    f"(it has: {known})",
                )
            ]
        )
    base = task.base.to_pose().matrix()
    context = ArmContext(
        base_in_world=base,
        payload_mass_kg=task.payload.mass,
        payload_com_m=task.payload.com,
        obstacles=_obstacles(task),
    )
    return PreparedTask(task, catalog, resolve_task(task), context, part)
