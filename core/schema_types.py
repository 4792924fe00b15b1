"""Field types and models shared by the task and catalog schemas (pydantic, frozen)."""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, model_validator

from core.transforms import Pose, matrix_to_quat, rpy_to_matrix

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Vec3 = tuple[Finite, Finite, Finite]
QUAT_NORM_TOLERANCE = 1e-3
SHAPES = ("box", "cylinder", "sphere", "mesh")


class Strict(BaseModel):
    """Frozen, and refusing unknown fields."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class PoseIn(Strict):
    """A pose: ``xyz`` (m) and at most one of ``rpy`` (rad, URDF order) or ``quat_xyzw``
    (a unit quaternion, normalised on use)."""

    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 | None = None
    quat_xyzw: tuple[Finite, Finite, Finite, Finite] | None = None

    @model_validator(mode="after")
    def _rotation(self) -> PoseIn:
        if self.rpy is not None and self.quat_xyzw is not None:
            raise ValueError("give at most one of rpy or quat_xyzw")
        if self.quat_xyzw is not None:
            norm = math.sqrt(sum(c * c for c in self.quat_xyzw))
            if abs(norm - 1.0) > QUAT_NORM_TOLERANCE:
                raise ValueError(f"quat_xyzw must be a unit quaternion (its norm is {norm:.6g})")
        return self

    def to_pose(self) -> Pose:
        xyz = (float(self.xyz[0]), float(self.xyz[1]), float(self.xyz[2]))
        if self.quat_xyzw is not None:
            norm = math.sqrt(sum(c * c for c in self.quat_xyzw))
            x, y, z, w = (float(c) / norm for c in self.quat_xyzw)
            return Pose(xyz, (x, y, z, w))
        if self.rpy is not None:
            return Pose(xyz, matrix_to_quat(rpy_to_matrix(*self.rpy)))
        return Pose(xyz)


class BoxIn(Strict):
    size: tuple[Positive, Positive, Positive] = Field(description="edge lengths, m")


class CylinderIn(Strict):
    radius: Positive = Field(description="m")
    length: Positive = Field(description="m, along the pose's z axis")


class SphereIn(Strict):
    radius: Positive = Field(description="m")


def check_one_shape(model: BaseModel) -> None:
    """Raise unless exactly one of box, cylinder, sphere, mesh is given."""
    given = [k for k in SHAPES if getattr(model, k) is not None]
    if len(given) != 1:
        raise ValueError(f"give exactly one of box, cylinder, sphere, mesh (got {given})")
