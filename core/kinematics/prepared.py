"""A task prepared once for many evaluations: targets, coal obstacles, tool, payload."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass

import coal
import numpy as np
from numpy.typing import NDArray

from core.errors import FieldProblem, InvalidTask
from core.kinematics.arm import ArmContext, Obstacle, coal_shape, mesh_obstacle
from core.model.catalog import Catalog
from core.model.parts import Box, Cylinder, Part, PartKind, Shape, Sphere
from core.model.placement import BasePlacement, BaseRegion, base_matrix, placed_task
from core.model.targets import Targets, resolve_task
from core.model.task import ObstacleIn, Task

Triangles = NDArray[np.float64]  # (n, 3, 3) triangle corners, m


@dataclass(frozen=True)
class PreparedTask:
    """Everything an evaluation needs from a task, computed once.

    ``end_effector``: the task's real end effector part (also the virtual end
    effector's tool point and geometry). ``region``: where the base may stand when the
    task gives a region (`core.model.placement`); ``placement``: where it stands in
    ``context`` (the region's centre at its least yaw, until `placed`).
    """

    task: Task
    catalog: Catalog
    targets: tuple[Targets, ...]
    context: ArmContext
    end_effector: Part
    region: BaseRegion | None = None
    placement: BasePlacement | None = None

    @property
    def base_free(self) -> bool:
        """Whether the search chooses the base's position or yaw."""
        return self.region is not None and self.region.free

    @property
    def base_slack_m(self) -> tuple[float, float, float]:
        """How far (m) the base may move either way along each world axis (0 when fixed)."""
        return self.region.half_m if self.region is not None else (0.0, 0.0, 0.0)

    @property
    def base_yaw_rad(self) -> tuple[float, float] | None:
        """The base's yaw limits (rad) when the search chooses it, else None."""
        if self.region is None or not self.region.yaw_free:
            return None
        return self.region.yaw_rad

    def placed(self, placement: BasePlacement) -> PreparedTask:
        """This task with its base fixed at ``placement`` (its region's targets and
        obstacles kept: only the base moves)."""
        base = base_matrix(self.task.base, placement)
        context = dataclasses.replace(self.context, base_in_world=base)
        return PreparedTask(
            placed_task(self.task, placement),
            self.catalog,
            self.targets,
            context,
            self.end_effector,
            None,
            placement,
        )

    @property
    def home_targets(self) -> Targets:
        """The task's home pose as a one-frame trajectory named ``home`` (a task whose home
        is a pose)."""
        home = self.task.home
        assert home is not None and home.pose is not None
        return Targets("home", home.pose.to_pose().matrix()[None], None)

    @property
    def reach_targets(self) -> tuple[Targets, ...]:
        """What a design must reach: the trajectories' targets, then the home pose (a
        task whose home is a pose), which the search scores designs on as well."""
        home = self.task.home
        if home is None or home.pose is None:
            return self.targets
        return (*self.targets, self.home_targets)

    @property
    def frame_count(self) -> int:
        return sum(len(t) for t in self.targets)

    @property
    def mesh_triangles(self) -> int:
        """Triangles of the task's mesh obstacles, in all (counted on their collision
        meshes: the STL is not read again)."""
        return sum(
            int(o.shape.num_tris)
            for o in self.context.obstacles
            if isinstance(o.shape, coal.BVHModelBase)
        )


def obstacle_shape(obstacle: ObstacleIn) -> Shape | Triangles:
    """A task obstacle's shape: a primitive, or its mesh's triangles (m)."""
    if obstacle.box is not None:
        size = obstacle.box.size
        return Box((float(size[0]), float(size[1]), float(size[2])))
    if obstacle.cylinder is not None:
        return Cylinder(obstacle.cylinder.radius, obstacle.cylinder.length)
    if obstacle.sphere is not None:
        return Sphere(obstacle.sphere.radius)
    assert obstacle.mesh is not None
    return np.asarray(obstacle.mesh.triangles(), dtype=np.float64)


def _obstacles(task: Task) -> tuple[Obstacle, ...]:
    out = []
    for o in task.obstacles:
        pose = o.pose.to_pose().matrix()
        shape = obstacle_shape(o)
        if isinstance(shape, np.ndarray):
            out.append(mesh_obstacle(o.name, shape, pose))
        else:
            out.append(Obstacle(o.name, coal_shape(shape), pose))
    return tuple(out)


def check_task(task: Task, catalog: Catalog) -> None:
    """What a task asks of the catalog, checked without building anything: its end
    effector is one of the catalog's, and its objective weighs only parts the catalog
    has (a weight that would silently not apply). Raises `InvalidTask` naming each."""
    problems = []
    part = catalog.parts.get(task.end_effector)
    if part is None or part.kind != PartKind.END_EFFECTOR:
        known = ", ".join(p.id for p in catalog.of_kind(PartKind.END_EFFECTOR))
        problems.append(
            FieldProblem(
                "end_effector",
                f"{task.end_effector!r} is not an end effector of catalog {catalog.name!r} "
                f"(it has: {known})",
            )
        )
    if isinstance(task.objective, Mapping):
        problems += [
            FieldProblem(f"objective.{key}", f"no part {key!r} in catalog {catalog.name!r}")
            for key in task.objective
            if key not in catalog.parts
        ]
    if problems:
        raise InvalidTask(problems)


def prepare(task: Task, catalog: Catalog) -> PreparedTask:
    """Prepare ``task`` for evaluations with parts of ``catalog`` (`check_task` first:
    `InvalidTask` naming what the catalog lacks)."""
    check_task(task, catalog)
    part = catalog.parts[task.end_effector]
    region = BaseRegion.of(task)
    placement = region.nominal if region is not None else None
    base = base_matrix(task.base, placement or BasePlacement())
    context = ArmContext(
        base_in_world=base,
        payload_mass_kg=task.payload.mass,
        payload_com_m=task.payload.com,
        obstacles=_obstacles(task),
        clearance_m=task.clearance_m or 0.0,
        self_contact_joints=catalog.self_contact_joints,
    )
    return PreparedTask(task, catalog, resolve_task(task), context, part, region, placement)
