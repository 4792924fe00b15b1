"""The tree of designs: children by the connection rules, macro steps, reach.

Each edge of the tree is a *macro step*: up to ``max_connectors_in_row`` passive parts
(brackets, links), then one actuator. Actuators stand for their variant group (its
first member); end effectors and bases never appear inside a design.

Symmetry: a part mounted on the output of an actuator whose joint turns freely (no
position limits) and whose output frame turns about the joint's own axis is, at any
mount orientation, the same arm as at its first one with the joint offset by the
difference: the actuator's mass and geometry ride its housing, so nothing on the
moving side but that part and what follows it turns, and those turn the same either
way. The tree keeps the first orientation only (`turns_freely`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from core.kinematics.prepared import PreparedTask
from core.model.catalog import Catalog, Connection, LinkFamily
from core.model.design import Design
from core.model.parts import Part, PartKind
from core.search.costs import part_length_m


@dataclass(frozen=True, slots=True)
class MacroStep:
    """A design one macro step below another: its cost so far ``g`` (objective units),
    its reach ``reach_m`` (m, from the base to its last part's output) and its joints."""

    design: Design
    g: float
    reach_m: float
    dof: int


@dataclass(frozen=True, slots=True)
class TreeLimits:
    """Bounds on the designs considered: joints, parts (base and end effector
    included), passive parts in a row between two actuators."""

    max_dof: int
    max_parts: int
    max_connectors_in_row: int


def turns_freely(part: Part) -> bool:
    """Whether a child's mount orientation on ``part``'s output is only a joint offset:
    an actuator without position limits whose output frame, in its joint frame, is
    turned about z and moved along z alone."""
    a = part.actuator
    if a is None or a.position_limits_rad is not None or part.output is None:
        return False
    pose = part.output.pose
    x, y, _ = pose.xyz_m
    qx, qy, _, _ = pose.quat_xyzw
    return max(abs(x), abs(y), abs(qx), abs(qy)) <= 1e-12


class DesignTree:
    """Children and reach of designs, for one catalog and one end effector.

    A representative stands for the parts it groups: an actuator for its variants, and,
    with ``relax_lengths``, a link family's shortest member for the family (a link cut
    to length always stands for its cuts: `Catalog.sliding_families`); its length is the
    longest member's (reach bounds stay upper bounds).
    """

    def __init__(
        self,
        catalog: Catalog,
        end_effector: Part,
        limits: TreeLimits,
        relax_lengths: bool = False,
    ) -> None:
        self.catalog = catalog
        self.end_effector = end_effector
        self.limits = limits
        self.representative: dict[str, str] = {}
        self.members: dict[str, tuple[str, ...]] = {}
        self.families = catalog.sliding_families(relax_lengths)  # by representative
        self._length_m = {part.id: part_length_m(part) for part in catalog}
        for part in catalog:
            if part.kind == PartKind.END_EFFECTOR:
                continue
            group = catalog.variant_groups.get(part.id, (part.id,))
            family = catalog.link_families.get(part.id)
            if family is not None and family.members[0] in self.families:
                group = family.members
            self.representative[part.id] = group[0]
            self.members[group[0]] = group
        for rep, group in self.members.items():
            self._length_m[rep] = max(self._length_m[p] for p in group)
        for rep, family in self.families.items():
            self._length_m[rep] = part_length_m(catalog.part(family.longest))
        self._children: dict[str, tuple[Connection, ...]] = {}
        self._takes_end_effector = {
            part.id: catalog.connection_problem(part, end_effector, 0.0) is None for part in catalog
        }

    def children(self, design: Design) -> tuple[Connection, ...]:
        """Parts that may follow the design's last part (representatives, no end effector;
        after an actuator that `turns_freely`, each at its first mount orientation)."""
        last = design.chain[-1].part_id
        if last not in self._children:
            out: list[Connection] = []
            first_only = turns_freely(self.catalog.part(last))
            for c in self.catalog.children(self.catalog.part(last)):
                part = self.catalog.part(c.part_id)
                if part.kind in (PartKind.END_EFFECTOR, PartKind.BASE):
                    continue
                assert part.input is not None
                if first_only and c.orientation_deg != part.input.mount_orientations_deg[0]:
                    continue
                conn = Connection(self.representative[c.part_id], c.orientation_deg)
                if conn not in out:
                    out.append(conn)
            self._children[last] = tuple(out)
        return self._children[last]

    def takes_end_effector(self, part_id: str) -> bool:
        """True when the end effector may follow this part directly."""
        return self._takes_end_effector[part_id]

    def length_m(self, part_id: str) -> float:
        """The part's length (m): input to output, or to its tool point; a family
        representative's is its longest member's."""
        return self._length_m[part_id]

    def family(self, part_id: str) -> LinkFamily | None:
        """The link family ``part_id`` stands for in this tree, if any."""
        return self.families.get(part_id)

    def lengths(self) -> dict[str, float]:
        """Every representative's length (m), as `length_m`."""
        return {rep: self._length_m[rep] for rep in self.members}

    def collect(
        self,
        design: Design,
        g: float,
        reach_m: float,
        dof: int,
        connectors: int,
        out: list[MacroStep],
        cost_of: Callable[[str], float],
    ) -> None:
        """Macro steps below ``design`` (connectors, then an actuator) and, among the
        connector-ending prefixes, those that can take the end effector.

        Each design has one parent (itself without its last macro step, or without its
        trailing connectors), so no design is ever generated twice: the search keeps no
        set of the designs it has seen.
        """
        limits = self.limits
        for conn in self.children(design):
            part = self.catalog.part(conn.part_id)
            child = design.append(conn)
            if len(child) + 1 > limits.max_parts:
                continue
            cost = g + cost_of(conn.part_id)
            reach = reach_m + self._length_m[conn.part_id]
            if part.actuator is not None:
                if dof + 1 <= limits.max_dof:
                    out.append(MacroStep(child, cost, reach, dof + 1))
            elif connectors < limits.max_connectors_in_row:
                if self.takes_end_effector(conn.part_id):
                    out.append(MacroStep(child, cost, reach, dof))
                self.collect(child, cost, reach, dof, connectors + 1, out, cost_of)

    def base_point(self, design: Design, base_in_world: np.ndarray) -> np.ndarray:
        """The world position (m) of the design's base output."""
        base = self.catalog.part(design.chain[0].part_id)
        point = base_in_world @ base.output_in_part().matrix()
        return np.asarray(point[:3, 3])

    def distances_m(self, base_id: str, prepared: PreparedTask, points: np.ndarray) -> np.ndarray:
        """The least distance (m) from base ``base_id``'s output to each of ``points``
        ((P, 3), world) wherever the task lets the base stand: from the box of its
        positions, less the most its yaw range can swing the output about the base's
        vertical (the triangle inequality: never more than the distance from any
        placement)."""
        context = prepared.context
        point = self.base_point(Design((Connection(base_id),)), context.base_in_world)
        slack = np.asarray(prepared.base_slack_m)
        distance = np.linalg.norm(np.maximum(np.abs(points - point) - slack, 0.0), axis=1)
        yaw = prepared.base_yaw_rad
        if yaw is not None:
            radius = float(np.linalg.norm((point - context.base_in_world[:3, 3])[:2]))
            swing = 2.0 * radius * math.sin(min(math.pi, yaw[1] - yaw[0]) / 2.0)
            distance = np.maximum(distance - swing, 0.0)
        return np.asarray(distance)

    def beyond_reach(self, prepared: PreparedTask) -> tuple[tuple[str, tuple[int, ...]], ...]:
        """Frames no design within ``max_parts`` can reach (tool included) from anywhere
        the base may stand."""
        longest = max((self._length_m[p] for p in self.members), default=0.0)
        tool = part_length_m(self.end_effector)
        out = []
        for base in self.catalog.of_kind(PartKind.BASE):
            reach = part_length_m(base) + tool + longest * (self.limits.max_parts - 2)
            for targets in prepared.reach_targets:
                points = targets.tool_in_world[:, :3, 3]
                far = self.distances_m(base.id, prepared, points) > reach
                if far.any():
                    out.append((targets.name, tuple(int(i) for i in np.flatnonzero(far))))
        return tuple(out)


def reach_bound(
    farthest_m: float,
    reach_m: float,
    tool_length_m: float,
    cost_per_m: float,
    parts_per_m: float,
) -> tuple[float, int]:
    """(cost, parts) at least needed to lengthen an arm of reach ``reach_m`` (m) so that
    its tool gets to the farthest target, ``farthest_m`` from the base's output."""
    missing = farthest_m - reach_m - tool_length_m
    if missing <= 1e-9:
        return 0.0, 0
    return missing * cost_per_m, math.ceil(missing * parts_per_m - 1e-9)
