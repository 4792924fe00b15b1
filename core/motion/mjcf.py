"""Writing a design and its task as a MuJoCo model (MJCF), one self-contained XML file.

The model is a translation of the arm the evaluator builds (`core.kinematics.arm.build_arm`),
so both agree by construction: one MuJoCo body per Pinocchio body (the parts rigidly
joined between two actuators), its inertia the Pinocchio body's (parts and payload
combined), hinge joints ``joint_1`` … ``joint_n`` about z (ranges where the catalog
limits them), one ``motor`` actuator per joint (control in N·m, limited at the peak
torque). Sites: ``tool0`` (mounting face), ``tcp`` (tool point) and every task frame
(``target_<trajectory>_<k>``). Obstacles are static world geoms.

Collisions are exactly the evaluator's: arm against arm beyond neighbouring parts as
explicit ``<pair>`` elements, arm but the base against every obstacle by contact bits
(the arm's geoms but the base's have ``contype`` 1 and ``conaffinity`` 0, the obstacles'
``contype`` 0 and ``conaffinity`` 1, the base's both 0: an obstacle's thousands of
prisms need no pair each, and an object a user adds with MuJoCo's default bits
collides with the arm). Meshes
are inlined as vertex lists; MuJoCo collides meshes by their convex hulls, so a mesh
that is not convex is written as one thin prism per triangle (what coal collides is
that surface too).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from core.kinematics.arm import build_arm
from core.kinematics.prepared import PreparedTask, Triangles, obstacle_shape
from core.model.catalog import Catalog
from core.model.design import Design
from core.model.parts import Box, Cylinder, Mesh, PartKind, Shape, Sphere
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
ARM_BITS = (1, 0)  # contype, conaffinity of the arm's geoms but the base's
OBSTACLE_BITS = (0, 1)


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
    """Accumulates assets, geoms and pairs while the model tree is built."""

    def __init__(self, root: ET.Element) -> None:
        self.asset = ET.SubElement(root, "asset")
        self.meshes = 0

    def geoms(
        self,
        parent: ET.Element,
        name: str,
        shape: Shape | Triangles,
        placement: Matrix,
        rgba: str,
        bits: tuple[int, int] = (0, 0),
    ) -> list[str]:
        """Add a shape as geoms under ``parent`` at ``placement`` (4x4), with contact
        ``bits`` (contype, conaffinity); their names."""
        common = {
            "contype": str(bits[0]),
            "conaffinity": str(bits[1]),
            "rgba": rgba,
            **_pose_attributes(placement),
        }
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
        else:
            triangles = shape
        names = []
        for k, vertices in enumerate(convex_pieces(triangles)):
            mesh = f"mesh_{self.meshes}"
            self.meshes += 1
            ET.SubElement(self.asset, "mesh", {"name": mesh, "vertex": _text(vertices)})
            geom = f"{name}_{k}"
            ET.SubElement(parent, "geom", {"name": geom, "type": "mesh", "mesh": mesh, **common})
            names.append(geom)
        return names


def _inertial(body: ET.Element, inertia: pin.Inertia) -> None:
    i = inertia.inertia
    full = (i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2])
    ET.SubElement(
        body,
        "inertial",
        {
            "pos": _text(inertia.lever),
            "mass": repr(float(inertia.mass)),
            "fullinertia": _text(full),
        },
    )


def design_to_mjcf(
    design: Design,
    catalog: Catalog,
    prepared: PreparedTask,
    name: str,
    obstacles: bool = True,
) -> str:
    """The MJCF text of a complete design doing ``prepared``'s task (see the module);
    ``obstacles`` False leaves out the task's obstacles (the simulated tracking run: the
    evaluator checks contacts at every frame, and a large mesh obstacle, one prism per
    triangle, would cost seconds to write and compile)."""
    parts = design.parts(catalog)
    arm = build_arm(list(zip(parts, design.chain, strict=True)), prepared.context)
    model, geometry = arm.model, arm.geometry
    root = ET.Element("mujoco", {"model": name})
    ET.SubElement(root, "compiler", {"angle": "radian", "autolimits": "true"})
    ET.SubElement(root, "option", {"timestep": "0.002", "integrator": "implicitfast"})
    writer = _Writer(root)
    world = ET.SubElement(root, "worldbody")
    bodies: dict[int, ET.Element] = {0: ET.SubElement(world, "body", {"name": "base_link"})}
    for j in range(1, model.njoints):
        parent = bodies[model.parents[j]]
        body = ET.SubElement(
            parent,
            "body",
            {"name": f"link_{j}", **_pose_attributes(model.jointPlacements[j].homogeneous)},
        )
        _inertial(body, model.inertias[j])
        joint_attributes = {"name": f"joint_{j}", "type": "hinge", "axis": "0 0 1"}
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
                ARM_BITS if int(index) > 0 else (0, 0),
            )
        )
    for frame_id, site in ((arm.tool0_frame, "tool0"), (arm.tcp_frame, "tcp")):
        frame = model.frames[frame_id]
        ET.SubElement(
            bodies[frame.parentJoint],
            "site",
            {"name": site, "size": "0.005", **_pose_attributes(frame.placement.homogeneous)},
        )
    for k, obstacle in enumerate(prepared.task.obstacles if obstacles else ()):
        placement = prepared.context.obstacles[k].pose_in_world
        geom_names.append(
            writer.geoms(
                world,
                f"obstacle_{obstacle.name}",
                obstacle_shape(obstacle),
                placement,
                OBSTACLE_RGBA,
                OBSTACLE_BITS,
            )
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
    contact = ET.SubElement(root, "contact")
    for k in arm.self_pairs:  # (the obstacles collide by their bits)
        pair = geometry.collisionPairs[k]
        for first in geom_names[pair.first]:
            for second in geom_names[pair.second]:
                ET.SubElement(contact, "pair", {"geom1": first, "geom2": second})
    actuators = ET.SubElement(root, "actuator")
    for j, chain_index in enumerate(arm.joint_parts, start=1):
        spec = parts[chain_index].actuator
        assert spec is not None
        peak = _text((-spec.peak_torque_nm, spec.peak_torque_nm))
        ET.SubElement(
            actuators,
            "motor",
            {"name": f"joint_{j}", "joint": f"joint_{j}", "ctrlrange": peak, "forcerange": peak},
        )
    if not len(writer.asset):
        root.remove(writer.asset)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"
