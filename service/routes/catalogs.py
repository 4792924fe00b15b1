"""/v1/catalogs: the shipped catalogs and each tenant's own (pushed as zips, kept as
immutable versions: `jobs.catalogs`), their parts, meshes and kits.

The shipped catalogs are public; a tenant's are seen by its keys only (another
tenant's is a 404, as one that does not exist)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

from fastapi import APIRouter, Query, Request, Response
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import FileResponse
from starlette.requests import ClientDisconnect

from core.errors import InvalidDesign
from core.model.catalog import Catalog, shipped_catalogs
from core.model.design import Design
from core.model.parts import Box, Cylinder, Interface, Mesh, Part, Sphere
from jobs.catalogs import (
    CatalogInfo,
    CatalogRefused,
    CatalogStore,
    ResolvedCatalog,
    UnknownTenantCatalog,
)
from service.auth import PrincipalDep, ReaderDep
from service.jobs_view import iso
from service.problems import Problem
from service.schemas import VERSION_PATTERN, CatalogDetail, CatalogOut, KitOut, PartOut

router = APIRouter(prefix="/v1/catalogs", tags=["catalogs"])


def _interface(i: Interface | None) -> dict[str, object] | None:
    if i is None:
        return None
    return {
        "type": i.type,
        "polarity": i.polarity,
        "xyz_m": list(i.pose.xyz_m),
        "quat_xyzw": list(i.pose.quat_xyzw),
        "mount_orientations_deg": list(i.mount_orientations_deg),
    }


def _geometry(catalog: str, p: Part, query: str = "") -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    for index, g in enumerate(p.geometry):
        where = {"xyz_m": list(g.pose.xyz_m), "quat_xyzw": list(g.pose.quat_xyzw)}
        s = g.shape
        if isinstance(s, Box):
            out.append({"shape": "box", "size_m": list(s.size_m)} | where)
        elif isinstance(s, Cylinder):
            out.append({"shape": "cylinder", "radius_m": s.radius_m, "length_m": s.length_m})
            out[-1] |= where
        elif isinstance(s, Sphere):
            out.append({"shape": "sphere", "radius_m": s.radius_m} | where)
        else:
            url = f"/v1/catalogs/{catalog}/parts/{p.id}/meshes/{index}{query}"
            out.append({"shape": "mesh", "url": url, "scale": s.scale} | where)
    return out


def part_out(p: Part, catalog: str, query: str = "") -> PartOut:
    """A part as the API shows it; ``query``: what its mesh URLs carry (a tenant's
    catalog's ``?version=``)."""
    a = p.actuator
    return PartOut(
        id=p.id,
        name=p.name,
        kind=str(p.kind),
        label=p.label,
        price=p.price,
        mass_kg=p.inertial.mass_kg,
        actuator=None
        if a is None
        else {
            "peak_torque_nm": a.peak_torque_nm,
            "continuous_torque_nm": a.continuous_torque_nm,
            "max_speed_rad_s": a.max_speed_rad_s,
            "position_limits_rad": list(a.position_limits_rad) if a.position_limits_rad else None,
        },
        tool_xyz_m=list(p.tool_pose.xyz_m) if p.tool_pose else None,
        input=_interface(p.input),
        output=_interface(p.output),
        output_in_part=None
        if p.output is None
        else {
            "xyz_m": list(p.output_in_part().xyz_m),
            "quat_xyzw": list(p.output_in_part().quat_xyzw),
        },
        geometry=_geometry(catalog, p, query),
        cut_to_length=None
        if p.cut is None
        else {
            "extension_range_m": list(p.cut.extension_range_m),
            "price_per_m": p.cut.price_per_m,
            "mass_per_m": p.cut.mass_per_m,
        },
        cut_to_m=p.cut_to_m,
    )


ZIPS = ("application/zip", "application/octet-stream")  # what a pushed catalog may say it is


def _store(request: Request) -> CatalogStore:
    store: CatalogStore = request.app.state.catalogs
    return store


Version = Annotated[
    str | None,
    Query(pattern=VERSION_PATTERN, description="a version (16 hex digits); none: the newest"),
]


def _resolve(request: Request, who: ReaderDep, name: str, version: str | None) -> ResolvedCatalog:
    """The catalog ``name`` (of ``version``) as ``who`` sees it, else a 404."""
    if who is None and name not in shipped_catalogs():
        raise Problem(404, "Not found", str(UnknownTenantCatalog(name, version)))
    try:
        return _store(request).resolve(who.tenant if who else "", name, version)
    except UnknownTenantCatalog as exc:
        raise Problem(404, "Not found", str(exc)) from None


def _query(resolved: ResolvedCatalog) -> str:
    return "" if resolved.shipped else f"?version={resolved.version}"


def _shipped_out(c: Catalog) -> CatalogOut:
    return CatalogOut(
        name=c.name,
        description=c.description,
        currency=c.currency,
        part_count=len(c.parts),
        version=c.version,
        source="shipped",
    )


def _info_out(info: CatalogInfo, versions: int = 1) -> CatalogOut:
    return CatalogOut(
        name=info.name,
        description=info.description,
        currency=info.currency,
        part_count=info.part_count,
        version=info.version,
        source="tenant",
        extends=info.extends,
        created_at=iso(info.created_at),
        size_bytes=info.size_bytes,
        versions=versions,
    )


@router.get("", response_model=list[CatalogOut])
def list_catalogs(request: Request, who: ReaderDep) -> list[CatalogOut]:
    """The shipped catalogs, then yours (each at its newest version; ``versions``: how
    many it has)."""
    out = []
    for name in shipped_catalogs():
        out.append(_shipped_out(_store(request).resolve("", name).load()))
    if who is not None:
        stored = _store(request).versions(who.tenant)
        counts: dict[str, int] = {}
        for info in stored:
            counts[info.name] = counts.get(info.name, 0) + 1
        newest: dict[str, CatalogInfo] = {}
        for info in stored:  # newest first within each name
            newest.setdefault(info.name, info)
        out.extend(_info_out(info, counts[name]) for name, info in newest.items())
    return out


@router.post(
    "",
    status_code=201,
    response_model=CatalogOut,
    responses={
        200: {"description": "the same content was pushed before: that version"},
        201: {"description": "a new version"},
        409: {"description": "over the tenant's catalog quota"},
    },
    openapi_extra={
        "requestBody": {
            "required": True,
            "content": {
                media: {"schema": {"type": "string", "format": "binary"}} for media in ZIPS
            },
            "description": "a zip of a catalog directory (catalog.json, part files, meshes)",
        }
    },
)
async def push_catalog(request: Request, who: PrincipalDep, response: Response) -> CatalogOut:
    """Push a catalog (a zip of its directory, as `parts_catalog/` lays one out; it may
    extend a shipped catalog): checked, then kept as an immutable version named by its
    content. Each problem is a 422 naming the file, the part and the field."""
    media = request.headers.get("content-type", "").split(";", 1)[0].strip().lower()
    if media not in ZIPS:
        raise Problem(
            415,
            "Unsupported media type",
            f"Content-Type {media!r}: a catalog is pushed as application/zip "
            "(or application/octet-stream)",
        )
    try:
        data = await request.body()
    except ClientDisconnect:
        raise Problem(400, "Bad request", "the request body did not arrive") from None
    try:
        info, created = await run_in_threadpool(_store(request).push, who.tenant, data)
    except CatalogRefused as exc:
        raise Problem(409, "Catalog quota exceeded", str(exc)) from None
    response.status_code = 201 if created else 200
    response.headers["Location"] = f"/v1/catalogs/{info.name}?version={info.version}"
    return _info_out(info, len(_store(request).versions(who.tenant, info.name)))


@router.get("/{name}", response_model=CatalogDetail)
def get_catalog_detail(
    request: Request, who: ReaderDep, name: str, version: Version = None
) -> CatalogDetail:
    """One catalog with all its parts (a tenant's at ``version``, else its newest)."""
    resolved = _resolve(request, who, name, version)
    c = resolved.load()
    if resolved.shipped:
        summary = _shipped_out(c)
    else:
        assert who is not None
        stored = _store(request).versions(who.tenant, name)
        info = next(v for v in stored if v.version == resolved.version)
        summary = _info_out(info, len(stored))
    return CatalogDetail(
        **summary.model_dump(), parts=[part_out(p, c.name, _query(resolved)) for p in c]
    )


@router.get("/{name}/versions", response_model=list[CatalogOut])
def get_catalog_versions(request: Request, who: ReaderDep, name: str) -> list[CatalogOut]:
    """The versions of a catalog, newest first (a shipped catalog has one)."""
    if name in shipped_catalogs():
        return [_shipped_out(_resolve(request, who, name, None).load())]
    stored = [] if who is None else _store(request).versions(who.tenant, name)
    if not stored:
        raise Problem(404, "Not found", str(UnknownTenantCatalog(name, None)))
    return [_info_out(info, len(stored)) for info in stored]


@router.get(
    "/{name}/archive",
    response_class=Response,
    responses={200: {"content": {"application/zip": {}}}},
)
def get_catalog_archive(
    request: Request, who: ReaderDep, name: str, version: Version = None
) -> Response:
    """The catalog as a zip (a shipped one packed now; a tenant's as it was pushed):
    what ``armsynth catalog pull`` unpacks."""
    resolved = _resolve(request, who, name, version)
    data = _store(request).archive(who.tenant if who else "", name, resolved.version)
    filename = f"{name}-{resolved.version}.zip"
    return Response(
        data,
        media_type="application/zip",
        headers={"Content-Disposition": f'attachment; filename="{filename}"'},
    )


@router.delete(
    "/{name}",
    status_code=204,
    responses={409: {"description": "a queued or running job uses it, or it is shipped"}},
)
def delete_catalog(
    request: Request, who: PrincipalDep, name: str, version: Version = None
) -> Response:
    """Delete a version of your catalog (without ``version``: every version). Refused
    (409) while a queued or running job uses it; a finished job keeps its record."""
    if name in shipped_catalogs():
        raise Problem(409, "Conflict", f"{name!r} is a shipped catalog: it cannot be deleted")
    try:
        _store(request).delete(who.tenant, name, version)
    except UnknownTenantCatalog as exc:
        raise Problem(404, "Not found", str(exc)) from None
    except CatalogRefused as exc:
        raise Problem(409, "Catalog in use", str(exc)) from None
    return Response(status_code=204)


@router.get("/{name}/parts/{part_id}", response_model=PartOut)
def get_part(
    request: Request, who: ReaderDep, name: str, part_id: str, version: Version = None
) -> PartOut:
    """One part; ``<id>@<mm>mm`` is a link cut to length cut to that extension."""
    resolved = _resolve(request, who, name, version)
    c = resolved.load()
    try:
        part = c.part(part_id)
    except InvalidDesign as exc:
        raise Problem(404, "Not found", f"catalog {name!r} has no part {part_id!r}") from exc
    return part_out(part, c.name, _query(resolved))


@router.get(
    "/{name}/parts/{part_id}/meshes/{index}",
    response_class=FileResponse,
    responses={200: {"content": {"model/stl": {}}}},
)
def get_part_mesh(
    request: Request, who: ReaderDep, name: str, part_id: str, index: int, version: Version = None
) -> FileResponse:
    """The STL file of one of a part's mesh shapes (its index in ``geometry``)."""
    c = _resolve(request, who, name, version).load()
    if part_id not in c.parts:
        raise Problem(404, "Not found", f"catalog {name!r} has no part {part_id!r}")
    shapes = c.part(part_id).geometry
    if not 0 <= index < len(shapes) or not isinstance(shapes[index].shape, Mesh):
        raise Problem(404, "Not found", f"part {part_id!r} has no mesh shape {index}")
    mesh = shapes[index].shape
    assert isinstance(mesh, Mesh)
    return FileResponse(mesh.path, media_type="model/stl")


@router.get("/{name}/kits", response_model=list[KitOut])
def get_kits(request: Request, who: ReaderDep, name: str, version: Version = None) -> list[KitOut]:
    """The catalog's kits: each one's parts and its design in one line."""
    c = _resolve(request, who, name, version).load()
    kits = []
    for path in sorted((Path(c.directory) / "kits").glob("*.json")):
        data = json.loads(path.read_text(encoding="utf-8"))
        design = Design.from_json(data, c)
        kits.append(KitOut(name=data["name"], design=design.one_line(c), parts=data["parts"]))
    return kits
