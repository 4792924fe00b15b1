"""Designs: a chain of parts from a base to (eventually) an end effector.

A design is an immutable, hashable value. A *partial* design (no end effector yet) is a
valid design too; the search scores it with a virtual end effector.

JSON form::

    {"parts": [{"part": "base-plate"}, {"part": "X5-4"},
               {"part": "X5HeavyRightOutside", "orientation_deg": 0}, ...]}

One-line form: part labels joined by `` > ``, a mounting orientation other than zero
written ``@90``: ``base-plate > X5-4 > X5HeavyRightOutside > X5-9 > link(0.325, π) > X5-4``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from core.errors import FieldProblem, IncompatibleConnection, InvalidDesign
from core.model.catalog import Catalog, Connection
from core.model.parts import Part, PartKind


@dataclass(frozen=True, slots=True)
class Design:
    """Parts in chain order, the base first; each with its mounting orientation (deg)."""

    chain: tuple[Connection, ...]

    @staticmethod
    def of(part_ids: Iterable[str | tuple[str, float]]) -> Design:
        """A design from part ids, or (id, orientation_deg) pairs."""
        chain = tuple(
            Connection(p) if isinstance(p, str) else Connection(p[0], float(p[1])) for p in part_ids
        )
        return Design(chain)

    def __len__(self) -> int:
        return len(self.chain)

    @property
    def part_ids(self) -> tuple[str, ...]:
        """Ids of the parts, base first."""
        return tuple(c.part_id for c in self.chain)

    def append(self, connection: Connection) -> Design:
        """This design with one more part at its end."""
        return Design((*self.chain, connection))

    def parts(self, catalog: Catalog) -> tuple[Part, ...]:
        """The parts themselves."""
        return tuple(catalog.part(c.part_id, f"parts.{i}.part") for i, c in enumerate(self.chain))

    def is_complete(self, catalog: Catalog) -> bool:
        """True when the design ends in an end effector."""
        return (
            bool(self.chain) and catalog.part(self.chain[-1].part_id).kind == PartKind.END_EFFECTOR
        )

    def dof(self, catalog: Catalog) -> int:
        """Number of joints."""
        return sum(1 for p in self.parts(catalog) if p.is_actuator)

    def one_line(self, catalog: Catalog) -> str:
        """The readable one-line form."""
        words = []
        for c in self.chain:
            label = catalog.part(c.part_id).label
            words.append(label if c.orientation_deg == 0 else f"{label}@{c.orientation_deg:g}")
        return " > ".join(words)

    def to_json(self) -> dict[str, Any]:
        """The JSON form (a dict ready for `json.dumps`)."""
        parts: list[dict[str, Any]] = []
        for c in self.chain:
            entry: dict[str, Any] = {"part": c.part_id}
            if c.orientation_deg != 0:
                entry["orientation_deg"] = c.orientation_deg
            parts.append(entry)
        return {"parts": parts}

    @staticmethod
    def from_json(data: Mapping[str, Any] | Any, catalog: Catalog) -> Design:
        """Parse and check a design's JSON form against a catalog.

        Raises `InvalidDesign` (or its subclasses) naming the field at fault.
        """
        if not isinstance(data, Mapping) or not isinstance(data.get("parts"), list):
            raise InvalidDesign([FieldProblem("parts", 'a design is {"parts": [...]}')])
        extra = set(data) - {"parts", "catalog", "name"}
        if extra:
            raise InvalidDesign([FieldProblem(k, "unknown field") for k in sorted(extra)])
        chain: list[Connection] = []
        for i, entry in enumerate(data["parts"]):
            where = f"parts.{i}"
            if isinstance(entry, str):
                entry = {"part": entry}
            if not isinstance(entry, Mapping) or not isinstance(entry.get("part"), str):
                raise InvalidDesign([FieldProblem(f"{where}.part", "must be a part id string")])
            unknown = set(entry) - {"part", "orientation_deg"}
            if unknown:
                raise InvalidDesign(
                    [FieldProblem(f"{where}.{k}", "unknown field") for k in unknown]
                )
            orientation = entry.get("orientation_deg", 0.0)
            if (
                isinstance(orientation, bool)
                or not isinstance(orientation, int | float)
                or not abs(orientation) <= 360.0
            ):
                raise InvalidDesign(
                    [
                        FieldProblem(
                            f"{where}.orientation_deg", "must be a number of degrees within ±360"
                        )
                    ]
                )
            chain.append(Connection(entry["part"], float(orientation)))
        design = Design(tuple(chain))
        check_design(design, catalog)
        return design


def check_design(design: Design, catalog: Catalog) -> None:
    """Raise `InvalidDesign` unless every part exists and each follows its parent."""
    if not design.chain:
        raise InvalidDesign([FieldProblem("parts", "a design needs at least a base")])
    parts = design.parts(catalog)
    if parts[0].kind != PartKind.BASE:
        raise InvalidDesign(
            [FieldProblem("parts.0.part", f"{parts[0].id!r} is a {parts[0].kind}, not a base")]
        )
    if design.chain[0].orientation_deg != 0:
        raise InvalidDesign([FieldProblem("parts.0.orientation_deg", "a base has no orientation")])
    for i in range(1, len(parts)):
        if parts[i].kind == PartKind.BASE:
            raise InvalidDesign([FieldProblem(f"parts.{i}.part", "only the first part is a base")])
        why = catalog.connection_problem(parts[i - 1], parts[i], design.chain[i].orientation_deg)
        if why is not None:
            raise IncompatibleConnection(f"parts.{i}", parts[i - 1].id, parts[i].id, why)
