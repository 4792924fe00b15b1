"""The tree's layers: which package may import which (the arrows run one way)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from tests.helpers import ROOT

# package (or sub-package) -> top-level packages it must not import
FORBIDDEN = {
    "core": {"service", "worker", "jobs", "bench", "examples", "tests"},
    "jobs": {"service", "worker"},
    "worker": {"service"},
    "service": {"worker"},  # the API; its command line (service/cli) runs the workers
}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_a_layer_does_not_import_the_layers_above_it(package: str) -> None:
    """core imports none of the front ends; jobs neither API nor workers; the API and
    the workers only the jobs layer between them."""
    offenders = []
    for path in sorted((ROOT / package).rglob("*.py")):
        if package == "service" and "cli" in path.relative_to(ROOT / package).parts:
            continue
        bad = _imports(path) & FORBIDDEN[package]
        if bad:
            offenders.append(f"{path.relative_to(ROOT)}: {sorted(bad)}")
    assert offenders == []


# the engine's rooms, each importing only those before it (and the roots core.errors,
# core.budget and core.defaults); export sits beside search, above evaluation; interop
# (other tools' formats) on the model alone
ROOMS = ("model", "kinematics", "motion", "evaluation", "search")
BELOW = {room: set(ROOMS[: k + 1]) for k, room in enumerate(ROOMS)}
BELOW["export"] = {"model", "kinematics", "motion", "evaluation", "export"}
BELOW["interop"] = {"model", "interop"}  # other tools' formats, read into the model
ROOTS = {"errors", "budget", "defaults"}


def _core_rooms(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    rooms = set()
    for node in ast.walk(tree):
        modules = []
        if isinstance(node, ast.Import):
            modules = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            modules = [node.module]
        for module in modules:
            parts = module.split(".")
            if parts[0] == "core" and len(parts) > 1:
                rooms.add(parts[1])
    return rooms


@pytest.mark.parametrize("room", sorted(BELOW))
def test_an_engine_room_imports_only_the_rooms_below_it(room: str) -> None:
    offenders = []
    for path in sorted((ROOT / "core" / room).rglob("*.py")):
        bad = _core_rooms(path) - BELOW[room] - ROOTS
        if bad:
            offenders.append(f"{path.relative_to(ROOT)}: {sorted(bad)}")
    assert offenders == []


def test_the_engine_has_no_module_outside_its_rooms_but_the_roots() -> None:
    loose = {p.stem for p in (ROOT / "core").glob("*.py")} - {"__init__"}
    assert loose == ROOTS
