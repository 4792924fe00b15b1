"""Modular parts as immutable values: interfaces, inertia, geometry, actuator ratings.

Frames: every part's own frame is its *input* interface frame (a base has none and
uses its mounting frame). All poses, centres of mass and geometries of a part are
expressed in that frame. An actuator's joint turns about +z of its joint frame, and
its output interface is given in the joint's moving frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import NDArray

from core.errors import NoOutput
from core.model.transforms import IDENTITY, Pose


class PartKind(StrEnum):
    """What a part is; decides which fields it must have."""

    BASE = "base"
    ACTUATOR = "actuator"
    LINK = "link"
    BRACKET = "bracket"
    END_EFFECTOR = "end_effector"


@dataclass(frozen=True, slots=True)
class Interface:
    """A mechanical interface: parts join where types match and polarities differ.

    ``pose``: the interface frame in the part frame (identity for inputs).
    ``mount_orientations_deg``: rotations about the interface's z axis (deg) at which a
    child may be mounted on it; only on inputs.
    """

    type: str
    polarity: str
    pose: Pose = IDENTITY
    mount_orientations_deg: tuple[float, ...] = (0.0,)


@dataclass(frozen=True, slots=True)
class Inertial:
    """Mass (kg), centre of mass (m, part frame) and inertia about the COM (kg·m²).

    ``inertia_kgm2`` is (ixx, iyy, izz, ixy, ixz, iyz), axes parallel to the part frame.
    """

    mass_kg: float
    com_m: tuple[float, float, float]
    inertia_kgm2: tuple[float, float, float, float, float, float]


@dataclass(frozen=True, slots=True)
class Box:
    """A box with edge lengths ``size_m`` (m), centred on its pose."""

    size_m: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class Cylinder:
    """A cylinder about the z axis of its pose, centred on it; radius and length in m."""

    radius_m: float
    length_m: float


@dataclass(frozen=True, slots=True)
class Sphere:
    """A sphere of radius ``radius_m`` (m) centred on its pose."""

    radius_m: float


@dataclass(frozen=True, slots=True)
class Mesh:
    """A triangle mesh from an STL file (absolute path), scaled by ``scale``."""

    path: str
    scale: float = 1.0


Shape = Box | Cylinder | Sphere | Mesh


@dataclass(frozen=True, slots=True)
class Geometry:
    """A collision (and visual) shape placed in the part frame."""

    shape: Shape
    pose: Pose = IDENTITY


@dataclass(frozen=True, slots=True)
class ActuatorSpec:
    """A revolute joint and its ratings.

    ``joint_pose``: joint frame in the part frame; the joint turns about its +z.
    Torques in N·m, speed in rad/s, limits in rad (``None``: continuous rotation).
    ``max_speed_rad_s`` is the no-load speed. The torque-speed envelope: the torque the
    actuator can give at a speed, from ``torque_speed_nm`` ((speed rad/s, torque N·m)
    points, interpolated) when the catalog has a published curve, else the straight line
    from the peak torque at stall to zero at the no-load speed. ``gear_ratio`` and
    ``rotor_inertia_kg_m2`` (the motor's rotor, at the motor) give the armature; None:
    unknown (no armature).
    """

    joint_pose: Pose
    peak_torque_nm: float
    continuous_torque_nm: float
    max_speed_rad_s: float
    position_limits_rad: tuple[float, float] | None = None
    torque_speed_nm: tuple[tuple[float, float], ...] = ()
    gear_ratio: float | None = None
    rotor_inertia_kg_m2: float | None = None

    @property
    def armature_kg_m2(self) -> float:
        """The rotor's inertia seen at the output: rotor inertia · gear ratio² (kg·m²)."""
        if self.gear_ratio is None or self.rotor_inertia_kg_m2 is None:
            return 0.0
        return self.rotor_inertia_kg_m2 * self.gear_ratio**2

    @property
    def damping_nm_s_rad(self) -> float:
        """The envelope's slope from stall to no-load (N·m·s/rad): a joint with this
        damping, pushed at the stall torque, settles at the no-load speed."""
        return float(self.available_torque_nm(0.0)) / self.max_speed_rad_s

    def available_torque_nm(self, speed_rad_s: float | NDArray[np.float64]) -> NDArray[np.float64]:
        """The envelope: the torque (N·m) available at a joint speed (rad/s, either sign)."""
        speed = np.abs(np.asarray(speed_rad_s, dtype=np.float64))
        if self.torque_speed_nm:
            points = np.array(self.torque_speed_nm)
            return np.asarray(np.interp(speed, points[:, 0], points[:, 1], right=0.0))
        return np.asarray(self.peak_torque_nm * np.clip(1.0 - speed / self.max_speed_rad_s, 0, 1))


@dataclass(frozen=True, slots=True)
class HrdfElement:
    """How a part is written in HEBI's robot description format (HRDF).

    ``element``: the HRDF element (``actuator``, ``bracket``, ``link``,
    ``end-effector``); ``type``: its ``type`` attribute (``X5-4``, ``X5HeavyRightOutside``,
    ``X5``, ``X5Parallel``). Links also carry ``extension_m`` (m) and ``twist_rad`` (rad).
    """

    element: str
    type: str
    extension_m: float | None = None
    twist_rad: float | None = None


@dataclass(frozen=True, slots=True)
class CutToLength:
    """A link the supplier cuts to any length in ``extension_range_m`` (m), to the
    millimetre. Its catalog entry describes it at the shortest extension; each metre
    more adds ``price_per_m`` to its price and ``mass_per_m`` (kg) to its mass. Its
    length runs along its frame's +x (see `cut_part`)."""

    extension_range_m: tuple[float, float]
    price_per_m: float
    mass_per_m: float

    @property
    def extension_range_mm(self) -> tuple[int, int]:
        """``extension_range_m`` in whole millimetres, the unit cuts are named in."""
        shortest, longest = self.extension_range_m
        return round(shortest * 1000), round(longest * 1000)


@dataclass(frozen=True, slots=True)
class Part:
    """One modular part of a catalog.

    ``price``: a user-editable cost in the catalog's currency. ``tool_pose`` (end
    effectors only): the tool point in the part frame. ``label``: short text for the
    one-line form of a design. ``hrdf``: the HEBI element this part is (``None``: not a
    HEBI part; end effectors without one are written as HRDF custom end effectors).
    ``cut``: set on a link listed as cut to length (the entry is its shortest cut);
    `cut_part` gives it at another length, with ``cut_to_m``, the extension (m) to cut.
    """

    id: str
    name: str
    kind: PartKind
    label: str
    price: float
    inertial: Inertial
    geometry: tuple[Geometry, ...]
    input: Interface | None
    output: Interface | None
    actuator: ActuatorSpec | None = None
    tool_pose: Pose | None = None
    hrdf: HrdfElement | None = None
    cut: CutToLength | None = None
    cut_to_m: float | None = None

    @property
    def is_actuator(self) -> bool:
        """True for parts that add a joint."""
        return self.actuator is not None

    def output_in_part(self) -> Pose:
        """The output interface frame in the part frame, joint at zero (actuators)."""
        if self.output is None:
            raise NoOutput(self.id)
        if self.actuator is None:
            return self.output.pose
        return Pose.from_matrix(self.actuator.joint_pose.matrix() @ self.output.pose.matrix())


def can_connect(parent_output: Interface, child_input: Interface) -> str | None:
    """None when the child's input mates with the parent's output, else why not."""
    if parent_output.type != child_input.type:
        return f"interface types differ ({parent_output.type} vs {child_input.type})"
    if parent_output.polarity == child_input.polarity:
        return f"both interfaces have polarity {child_input.polarity}"
    return None


CUT_SEPARATOR = "@"  # a cut link's id: its catalog id, then "@", then its extension in mm


def cut_id(part_id: str, extension_mm: int) -> str:
    """The id of a cut-to-length link cut to ``extension_mm`` (mm)."""
    return f"{part_id}{CUT_SEPARATOR}{extension_mm}mm"


def cut_part(part: Part, extension_mm: int) -> Part:
    """``part``, a cut-to-length link, cut to an extension of ``extension_mm`` (mm).

    Extending a link by d (m) beyond its listed, shortest cut stretches it along its
    frame's x: the output moves by d along x; cylinders along x and boxes lengthen by d
    and their centres move by d/2; other shapes beyond the listed middle move with the
    output, the rest stay. The mass grows by ``mass_per_m`` · d and its centre moves by
    d/2 along x; the inertia scales with the mass and its two axes across x add
    m · (e² − e₀²) / 12, e₀ and e the listed and the new extension (a uniform tube's).
    For HEBI's X-series links this gives the parts HEBI lists at each length.
    """
    cut = part.cut
    if cut is None or part.output is None:
        raise ValueError(f"part {part.id!r} is not cut to length")
    extension_m = extension_mm / 1000.0
    listed_m = cut.extension_range_m[0]
    d = extension_m - listed_m
    mass = part.inertial.mass_kg + cut.mass_per_m * d
    ratio = mass / part.inertial.mass_kg
    ixx, iyy, izz, ixy, ixz, iyz = (v * ratio for v in part.inertial.inertia_kgm2)
    across = mass * (extension_m**2 - listed_m**2) / 12.0
    cx, cy, cz = part.inertial.com_m
    hrdf = part.hrdf
    if hrdf is not None and hrdf.extension_m is not None:
        hrdf = HrdfElement(hrdf.element, hrdf.type, extension_m, hrdf.twist_rad)
    output = part.output
    ox, oy, oz = output.pose.xyz_m
    return Part(
        id=cut_id(part.id, extension_mm),
        name=f"{part.name}, cut to {extension_m:g} m",
        kind=part.kind,
        label=f"{part.label}[{extension_mm}mm]",
        price=round(part.price + cut.price_per_m * d, 2),
        inertial=Inertial(
            mass, (cx + d / 2, cy, cz), (ixx, iyy + across, izz + across, ixy, ixz, iyz)
        ),
        geometry=tuple(_stretched(g, d, listed_m) for g in part.geometry),
        input=part.input,
        output=Interface(
            output.type,
            output.polarity,
            Pose((ox + d, oy, oz), output.pose.quat_xyzw),
            output.mount_orientations_deg,
        ),
        hrdf=hrdf,
        cut_to_m=extension_m,
    )


def _stretched(geometry: Geometry, d: float, listed_m: float) -> Geometry:
    """One shape of a cut link lengthened by ``d`` (m), as `cut_part` says."""
    rotation = geometry.pose.matrix()[:3, :3]
    gx, gy, gz = geometry.pose.xyz_m
    shape = geometry.shape
    along = np.abs(rotation[0, :])  # the part's x in the shape's own axes
    if isinstance(shape, Cylinder) and along[2] > 1.0 - 1e-9:
        shape, gx = Cylinder(shape.radius_m, shape.length_m + d), gx + d / 2
    elif isinstance(shape, Box) and along.max() > 1.0 - 1e-9:
        size = list(shape.size_m)
        size[int(along.argmax())] += d
        shape, gx = Box((size[0], size[1], size[2])), gx + d / 2
    elif gx > listed_m / 2:
        gx += d
    else:
        return geometry
    return Geometry(shape, Pose((gx, gy, gz), geometry.pose.quat_xyzw))
