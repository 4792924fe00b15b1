"""Writing a design in HEBI's robot description format (HRDF), for HEBI's SDK and Arm API.

A design has an HRDF when every part after the base is a HEBI element (its catalog
entry carries ``hrdf``), except the end effector: one without a HEBI type is written as
a ``Custom`` end effector with its mass, centre of mass, inertia and tool point. The
base is not an HRDF element: the robot's base frame (``rot``/``trans`` of ``<robot>``)
is the base part's frame in the task's world (the URDF's ``base_link``, the task's base
pose), and a massless first ``<rigid-body>`` carries it to the base's output face, where
the first actuator mounts: HEBI's base frame and the URDF's ``base_link`` are one. A
mounting orientation other than zero becomes a massless ``<rigid-body>`` that turns the
next element about z, exactly as `core.kinematics.chain.mounted` does.

Frames in HEBI's model: the ``output`` frame of the last actuator is the arm's
``tool0`` (the URDF's mounting face), the end-effector frame is its ``tcp``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from xml.sax.saxutils import quoteattr

import numpy as np

from core.errors import ArmsynthError
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.parts import Part, PartKind
from core.model.transforms import Matrix, pose_matrix

HRDF_VERSION = "1.4.0"


class NotHebi(ArmsynthError):
    """A design has a part that is no HEBI element, so it has no HRDF."""

    def __init__(self, part_id: str, index: int) -> None:
        self.part_id = part_id
        self.index = index
        super().__init__(
            f"part {index} ({part_id!r}) is not a HEBI part (its catalog entry has no 'hrdf')"
        )


def hrdf_problem(design: Design, catalog: Catalog) -> NotHebi | None:
    """Why ``design`` has no HRDF (the first non-HEBI part), or None when it has one."""
    for index, part in enumerate(design.parts(catalog)):
        if index == 0 or part.kind == PartKind.END_EFFECTOR:
            continue
        if part.hrdf is None:
            return NotHebi(part.id, index)
    return None


def _number(value: float) -> str:
    """A float as HRDF text: multiples of π/4 as formulas, others as the shortest
    decimal that reads back as the same float."""
    quarters = value / (math.pi / 4)
    if value != 0 and abs(quarters - round(quarters)) < 1e-12:
        k = round(quarters)
        sign = "-" if k < 0 else ""
        k = abs(k)
        if k % 4 == 0:
            return f"{sign}{k // 4}*pi" if k != 4 else f"{sign}pi"
        if k % 2 == 0:
            return f"{sign}pi/2" if k == 2 else f"{sign}{k // 2}*pi/2"
        return f"{sign}pi/4" if k == 1 else f"{sign}{k}*pi/4"
    return "0" if value == 0 else repr(float(value))


def _ascii(text: str) -> str:
    """HRDF text in ASCII: hebi-py 2.16 fails to parse a string with non-ASCII letters."""
    text = text.replace("π", "pi").replace("--", "- -")
    return text.encode("ascii", "backslashreplace").decode("ascii")


def _vector(values: Sequence[float] | Matrix) -> str:
    return " ".join(_number(float(v)) for v in values)


def _rotation(matrix: Matrix) -> str:
    """A 3x3 rotation as HRDF's nine row-major entries."""
    return " ".join(_number(float(v)) for v in np.asarray(matrix)[:3, :3].ravel())


def _attributes(**values: str) -> str:
    return "".join(f" {key}={quoteattr(value)}" for key, value in values.items())


def _inertia_attributes(part: Part) -> dict[str, str]:
    ixx, iyy, izz, ixy, ixz, iyz = part.inertial.inertia_kgm2
    return {
        "mass": _number(part.inertial.mass_kg),
        "com_trans": _vector(part.inertial.com_m),
        "ixx": _number(ixx),
        "iyy": _number(iyy),
        "izz": _number(izz),
        "ixy": _number(ixy),
        "ixz": _number(ixz),
        "iyz": _number(iyz),
    }


def hrdf_element(part: Part, joint: int = 0) -> str:
    """One part as an HRDF element line (``joint``: the tag number of an actuator)."""
    h = part.hrdf
    if part.kind == PartKind.END_EFFECTOR:
        assert part.tool_pose is not None
        if h is not None:
            return f"  <end-effector{_attributes(type=h.type, tag='tcp')}/>"
        tool = pose_matrix(part.tool_pose)
        attributes = {
            "type": "Custom",
            **_inertia_attributes(part),
            "output_rot": _rotation(tool),
            "output_trans": _vector(tool[:3, 3]),
            "tag": "tcp",
        }
        return f"  <end-effector{_attributes(**attributes)}/>"
    assert h is not None
    if h.element == "actuator":
        return f"  <actuator{_attributes(type=h.type, tag=f'joint_{joint}')}/>"
    if h.element == "link":
        assert h.extension_m is not None and h.twist_rad is not None
        return (
            f"  <link{_attributes(type=h.type, extension=_number(h.extension_m))}"
            f"{_attributes(twist=_number(h.twist_rad))}/>"
        )
    return f"  <{h.element}{_attributes(type=h.type)}/>"


def _payload_element(end_effector: Part, mass_kg: float, com_in_tcp_m: Sequence[float]) -> str:
    """The payload as a massive, still rigid body at the end effector's input (the last
    actuator's output): its centre of mass where the task puts it, in the tcp frame."""
    assert end_effector.tool_pose is not None
    tcp = pose_matrix(end_effector.tool_pose)  # in the end effector's input frame
    com = tcp[:3, :3] @ np.asarray(com_in_tcp_m, dtype=float) + tcp[:3, 3]
    return f"  <rigid-body{_attributes(mass=_number(mass_kg), com_trans=_vector(com))}/>"


def design_to_hrdf(
    design: Design,
    catalog: Catalog,
    base_in_world: Matrix | None = None,
    payload: tuple[float, Sequence[float]] | None = None,
) -> str:
    """The HRDF text of a design whose parts are HEBI elements (see the module).

    ``base_in_world``: the base part's frame in the world (4x4; identity by default).
    ``payload``: (mass kg, centre of mass m in the tcp frame), written as a rigid body
    at the last actuator's output, before the end effector, so that HEBI's gravity
    compensation carries it. Raises `NotHebi` naming the first part that is not a HEBI
    element.
    """
    problem = hrdf_problem(design, catalog)
    if problem is not None:
        raise problem
    parts = design.parts(catalog)
    base = parts[0]
    assert base.output is not None
    world_base = np.eye(4) if base_in_world is None else np.asarray(base_in_world)
    face = pose_matrix(base.output.pose)  # where the first actuator mounts, in the base
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f"<!-- {_ascii(design.one_line(catalog))} (written by armsynth) -->",
        f"<robot{_attributes(version=HRDF_VERSION)}"
        f"{_attributes(rot=_rotation(world_base), trans=_vector(world_base[:3, 3]))}>",
    ]
    if not np.allclose(face, np.eye(4), atol=1e-12):
        mount = _attributes(output_rot=_rotation(face), output_trans=_vector(face[:3, 3]))
        lines.append(f'  <rigid-body mass="0"{mount}/>')  # the base, still: no mass
    joint = 0
    for index in range(1, len(parts)):
        orientation = design.chain[index].orientation_deg
        if orientation != 0.0:
            turn = f"Rz({_number(math.radians(orientation))})"
            lines.append(f'  <rigid-body mass="0" output_rot="{turn}"/>')
        if parts[index].is_actuator:
            joint += 1
        if parts[index].kind == PartKind.END_EFFECTOR and payload is not None and payload[0] > 0:
            lines.append(_payload_element(parts[index], *payload))
        lines.append(hrdf_element(parts[index], joint))
    lines.append("</robot>")
    return "\n".join(lines) + "\n"
