"""Base placement: the region a task lets the base stand in (`BaseRegion`), where the
search put it (`BasePlacement`), and the task with its base fixed there (`placed_task`).

A placement is an offset (m, world axes) of the base origin from the task's base
``xyz`` and a yaw (rad) about the world z added to the base's orientation: the base
frame is ``Trans(xyz + offset) · Rz(yaw) · R_base``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from core.model.task import BaseIn, Task
from core.model.transforms import Matrix, matrix_to_rpy

ROUND_DIGITS = 6  # a chosen position is kept to the micrometre (and a yaw to the µrad)


@dataclass(frozen=True, slots=True)
class BasePlacement:
    """Where the base stands within its region: ``offset_m`` from the task's base
    ``xyz`` (m, world axes) and ``yaw_rad`` about the world z (added to its orientation)."""

    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_rad: float = 0.0

    @property
    def row(self) -> np.ndarray:
        """The placement as a row (4,): offset x, y, z (m), yaw (rad)."""
        return np.array([*self.offset_m, self.yaw_rad])


@dataclass(frozen=True, slots=True)
class BaseRegion:
    """A task's base region: half its edges (m, world axes), its yaw range (rad) and the
    grid its positions snap to (m, counted from the centre; None: none)."""

    half_m: tuple[float, float, float]
    yaw_rad: tuple[float, float]
    step_m: float | None = None
    prefer: str | None = None  # "centre", "clearance" or None (`RegionIn.prefer`)

    @staticmethod
    def of(task: Task) -> BaseRegion | None:
        """The task's region, or None when its base is fixed (no region)."""
        region = task.base.region
        if region is None:
            return None
        sx, sy, sz = (float(v) / 2 for v in region.size_m)
        lo, hi = (float(v) for v in region.yaw_rad)
        return BaseRegion((sx, sy, sz), (lo, hi), region.step_m, region.prefer)

    @property
    def yaw_free(self) -> bool:
        """Whether the yaw is a variable (its range is more than one value)."""
        return self.yaw_rad[1] > self.yaw_rad[0]

    @property
    def moves(self) -> bool:
        """Whether the position is a variable (some edge is longer than 0)."""
        return any(h > 0.0 for h in self.half_m)

    @property
    def free(self) -> bool:
        """Whether the search has anything to choose (a region of one pose has not)."""
        return self.moves or self.yaw_free

    @property
    def extent_row(self) -> np.ndarray:
        """How far a placement may be from the centre, as a row (4,): half the box's
        edges (m) and half the yaw range (rad)."""
        return np.array([*self.half_m, (self.yaw_rad[1] - self.yaw_rad[0]) / 2])

    @property
    def centre_row(self) -> np.ndarray:
        """The region's centre as a placement row (4,): the box's centre, the middle of
        the yaw range."""
        return np.array([0.0, 0.0, 0.0, sum(self.yaw_rad) / 2])

    def off_centre(self, row: np.ndarray) -> float:
        """How far a placement row is from the region's centre, in half extents along
        each free coordinate."""
        extent = self.extent_row
        free = extent > 0.0
        return float(np.linalg.norm((row - self.centre_row)[free] / extent[free]))

    @property
    def nominal(self) -> BasePlacement:
        """The region's centre, at its least yaw (its only one when the yaw is fixed)."""
        return BasePlacement((0.0, 0.0, 0.0), self.yaw_rad[0])

    def axis_values(self, axis: int) -> tuple[float, ...] | None:
        """The grid's offsets (m) along one world axis, or None without a grid."""
        if self.step_m is None:
            return None
        steps = int(self._grid_steps()[axis])
        return tuple(round(k * self.step_m, 9) for k in range(-steps, steps + 1))

    def _grid_steps(self) -> np.ndarray:
        """How many grid steps fit in each half edge (3,); the grid must have a step."""
        assert self.step_m is not None
        return np.floor(np.asarray(self.half_m) / self.step_m + 1e-9)

    def grid_size(self) -> int | None:
        """How many positions the grid has (None without a grid)."""
        if self.step_m is None:
            return None
        return math.prod(len(self.axis_values(a) or ()) for a in range(3))

    def snap(self, offset_m: np.ndarray, yaw_rad: float) -> BasePlacement:
        """The nearest placement within the region to an offset (m) and yaw (rad): on
        the grid when it has one, rounded (`ROUND_DIGITS`)."""
        ((x, y, z, yaw),) = self.snap_rows(np.array([[*offset_m[:3], yaw_rad]]))
        return BasePlacement((float(x), float(y), float(z)), float(yaw))

    def snap_rows(self, rows: np.ndarray) -> np.ndarray:
        """`snap` for many placements: rows (P, 4) of offset x, y, z (m) and yaw (rad)."""
        half = np.asarray(self.half_m)
        xyz = np.clip(rows[:, :3], -half, half)
        if self.step_m is not None:
            most = self._grid_steps() * self.step_m
            xyz = np.clip(np.round(xyz / self.step_m) * self.step_m, -most, most)
        lo, hi = self.yaw_rad
        yaw = np.clip(np.round(np.clip(rows[:, 3], lo, hi), ROUND_DIGITS), lo, hi)
        return np.column_stack([np.round(xyz, ROUND_DIGITS), yaw]) + 0.0

    def placement(self, row: np.ndarray) -> BasePlacement:
        """The placement of one snapped row (`snap_rows`)."""
        return BasePlacement((float(row[0]), float(row[1]), float(row[2])), float(row[3]))


def base_matrix(base: BaseIn, placement: BasePlacement) -> Matrix:
    """The base frame (4x4, world) of ``base`` placed at ``placement``."""
    out: Matrix = base_matrices(base, placement.row[None])[0]
    return out


def base_matrices(base: BaseIn, rows: np.ndarray) -> np.ndarray:
    """`base_matrix` for many placements: rows (P, 4) of offset (m) and yaw (rad)."""
    nominal = base.to_pose().matrix()
    c, s = np.cos(rows[:, 3]), np.sin(rows[:, 3])
    turn = np.zeros((len(rows), 3, 3))
    turn[:, 0, 0], turn[:, 0, 1], turn[:, 1, 0], turn[:, 1, 1] = c, -s, s, c
    turn[:, 2, 2] = 1.0
    out = np.tile(np.eye(4), (len(rows), 1, 1))
    out[:, :3, :3] = turn @ nominal[:3, :3]
    out[:, :3, 3] = nominal[:3, 3] + rows[:, :3]
    return out


def placed_task(task: Task, placement: BasePlacement) -> Task:
    """``task`` with its base fixed at ``placement`` (its region dropped): the task the
    design found does, which its package and reports are written for."""
    frame = base_matrix(task.base, placement)
    x, y, z = (round(float(v), 9) + 0.0 for v in frame[:3, 3])
    roll, pitch, yaw = (round(v, 12) + 0.0 for v in matrix_to_rpy(frame[:3, :3]))
    return task.model_copy(update={"base": BaseIn(xyz=(x, y, z), rpy=(roll, pitch, yaw))})


class PlacedBase(BaseModel):
    """Where the search stood the base, for a task that gives a base region: its pose
    (world) and how far that is from the task's base pose."""

    model_config = ConfigDict(frozen=True)

    xyz: tuple[float, float, float] = Field(description="the base origin (m, world)")
    rpy: tuple[float, float, float] = Field(description="its orientation (rad, URDF order)")
    offset_m: tuple[float, float, float] = Field(
        description="from the task's base xyz (m, world axes)"
    )
    yaw_rad: float = Field(description="about the world z, added to the base's orientation")
    message: str = Field(description="the same in a sentence")

    @staticmethod
    def of(task: Task, placement: BasePlacement) -> PlacedBase:
        base = placed_task(task, placement).base
        assert base.rpy is not None
        (x, y, z), (dx, dy, dz) = base.xyz, placement.offset_m
        message = (
            f"the base stands at ({x:.4g}, {y:.4g}, {z:.4g}) m, yaw {placement.yaw_rad:.4g} "
            f"rad: ({dx:.4g}, {dy:.4g}, {dz:.4g}) m from its region's centre"
        )
        return PlacedBase(
            xyz=base.xyz,
            rpy=base.rpy,
            offset_m=placement.offset_m,
            yaw_rad=placement.yaw_rad,
            message=message,
        )


__all__ = ["BasePlacement", "BaseRegion", "PlacedBase", "base_matrix", "placed_task"]
