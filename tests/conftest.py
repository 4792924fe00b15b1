from __future__ import annotations

import pytest

from core.catalog import Catalog, get_catalog


@pytest.fixture(scope="session")
def hebi() -> Catalog:
    return get_catalog("hebi-x")


@pytest.fixture(scope="session")
def tiny() -> Catalog:
    return get_catalog("tiny")
