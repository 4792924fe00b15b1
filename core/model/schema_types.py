"""Field types and models shared by the task and catalog schemas (pydantic, frozen)."""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator

from core.model.transforms import Pose, matrix_to_quat, rpy_to_matrix

# Every number is a JSON number (strict: no strings, no booleans), finite, and within a
# physical bound: a robot cell is well inside ±100 m, an angle within ±100 rad.
MAX_COORDINATE_M = 100.0
MAX_SIZE_M = 100.0
MAX_ANGLE_RAD = 100.0
Finite = Annotated[float, Field(allow_inf_nan=False, strict=True)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False, strict=True)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False, strict=True)]
Coordinate = Annotated[
    float, Field(ge=-MAX_COORDINATE_M, le=MAX_COORDINATE_M, allow_inf_nan=False, strict=True)
]
Size = Annotated[float, Field(gt=0, le=MAX_SIZE_M, allow_inf_nan=False, strict=True)]
Angle = Annotated[
    float, Field(ge=-MAX_ANGLE_RAD, le=MAX_ANGLE_RAD, allow_inf_nan=False, strict=True)
]
Vec3 = tuple[Coordinate, Coordinate, Coordinate]


def _printable(name: str) -> str:
    bad = sorted({f"U+{ord(c):04X}" for c in name if ord(c) < 0x20 or ord(c) == 0x7F})
    if bad:
        raise ValueError(f"must not contain a control character (it has {', '.join(bad)})")
    return name


# a name that goes into files (package.xml, URDF, CSV): printable, no control character
Name = Annotated[
    str,
    Field(
        min_length=1,
        max_length=100,
        description="1 to 100 characters, none of them a control character",
    ),
    AfterValidator(_printable),
]
QUAT_NORM_TOLERANCE = 1e-3
SHAPES = ("box", "cylinder", "sphere", "mesh")


class Strict(BaseModel):
    """Frozen, and refusing unknown fields."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class PoseIn(Strict):
    """A pose: ``xyz`` (m) and at most one of ``rpy`` (rad, URDF order) or ``quat_xyzw``
    (a unit quaternion, normalised on use)."""

    xyz: Vec3 = Field(default=(0.0, 0.0, 0.0), description="m, each within ±100")
    rpy: tuple[Angle, Angle, Angle] | None = None
    quat_xyzw: tuple[Finite, Finite, Finite, Finite] | None = None  # unit: bounded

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
    size: tuple[Size, Size, Size] = Field(description="edge lengths, m (at most 100)")


class CylinderIn(Strict):
    radius: Size = Field(description="m")
    length: Size = Field(description="m, along the pose's z axis")


class SphereIn(Strict):
    radius: Size = Field(description="m")


def check_one_shape(model: BaseModel) -> None:
    """Raise unless exactly one of box, cylinder, sphere, mesh is given."""
    given = [k for k in SHAPES if getattr(model, k) is not None]
    if len(given) != 1:
        raise ValueError(f"give exactly one of box, cylinder, sphere, mesh (got {given})")
