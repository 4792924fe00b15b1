"""Writing a design as a URDF (with yourdfpy), with REP-199 / ROS-Industrial frames.

Links: ``world`` (the task's frame), ``base_link`` (the base part), ``base`` (REP-199's
base frame: the base's mounting face for the first actuator, which is also HEBI's base
frame), one link per further part, ``flange`` (the mounting face of the last actuator,
x out of the arm), ``tool0`` (same origin, z out: where a tool attaches),
``end_effector`` (the end effector's body), ``tcp`` (the tool point the task's frames
are matched by) and, with a payload, ``payload``. Joints: ``joint_1`` … ``joint_n``
(revolute, effort = peak torque, velocity = max speed), fixed joints elsewhere. Meshes
are copied into ``meshes/`` and referenced as ``package://<package>/meshes/…``: the
package directory is named after the package, so Pinocchio finds them with the
package's parent directory in ``package_dirs`` and yourdfpy next to the URDF's folder.
"""

from __future__ import annotations

import re
import shutil
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import yourdfpy

from core.kinematics.chain import mounted
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.parts import Box, Cylinder, Geometry, Mesh, Part, PartKind, Sphere
from core.model.transforms import Matrix, rot_x, rot_z

# Continuously rotating actuators are written as revolute joints with these limits (rad),
# so that every loader gives one coordinate per joint (Pinocchio would give a continuous
# joint two); trajectories are wrapped to start within (-π, π].
CONTINUOUS_URDF_LIMIT_RAD = 2 * np.pi

COLORS = {
    PartKind.BASE: (0.25, 0.25, 0.25, 1.0),
    PartKind.ACTUATOR: (0.8, 0.1, 0.1, 1.0),
    PartKind.BRACKET: (0.6, 0.6, 0.6, 1.0),
    PartKind.LINK: (0.75, 0.75, 0.78, 1.0),
    PartKind.END_EFFECTOR: (0.2, 0.3, 0.8, 1.0),
}


# REP-199: tool0 = flange · TOOL0_IN_FLANGE turns flange's x (out of the arm) into z
TOOL0_IN_FLANGE = np.eye(4)
TOOL0_IN_FLANGE[:3, :3] = rot_z(np.pi / 2) @ rot_x(np.pi / 2)
TOOL0_IN_FLANGE.flags.writeable = False


def safe_name(text: str) -> str:
    """A name fit for URDF links and ROS packages."""
    return re.sub(r"[^A-Za-z0-9_]+", "_", text).strip("_")


def mesh_file_names(parts: Sequence[Part]) -> dict[str, str]:
    """The file in ``meshes/`` of each mesh the parts use (mesh path -> file name)."""
    names: dict[str, str] = {}
    for part in parts:
        for geom in part.geometry:
            if isinstance(geom.shape, Mesh) and geom.shape.path not in names:
                names[geom.shape.path] = f"{safe_name(part.id)}_{len(names)}.stl"
    return names


MUJOCO_EXTENSION = (
    '  <mujoco>\n    <compiler meshdir="../meshes" strippath="true" discardvisual="true"/>\n'
    "  </mujoco>\n"
)  # MuJoCo's URDF extension: where it finds the meshes (it ignores package://)


def part_link_name(index: int, part: Part) -> str:
    """The URDF link of the ``index``-th part of a design: ``base_link``, ``end_effector``
    or ``part_<index>_<part id>``."""
    if index == 0:
        return "base_link"
    if part.kind == PartKind.END_EFFECTOR:
        return "end_effector"
    return f"part_{index:02d}_{safe_name(part.id)}"


def _geometry(geom: Geometry, mesh_names: dict[str, str], package: str) -> yourdfpy.Geometry:
    shape = geom.shape
    if isinstance(shape, Box):
        return yourdfpy.Geometry(box=yourdfpy.Box(np.array(shape.size_m)))
    if isinstance(shape, Cylinder):
        return yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(shape.radius_m, shape.length_m))
    if isinstance(shape, Sphere):
        return yourdfpy.Geometry(sphere=yourdfpy.Sphere(shape.radius_m))
    assert isinstance(shape, Mesh)
    filename = f"package://{package}/meshes/{mesh_names[shape.path]}"
    scale = None if shape.scale == 1.0 else np.array([shape.scale] * 3)
    return yourdfpy.Geometry(mesh=yourdfpy.Mesh(filename, scale))


def _inertial(part: Part, frame_in_link: Matrix) -> yourdfpy.Inertial:
    ixx, iyy, izz, ixy, ixz, iyz = part.inertial.inertia_kgm2
    tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    rotation = frame_in_link[:3, :3]
    origin = np.eye(4)
    origin[:3, 3] = frame_in_link[:3, :3] @ np.array(part.inertial.com_m) + frame_in_link[:3, 3]
    return yourdfpy.Inertial(
        origin=origin, mass=part.inertial.mass_kg, inertia=rotation @ tensor @ rotation.T
    )


def _link(
    name: str, part: Part, frame_in_link: Matrix, mesh_names: dict[str, str], package: str
) -> yourdfpy.Link:
    visuals, collisions = [], []
    material = yourdfpy.Material(
        name=f"armsynth_{part.kind}", color=yourdfpy.Color(np.array(COLORS[part.kind]))
    )
    for k, geom in enumerate(part.geometry):
        origin = frame_in_link @ geom.pose.matrix()
        g = _geometry(geom, mesh_names, package)
        visuals.append(
            yourdfpy.Visual(name=f"{name}_visual_{k}", origin=origin, geometry=g, material=material)
        )
        collisions.append(
            yourdfpy.Collision(name=f"{name}_collision_{k}", origin=origin, geometry=g)
        )
    return yourdfpy.Link(
        name=name, inertial=_inertial(part, frame_in_link), visuals=visuals, collisions=collisions
    )


def _fixed(name: str, parent: str, child: str, origin: Matrix) -> yourdfpy.Joint:
    return yourdfpy.Joint(name=name, type="fixed", parent=parent, child=child, origin=origin)


def design_to_urdf(
    design: Design,
    catalog: Catalog,
    name: str,
    base_in_world: Matrix | None = None,
    payload: tuple[float, Sequence[float]] | None = None,
    package: str | None = None,
) -> tuple[yourdfpy.URDF, dict[str, str]]:
    """The URDF of a complete design, and the mesh files it needs (source -> file name).

    ``package``: the ROS package name for mesh URIs (default: the robot name).

    ``payload``: (mass kg, com m in the tool frame) to add as a ``payload`` link.
    """
    parts = design.parts(catalog)
    package = package or safe_name(name)
    mesh_names = mesh_file_names(parts)
    links = [yourdfpy.Link(name="world")]
    joints = [
        _fixed(
            "world_to_base_link",
            "world",
            "base_link",
            np.eye(4) if base_in_world is None else base_in_world,
        )
    ]
    parent = "base_link"
    # frame of the next part in the parent link's frame; a part gets a link of its own
    links.append(_link(part_link_name(0, parts[0]), parts[0], np.eye(4), mesh_names, package))
    assert parts[0].output is not None
    next_in_parent = parts[0].output.pose.matrix()
    links.append(yourdfpy.Link(name="base"))
    joints.append(_fixed("base_link_to_base", "base_link", "base", next_in_parent))
    n_joint = 0
    for index in range(1, len(parts)):
        part, connection = parts[index], design.chain[index]
        part_in_parent = mounted(next_in_parent, connection.orientation_deg)
        if part.kind == PartKind.END_EFFECTOR:
            assert part.tool_pose is not None
            flange_in_parent = part_in_parent @ np.linalg.inv(TOOL0_IN_FLANGE)
            links.append(yourdfpy.Link(name="flange"))
            joints.append(_fixed(f"{parent}_to_flange", parent, "flange", flange_in_parent))
            links.append(yourdfpy.Link(name="tool0"))
            joints.append(_fixed("flange_to_tool0", "flange", "tool0", TOOL0_IN_FLANGE))
            links.append(_link(part_link_name(index, part), part, np.eye(4), mesh_names, package))
            joints.append(_fixed("tool0_to_end_effector", "tool0", "end_effector", np.eye(4)))
            links.append(yourdfpy.Link(name="tcp"))
            joints.append(_fixed("tool0_to_tcp", "tool0", "tcp", part.tool_pose.matrix()))
            if payload is not None and payload[0] > 0:
                mass, com = payload
                links.append(
                    yourdfpy.Link(
                        name="payload",
                        inertial=yourdfpy.Inertial(
                            origin=np.eye(4), mass=mass, inertia=np.eye(3) * 1e-6
                        ),
                    )
                )
                com_pose = np.eye(4)
                com_pose[:3, 3] = com
                joints.append(_fixed("tcp_to_payload", "tcp", "payload", com_pose))
            break
        link_name = part_link_name(index, part)
        links.append(_link(link_name, part, np.eye(4), mesh_names, package))
        joints.append(_fixed(f"{parent}_to_{link_name}", parent, link_name, part_in_parent))
        if part.actuator is not None:
            n_joint += 1
            a = part.actuator
            out_name = f"{link_name}_output"
            links.append(yourdfpy.Link(name=out_name))
            lower, upper = a.position_limits_rad or (
                -CONTINUOUS_URDF_LIMIT_RAD,
                CONTINUOUS_URDF_LIMIT_RAD,
            )
            joints.append(
                yourdfpy.Joint(
                    name=f"joint_{n_joint}",
                    type="revolute",
                    parent=link_name,
                    child=out_name,
                    origin=a.joint_pose.matrix(),
                    axis=np.array([0.0, 0.0, 1.0]),
                    limit=yourdfpy.Limit(
                        effort=a.peak_torque_nm,
                        velocity=a.max_speed_rad_s,
                        lower=lower,
                        upper=upper,
                    ),
                )
            )
            parent = out_name
            assert part.output is not None
            next_in_parent = part.output.pose.matrix()
        else:
            parent = link_name
            assert part.output is not None
            next_in_parent = part.output.pose.matrix()
    robot = yourdfpy.Robot(name=safe_name(name) or "arm", links=links, joints=joints)
    urdf = yourdfpy.URDF(
        robot=robot,
        build_scene_graph=False,
        load_meshes=False,
        filename_handler=yourdfpy.filename_handler_null,
    )
    return urdf, mesh_names


def partial_urdf(design: Design, catalog: Catalog, base_in_world: Matrix | None = None) -> str:
    """The URDF text of a design as far as it goes (the closest partial design of a
    search that found none), on ``world`` at ``base_in_world``, for a viewer."""
    urdf, _ = design_to_urdf(design, catalog, "closest", base_in_world)
    xml: bytes = urdf.write_xml_string()  # (lxml's bytes, with the XML declaration)
    return xml.decode("utf-8")


def write_urdf(
    design: Design,
    catalog: Catalog,
    directory: str | Path,
    name: str,
    base_in_world: Matrix | None = None,
    payload: tuple[float, Sequence[float]] | None = None,
    package: str | None = None,
) -> Path:
    """Write ``urdf/<name>.urdf`` and ``meshes/`` under ``directory``; return the URDF path.

    ``package``: the package name in mesh URIs (default: the directory's name).
    """
    root = Path(directory)
    urdf, meshes = design_to_urdf(
        design, catalog, name, base_in_world, payload, package or root.name
    )
    (root / "urdf").mkdir(parents=True, exist_ok=True)
    if meshes:
        (root / "meshes").mkdir(parents=True, exist_ok=True)
        for source, target in meshes.items():
            shutil.copyfile(source, root / "meshes" / target)
    path = root / "urdf" / f"{safe_name(name) or 'arm'}.urdf"
    urdf.write_xml_file(str(path))
    declaration, robot, rest = path.read_text(encoding="utf-8").split("\n", 2)
    assert robot.startswith("<robot ")
    path.write_text(f"{declaration}\n{robot}\n{MUJOCO_EXTENSION}{rest}", encoding="utf-8")
    return path
