"""Build a design into a Pinocchio model with a coal collision model, directly (no URDF).

Bodies: everything rigidly joined between two actuators is one Pinocchio body. An
actuator's housing belongs to the body it is mounted on; its joint starts the next one.
Frames ``tool0`` (the end effector's mounting face, z out of the arm: REP-199's tool0)
and ``tcp`` (the tool point, which the task's frames are matched by) are added when the
chain ends in an end effector (or a virtual one).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from core.kinematics.chain import walk
from core.kinematics.gap_kernel import Boxes, joints_in_world, near_pairs, pair_gaps
from core.model.catalog import Connection
from core.model.parts import Box, Cylinder, Geometry, Mesh, Part, PartKind, Sphere
from core.model.stl import parse_stl
from core.model.targets import ToolLoad
from core.model.transforms import Matrix, pose_matrix

CONTINUOUS_LIMIT_RAD = 1e9  # stands for "no limit" in Pinocchio's bounds


def _triangles_to_bvh(triangles: NDArray[np.float64]) -> coal.BVHModelOBBRSS:
    vertices = triangles.reshape(-1, 3)
    faces = np.arange(len(vertices), dtype=np.int64).reshape(-1, 3)
    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(faces), len(vertices))
    bvh.addVertices(vertices)
    bvh.addTriangles(faces)
    bvh.endModel()
    return bvh


_MESH_CACHE: dict[tuple[str, float], coal.BVHModelOBBRSS] = {}


def coal_shape(shape: Box | Cylinder | Sphere | Mesh) -> coal.CollisionGeometry:
    """The coal collision geometry of a shape (meshes are read once and cached)."""
    if isinstance(shape, Box):
        return coal.Box(*shape.size_m)
    if isinstance(shape, Cylinder):
        return coal.Cylinder(shape.radius_m, shape.length_m)
    if isinstance(shape, Sphere):
        return coal.Sphere(shape.radius_m)
    key = (shape.path, shape.scale)
    if key not in _MESH_CACHE:
        with open(shape.path, "rb") as f:
            _MESH_CACHE[key] = _triangles_to_bvh(parse_stl(f.read()) * shape.scale)
    return _MESH_CACHE[key]


@dataclass(frozen=True, slots=True)
class Obstacle:
    """A static obstacle: a name, a coal shape and its pose in the world (4x4), and the
    ``pieces`` the collision model checks instead of the shape (none: the shape)."""

    name: str
    shape: coal.CollisionGeometry
    pose_in_world: Matrix
    pieces: tuple[coal.CollisionGeometry, ...] = ()

    @property
    def collision_shapes(self) -> tuple[coal.CollisionGeometry, ...]:
        return self.pieces or (self.shape,)


BASE_SINK_M = 1e-3  # how deep a base may rest in the surface it stands on (m)


def base_sunk_into(base: Part, base_in_world: Matrix, obstacles: Sequence[Obstacle]) -> list[str]:
    """The obstacles the base part at ``base_in_world`` (4x4, world) goes into deeper
    than `BASE_SINK_M`: a base stands on a surface (touching it), never in it or in
    anything else. (The evaluator checks every other part against the obstacles; the
    base's own contacts matter only where the search places it.)"""
    request = coal.CollisionRequest()
    request.security_margin = -BASE_SINK_M
    out = []
    for obstacle in obstacles:
        there = coal.Transform3s(obstacle.pose_in_world[:3, :3], obstacle.pose_in_world[:3, 3])
        for geom in base.geometry:
            frame = base_in_world @ pose_matrix(geom.pose)
            here = coal.Transform3s(frame[:3, :3], frame[:3, 3])
            result = coal.CollisionResult()
            if coal.collide(coal_shape(geom.shape), here, obstacle.shape, there, request, result):
                out.append(obstacle.name)
                break
    return out


# a mesh obstacle is checked in pieces, each with its own bounding box: the arm inside an
# enclosure, or a tool at a window's frame, is inside the whole mesh's box at every pose,
# and far from most of its pieces' (`core.kinematics.gap_kernel` rules those pairs out)
MESH_SPLITS = 4  # halvings: at most 16 pieces
MESH_PIECE_TRIANGLES = 8  # a piece this small is not halved again


def mesh_pieces(
    triangles: NDArray[np.float64], splits: int = MESH_SPLITS
) -> list[NDArray[np.float64]]:
    """Triangles (n, 3, 3) halved ``splits`` times, each time by their centres along the
    longest side of the centres' box (a piece of at most twice `MESH_PIECE_TRIANGLES`
    stays whole). Every triangle is in one piece."""
    if splits == 0 or len(triangles) <= 2 * MESH_PIECE_TRIANGLES:
        return [triangles]
    centres = triangles.mean(axis=1)
    axis = int(np.argmax(np.ptp(centres, axis=0)))
    order = np.argsort(centres[:, axis], kind="stable")
    half = len(triangles) // 2
    return mesh_pieces(triangles[order[:half]], splits - 1) + mesh_pieces(
        triangles[order[half:]], splits - 1
    )


def mesh_obstacle(name: str, triangles: NDArray[np.float64], pose_in_world: Matrix) -> Obstacle:
    """An obstacle of triangles (n, 3, 3) in metres, checked in `mesh_pieces`."""
    pieces = mesh_pieces(triangles)
    shapes = tuple(_triangles_to_bvh(t) for t in pieces) if len(pieces) > 1 else ()
    return Obstacle(name, _triangles_to_bvh(triangles), pose_in_world, shapes)


@dataclass(frozen=True, slots=True)
class ArmContext:
    """What a task adds to a design: the base pose, the payload, the obstacles.

    ``base_in_world``: 4x4. ``payload_mass_kg`` at ``payload_com_m`` (tool frame, m).
    ``clearance_m``: the arm's moving parts but the end effector (which works at the
    obstacles) closer than this to an obstacle are in contact with it; the end effector
    and the parts fixed to the base are in contact when they touch.
    ``self_contact_joints``: the catalog's (`core.model.catalog.Catalog`): how many
    joints apart two parts' bodies must be for their contact to count.
    """

    base_in_world: Matrix = field(default_factory=lambda: np.eye(4))
    payload_mass_kg: float = 0.0
    payload_com_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    obstacles: tuple[Obstacle, ...] = ()
    clearance_m: float = 0.0
    self_contact_joints: int = 1  # `core.model.catalog.Catalog.self_contact_joints`


@dataclass(frozen=True, slots=True)
class _Bounds:
    """Each geometry's bounding box (its shape's own axis-aligned box, placed) in its
    joint's frame: centre (G, 3) m, axes (G, 3, 3) and half sizes (G, 3) m; the sphere
    about the same centre through the box's corners, radius (G,) m; and the joint; with
    each joint's placement in its parent's frame (J, 4, 4), which places them."""

    center_m: NDArray[np.float64]
    axes: NDArray[np.float64]
    half_m: NDArray[np.float64]
    radius_m: NDArray[np.float64]
    joint: NDArray[np.int64]
    joint_in_parent: NDArray[np.float64]


@dataclass(slots=True)
class ArmModel:
    """A built design: Pinocchio model and data, collision model, and bookkeeping.

    ``joint_parts[k]``: chain index of the actuator of joint k (q[k]).
    ``geometry_parts[g]``: chain index of the part of arm geometry g; obstacles follow
    the arm geometries and have index -1, ``obstacle_names`` naming each (a mesh's
    pieces, `Obstacle.pieces`, its name each). ``obstacle_pairs`` / ``self_pairs``:
    indices into the collision pairs of ``geometry``.
    """

    model: pin.Model
    data: pin.Data
    geometry: pin.GeometryModel
    geometry_data: pin.GeometryData
    tcp_frame: int
    tool0_frame: int
    joint_parts: tuple[int, ...]
    geometry_parts: tuple[int, ...]
    obstacle_names: tuple[str, ...]
    obstacle_pairs: tuple[int, ...]
    self_pairs: tuple[int, ...]
    lower_rad: NDArray[np.float64]
    upper_rad: NDArray[np.float64]
    limited: NDArray[np.bool_]
    bounds: _Bounds  # each geometry's bounding box and sphere
    pair_margin_m: NDArray[np.float64]  # per collision pair: the distance that counts as contact
    pair_first: NDArray[np.int64]
    pair_second: NDArray[np.int64]
    point_frames: tuple[int, ...] = ()

    @property
    def nq(self) -> int:
        """Number of joints."""
        return int(self.model.nq)

    @property
    def pair_boxes(self) -> Boxes:
        """The geometries' boxes and the pairs, as the bound kernels take them."""
        b = self.bounds
        return (
            b.joint,
            b.center_m,
            b.axes,
            b.half_m,
            b.radius_m,
            self.pair_first,
            self.pair_second,
        )

    @property
    def arm_geometry_count(self) -> int:
        """Number of geometry objects of the arm (obstacles come after them)."""
        return len(self.geometry_parts) - len(self.obstacle_names)


def _se3(matrix: Matrix) -> pin.SE3:
    return pin.SE3(np.ascontiguousarray(matrix[:3, :3]), np.ascontiguousarray(matrix[:3, 3]))


_INERTIAS: dict[str, tuple[Part, pin.Inertia]] = {}


def _inertia(part: Part) -> pin.Inertia:
    cached = _INERTIAS.get(part.id)
    if cached is not None and cached[0] is part:
        return cached[1]
    inertia = _make_inertia(part)
    _INERTIAS[part.id] = (part, inertia)
    return inertia


def _make_inertia(part: Part) -> pin.Inertia:
    ixx, iyy, izz, ixy, ixz, iyz = part.inertial.inertia_kgm2
    tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    return pin.Inertia(part.inertial.mass_kg, np.array(part.inertial.com_m), tensor)


@dataclass(frozen=True, slots=True)
class _Placement:
    """A part of the chain where the kinematic tree put it: its chain index, the
    Pinocchio joint it rides on, and its frame in that joint's frame."""

    index: int
    part: Part
    joint: int
    part_in_joint: Matrix


@dataclass(slots=True)
class _Tree:
    """The kinematic tree of a chain: the Pinocchio model with its joints, inertias, tool
    frames and point frames, and where each part was placed."""

    model: pin.Model
    placements: list[_Placement]
    joint_parts: list[int]
    lower: list[float]
    upper: list[float]
    tcp_frame: int
    tool0_frame: int
    point_frames: list[int]


def _kinematic_tree(
    items: Sequence[tuple[Part, Connection]],
    context: ArmContext,
    points: Sequence[tuple[int, tuple[float, float, float]]],
) -> _Tree:
    """Walk the chain once into a Pinocchio model: a revolute joint per actuator, each
    part's inertia on the body it rides, the payload at the tcp, frames ``tool0``,
    ``tcp`` and ``point_<k>``."""
    model = pin.Model()
    model.name = "arm"
    tree = _Tree(model, [], [], [], [], -1, -1, [-1] * len(points))
    joint = 0  # Pinocchio joint of the current body (0: the universe); equals the body index
    joint_frame = 0  # frame index of the current joint (0: the universe frame)
    for placed in walk(items, context.base_in_world):
        index, part, part_in_joint = placed.index, placed.part, placed.step.part_in_body
        tree.placements.append(_Placement(index, part, joint, part_in_joint))
        for k, (point_index, xyz) in enumerate(points):
            if point_index == index:
                placement = part_in_joint.copy()
                placement[:3, 3] = part_in_joint[:3, :3] @ np.array(xyz) + part_in_joint[:3, 3]
                placement[:3, :3] = np.eye(3)
                tree.point_frames[k] = model.addFrame(
                    pin.Frame(
                        f"point_{k}", joint, joint_frame, _se3(placement), pin.FrameType.OP_FRAME
                    )
                )
        if part.inertial.mass_kg > 0:
            model.appendBodyToJoint(joint, _inertia(part), _se3(part_in_joint))
        if part.actuator is not None and placed.step.joint_in_body is not None:
            a = part.actuator
            limits = a.position_limits_rad or (-CONTINUOUS_LIMIT_RAD, CONTINUOUS_LIMIT_RAD)
            joint = model.addJoint(
                joint,
                pin.JointModelRZ(),
                _se3(placed.step.joint_in_body),
                f"joint_{len(tree.joint_parts) + 1}",
                np.array([a.peak_torque_nm]),
                np.array([a.max_speed_rad_s]),
                np.array([limits[0]]),
                np.array([limits[1]]),
            )
            joint_frame = model.addJointFrame(joint)
            tree.joint_parts.append(index)
            tree.lower.append(limits[0])
            tree.upper.append(limits[1])
        elif part.tool_pose is not None:
            tree.tool0_frame = model.addFrame(
                pin.Frame("tool0", joint, joint_frame, _se3(part_in_joint), pin.FrameType.OP_FRAME)
            )
            tcp_in_joint = part_in_joint @ pose_matrix(part.tool_pose)
            tree.tcp_frame = model.addFrame(
                pin.Frame("tcp", joint, joint_frame, _se3(tcp_in_joint), pin.FrameType.OP_FRAME)
            )
            if context.payload_mass_kg > 0:
                inertia = pin.Inertia(
                    context.payload_mass_kg, np.array(context.payload_com_m), np.zeros((3, 3))
                )
                model.appendBodyToJoint(joint, inertia, _se3(tcp_in_joint))
    return tree


def _collision_model(
    placements: Sequence[_Placement], obstacles: Sequence[Obstacle], self_contact_joints: int
) -> tuple[pin.GeometryModel, list[int], list[int], list[int]]:
    """Every part's collision geometry on the joint it rides, then the obstacles and the
    pairs the evaluator checks: the model, each arm geometry's chain index, and the
    indices of the self and obstacle pairs."""
    geometry = pin.GeometryModel()
    geometry_parts: list[int] = []
    geometry_joint: list[int] = []
    for placed in placements:
        for g_index, geom in enumerate(placed.part.geometry):
            name = f"{placed.index}:{placed.part.id}:{g_index}"
            _add_geometry(geometry, name, placed.joint, placed.part_in_joint, geom)
            geometry_parts.append(placed.index)
            geometry_joint.append(placed.joint)
    self_pairs, obstacle_pairs = _collision_pairs(
        geometry, geometry_parts, geometry_joint, obstacles, self_contact_joints
    )
    return geometry, geometry_parts, self_pairs, obstacle_pairs


def build_arm(
    chain: Sequence[tuple[Part, Connection]],
    context: ArmContext,
    virtual_end_effector: Part | None = None,
    points: Sequence[tuple[int, tuple[float, float, float]]] = (),
    with_geometry: bool = True,
) -> ArmModel:
    """Build the chain (base first) into Pinocchio and coal: its kinematic tree, then
    (``with_geometry``) its collision model with the task's obstacles.

    ``virtual_end_effector``: appended after the last part whatever its interfaces, to
    score a partial design with the task's tool point and geometry. ``points``: (chain
    index, point in that part's frame, m) pairs that get frames ``point_<k>``, in
    ``ArmModel.point_frames``. ``with_geometry``: build the collision model (skip it
    when no collision will be checked).
    """
    items = list(chain)
    if virtual_end_effector is not None:
        items.append((virtual_end_effector, Connection(virtual_end_effector.id)))
    tree = _kinematic_tree(items, context, points)
    obstacles = context.obstacles if with_geometry else ()
    geometry, geometry_parts, self_pairs, obstacle_pairs = _collision_model(
        tree.placements if with_geometry else (), obstacles, context.self_contact_joints
    )
    bounds = _bounding_boxes(tree.model, geometry)
    lower_a = np.array(tree.lower, dtype=np.float64)
    upper_a = np.array(tree.upper, dtype=np.float64)
    geometry_data = pin.GeometryData(geometry)
    margins = np.zeros(len(geometry.collisionPairs))
    if context.clearance_m > 0:  # coal reports a contact below the margin
        # the parts that move but the end effector (which works at the obstacles; the parts
        # fixed to the base stand where the task put them)
        kept = {
            placed.index
            for placed in tree.placements
            if placed.joint > 0 and placed.part.kind != PartKind.END_EFFECTOR
        }
        for k in obstacle_pairs:
            if geometry_parts[geometry.collisionPairs[k].first] not in kept:
                continue
            geometry_data.collisionRequests[k].security_margin = context.clearance_m
            margins[k] = context.clearance_m
    return ArmModel(
        model=tree.model,
        data=tree.model.createData(),
        geometry=geometry,
        geometry_data=geometry_data,
        tcp_frame=tree.tcp_frame,
        tool0_frame=tree.tool0_frame,
        joint_parts=tuple(tree.joint_parts),
        geometry_parts=tuple(geometry_parts)
        + (-1,) * (len(geometry.geometryObjects) - len(geometry_parts)),
        obstacle_names=tuple(o.name for o in obstacles for _ in o.collision_shapes),
        obstacle_pairs=tuple(obstacle_pairs),
        self_pairs=tuple(self_pairs),
        lower_rad=lower_a,
        upper_rad=upper_a,
        limited=upper_a < CONTINUOUS_LIMIT_RAD,
        bounds=bounds,
        pair_first=np.array([p.first for p in geometry.collisionPairs], dtype=np.int64),
        pair_second=np.array([p.second for p in geometry.collisionPairs], dtype=np.int64),
        pair_margin_m=margins,
        point_frames=tuple(tree.point_frames),
    )


def _collision_pairs(
    geometry: pin.GeometryModel,
    geometry_parts: Sequence[int],
    geometry_joint: Sequence[int],
    obstacles: Sequence[Obstacle],
    self_contact_joints: int = 1,
) -> tuple[list[int], list[int]]:
    """Add the obstacles and the pairs the evaluator checks; their indices, (self, obstacle).

    Self pairs: arm geometries of parts more than one apart in the chain whose bodies
    are at least ``self_contact_joints`` joints apart (1: on different bodies). Obstacle
    pairs: every arm geometry but the base's (it stands on the environment) against each
    obstacle.
    """
    n_arm = len(geometry_parts)
    for obstacle in obstacles:
        for k, shape in enumerate(obstacle.collision_shapes):
            name = f"obstacle:{obstacle.name}" + (f":{k}" if obstacle.pieces else "")
            geometry.addGeometryObject(
                pin.GeometryObject(name, 0, _se3(obstacle.pose_in_world), shape)
            )
    self_pairs: list[int] = []
    for a in range(n_arm):
        for b in range(a + 1, n_arm):
            if abs(geometry_parts[a] - geometry_parts[b]) <= 1:
                continue
            if abs(geometry_joint[a] - geometry_joint[b]) < self_contact_joints:
                continue
            self_pairs.append(len(geometry.collisionPairs))
            geometry.addCollisionPair(pin.CollisionPair(a, b))
    obstacle_pairs: list[int] = []
    for o in range(len(geometry.geometryObjects) - n_arm):  # each obstacle geometry
        for a in range(n_arm):
            if geometry_parts[a] == 0:
                continue
            obstacle_pairs.append(len(geometry.collisionPairs))
            geometry.addCollisionPair(pin.CollisionPair(a, n_arm + o))
    return self_pairs, obstacle_pairs


def _bounding_boxes(model: pin.Model, geometry: pin.GeometryModel) -> _Bounds:
    """Each geometry's bounding box and sphere (`_Bounds`) on ``model``'s joints (a serial
    chain of joints about z: `_kinematic_tree`)."""
    centers, axes, halves, radii, joints = [], [], [], [], []
    for obj in geometry.geometryObjects:
        shape = obj.geometry
        shape.computeLocalAABB()
        box = shape.aabb_local
        low, high = np.asarray(box.min_), np.asarray(box.max_)
        centers.append(obj.placement.act((low + high) / 2))
        axes.append(np.array(obj.placement.rotation))
        halves.append((high - low) / 2)
        radii.append(float(np.linalg.norm(high - low) / 2))
        joints.append(obj.parentJoint)
    return _Bounds(
        np.array(centers, dtype=np.float64).reshape(-1, 3),
        np.array(axes, dtype=np.float64).reshape(-1, 3, 3),
        np.array(halves, dtype=np.float64).reshape(-1, 3),
        np.array(radii, dtype=np.float64),
        np.array(joints, dtype=np.int64),
        np.array([m.homogeneous for m in model.jointPlacements], dtype=np.float64),
    )


def _pair_gaps(arm: ArmModel, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Lower bounds (m) on every pair's distance at ``q`` (`core.kinematics.gap_kernel`)."""
    q = np.asarray(q, dtype=np.float64)
    rotations, translations = joints_in_world(arm.bounds.joint_in_parent, q)
    return pair_gaps(rotations, translations, arm.pair_boxes)


def least_distances(
    arm: ArmModel, q: NDArray[np.float64], groups: dict[str, list[int]]
) -> dict[str, float]:
    """The least distance (m) of each group of collision pairs at ``q`` (rad).

    Exact (coal) distances are computed in order of the pairs' bounding-sphere gaps, and
    only while a gap is below the least distance found so far.
    """
    if not len(arm.pair_first):
        return dict.fromkeys(groups, float("inf"))
    gap = _pair_gaps(arm, q)
    pin.updateGeometryPlacements(arm.model, arm.data, arm.geometry, arm.geometry_data, q)
    out = {}
    for name, pairs in groups.items():
        best = float("inf")
        ordered = np.asarray(pairs, dtype=np.intp)
        ordered = ordered[np.argsort(gap[ordered], kind="stable")]
        for k in ordered.tolist():
            if gap[k] >= best:
                break
            best = min(
                best, float(pin.computeDistance(arm.geometry, arm.geometry_data, k).min_distance)
            )
        out[name] = best
    return out


def _near_pairs(arm: ArmModel, q: NDArray[np.float64]) -> list[int]:
    """The pairs coal checks at ``q``: those the bounds do not rule out, with coal's
    placements updated when there are any."""
    if not len(arm.pair_first):
        return []
    q = np.asarray(q, dtype=np.float64)
    near: list[int] = near_pairs(
        arm.bounds.joint_in_parent, q, arm.pair_boxes, arm.pair_margin_m
    ).tolist()
    if near:
        pin.updateGeometryPlacements(arm.model, arm.data, arm.geometry, arm.geometry_data, q)
    return near


def colliding_pairs(arm: ArmModel, q: NDArray[np.float64]) -> list[int]:
    """Indices of the collision pairs in contact at ``q`` (rad): the arm against itself
    touching, against an obstacle closer than the task's clearance (`ArmContext`).

    Bounding boxes and spheres rule out most pairs (`core.kinematics.gap_kernel`); coal
    checks the rest exactly.
    """
    gm, gd = arm.geometry, arm.geometry_data
    return [k for k in _near_pairs(arm, q) if pin.computeCollision(gm, gd, k)]


def in_contact(arm: ArmModel, q: NDArray[np.float64]) -> bool:
    """Whether any pair is in contact at ``q`` (`colliding_pairs`, stopping at the first)."""
    gm, gd = arm.geometry, arm.geometry_data
    return any(pin.computeCollision(gm, gd, k) for k in _near_pairs(arm, q))


def _add_geometry(
    geometry: pin.GeometryModel, name: str, joint: int, part_in_joint: Matrix, geom: Geometry
) -> None:
    placement = _se3(part_in_joint @ pose_matrix(geom.pose))
    obj = pin.GeometryObject(name, joint, placement, coal_shape(geom.shape))
    geometry.addGeometryObject(obj)


def load_torques_nm(
    model: pin.Model, data: pin.Data, tcp_frame: int, q: NDArray[np.float64], load: ToolLoad
) -> NDArray[np.float64]:
    """The joint torques (N·m) that hold the process's ``load`` on the tool at ``q``:
    ``-Jᵀ w``, with the tool point's Jacobian in the load's axes (its own or the world's)."""
    frame = pin.LOCAL_WORLD_ALIGNED if load.in_world else pin.LOCAL
    jacobian = pin.computeFrameJacobian(model, data, q, tcp_frame, frame)
    return np.asarray(-jacobian.T @ load.wrench)


def tcp_pose(arm: ArmModel, q: NDArray[np.float64]) -> Matrix:
    """The tcp frame (tool point) in the world at joint values ``q`` (rad), 4x4."""
    pin.framesForwardKinematics(arm.model, arm.data, q)
    return np.asarray(arm.data.oMf[arm.tcp_frame].homogeneous)
