"""The shipped catalogs, walked part by part, and catalog validation errors."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import pytest

from core.errors import InvalidCatalog, UnknownCatalog
from core.model.catalog import get_catalog, load_catalog, shipped_catalogs
from core.model.parts import PartKind
from parts_catalog import CATALOGS_DIR
from parts_catalog.generate import render, torch_neck_stl

ALL_PARTS = [(name, pid) for name in shipped_catalogs() for pid in get_catalog(name).parts]


def test_shipped_catalogs_are_hebi_x_its_cut_links_and_tiny() -> None:
    """Three catalogs ship: the HEBI X-series default, the same with links cut to
    length, and the small test catalog."""
    assert shipped_catalogs() == ("hebi-x", "hebi-x-cut", "tiny")


@pytest.mark.parametrize(("catalog_name", "part_id"), ALL_PARTS)
def test_every_part_is_physical_and_connectable(catalog_name: str, part_id: str) -> None:
    """Each part has positive mass, finite inertia, geometry, and mates with some part."""
    catalog = get_catalog(catalog_name)
    part = catalog.part(part_id)
    assert part.inertial.mass_kg > 0
    assert all(math.isfinite(v) for v in part.inertial.inertia_kgm2)
    assert part.geometry, "every part has collision geometry"
    if part.kind == PartKind.ACTUATOR:
        a = part.actuator
        assert a is not None and 0 < a.continuous_torque_nm <= a.peak_torque_nm
        assert a.max_speed_rad_s > 0
    if part.output is not None:
        assert catalog.children(part), f"nothing can follow {part_id}"
    if part.input is not None:
        assert any(part_id in {c.part_id for c in catalog.children(p)} for p in catalog)


def test_hebi_catalog_has_the_parts_the_reference_lists() -> None:
    """hebi-x: 6 actuators, 6 brackets, 20 links, a base and 4 end effectors."""
    c = get_catalog("hebi-x")
    kinds = {k: sorted(p.id for p in c.of_kind(k)) for k in PartKind}
    assert kinds[PartKind.ACTUATOR] == sorted(["X5-1", "X5-4", "X5-9", "X8-3", "X8-9", "X8-16"])
    assert len(kinds[PartKind.BRACKET]) == 6
    assert len(kinds[PartKind.LINK]) == 20
    assert kinds[PartKind.END_EFFECTOR] == ["flange", "gripper", "sealing-gun", "welding-torch"]
    assert kinds[PartKind.BASE] == ["base-plate"]


def test_actuators_of_one_size_are_variants_of_each_other() -> None:
    """Variant groups join actuators that differ only in ratings, mass and price."""
    c = get_catalog("hebi-x")
    assert c.variant_groups["X5-4"] == ("X5-1", "X5-4", "X5-9")
    assert c.variant_groups["X8-16"] == ("X8-3", "X8-9", "X8-16")


def test_actuator_ratings_match_the_reference() -> None:
    """X8-9: 23 N·m peak and 39 RPM (HEBI's SDK), 9 N·m continuous (its name), 0.48 kg."""
    a = get_catalog("hebi-x").part("X8-9")
    assert a.actuator is not None
    assert (a.actuator.peak_torque_nm, a.actuator.continuous_torque_nm) == (23.0, 9.0)
    assert a.actuator.max_speed_rad_s == pytest.approx(39 * 2 * math.pi / 60, abs=1e-9)
    assert a.inertial.mass_kg == 0.48


def test_committed_catalog_files_are_what_the_generator_writes() -> None:
    """The JSON data files and the torch mesh equal parts_catalog/generate.py's output."""
    for path, text in render().items():
        assert path.read_text(encoding="utf-8") == text, path.name
    mesh = CATALOGS_DIR / "hebi-x" / "meshes" / "welding-torch-neck.stl"
    assert mesh.read_bytes() == torch_neck_stl()


def _copy_tiny(tmp_path: Path) -> Path:
    target = tmp_path / "mine"
    shutil.copytree(CATALOGS_DIR / "tiny", target)
    return target


def test_a_bad_field_is_named_with_file_and_part(tmp_path: Path) -> None:
    """A negative mass is reported as parts.json, part J1, field mass_kg."""
    directory = _copy_tiny(tmp_path)
    data = json.loads((directory / "parts.json").read_text())
    data["parts"][1]["mass_kg"] = -1
    (directory / "parts.json").write_text(json.dumps(data))
    with pytest.raises(InvalidCatalog) as info:
        load_catalog(directory)
    assert [p.field for p in info.value.problems] == ["parts.json:part J1:mass_kg"]


def test_a_duplicate_part_id_is_an_error(tmp_path: Path) -> None:
    """Two parts with one id are refused, naming the second."""
    directory = _copy_tiny(tmp_path)
    data = json.loads((directory / "parts.json").read_text())
    (directory / "more.json").write_text(json.dumps({"parts": [data["parts"][1]]}))
    with pytest.raises(InvalidCatalog) as info:
        load_catalog(directory)
    assert [p.field for p in info.value.problems] == ["parts.json:part J1:id"]


def test_a_user_catalog_directory_loads_by_path(tmp_path: Path) -> None:
    """A copied and edited catalog directory is usable by its path."""
    directory = _copy_tiny(tmp_path)
    data = json.loads((directory / "parts.json").read_text())
    data["parts"][1]["price"] = 99.0
    (directory / "parts.json").write_text(json.dumps(data))
    assert get_catalog(str(directory)).part("J1").price == 99.0


def test_an_unknown_catalog_name_lists_the_shipped_ones() -> None:
    """Asking for a catalog that does not exist names the ones that do."""
    with pytest.raises(UnknownCatalog) as info:
        get_catalog("no-such-catalog")
    assert info.value.known == ("hebi-x", "hebi-x-cut", "tiny")


def test_stl_errors_are_armsynth_errors() -> None:
    """An unreadable mesh raises under the one exception root, by its own name."""
    from core.errors import ArmsynthError, MeshUnreadable
    from core.model.stl import parse_stl

    with pytest.raises(MeshUnreadable) as info:
        parse_stl(b"not a mesh")
    assert isinstance(info.value, ArmsynthError) and not isinstance(info.value, ValueError)
