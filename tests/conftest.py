from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from core.catalog import Catalog, get_catalog
from tests.test_e2e import Service


@pytest.fixture(scope="session")
def hebi() -> Catalog:
    return get_catalog("hebi-x")


@pytest.fixture(scope="session")
def tiny() -> Catalog:
    return get_catalog("tiny")


@pytest.fixture
def service(tmp_path: Path) -> Iterator[Service]:
    """A real server on a loopback port (workers started by the test)."""
    s = Service(tmp_path / "data")
    try:
        yield s
    finally:
        s.stop()
