"""A catalog as one file: a zip of its directory (``catalog.json``, part files, meshes),
packed the same way every time, unpacked within bounds, and named by its content.

A zip packed from a directory unpacks to files of the same content version
(`core.model.catalog.content_version`), whatever the zip's timestamps or order.

An uploaded catalog may extend only a shipped one (by name): it has no directory beside
it to extend.
"""

from __future__ import annotations

import io
import json
import os
import stat
import zipfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from core.errors import FieldProblem, InvalidCatalog, InvalidInput, MeshUnreadable
from core.model.catalog import Catalog, catalog_files, load_catalog, shipped_catalogs
from core.model.design import Design
from core.model.parts import Mesh
from core.model.stl import parse_stl
from parts_catalog import CATALOGS_DIR

ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)  # every packed entry's timestamp: packing is repeatable


@dataclass(frozen=True, slots=True)
class ArchiveLimits:
    """Bounds on an uploaded catalog: the zip (bytes), its files unpacked (bytes, and
    how many), its parts, and the triangles of all its meshes."""

    max_zip_bytes: int = 20_000_000
    max_unpacked_bytes: int = 100_000_000
    max_files: int = 2_000
    max_parts: int = 1_000
    max_triangles: int = 2_000_000


def pack_catalog(directory: str | os.PathLike[str]) -> bytes:
    """The zip of a catalog directory (validated first: `InvalidCatalog` otherwise, and
    when it extends anything but a shipped catalog)."""
    root = Path(directory)
    _check_extends(load_catalog(root).extends)
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as archive:
        for relative, path in catalog_files(root):
            entry = zipfile.ZipInfo(relative, ZIP_EPOCH)
            entry.external_attr = 0o644 << 16
            entry.compress_type = zipfile.ZIP_DEFLATED
            archive.writestr(entry, path.read_bytes())
    return out.getvalue()


def _check_extends(extends: str | None) -> None:
    if extends is not None and extends not in shipped_catalogs():
        why = (
            f"{extends!r} is not a shipped catalog: an uploaded catalog extends only "
            f"a shipped one ({', '.join(shipped_catalogs())})"
        )
        raise InvalidCatalog([FieldProblem("catalog.json:extends", why)])


def _entries(archive: zipfile.ZipFile, limits: ArchiveLimits) -> dict[str, zipfile.ZipInfo]:
    """The archive's files by their path in the catalog (a single top folder holding
    ``catalog.json`` is taken off), each checked: no absolute path, no ``..``, no link,
    within the bounds."""
    infos = [i for i in archive.infolist() if not i.is_dir()]
    if len(infos) > limits.max_files:
        why = f"{len(infos)} files; at most {limits.max_files}"
        raise InvalidCatalog([FieldProblem("archive", why)])
    names = {i.filename: i for i in infos}
    tops = {PurePosixPath(n).parts[0] for n in names if PurePosixPath(n).parts}
    strip = ""
    if "catalog.json" not in names and len(tops) == 1:
        (top,) = tops
        if f"{top}/catalog.json" in names:
            strip = f"{top}/"
    problems: list[FieldProblem] = []
    out: dict[str, zipfile.ZipInfo] = {}
    total = 0
    for name, info in names.items():
        path = PurePosixPath(name.removeprefix(strip))
        if "\\" in name or path.is_absolute() or ".." in path.parts or not path.parts:
            problems.append(FieldProblem(name, "a path outside the catalog"))
            continue
        if stat.S_ISLNK(info.external_attr >> 16):
            problems.append(FieldProblem(name, "a symbolic link; give the file itself"))
            continue
        total += info.file_size
        out[path.as_posix()] = info
    if total > limits.max_unpacked_bytes:
        why = f"{total} bytes unpacked; at most {limits.max_unpacked_bytes}"
        problems.append(FieldProblem("archive", why))
    if "catalog.json" not in out:
        problems.append(FieldProblem("catalog.json", "missing: the archive needs one at its top"))
    if problems:
        raise InvalidCatalog(problems)
    return out


def _extract(archive: zipfile.ZipFile, entries: dict[str, zipfile.ZipInfo], dest: Path) -> None:
    for relative, info in entries.items():
        target = dest / relative
        target.parent.mkdir(parents=True, exist_ok=True)
        with archive.open(info) as source:
            data = source.read(info.file_size + 1)  # a size that lies is caught here
        if len(data) != info.file_size:
            why = "its size differs from what the archive says"
            raise InvalidCatalog([FieldProblem(relative, why)])
        target.write_bytes(data)


def _check_parts(catalog: Catalog, root: Path, limits: ArchiveLimits) -> None:
    """Every mesh inside the catalog (or the shipped one it extends) and readable; the
    parts and triangles within the bounds."""
    problems: list[FieldProblem] = []
    if len(catalog.parts) > limits.max_parts:
        why = f"{len(catalog.parts)} parts; at most {limits.max_parts}"
        problems.append(FieldProblem("parts", why))
    triangles = 0
    inside = root.resolve()
    for part in catalog:
        for n, g in enumerate(part.geometry):
            if not isinstance(g.shape, Mesh):
                continue
            path = Path(g.shape.path).resolve()
            where = f"part {part.id}:geometry.{n}.mesh.file"
            if not path.is_relative_to(inside):
                if any(path.is_relative_to(d) for d in _shipped_dirs()):
                    continue  # a part of the shipped catalog it extends
                problems.append(FieldProblem(where, "a file outside the catalog"))
                continue
            try:
                triangles += len(parse_stl(path.read_bytes()))
            except MeshUnreadable as exc:
                problems.append(FieldProblem(where, str(exc)))
    problems.extend(_kit_problems(catalog, root))
    if triangles > limits.max_triangles:
        why = f"{triangles} mesh triangles in all; at most {limits.max_triangles}"
        problems.append(FieldProblem("meshes", why))
    if problems:
        raise InvalidCatalog(problems)


def _kit_problems(catalog: Catalog, root: Path) -> list[FieldProblem]:
    """What is wrong with the kits (``kits/*.json``: a name and a design of the
    catalog's parts), each named by its file."""
    problems = []
    for path in sorted((root / "kits").glob("*.json")):
        where = f"kits/{path.name}"
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            problems.append(FieldProblem(where, f"cannot read JSON: {exc}"))
            continue
        if not isinstance(data, dict) or not isinstance(data.get("name"), str):
            problems.append(FieldProblem(f"{where}:name", "a kit needs a name (text)"))
            continue
        try:
            Design.from_json(data, catalog)
        except InvalidInput as exc:
            problems.extend(FieldProblem(f"{where}:{p.field}", p.problem) for p in exc.problems)
    return problems


def _shipped_dirs() -> tuple[Path, ...]:
    return tuple((CATALOGS_DIR / name).resolve() for name in shipped_catalogs())


def extract_archive(data: bytes, dest: str | os.PathLike[str], limits: ArchiveLimits) -> None:
    """Unpack the catalog zip ``data`` into ``dest`` as it is (no check of the catalog
    itself): within ``limits``, every file inside ``dest`` (`InvalidCatalog` otherwise)."""
    if len(data) > limits.max_zip_bytes:
        why = f"{len(data)} bytes; at most {limits.max_zip_bytes}"
        raise InvalidCatalog([FieldProblem("archive", why)])
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            _extract(archive, _entries(archive, limits), Path(dest))
    except (zipfile.BadZipFile, zipfile.LargeZipFile, NotImplementedError, EOFError) as exc:
        raise InvalidCatalog([FieldProblem("archive", f"not a readable zip: {exc}")]) from None


def unpack_catalog(data: bytes, dest: str | os.PathLike[str], limits: ArchiveLimits) -> Catalog:
    """Unpack the zip ``data`` into the empty directory ``dest`` and load it, checked
    against ``limits``; `InvalidCatalog` names each problem's file, part and field (the
    catalog's own name must not be a shipped one's)."""
    root = Path(dest)
    extract_archive(data, root, limits)
    catalog = load_catalog(root)
    _check_extends(catalog.extends)
    if catalog.name in shipped_catalogs():
        why = f"{catalog.name!r} is a shipped catalog's name: give yours another"
        raise InvalidCatalog([FieldProblem("catalog.json:name", why)])
    _check_parts(catalog, root, limits)
    return catalog
