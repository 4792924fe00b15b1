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
