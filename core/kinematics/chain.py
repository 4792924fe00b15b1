"""The chain walker: where each part of a chain sits, written once for every consumer.

The mount rule: a child's frame is its parent's output frame turned about its z by the
mounting orientation, ``child = output · Rz(orientation)`` (`mounted`). Walking a chain
from the base (`place`, one part; `walk`, all of them) groups the parts into rigid
*bodies*: body 0 is the world (the base and whatever is rigidly joined to it), body k
the moving frame of joint k. Pinocchio models, the batched IK's fixed transforms, URDF,
HRDF and MJCF writers all place parts with these two functions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from core.model.catalog import Connection
from core.model.parts import Part
from core.model.transforms import Matrix, pose_matrix, rot_z


def mounted(output_in_body: Matrix, orientation_deg: float) -> Matrix:
    """The child's frame: the parent's output frame (4x4) turned about its z (deg)."""
    if orientation_deg == 0.0:
        return output_in_body
    turned = output_in_body.copy()
    turned[:3, :3] = output_in_body[:3, :3] @ rot_z(math.radians(orientation_deg))
    return turned


@dataclass(frozen=True, slots=True)
class Placement:
    """One part placed in its body.

    ``part_in_body``: the part's frame in its body's frame (4x4). ``joint_in_body``: for
    an actuator, its joint frame in the same body (the next body starts there).
    ``next_output``: where the next part mounts, in the body it belongs to (the new
    joint's body after an actuator); ``None`` after an end effector.
    """

    part_in_body: Matrix
    joint_in_body: Matrix | None
    next_output: Matrix | None


def place(output_in_body: Matrix, part: Part, orientation_deg: float) -> Placement:
    """Mount ``part`` at ``orientation_deg`` (deg) on an output frame of the current body."""
    part_in_body = mounted(output_in_body, orientation_deg)
    if part.actuator is not None:
        assert part.output is not None
        joint_in_body = part_in_body @ pose_matrix(part.actuator.joint_pose)
        return Placement(part_in_body, joint_in_body, pose_matrix(part.output.pose))
    if part.output is None:
        return Placement(part_in_body, None, None)
    return Placement(part_in_body, None, part_in_body @ pose_matrix(part.output.pose))


@dataclass(frozen=True, slots=True)
class PlacedPart:
    """A part of a walked chain: its chain index, the body it is rigidly part of (0: the
    world, k: joint k's moving frame), and its `Placement`."""

    index: int
    part: Part
    connection: Connection
    body: int
    step: Placement


def walk(chain: Sequence[tuple[Part, Connection]], base_in_world: Matrix) -> list[PlacedPart]:
    """Place every part of a chain (base first; the base's orientation is ignored)."""
    out: list[PlacedPart] = []
    here = base_in_world
    body = 0
    for index, (part, connection) in enumerate(chain):
        step = place(here, part, connection.orientation_deg if index > 0 else 0.0)
        out.append(PlacedPart(index, part, connection, body, step))
        if step.joint_in_body is not None:
            body += 1
        if step.next_output is None:
            break
        here = step.next_output
    return out
