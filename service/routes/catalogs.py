"""/v1/catalogs: the shipped catalogs and their parts."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from fastapi import APIRouter
from fastapi.responses import FileResponse

from core.errors import InvalidDesign, UnknownCatalog
from core.model.catalog import Catalog, get_catalog, shipped_catalogs
from core.model.design import Design
from core.model.parts import Box, Cylinder, Interface, Mesh, Part, Sphere
from service.problems import Problem
from service.schemas import CatalogDetail, CatalogOut, KitOut, PartOut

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


def _geometry(catalog: str, p: Part) -> list[dict[str, Any]]:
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
            url = f"/v1/catalogs/{catalog}/parts/{p.id}/meshes/{index}"
            out.append({"shape": "mesh", "url": url, "scale": s.scale} | where)
    return out


def part_out(p: Part, catalog: str) -> PartOut:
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
        geometry=_geometry(catalog, p),
        cut_to_length=None
        if p.cut is None
        else {
            "extension_range_m": list(p.cut.extension_range_m),
            "price_per_m": p.cut.price_per_m,
            "mass_per_m": p.cut.mass_per_m,
        },
        cut_to_m=p.cut_to_m,
    )


def _catalog(name: str) -> Catalog:
    if name not in shipped_catalogs():
        raise Problem(404, "Not found", str(UnknownCatalog(name, shipped_catalogs())))
    return get_catalog(name)


@router.get("", response_model=list[CatalogOut])
def list_catalogs() -> list[CatalogOut]:
    """The shipped catalogs."""
    out = []
    for name in shipped_catalogs():
        c = get_catalog(name)
        out.append(
            CatalogOut(
                name=c.name, description=c.description, currency=c.currency, part_count=len(c.parts)
            )
        )
    return out


@router.get("/{name}", response_model=CatalogDetail)
def get_catalog_detail(name: str) -> CatalogDetail:
    """One catalog with all its parts."""
    c = _catalog(name)
    return CatalogDetail(
        name=c.name,
        description=c.description,
        currency=c.currency,
        part_count=len(c.parts),
        parts=[part_out(p, c.name) for p in c],
    )


@router.get("/{name}/parts/{part_id}", response_model=PartOut)
def get_part(name: str, part_id: str) -> PartOut:
    """One part; ``<id>@<mm>mm`` is a link cut to length cut to that extension."""
    c = _catalog(name)
    try:
        part = c.part(part_id)
    except InvalidDesign as exc:
        raise Problem(404, "Not found", f"catalog {name!r} has no part {part_id!r}") from exc
    return part_out(part, c.name)


@router.get(
    "/{name}/parts/{part_id}/meshes/{index}",
    response_class=FileResponse,
    responses={200: {"content": {"model/stl": {}}}},
)
def get_part_mesh(name: str, part_id: str, index: int) -> FileResponse:
    """The STL file of one of a part's mesh shapes (its index in ``geometry``)."""
    c = _catalog(name)
    if part_id not in c.parts:
        raise Problem(404, "Not found", f"catalog {name!r} has no part {part_id!r}")
    shapes = c.part(part_id).geometry
    if not 0 <= index < len(shapes) or not isinstance(shapes[index].shape, Mesh):
        raise Problem(404, "Not found", f"part {part_id!r} has no mesh shape {index}")
    mesh = shapes[index].shape
    assert isinstance(mesh, Mesh)
    return FileResponse(mesh.path, media_type="model/stl")


@router.get("/{name}/kits", response_model=list[KitOut])
def get_kits(name: str) -> list[KitOut]:
    """The catalog's kits: each one's parts and its design in one line."""
    c = _catalog(name)
    kits = []
    for path in sorted((Path(c.directory) / "kits").glob("*.json")):
        data = json.loads(path.read_text(encoding="utf-8"))
        design = Design.from_json(data, c)
        kits.append(KitOut(name=data["name"], design=design.one_line(c), parts=data["parts"]))
    return kits
