"""Loading a catalog directory, looking parts up, and the connection rules between them.

Connection rules: a child part may follow a parent when the parent's output interface
and the child's input interface have the same type and opposite polarities. The child
may be mounted at each of its input's ``mount_orientations_deg`` (rotation about the
interface z axis). The child's frame is then

    child_in_parent = output_in_parent · Rz(orientation)

(mating frames coincide: both interface frames have z pointing away from the parent).
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydantic import ValidationError

from core.errors import FieldProblem, InvalidCatalog, InvalidDesign, UnknownCatalog, UnknownPart
from core.model.catalog_schema import CatalogHeader, PartFile, to_part
from core.model.parts import CUT_SEPARATOR, Mesh, Part, PartKind, can_connect, cut_id, cut_part
from core.model.transforms import Matrix
from parts_catalog import CATALOGS_DIR

VERSION_DIGITS = 16  # hex digits of a catalog's content version
FAMILY_TOLERANCE_M = 1e-6  # output translations this close to one line are on it
CUT_GRID = 5  # lengths across a cut link's range tried besides the one its IK slid to
# a cut link's extension in whole mm, written one way only (no sign, no leading zero, at
# most 6 digits): each cut has one id, so the cache of cuts is bounded by the ranges
_CUT_SUFFIX = re.compile(r"([1-9]\d{0,5}|0)mm")


def _field_path(loc: tuple[int | str, ...]) -> str:
    return ".".join(str(p) for p in loc)


@dataclass(frozen=True, slots=True)
class Connection:
    """A child part mounted on a parent's output at ``orientation_deg`` about its z."""

    part_id: str
    orientation_deg: float = 0.0


@dataclass(frozen=True, slots=True)
class LinkFamily:
    """Links that differ only in length: same interfaces and output orientation, outputs
    on one line. ``members``: shortest first; ``extensions_m``: each member's output
    beyond the shortest's, along ``direction`` (a unit vector, part frame), so that the
    output of member i is the shortest's moved by ``direction · extensions_m[i]``.

    The search may branch on the family (its shortest member stands for it) and let the
    scoring IK slide the length over the family's range: a relaxation.

    ``cut_m``: set for a link cut to length (`core.model.parts.CutToLength`), its extension
    range (m); ``members`` is then the link as listed, its shortest cut, and
    `candidates` gives the lengths to try.
    """

    members: tuple[str, ...]
    extensions_m: tuple[float, ...]
    direction: tuple[float, float, float]
    cut_m: tuple[float, float] | None = None

    @property
    def range_m(self) -> float:
        """How far the length slides beyond the shortest member's (m)."""
        if self.cut_m is not None:
            return self.cut_m[1] - self.cut_m[0]
        return self.extensions_m[-1]

    @property
    def longest(self) -> str:
        """The id of the longest member (for a cut link, its longest cut)."""
        if self.cut_m is not None:
            return cut_id(self.members[0], self._cut_mm[1])
        return self.members[-1]

    @property
    def _cut_mm(self) -> tuple[int, int]:
        assert self.cut_m is not None
        return round(self.cut_m[0] * 1000), round(self.cut_m[1] * 1000)

    def candidates(self, slid_m: float) -> LinkFamily:
        """The members to try when the IK slid the length ``slid_m`` (m) beyond the
        shortest: a family's own; for a cut link, the cut nearest ``slid_m`` (to the
        millimetre) and `CUT_GRID` cuts evenly across the range, as a family of those."""
        if self.cut_m is None:
            return self
        shortest_mm, longest_mm = self._cut_mm
        grid = np.linspace(shortest_mm, longest_mm, CUT_GRID)
        wanted = round(shortest_mm + 1000 * slid_m)
        lengths_mm = sorted({min(max(wanted, shortest_mm), longest_mm), *map(round, grid)})
        return LinkFamily(
            tuple(cut_id(self.members[0], mm) for mm in lengths_mm),
            tuple((mm - shortest_mm) / 1000 for mm in lengths_mm),
            self.direction,
        )

    @property
    def slide_in_part(self) -> Matrix:
        """A frame at the part's origin whose z axis is ``direction`` (4x4, read-only)."""
        return _frame_along(self.direction)


@functools.lru_cache(maxsize=256)
def _frame_along(direction: tuple[float, float, float]) -> Matrix:
    z = np.array(direction)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    frame = np.eye(4)
    frame[:3, 0], frame[:3, 1], frame[:3, 2] = x, np.cross(z, x), z
    frame.flags.writeable = False
    return frame


@dataclass(frozen=True)
class Catalog:
    """An immutable set of parts with their connection rules.

    ``variant_groups`` maps each actuator id to the ids of every actuator that is
    kinematically the same (same interfaces, joint frame, limits and geometry), so that
    a search can branch over one and choose among the others by torque, speed and cost.
    ``link_families`` maps each link that has others of other lengths, and each link
    cut to length, to its `LinkFamily`.
    """

    name: str
    description: str
    currency: str
    directory: str
    parts: Mapping[str, Part]
    version: str = ""  # `content_version` of ``directory``
    self_contact_joints: int = 1  # `core.model.catalog_schema.CatalogHeader`
    extends: str | None = None  # the catalog it extends, as its catalog.json names it
    variant_groups: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    link_families: Mapping[str, LinkFamily] = field(default_factory=dict)
    _cuts: dict[str, Part] = field(default_factory=dict, repr=False, compare=False)

    def part(self, part_id: str, field_name: str = "part") -> Part:
        """The part of that id; `UnknownPart` names ``field_name`` otherwise.

        A cut-to-length link cut to e mm is ``<its id>@<e>mm`` (`core.model.parts.cut_id`);
        a length outside its range raises `InvalidDesign` naming ``field_name``."""
        found = self.parts.get(part_id) or self._cuts.get(part_id)
        if found is not None:
            return found
        listed, _, length = part_id.rpartition(CUT_SEPARATOR)
        template = self.parts.get(listed)
        matched = _CUT_SUFFIX.fullmatch(length)
        if template is None or template.cut is None or matched is None:
            raise UnknownPart(field_name, part_id, self.name)
        lo_mm, hi_mm = template.cut.extension_range_mm
        extension_mm = int(matched.group(1))
        if not lo_mm <= extension_mm <= hi_mm:
            why = f"{listed!r} is cut from {lo_mm} to {hi_mm} mm, not to {extension_mm} mm"
            raise InvalidDesign([FieldProblem(field_name, why)])
        cut = cut_part(template, extension_mm)
        if len(self._cuts) < 100_000:
            self._cuts[part_id] = cut
        return cut

    def family(self, part_id: str) -> LinkFamily | None:
        """The link family of a part (a cut link's for each of its cuts), if any."""
        listed = part_id.rpartition(CUT_SEPARATOR)[0] if CUT_SEPARATOR in part_id else part_id
        return self.link_families.get(listed)

    def sliding_families(self, relax_lengths: bool) -> dict[str, LinkFamily]:
        """The families whose length a search slides, by their shortest member: cut
        links' always (their lengths cannot be listed), the others' with
        ``relax_lengths`` (`core.search.options.SearchOptions.relax_lengths`)."""
        return {
            f.members[0]: f
            for f in self.link_families.values()
            if relax_lengths or f.cut_m is not None
        }

    def of_kind(self, kind: PartKind) -> tuple[Part, ...]:
        """Parts of one kind, in catalog order."""
        return tuple(p for p in self.parts.values() if p.kind == kind)

    def __iter__(self) -> Iterator[Part]:
        return iter(self.parts.values())

    def children(self, parent: Part) -> tuple[Connection, ...]:
        """Every (part, orientation) that may follow ``parent``, in catalog order."""
        if parent.output is None:
            return ()
        out: list[Connection] = []
        for child in self.parts.values():
            if child.input is None or can_connect(parent.output, child.input) is not None:
                continue
            out.extend(Connection(child.id, o) for o in child.input.mount_orientations_deg)
        return tuple(out)

    def connection_problem(self, parent: Part, child: Part, orientation_deg: float) -> str | None:
        """None when ``child`` may follow ``parent`` at that orientation, else why not."""
        if parent.output is None:
            return f"{parent.id!r} has no output interface"
        if child.input is None:
            return f"{child.id!r} has no input interface"
        why = can_connect(parent.output, child.input)
        if why is not None:
            return why
        allowed = child.input.mount_orientations_deg
        if not any(math.isclose(orientation_deg, a, abs_tol=1e-9) for a in allowed):
            return f"orientation {orientation_deg:g} deg is not one of {list(allowed)}"
        return None


def _variant_signature(part: Part) -> tuple[object, ...]:
    assert part.actuator is not None
    a = part.actuator
    return (part.input, part.output, a.joint_pose, a.position_limits_rad, part.geometry)


def _group_variants(parts: Mapping[str, Part]) -> dict[str, tuple[str, ...]]:
    by_signature: dict[tuple[object, ...], list[str]] = {}
    for p in parts.values():
        if p.actuator is not None:
            by_signature.setdefault(_variant_signature(p), []).append(p.id)
    return {pid: tuple(ids) for ids in by_signature.values() for pid in ids}


def _family_signature(part: Part) -> tuple[object, ...]:
    assert part.input is not None and part.output is not None
    out = part.output
    rotation = tuple(round(v, 9) for v in out.pose.matrix()[:3, :3].ravel())
    return (part.kind, part.input, out.type, out.polarity, out.mount_orientations_deg, rotation)


def _family(ids: list[str], parts: Mapping[str, Part]) -> LinkFamily | None:
    """The family of links ``ids`` (one signature) when their outputs lie on one line."""
    points = {pid: np.array(parts[pid].output_in_part().xyz_m) for pid in ids}
    a, b = min(ids, key=lambda p: tuple(points[p])), max(ids, key=lambda p: tuple(points[p]))
    span = points[b] - points[a]
    length = float(np.linalg.norm(span))
    if length <= FAMILY_TOLERANCE_M:
        return None
    direction = span / length
    along = {pid: float((points[pid] - points[a]) @ direction) for pid in ids}
    for pid in ids:
        off_line = points[pid] - points[a] - along[pid] * direction
        if np.linalg.norm(off_line) > FAMILY_TOLERANCE_M:
            return None
    order = sorted(ids, key=lambda p: along[p])
    return LinkFamily(
        tuple(order),
        tuple(along[p] for p in order),
        (float(direction[0]), float(direction[1]), float(direction[2])),
    )


def _group_link_families(parts: Mapping[str, Part]) -> dict[str, LinkFamily]:
    by_signature: dict[tuple[object, ...], list[str]] = {}
    out: dict[str, LinkFamily] = {}
    for p in parts.values():
        if p.cut is not None:
            out[p.id] = LinkFamily((p.id,), (0.0,), (1.0, 0.0, 0.0), p.cut.extension_range_m)
        elif p.kind == PartKind.LINK and p.input is not None and p.output is not None:
            by_signature.setdefault(_family_signature(p), []).append(p.id)
    for ids in by_signature.values():
        family = _family(ids, parts) if len(ids) > 1 else None
        if family is not None:
            out.update(dict.fromkeys(family.members, family))
    return out


def _load_json(path: Path, problems: list[FieldProblem]) -> object | None:
    try:
        data: object = json.loads(path.read_text(encoding="utf-8"))
        return data
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        problems.append(FieldProblem(path.name, f"cannot read JSON: {exc}"))
        return None


def _header(root: Path, problems: list[FieldProblem]) -> CatalogHeader | None:
    header_raw = _load_json(root / "catalog.json", problems)
    if header_raw is None:
        return None
    try:
        return CatalogHeader.model_validate(header_raw)
    except ValidationError as exc:
        for err in exc.errors():
            problems.append(FieldProblem(f"catalog.json:{_field_path(err['loc'])}", err["msg"]))
        return None


def _part_files(
    root: Path, header: CatalogHeader, problems: list[FieldProblem], seen: tuple[Path, ...] = ()
) -> dict[str, Path]:
    """The part files of a catalog by name, those of the catalog it extends included
    (its own replace theirs)."""
    files: dict[str, Path] = {}
    if header.extends is not None:
        name = header.extends
        shipped = CATALOGS_DIR / name
        is_shipped = "/" not in name and (shipped / "catalog.json").is_file()
        base = (shipped if is_shipped else root / name).resolve()
        if base in (root.resolve(), *seen):
            problems.append(FieldProblem("catalog.json:extends", "catalogs extend in a circle"))
        elif not (base / "catalog.json").is_file():
            problems.append(FieldProblem("catalog.json:extends", f"no catalog {name!r} to extend"))
        elif (base_header := _header(base, problems)) is not None:
            files = _part_files(base, base_header, problems, (*seen, root.resolve()))
    files.update({p.name: p for p in sorted(root.glob("*.json")) if p.name != "catalog.json"})
    return files


def load_catalog(directory: str | os.PathLike[str]) -> Catalog:
    """Load and validate the catalog in ``directory``.

    Raises `InvalidCatalog` listing every problem, each naming file, part and field.
    """
    root = Path(directory)
    problems: list[FieldProblem] = []
    header = _header(root, problems)
    files = _part_files(root, header, problems) if header is not None else {}
    parts: dict[str, Part] = {}
    for path in files.values():
        raw = _load_json(path, problems)
        if raw is None:
            continue
        try:
            spec = PartFile.model_validate(raw)
        except ValidationError as exc:
            for err in exc.errors():
                loc = err["loc"]
                where = path.name
                if len(loc) >= 2 and loc[0] == "parts" and isinstance(raw, dict):
                    try:
                        pid = raw["parts"][int(loc[1])].get("id", f"#{loc[1]}")
                    except (KeyError, IndexError, TypeError, ValueError, AttributeError):
                        pid = f"#{loc[1]}"
                    where = f"{path.name}:part {pid}:{_field_path(loc[2:]) or '(entry)'}"
                else:
                    where = f"{path.name}:{_field_path(loc)}"
                problems.append(FieldProblem(where, err["msg"]))
            continue
        for entry in spec.parts:
            if entry.id in parts:
                problems.append(
                    FieldProblem(f"{path.name}:part {entry.id}:id", "duplicate part id")
                )
                continue
            part = to_part(entry, str(path.parent))
            for n, g in enumerate(part.geometry):
                if isinstance(g.shape, Mesh) and not os.path.isfile(g.shape.path):
                    problems.append(
                        FieldProblem(
                            f"{path.name}:part {entry.id}:geometry.{n}.mesh.file",
                            f"no such file {os.path.relpath(g.shape.path, path.parent)!r} "
                            "beside it",
                        )
                    )
            parts[entry.id] = part
    if not problems and not any(p.kind == PartKind.BASE for p in parts.values()):
        problems.append(FieldProblem(root.name, "a catalog needs at least one base part"))
    if problems or header is None:
        raise InvalidCatalog(problems)
    return Catalog(
        name=header.name,
        description=header.description,
        currency=header.currency,
        directory=str(root.resolve()),
        parts=parts,
        version=content_version(root),
        self_contact_joints=header.self_contact_joints,
        extends=header.extends,
        variant_groups=_group_variants(parts),
        link_families=_group_link_families(parts),
    )


def catalog_files(root: Path) -> Iterator[tuple[str, Path]]:
    """The files of a catalog directory as (relative POSIX path, path), in path order."""
    found = []
    for path in root.rglob("*"):
        relative = path.relative_to(root)
        if any(p.startswith(".") or p == "__pycache__" for p in relative.parts):
            continue
        if path.is_file():
            found.append((relative.as_posix(), path))
    yield from sorted(found)


def content_version(root: str | os.PathLike[str]) -> str:
    """The content version of the catalog directory ``root``: the SHA-256 of its files
    (paths and bytes, in path order; hidden files and ``__pycache__`` left out), in
    `VERSION_DIGITS` hex digits. It names what a job ran on: an uploaded catalog's
    versions are these (`core.model.catalog_archive`)."""
    digest = hashlib.sha256()
    for relative, path in catalog_files(Path(root)):
        data = path.read_bytes()
        digest.update(f"{relative}\0{len(data)}\0".encode())
        digest.update(data)
    return digest.hexdigest()[:VERSION_DIGITS]


def shipped_catalogs() -> tuple[str, ...]:
    """Names of the catalogs that ship in ``parts_catalog/``."""
    return tuple(sorted(p.parent.name for p in CATALOGS_DIR.glob("*/catalog.json")))


_CACHE: dict[str, Catalog] = {}


def get_catalog(name_or_path: str) -> Catalog:
    """A shipped catalog by name, or a user's catalog directory by path (cached)."""
    if name_or_path in _CACHE:
        return _CACHE[name_or_path]
    shipped = CATALOGS_DIR / name_or_path
    if (shipped / "catalog.json").is_file() and "/" not in name_or_path:
        directory = shipped
    elif os.path.isdir(name_or_path):
        directory = Path(name_or_path)
    else:
        raise UnknownCatalog(name_or_path, shipped_catalogs())
    catalog = load_catalog(directory)
    _CACHE[name_or_path] = catalog
    return catalog
