"""The one exception root of the engine, and its data-carrying subclasses."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class FieldProblem:
    """One thing wrong with one field of the user's input.

    ``field`` is a dotted path (``trajectories.0.frames.3.quat_xyzw``); ``problem`` says
    what is wrong in words a user can act on.
    """

    field: str
    problem: str

    def __str__(self) -> str:
        return f"{self.field}: {self.problem}" if self.field else self.problem


class ArmsynthError(Exception):
    """Root of every error armsynth raises on purpose."""


class InvalidInput(ArmsynthError):
    """User input (a task, a design, a catalog, options) is malformed.

    Carries one `FieldProblem` per problem found, so a caller can name every field.
    """

    def __init__(self, what: str, problems: Sequence[FieldProblem]) -> None:
        self.what = what
        self.problems = tuple(problems)
        listed = "; ".join(str(p) for p in self.problems)
        super().__init__(f"invalid {what}: {listed}")


class InvalidTask(InvalidInput):
    """The task JSON does not validate."""

    def __init__(self, problems: Sequence[FieldProblem]) -> None:
        super().__init__("task", problems)


class InvalidDesign(InvalidInput):
    """The design JSON does not validate, or its parts cannot be joined."""

    def __init__(self, problems: Sequence[FieldProblem]) -> None:
        super().__init__("design", problems)


class InvalidCatalog(InvalidInput):
    """A catalog data file does not validate; problems name file, part and field."""

    def __init__(self, problems: Sequence[FieldProblem]) -> None:
        super().__init__("catalog", problems)


class InvalidOptions(InvalidInput):
    """Search or evaluation options out of their range; fields are ``options.<name>``."""

    def __init__(self, problems: Sequence[FieldProblem]) -> None:
        super().__init__("options", problems)


class MeshUnreadable(ArmsynthError):
    """Bytes that should be an STL mesh are not a readable one."""


class NoOutput(ArmsynthError):
    """A part was asked for the output interface it does not have (an end effector)."""

    def __init__(self, part_id: str) -> None:
        self.part_id = part_id
        super().__init__(f"part {part_id!r} has no output interface")


class UnknownCatalog(ArmsynthError):
    """No catalog of that name is shipped, and no directory of that path exists."""

    def __init__(self, name: str, known: Sequence[str]) -> None:
        self.name = name
        self.known = tuple(known)
        super().__init__(f"unknown catalog {name!r}; shipped catalogs: {', '.join(known)}")


class UnknownPart(InvalidDesign):
    """A design or task names a part the catalog does not have."""

    def __init__(self, field: str, part_id: str, catalog: str) -> None:
        self.part_id = part_id
        self.catalog = catalog
        super().__init__([FieldProblem(field, f"unknown part {part_id!r} in catalog {catalog!r}")])


class IncompatibleConnection(InvalidDesign):
    """Two consecutive parts of a design cannot be joined (types or polarities differ)."""

    def __init__(self, field: str, parent_id: str, child_id: str, why: str) -> None:
        self.parent_id = parent_id
        self.child_id = child_id
        super().__init__([FieldProblem(field, f"{child_id!r} cannot follow {parent_id!r}: {why}")])
