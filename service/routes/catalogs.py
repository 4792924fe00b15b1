"""/v1/catalogs: the shipped catalogs and their parts."""

from __future__ import annotations

from fastapi import APIRouter

from core.catalog import Catalog, get_catalog, shipped_catalogs
from core.errors import UnknownCatalog
from core.parts import Interface, Part
from service.problems import Problem
from service.schemas import CatalogDetail, CatalogOut, PartOut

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


def part_out(p: Part) -> PartOut:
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
        parts=[part_out(p) for p in c],
    )


@router.get("/{name}/parts/{part_id}", response_model=PartOut)
def get_part(name: str, part_id: str) -> PartOut:
    """One part."""
    c = _catalog(name)
    if part_id not in c.parts:
        raise Problem(404, "Not found", f"catalog {name!r} has no part {part_id!r}")
    return part_out(c.part(part_id))
