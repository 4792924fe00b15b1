"""The JSON schema of catalog data files (pydantic), and its conversion to `Part` values.

A catalog directory holds ``catalog.json`` (``{"name", "description", "currency"}``,
and ``extends`` to build on another catalog) and any number of part files ``*.json``,
each ``{"parts": [ ... ]}``. Lengths in m,
masses in kg, torques in N·m, speeds in rad/s, angles in rad except mounting
orientations (deg, so that they compare exactly).
"""

from __future__ import annotations

import itertools
import os
from typing import Literal

from pydantic import Field, field_validator, model_validator

from core.model.parts import (
    ActuatorSpec,
    Box,
    CutToLength,
    Cylinder,
    Geometry,
    HrdfElement,
    Inertial,
    Interface,
    Mesh,
    Part,
    PartKind,
    Sphere,
)
from core.model.schema_types import (
    BoxIn,
    CylinderIn,
    Finite,
    NonNegative,
    PoseIn,
    Positive,
    SphereIn,
    Strict,
    Vec3,
    check_one_shape,
)


class MeshSpec(Strict):
    file: str = Field(description="STL file, relative to the catalog directory")
    scale: Positive = 1.0


class GeometrySpec(Strict):
    """One shape: exactly one of box, cylinder, sphere, mesh, and its pose."""

    box: BoxIn | None = None
    cylinder: CylinderIn | None = None
    sphere: SphereIn | None = None
    mesh: MeshSpec | None = None
    pose: PoseIn = PoseIn()

    @model_validator(mode="after")
    def _exactly_one(self) -> GeometrySpec:
        check_one_shape(self)
        return self


class InterfaceSpec(Strict):
    type: str = Field(min_length=1)
    polarity: str = Field(min_length=1)
    pose: PoseIn = PoseIn()
    mount_orientations_deg: tuple[Finite, ...] = (0.0,)

    @field_validator("mount_orientations_deg")
    @classmethod
    def _distinct(cls, value: tuple[float, ...]) -> tuple[float, ...]:
        if not value:
            raise ValueError("list at least one orientation")
        if len(set(value)) != len(value):
            raise ValueError("orientations must be distinct")
        return value


class InertiaSpec(Strict):
    ixx: NonNegative
    iyy: NonNegative
    izz: NonNegative
    ixy: Finite = 0.0
    ixz: Finite = 0.0
    iyz: Finite = 0.0


class ActuatorFields(Strict):
    joint_pose: PoseIn
    peak_torque_nm: Positive
    continuous_torque_nm: Positive
    max_speed_rad_s: Positive
    position_limits_rad: tuple[Finite, Finite] | None = None
    torque_speed_nm: tuple[tuple[NonNegative, NonNegative], ...] = Field(
        default=(),
        description="a published torque-speed curve: (speed rad/s, torque N·m) points, "
        "speeds increasing; without one, peak torque falls linearly to 0 at max speed",
    )
    gear_ratio: Positive | None = Field(
        default=None, description="the gearbox's reduction (motor turns per output turn)"
    )
    rotor_inertia_kgm2: NonNegative | None = Field(
        default=None,
        description="the motor rotor's inertia about its axis, at the motor (kg·m²); with "
        "gear_ratio it gives the armature (rotor inertia · ratio²) of the MuJoCo model",
    )

    @model_validator(mode="after")
    def _ordered(self) -> ActuatorFields:
        if self.continuous_torque_nm > self.peak_torque_nm:
            raise ValueError("continuous_torque_nm exceeds peak_torque_nm")
        speeds = [p[0] for p in self.torque_speed_nm]
        if any(b <= a for a, b in itertools.pairwise(speeds)):
            raise ValueError("torque_speed_nm speeds must increase")
        lim = self.position_limits_rad
        if lim is not None and not lim[0] < lim[1]:
            raise ValueError("position_limits_rad must be [lower, upper] with lower < upper")
        return self


class HrdfSpec(Strict):
    """The HEBI element a part is, for HRDF export (see `core.model.parts.HrdfElement`)."""

    element: Literal["actuator", "bracket", "link", "end-effector"]
    type: str = Field(min_length=1)
    extension_m: Positive | None = None
    twist_rad: Finite | None = None

    @model_validator(mode="after")
    def _link_fields(self) -> HrdfSpec:
        is_link = self.element == "link"
        if is_link != (self.extension_m is not None and self.twist_rad is not None):
            raise ValueError("extension_m and twist_rad go with element 'link', and only with it")
        return self


class CutSpec(Strict):
    """A link cut to any length (see `core.model.parts.CutToLength`): its entry describes it
    at the shortest extension of the range."""

    extension_range_m: tuple[NonNegative, Positive] = Field(
        description="[shortest, longest] extension (m), each a whole number of millimetres"
    )
    price_per_m: NonNegative = Field(description="price added per metre of extension")
    mass_per_m: NonNegative = Field(description="mass (kg) added per metre of extension")

    @field_validator("extension_range_m")
    @classmethod
    def _whole_mm(cls, value: tuple[float, float]) -> tuple[float, float]:
        if not value[0] < value[1]:
            raise ValueError("must be [shortest, longest] with shortest < longest")
        if any(abs(v * 1000 - round(v * 1000)) > 1e-6 for v in value):
            raise ValueError("links are cut to the millimetre: give whole millimetres")
        return value


class PartSpec(Strict):
    id: str = Field(min_length=1, pattern=r"^[A-Za-z0-9_.\-]+$")
    name: str = Field(min_length=1)
    kind: Literal["base", "actuator", "link", "bracket", "end_effector"]
    label: str | None = None
    price: NonNegative
    mass_kg: NonNegative
    com_m: Vec3 = (0.0, 0.0, 0.0)
    inertia_kgm2: InertiaSpec
    geometry: tuple[GeometrySpec, ...] = ()
    input: InterfaceSpec | None = None
    output: InterfaceSpec | None = None
    actuator: ActuatorFields | None = None
    tool_pose: PoseIn | None = None
    hrdf: HrdfSpec | None = None
    cut_to_length: CutSpec | None = None

    @model_validator(mode="after")
    def _fields_of_kind(self) -> PartSpec:
        need_input = self.kind != "base"
        need_output = self.kind != "end_effector"
        if need_input != (self.input is not None):
            raise ValueError(f"a {self.kind} {'needs' if need_input else 'has no'} input")
        if need_output != (self.output is not None):
            raise ValueError(f"a {self.kind} {'needs' if need_output else 'has no'} output")
        if (self.kind == "actuator") != (self.actuator is not None):
            raise ValueError("actuator fields go with kind 'actuator', and only with it")
        if (self.kind == "end_effector") != (self.tool_pose is not None):
            raise ValueError("tool_pose goes with kind 'end_effector', and only with it")
        if self.hrdf is not None and self.hrdf.element != self.kind.replace("_", "-"):
            raise ValueError(f"hrdf.element {self.hrdf.element!r} does not fit kind {self.kind!r}")
        if self.cut_to_length is not None:
            if self.kind != "link":
                raise ValueError("cut_to_length goes with kind 'link' only")
            shortest = self.cut_to_length.extension_range_m[0]
            listed = self.hrdf.extension_m if self.hrdf is not None else None
            if listed is not None and abs(listed - shortest) > 1e-9:
                raise ValueError(
                    f"hrdf.extension_m {listed:g} must be the shortest cut {shortest:g}: "
                    "a cut link's entry describes its shortest cut"
                )
        return self


class CatalogHeader(Strict):
    name: str = Field(min_length=1, pattern=r"^[A-Za-z0-9_.\-]+$")
    description: str = ""
    currency: str = "USD"
    self_contact_joints: int = Field(
        default=1,
        ge=1,
        le=2,
        description="how many joints apart two parts' bodies must be for a contact between "
        "them to count (parts next to each other never count): 1, the default, or 2 for "
        "modules whose bodies one joint apart may overlap (Timor's rigid_via_joint)",
    )
    extends: str | None = Field(
        default=None,
        description="a catalog whose part files this one also has (a shipped catalog's "
        "name, or a directory relative to this one); a file of the same name here "
        "replaces that catalog's",
    )


class PartFile(Strict):
    parts: tuple[PartSpec, ...]


def _shape(spec: GeometrySpec, directory: str) -> Box | Cylinder | Sphere | Mesh:
    if spec.box is not None:
        return Box(tuple(float(v) for v in spec.box.size))  # type: ignore[arg-type]
    if spec.cylinder is not None:
        return Cylinder(spec.cylinder.radius, spec.cylinder.length)
    if spec.sphere is not None:
        return Sphere(spec.sphere.radius)
    assert spec.mesh is not None
    return Mesh(os.path.abspath(os.path.join(directory, spec.mesh.file)), spec.mesh.scale)


def _interface(spec: InterfaceSpec) -> Interface:
    return Interface(spec.type, spec.polarity, spec.pose.to_pose(), spec.mount_orientations_deg)


def to_part(spec: PartSpec, directory: str) -> Part:
    """The domain value of a validated part entry; mesh paths resolve in ``directory``."""
    i = spec.inertia_kgm2
    actuator = None
    if spec.actuator is not None:
        a = spec.actuator
        actuator = ActuatorSpec(
            a.joint_pose.to_pose(),
            a.peak_torque_nm,
            a.continuous_torque_nm,
            a.max_speed_rad_s,
            a.position_limits_rad,
            tuple((float(w), float(t)) for w, t in a.torque_speed_nm),
            a.gear_ratio,
            a.rotor_inertia_kgm2,
        )
    return Part(
        id=spec.id,
        name=spec.name,
        kind=PartKind(spec.kind),
        label=spec.label or spec.id,
        price=spec.price,
        inertial=Inertial(spec.mass_kg, spec.com_m, (i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz)),
        geometry=tuple(Geometry(_shape(g, directory), g.pose.to_pose()) for g in spec.geometry),
        input=_interface(spec.input) if spec.input else None,
        output=_interface(spec.output) if spec.output else None,
        actuator=actuator,
        tool_pose=spec.tool_pose.to_pose() if spec.tool_pose else None,
        hrdf=(
            HrdfElement(h.element, h.type, h.extension_m, h.twist_rad)
            if (h := spec.hrdf) is not None
            else None
        ),
        cut=(
            CutToLength(c.extension_range_m, c.price_per_m, c.mass_per_m)
            if (c := spec.cut_to_length) is not None
            else None
        ),
    )
