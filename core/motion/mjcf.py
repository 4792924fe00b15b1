"""Writing a design as a MuJoCo model (MJCF), and its task as a scene that includes it.

The arm is a translation of the arm the evaluator builds (`core.kinematics.arm.build_arm`),
so both agree by construction: one MuJoCo body per Pinocchio body (the parts rigidly
joined between two actuators), its inertia the Pinocchio body's (parts and payload
combined), hinge joints ``joint_1`` … ``joint_n`` about z (ranges where the catalog
limits them). Sites: ``tool0`` (mounting face) and ``tcp`` (tool point).

Actuation, two ways (`MjcfOptions.drive`):
- the simulated run's: one ``motor`` per joint (N·m, limited at the peak torque), no
  passive terms; its controller applies the torque-speed envelope itself;
- the package's, like MuJoCo Menagerie's models: a default class per actuator model
  whose joints carry the armature (the rotor's inertia reflected through the gearbox,
  ``ActuatorSpec.armature_kg_m2``) and damping (``damping_nm_s_rad``, the straight-line
  torque-speed envelope's slope: with the force limited at the peak torque, a joint
  driven at its peak torque settles at its no-load speed); a ``position`` actuator per
  joint with the simulated run's gains at the home pose, and a ``motor`` per joint
  (``joint_<k>_torque``) in actuator group `MOTOR_GROUP`, disabled by default
  (``model.opt.disableactuator = 1`` switches to torque control); the ``home`` keyframe.
  Gravity is compensated through the actuators, as HEBI's Arm API compensates it
  (``gravcomp`` on the arm's bodies, ``actuatorgravcomp`` on its joints: the compensation
  is part of the actuator's force and counts against its limit at the peak torque, so a
  step, even one gravity helps, stays within the joint's no-load speed); set
  ``model.body_gravcomp[:] = 0`` to drive the bare arm.

Collisions are exactly the evaluator's, with MuJoCo's default contact bits on every geom
(so an object a user adds collides with the arm and the obstacles): MuJoCo already
collides the geoms of bodies that are neither the same nor parent and child, which are
exactly parts two or more apart on different bodies; between a parent and a child body
(which MuJoCo filters, and ``<exclude>`` for ``base_link`` and ``link_1``: MuJoCo does not
filter a parent welded to the world) the evaluator's pairs are explicit ``<pair>``
elements. Meshes
MuJoCo can use as they are (convex: it collides a mesh's hull) are read from the
package's files when given, else inlined as vertex lists; a mesh that is not convex is
collided as one thin prism per triangle (what coal collides is that surface too) and,
when its file is given, drawn from the file (a geom in group 2 without contacts, the
prisms in group 3).

`scene_mjcf` is ``mjcf/scene.xml``: the arm included, a floor, a light, the task's
obstacles (static world geoms) and every task frame (sites ``target_<trajectory>_<k>``).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from core.kinematics.arm import ArmModel, build_arm
from core.kinematics.prepared import PreparedTask, Triangles, obstacle_shape
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.parts import Box, Cylinder, Mesh, Part, PartKind, Shape, Sphere
from core.model.stl import parse_stl
from core.model.transforms import Matrix, matrix_to_quat

PRISM_HALF_THICKNESS_M = 5e-5  # a non-convex mesh's triangles become prisms this thick
CONVEX_TOLERANCE_M = 1e-9
TARGET_SITE_SIZE_M = 0.004
RGBA = {
    PartKind.BASE: "0.25 0.25 0.25 1",
    PartKind.ACTUATOR: "0.8 0.1 0.1 1",
    PartKind.BRACKET: "0.6 0.6 0.6 1",
    PartKind.LINK: "0.75 0.75 0.78 1",
    PartKind.END_EFFECTOR: "0.2 0.3 0.8 1",
}
OBSTACLE_RGBA = "0.55 0.45 0.3 0.6"
# a non-convex mesh read from a file: the file drawn (group 2, no contacts), its prisms
# collided (group 3, hidden by default), as Menagerie's models split visual and collision
VISUAL = {"contype": "0", "conaffinity": "0", "group": "2"}
COLLISION = {"group": "3"}
MOTOR_GROUP = 1  # the package's motors' actuator group, disabled at load


def _text(values: Sequence[float] | NDArray[np.float64]) -> str:
    return " ".join(repr(v) if v != 0 else "0" for v in np.asarray(values, float).ravel().tolist())


def _pose_attributes(matrix: Matrix) -> dict[str, str]:
    x, y, z, w = matrix_to_quat(matrix[:3, :3])
    return {"pos": _text(matrix[:3, 3]), "quat": _text((w, x, y, z))}


CONVEX_CHECK_CHUNK = 1 << 22  # face-vertex pairs measured at once (32 MiB of heights)


def is_convex(triangles: Triangles) -> bool:
    """True when every vertex lies on the inner side of every face's plane (measured a
    chunk of faces at a time, stopping at the first vertex outside: a large concave
    mesh is told apart in its first chunk, in bounded memory)."""
    vertices = np.unique(triangles.reshape(-1, 3), axis=0)
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    lengths = np.linalg.norm(normals, axis=1)
    keep = lengths > 1e-15
    normals = normals[keep] / lengths[keep, None]
    origins = triangles[keep, 0]
    faces = max(1, CONVEX_CHECK_CHUNK // max(1, len(vertices)))
    for start in range(0, len(normals), faces):
        heights = (vertices @ normals[start : start + faces].T) - np.einsum(
            "fk,fk->f", origins[start : start + faces], normals[start : start + faces]
        )
        if np.any(heights > CONVEX_TOLERANCE_M):
            return False
    return True


def convex_pieces(triangles: Triangles) -> list[NDArray[np.float64]]:
    """Vertex sets (k, 3) whose convex hulls together are the mesh's surface: the mesh
    itself when convex, else one thin prism per (non-degenerate) triangle."""
    if is_convex(triangles):
        return [triangles.reshape(-1, 3)]
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    lengths = np.linalg.norm(normals, axis=1)
    keep = lengths >= 1e-15
    offsets = (normals[keep] / lengths[keep, None] * PRISM_HALF_THICKNESS_M)[:, None, :]
    kept = triangles[keep]
    return list(np.concatenate([kept + offsets, kept - offsets], axis=1))


class _Writer:
    """Accumulates assets and geoms while the model tree is built; ``mesh_files``: mesh
    path -> file MuJoCo reads it from (when it is convex)."""

    def __init__(
        self, root: ET.Element, mesh_files: dict[str, str], mesh_prefix: str = "mesh"
    ) -> None:
        self.asset = ET.SubElement(root, "asset")
        self.meshes = 0
        self.mesh_files = mesh_files
        self.mesh_prefix = mesh_prefix

    def geoms(
        self,
        parent: ET.Element,
        name: str,
        shape: Shape | Triangles,
        placement: Matrix,
        rgba: str,
    ) -> list[str]:
        """Add a shape as geoms under ``parent`` at ``placement`` (4x4); their names."""
        common = {"rgba": rgba, **_pose_attributes(placement)}
        if isinstance(shape, Box):
            size = _text(np.array(shape.size_m) / 2)
            ET.SubElement(parent, "geom", {"name": name, "type": "box", "size": size, **common})
            return [name]
        if isinstance(shape, Cylinder):
            size = _text((shape.radius_m, shape.length_m / 2))
            ET.SubElement(
                parent, "geom", {"name": name, "type": "cylinder", "size": size, **common}
            )
            return [name]
        if isinstance(shape, Sphere):
            size = _text((shape.radius_m,))
            ET.SubElement(parent, "geom", {"name": name, "type": "sphere", "size": size, **common})
            return [name]
        if isinstance(shape, Mesh):
            with open(shape.path, "rb") as f:
                triangles = parse_stl(f.read()) * shape.scale
            if shape.path in self.mesh_files:
                mesh = f"{self.mesh_prefix}_{self.meshes}"
                self.meshes += 1
                scale = _text((shape.scale,) * 3)
                attributes = {"name": mesh, "file": self.mesh_files[shape.path], "scale": scale}
                ET.SubElement(self.asset, "mesh", attributes)
                if is_convex(triangles):  # MuJoCo collides the file's hull: the mesh itself
                    whole = {"name": name, "type": "mesh", "mesh": mesh, **common}
                    ET.SubElement(parent, "geom", whole)
                    return [name]
                visual = {"name": f"{name}_visual", "type": "mesh", "mesh": mesh, **VISUAL}
                ET.SubElement(parent, "geom", {**visual, **common})  # drawn, not collided
                common = {**common, **COLLISION}
        else:
            triangles = shape
        names = []
        for k, vertices in enumerate(convex_pieces(triangles)):
            mesh = f"{self.mesh_prefix}_{self.meshes}"
            self.meshes += 1
            ET.SubElement(self.asset, "mesh", {"name": mesh, "vertex": _text(vertices)})
            geom = f"{name}_{k}"
            ET.SubElement(parent, "geom", {"name": geom, "type": "mesh", "mesh": mesh, **common})
            names.append(geom)
        return names


# the compiler: radians, limits where ranges are given, and the least mass (kg) and
# principal moments (kg·m²) a moving body may have (MuJoCo needs both above 0: a body of
# massless parts, as Timor's modules have, gets these; every real part is far above),
# its moments made to meet the triangle inequality where a catalog's break it
COMPILER = {
    "angle": "radian",
    "autolimits": "true",
    "boundmass": "1e-6",
    "boundinertia": "1e-10",
    "balanceinertia": "true",
}


def _inertial(body: ET.Element, inertia: pin.Inertia) -> None:
    """The body's inertial: ``fullinertia`` when the tensor is a body's (positive
    definite, its principal moments meeting the triangle inequality), else its principal
    moments (negatives from rounding made 0) and axes, which the compiler then bounds and
    balances (`COMPILER`: a body of massless parts, a catalog's impossible moments)."""
    i = inertia.inertia
    attributes = {"pos": _text(inertia.lever), "mass": repr(float(inertia.mass))}
    moments, axes = np.linalg.eigh(i)
    positive = moments[0] > 1e-12 * max(1.0, float(moments[-1]))
    if positive and moments[0] + moments[1] >= moments[2]:
        attributes["fullinertia"] = _text((i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]))
    else:
        if np.linalg.det(axes) < 0:
            axes[:, 0] = -axes[:, 0]
        x, y, z, w = matrix_to_quat(axes)
        attributes["diaginertia"] = _text(np.maximum(moments, 0.0))
        attributes["quat"] = _text((w, x, y, z))
    ET.SubElement(body, "inertial", attributes)


@dataclass(frozen=True, slots=True)
class Drive:
    """The package's actuation (Menagerie-like; `design_to_mjcf`): per joint the position
    actuator's gains (``kp_nm_rad``, ``kd_nm_s_rad``: the simulated run's feedback at the
    home pose) and the home pose (rad) of the ``home`` keyframe."""

    kp_nm_rad: tuple[float, ...]
    kd_nm_s_rad: tuple[float, ...]
    home_rad: tuple[float, ...]


@dataclass(frozen=True, slots=True)
class MjcfOptions:
    """What the arm's MJCF holds. ``drive`` None: one motor per joint and no passive
    terms (the simulated run, whose controller applies the torque-speed envelope itself);
    a `Drive`: the package's model (see the module). ``mesh_files``: (part mesh path,
    file name relative to the MJCF) of meshes MuJoCo may read from a file (a convex mesh:
    MuJoCo collides its hull); the others are inlined."""

    drive: Drive | None = None
    mesh_files: tuple[tuple[str, str], ...] = ()


def _actuator_class(spec_id: str) -> str:
    return f"actuator_{spec_id}"


def design_to_mjcf(
    design: Design,
    catalog: Catalog,
    prepared: PreparedTask,
    name: str,
    options: MjcfOptions | None = None,
) -> str:
    """The MJCF text of a complete design for ``prepared``'s task: the arm alone (the
    obstacles and task frames are `scene_mjcf`'s), see the module."""
    options = options or MjcfOptions()
    drive = options.drive
    parts = design.parts(catalog)
    arm = build_arm(list(zip(parts, design.chain, strict=True)), prepared.context)
    model, geometry = arm.model, arm.geometry
    root = ET.Element("mujoco", {"model": name})
    ET.SubElement(root, "compiler", COMPILER)
    option = {"timestep": "0.002", "integrator": "implicitfast"}
    if drive is not None:
        option["actuatorgroupdisable"] = str(MOTOR_GROUP)
    ET.SubElement(root, "option", option)
    joint_specs = [(j, parts[i]) for j, i in enumerate(arm.joint_parts, start=1)]
    if drive is not None:
        _defaults(root, [part for _, part in joint_specs])
    writer = _Writer(root, dict(options.mesh_files))
    world = ET.SubElement(root, "worldbody")
    bodies: dict[int, ET.Element] = {0: ET.SubElement(world, "body", {"name": "base_link"})}
    for j in range(1, model.njoints):
        parent = bodies[model.parents[j]]
        attributes = {"name": f"link_{j}", **_pose_attributes(model.jointPlacements[j].homogeneous)}
        if drive is not None:
            attributes["gravcomp"] = "1"  # compensated through the actuators (see the module)
        body = ET.SubElement(parent, "body", attributes)
        _inertial(body, model.inertias[j])
        joint_attributes = {"name": f"joint_{j}", "type": "hinge", "axis": "0 0 1"}
        if drive is not None:
            joint_attributes["class"] = _actuator_class(joint_specs[j - 1][1].id)
        if arm.limited[j - 1]:
            joint_attributes["range"] = _text((arm.lower_rad[j - 1], arm.upper_rad[j - 1]))
        ET.SubElement(body, "joint", joint_attributes)
        bodies[j] = body
    geom_names: list[list[str]] = []
    for g, obj in enumerate(geometry.geometryObjects):
        if g >= arm.arm_geometry_count:
            break
        index, part_id, g_index = obj.name.split(":")
        part = parts[int(index)]
        shape = part.geometry[int(g_index)].shape
        geom_names.append(
            writer.geoms(
                bodies[obj.parentJoint],
                f"p{index}_{part_id}_{g_index}",
                shape,
                obj.placement.homogeneous,
                RGBA[part.kind],
            )
        )
    for frame_id, site in ((arm.tool0_frame, "tool0"), (arm.tcp_frame, "tcp")):
        frame = model.frames[frame_id]
        ET.SubElement(
            bodies[frame.parentJoint],
            "site",
            {"name": site, "size": "0.005", **_pose_attributes(frame.placement.homogeneous)},
        )
    _contact_pairs(root, arm, geom_names)
    _actuators(root, joint_specs, drive)
    if not len(writer.asset):
        root.remove(writer.asset)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def _contact_pairs(root: ET.Element, arm: ArmModel, geom_names: list[list[str]]) -> None:
    """The evaluator's pairs between a parent and a child body, as ``<pair>`` elements
    (MuJoCo's contact bits collide the others: see the module)."""
    contact = ET.SubElement(root, "contact")
    if arm.model.njoints > 1:  # MuJoCo does not filter a static parent (base_link's) body
        ET.SubElement(contact, "exclude", {"body1": "base_link", "body2": "link_1"})
    objects, parents = arm.geometry.geometryObjects, arm.model.parents
    for k in arm.self_pairs:
        pair = arm.geometry.collisionPairs[k]
        first, second = objects[pair.first].parentJoint, objects[pair.second].parentJoint
        if parents[max(first, second)] != min(first, second):
            continue
        for a in geom_names[pair.first]:
            for b in geom_names[pair.second]:
                ET.SubElement(contact, "pair", {"geom1": a, "geom2": b})
    if not len(contact):
        root.remove(contact)


def _defaults(root: ET.Element, actuator_parts: list[Part]) -> None:
    """One default class per actuator model: the joint's armature (reflected rotor
    inertia) and damping (the torque-speed line's slope), the actuators' force limits."""
    default = ET.SubElement(root, "default")
    seen: set[str] = set()
    for part in actuator_parts:
        spec = part.actuator
        assert spec is not None
        if part.id in seen:
            continue
        seen.add(part.id)
        cls = ET.SubElement(default, "default", {"class": _actuator_class(part.id)})
        limit = _text((-spec.peak_torque_nm, spec.peak_torque_nm))
        ET.SubElement(
            cls,
            "joint",
            {
                "armature": repr(spec.armature_kg_m2),
                "damping": repr(spec.damping_nm_s_rad),
                "actuatorgravcomp": "true",
                "actuatorfrcrange": limit,
            },
        )
        ET.SubElement(cls, "position", {"forcerange": limit})
        ET.SubElement(cls, "motor", {"ctrlrange": limit, "forcerange": limit})


def _actuators(root: ET.Element, joint_specs: list[tuple[int, Part]], drive: Drive | None) -> None:
    """Motors only (no drive), or position actuators with the drive's gains, motors in
    the disabled group `MOTOR_GROUP`, and the ``home`` keyframe."""
    actuators = ET.SubElement(root, "actuator")
    if drive is None:
        for j, part in joint_specs:
            spec = part.actuator
            assert spec is not None
            peak = _text((-spec.peak_torque_nm, spec.peak_torque_nm))
            ET.SubElement(
                actuators,
                "motor",
                {
                    "name": f"joint_{j}",
                    "joint": f"joint_{j}",
                    "ctrlrange": peak,
                    "forcerange": peak,
                },
            )
        return
    for j, part in joint_specs:
        ET.SubElement(
            actuators,
            "position",
            {
                "name": f"joint_{j}",
                "joint": f"joint_{j}",
                "class": _actuator_class(part.id),
                "kp": repr(float(drive.kp_nm_rad[j - 1])),
                "kv": repr(float(drive.kd_nm_s_rad[j - 1])),
            },
        )
    for j, part in joint_specs:
        ET.SubElement(
            actuators,
            "motor",
            {
                "name": f"joint_{j}_torque",
                "joint": f"joint_{j}",
                "class": _actuator_class(part.id),
                "group": str(MOTOR_GROUP),
            },
        )
    keyframe = ET.SubElement(root, "keyframe")
    home = _text(drive.home_rad)
    ctrl = _text((*drive.home_rad, *([0.0] * len(joint_specs))))
    ET.SubElement(keyframe, "key", {"name": "home", "qpos": home, "ctrl": ctrl})


def scene_mjcf(prepared: PreparedTask, name: str, arm_file: str) -> str:
    """``mjcf/scene.xml``: ``arm_file`` included, a floor at the cell's lowest point, a
    light, the task's obstacles (world geoms) and frames (sites ``target_<trajectory>_<k>``)."""
    root = ET.Element("mujoco", {"model": f"{name} scene"})
    ET.SubElement(root, "include", {"file": arm_file})
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "headlight", {"diffuse": "0.6 0.6 0.6", "ambient": "0.3 0.3 0.3"})
    writer = _Writer(root, {}, mesh_prefix="obstacle_mesh")
    ET.SubElement(
        writer.asset,
        "texture",
        {
            "type": "2d",
            "name": "grid",
            "builtin": "checker",
            "mark": "edge",
            "rgb1": "0.3 0.35 0.4",
            "rgb2": "0.2 0.25 0.3",
            "markrgb": "0.8 0.8 0.8",
            "width": "300",
            "height": "300",
        },
    )
    ET.SubElement(
        writer.asset,
        "material",
        {
            "name": "grid",
            "texture": "grid",
            "texuniform": "true",
            "texrepeat": "5 5",
            "reflectance": "0.2",
        },
    )
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "light", {"pos": "0 0 3", "dir": "0 0 -1", "directional": "true"})
    floor_z = min(0.0, float(prepared.context.base_in_world[2, 3]), *_lowest(prepared))
    ET.SubElement(
        world,
        "geom",
        {
            "name": "floor",
            "type": "plane",
            "size": "0 0 0.05",
            "material": "grid",
            "pos": _text((0.0, 0.0, floor_z)),
        },
    )
    for k, obstacle in enumerate(prepared.task.obstacles):
        placement = prepared.context.obstacles[k].pose_in_world
        writer.geoms(
            world, f"obstacle_{obstacle.name}", obstacle_shape(obstacle), placement, OBSTACLE_RGBA
        )
    for targets in prepared.targets:
        for k, frame_in_world in enumerate(targets.tool_in_world):
            ET.SubElement(
                world,
                "site",
                {
                    "name": f"target_{targets.name}_{k}",
                    "size": _text((TARGET_SITE_SIZE_M,)),
                    "rgba": "0.1 0.7 0.2 0.5",
                    **_pose_attributes(frame_in_world),
                },
            )
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def _lowest(prepared: PreparedTask) -> list[float]:
    """The lowest z (m) of each obstacle's bounding box in the world."""
    out = []
    for obstacle in prepared.context.obstacles:
        aabb = obstacle.shape.aabb_local
        corners = np.array(
            [
                [x, y, z, 1.0]
                for x in (aabb.min_[0], aabb.max_[0])
                for y in (aabb.min_[1], aabb.max_[1])
                for z in (aabb.min_[2], aabb.max_[2])
            ]
        )
        out.append(float((obstacle.pose_in_world @ corners.T)[2].min()))
    return out
