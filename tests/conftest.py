from __future__ import annotations

import itertools
from collections.abc import Iterator
from pathlib import Path

import pytest

from bench.postgres import TempPostgres
from core.export.package import package_name, write_package
from core.model.catalog import Catalog, get_catalog
from core.model.serial import to_json
from core.search import SearchOptions, search
from jobs.db import make_engine, sqlite_url
from tests.helpers import PACKAGE_EXAMPLES, example_task
from tests.test_e2e import Service
from worker.main import warm_up

TEMPLATE = "armsynth_template"
_databases = itertools.count()


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Under pytest-xdist, the tests that read the package examples run on one worker, so
    their searches (the session fixture ``packages``) run once."""
    for item in items:
        if "packages" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("packages"))


@pytest.fixture(scope="session")
def hebi() -> Catalog:
    return get_catalog("hebi-x")


@pytest.fixture(scope="session")
def tiny() -> Catalog:
    return get_catalog("tiny")


@pytest.fixture(scope="session")
def packages(tmp_path_factory: pytest.TempPathFactory, hebi: Catalog) -> dict[str, Path]:
    """Every package example's package, for the best design an 8 s search finds (made
    once: the package tests and the ROS 2 tests read them). The engine is warmed up
    first, as a worker does, so that a cold numba cache is not compiled in the first
    search's time."""
    warm_up()
    out = {}
    for example in PACKAGE_EXAMPLES:
        task = example_task(example)
        result = search(task, hebi, SearchOptions(time_limit_s=8))
        assert result.design is not None and result.evaluation is not None, example
        out[example] = write_package(
            tmp_path_factory.mktemp(example) / package_name(task),
            result.design,
            hebi,
            task,
            result.evaluation,
            to_json(result.summary()),
        )
    return out


@pytest.fixture(scope="session")
def package(packages: dict[str, Path]) -> Path:
    """The weld seam's package."""
    return packages["weld-seam"]


@pytest.fixture
def service(tmp_path: Path) -> Iterator[Service]:
    """A real server on a loopback port (workers started by the test)."""
    s = Service(tmp_path / "data")
    try:
        yield s
    finally:
        s.stop()


@pytest.fixture(scope="session")
def postgres() -> Iterator[TempPostgres]:
    """The machine's PostgreSQL, run in a temporary directory for the session, with a
    template database at the newest revision."""
    with TempPostgres() as pg:
        make_engine(pg.create_database(TEMPLATE)).dispose()
        yield pg


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    """A new database at the newest revision, on each backend in turn."""
    if request.param == "sqlite":
        return sqlite_url(tmp_path / "data")
    pg: TempPostgres = request.getfixturevalue("postgres")
    return pg.create_database(f"test_{next(_databases)}", template=TEMPLATE)
