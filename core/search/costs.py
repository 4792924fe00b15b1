"""Part costs under a task's objective, and the admissible lower bounds built on them.

Objectives: ``count`` (each part 1, as in the method), ``price`` (the catalog's
prices), ``mass`` (kg), or a map of part id to weight (parts it does not name weigh 1).
The base is common to every design and costs nothing.

Lower bounds on the cost still to add below a design (all admissible):

- *structure*: the cheapest chain of parts, joined by the connection rules, from the
  design's last part to the task's end effector, with at least ``m`` parts before it
  (``m = 1`` once the direct completion has been goal-checked);
- *reach*: the tool point can get no farther from the base's output than the sum of
  the parts' interface-to-interface distances plus the tool's; a target beyond that
  needs more length, which costs at least ``length · min(cost / length)``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from core.model.catalog import Catalog
from core.model.objective import part_cost
from core.model.parts import Part, PartKind
from core.model.task import Objective

COST_TOLERANCE = 1e-9  # two costs closer than this are equal (objective units)


def part_length_m(part: Part) -> float:
    """Distance (m) from the part's input to its output, or to its tool point."""
    if part.tool_pose is not None:
        return float(np.linalg.norm(part.tool_pose.xyz_m))
    if part.output is None:
        return 0.0
    return float(np.linalg.norm(part.output_in_part().xyz_m))


@dataclass(frozen=True)
class CostModel:
    """Costs of the search's parts and the precomputed tables behind its bounds.

    ``finish[(part_id, m)]``: least cost of parts appended after ``part_id`` up to and
    including the end effector, with at least ``m`` (0 or 1) parts before it; ``inf``
    when none exists. ``finish_parts`` is the same in number of parts.
    ``cost_per_m``: least cost per metre of length a non-base part adds.
    """

    costs: Mapping[str, float]
    finish: Mapping[tuple[str, int], float]
    finish_parts: Mapping[tuple[str, int], int]
    cost_per_m: float
    parts_per_m: float
    end_effector_cost: float
    tool_length_m: float

    def cost(self, part_id: str) -> float:
        return self.costs[part_id]


def build_cost_model(
    catalog: Catalog,
    objective: Objective,
    end_effector: Part,
    members: Mapping[str, tuple[str, ...]],
    length_m: Mapping[str, float] | None = None,
) -> CostModel:
    """Costs and bound tables for a search over ``catalog`` toward ``end_effector``.

    ``members``: each representative part id and the parts it stands for; a
    representative costs as little as its cheapest member. ``length_m``: each
    representative's length (m), at least its longest member's (`part_length_m` of the
    representative itself when not given).
    """

    def length(pid: str) -> float:
        return length_m[pid] if length_m is not None else part_length_m(catalog.part(pid))

    costs = {
        pid: min(part_cost(catalog.part(v), objective) for v in variants)
        for pid, variants in members.items()
    }
    costs[end_effector.id] = part_cost(end_effector, objective)
    nodes = [pid for pid in members if catalog.part(pid).kind != PartKind.END_EFFECTOR]
    # finish costs by Bellman-Ford over the connection graph (small: tens of parts)
    finish: dict[tuple[str, int], float] = {}
    finish_parts: dict[tuple[str, int], int] = {}
    children = {
        pid: sorted({c.part_id for c in catalog.children(catalog.part(pid))} & set(members))
        for pid in nodes
    }
    for pid in nodes:
        direct = end_effector.id in {c.part_id for c in catalog.children(catalog.part(pid))}
        finish[(pid, 0)] = costs[end_effector.id] if direct else math.inf
        finish_parts[(pid, 0)] = 1 if direct else 10**6
        finish[(pid, 1)] = math.inf
        finish_parts[(pid, 1)] = 10**6
    for _ in range(len(nodes) + 1):
        changed = False
        for pid in nodes:
            for child in children[pid]:
                if child not in children:
                    continue
                via = costs[child] + min(finish[(child, 0)], finish[(child, 1)])
                via_n = 1 + min(finish_parts[(child, 0)], finish_parts[(child, 1)])
                for m in (0, 1):
                    if via < finish[(pid, m)] - 1e-12:
                        finish[(pid, m)] = via
                        changed = True
                    if via_n < finish_parts[(pid, m)]:
                        finish_parts[(pid, m)] = via_n
                        changed = True
        if not changed:
            break
    ratios = [
        costs[p] / length(p)
        for p in nodes
        if catalog.part(p).kind != PartKind.BASE and length(p) > 1e-9
    ]
    lengths = [length(p) for p in nodes if catalog.part(p).kind != PartKind.BASE]
    return CostModel(
        costs=costs,
        finish=finish,
        finish_parts=finish_parts,
        cost_per_m=min(ratios) if ratios else 0.0,
        parts_per_m=1.0 / max(lengths) if lengths and max(lengths) > 0 else math.inf,
        end_effector_cost=costs[end_effector.id],
        tool_length_m=part_length_m(end_effector),
    )
