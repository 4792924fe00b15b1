"""What a design costs under the task's objective: the rule the search minimises and the
package's bill reports (part counts, prices, masses or user weights; the base is free)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from core.model.parts import Part, PartKind
from core.model.task import Objective


def by_cycle_time(objective: Objective) -> bool:
    """Whether the objective breaks ties of its parts' cost by the cycle time
    (``["count", "cycle_time"]``: fewest parts, then the fastest cycle)."""
    return isinstance(objective, tuple)


def part_cost(part: Part, objective: Objective) -> float:
    """The cost of one part under an objective (the base is free); a lexicographic
    objective's parts cost what its first term says."""
    if isinstance(objective, tuple):
        objective = objective[0]
    if part.kind == PartKind.BASE:
        return 0.0
    if objective == "count":
        return 1.0
    if objective == "price":
        return part.price
    if objective == "mass":
        return part.inertial.mass_kg
    assert isinstance(objective, Mapping)
    return float(objective.get(part.id, 1.0))


def design_cost(parts: Iterable[Part], objective: Objective) -> float:
    """The cost of a design's parts under an objective."""
    return sum(part_cost(p, objective) for p in parts)
