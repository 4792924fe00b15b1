"""Schema migrations on SQLite and PostgreSQL: an empty database and one an earlier
release made both come to the newest revision, with the models' schema and their rows
kept."""

from __future__ import annotations

import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest
from alembic import command
from sqlalchemy import create_engine, inspect, text
from sqlmodel import SQLModel

from bench.postgres import TempPostgres
from jobs.db import make_engine, sqlite_url
from jobs.migrate import alembic_config, current, head
from jobs.packages import read_package
from jobs.queue import NewJob, Queue
from tests.helpers import ROOT

pytestmark = pytest.mark.slow  # each runs the command line, a server or an oracle

PREVIOUS_RELEASE = "0002"  # armsynth 0.2: tenants and keys, packages as files

# the schema as the first release's create_all made it (armsynth 0.1.0, SQLite)
FIRST_RELEASE_DDL = """
CREATE TABLE job_events (id INTEGER NOT NULL, job_id VARCHAR NOT NULL,
    action VARCHAR NOT NULL, worker VARCHAR, at FLOAT NOT NULL, PRIMARY KEY (id));
CREATE INDEX ix_job_events_job_id ON job_events (job_id);
CREATE TABLE jobs (id VARCHAR NOT NULL, status VARCHAR NOT NULL, catalog VARCHAR NOT NULL,
    task_json VARCHAR NOT NULL, options_json VARCHAR NOT NULL, task_name VARCHAR NOT NULL,
    idempotency_key VARCHAR, request_hash VARCHAR, created_at FLOAT NOT NULL,
    updated_at FLOAT NOT NULL, started_at FLOAT, finished_at FLOAT,
    attempts INTEGER NOT NULL, max_attempts INTEGER NOT NULL, lease_owner VARCHAR,
    lease_expires_at FLOAT, cancel_requested BOOLEAN NOT NULL, progress_json VARCHAR,
    result_json VARCHAR, design_json VARCHAR, error VARCHAR, package_path VARCHAR,
    version INTEGER NOT NULL, PRIMARY KEY (id), UNIQUE (idempotency_key));
CREATE INDEX ix_jobs_status_created ON jobs (status, created_at);
CREATE INDEX ix_jobs_created ON jobs (created_at, id);
INSERT INTO jobs VALUES ('j1', 'succeeded', 'hebi-x', '{}', '{}', 'old job', NULL, NULL,
    1.0, 2.0, 1.5, 2.0, 1, 3, NULL, NULL, 0, NULL, '{"cost": 6}', NULL, NULL, NULL, 4);
INSERT INTO job_events (job_id, action, worker, at) VALUES ('j1', 'succeeded', 'w', 2.0);
"""


def _schema(url: str) -> dict[str, tuple[list[tuple[str, str, bool]], list[str]]]:
    engine = create_engine(url)
    inspector = inspect(engine)
    schema = {
        table: (
            sorted(
                (c["name"], str(c["type"]), bool(c["nullable"]))
                for c in inspector.get_columns(table)
            ),
            sorted(i["name"] for i in inspector.get_indexes(table)),
        )
        for table in inspector.get_table_names()
        if table != "alembic_version"
    }
    engine.dispose()
    return schema


def test_an_empty_database_is_made_at_the_newest_revision_with_the_models_schema(
    tmp_path: Path,
) -> None:
    """Upgraded from nothing, the database's tables, columns and indexes are the models'
    (a model changed without a migration fails here)."""
    engine = make_engine(sqlite_url(tmp_path / "new"))
    assert current(engine) == head()
    models = tmp_path / "models.db"
    SQLModel.metadata.create_all(create_engine(f"sqlite:///{models}"))
    assert _schema(f"sqlite:///{tmp_path / 'new' / 'armsynth.db'}") == _schema(
        f"sqlite:///{models}"
    )


def test_a_database_of_the_first_release_is_upgraded_with_its_rows(tmp_path: Path) -> None:
    """The first release's database (no migration table): stamped and upgraded, its job
    and event kept."""
    data = tmp_path / "data"
    data.mkdir()
    with sqlite3.connect(data / "armsynth.db") as db:
        db.executescript(FIRST_RELEASE_DDL)
    r = subprocess.run(
        [sys.executable, "-m", "service.cli", "db", "upgrade", "--data-dir", str(data)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert (r.returncode, r.stdout.strip()) == (
        0,
        f"database at revision {head()} (newest {head()})",
    )
    with sqlite3.connect(data / "armsynth.db") as db:
        assert db.execute("SELECT task_name, result_json FROM jobs").fetchall() == [
            ("old job", '{"cost": 6}')
        ]
        assert db.execute("SELECT count(*) FROM job_events").fetchone() == (1,)


def test_an_empty_postgresql_database_is_made_with_the_models_schema(
    postgres: TempPostgres,
) -> None:
    """On PostgreSQL too, the upgraded schema is the models' (types, nullability,
    indexes)."""
    engine = make_engine(postgres.create_database("migrate_empty"))
    assert current(engine) == head()
    engine.dispose()
    models = create_engine(postgres.create_database("migrate_models"))
    SQLModel.metadata.create_all(models)
    models.dispose()
    assert _schema(postgres.url("migrate_empty")) == _schema(postgres.url("migrate_models"))


def test_a_postgresql_database_of_the_previous_release_is_upgraded_with_its_rows(
    postgres: TempPostgres,
) -> None:
    """A database the previous release made (revision 0002) with a finished job and a
    key: `armsynth db upgrade --database-url` brings it to the newest revision, its rows
    kept, the old job without a stored package."""
    url = postgres.create_database("migrate_previous")
    engine = create_engine(url)
    with engine.begin() as connection:
        config = alembic_config(connection)
        command.upgrade(config, PREVIOUS_RELEASE)
        connection.execute(
            text(
                "INSERT INTO jobs (id, tenant, status, catalog, task_json, options_json, "
                "task_name, created_at, updated_at, attempts, max_attempts, "
                "cancel_requested, result_json, package_path, version) VALUES ('j1', 'acme', "
                "'succeeded', 'hebi-x', '{}', '{}', 'old job', 1, 2, 1, 3, false, "
                "'{\"cost\": 6}', '/data/packages/j1-1.zip', 4)"
            )
        )
    r = subprocess.run(
        [sys.executable, "-m", "service.cli", "db", "upgrade", "--database-url", url],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert (r.returncode, r.stdout.strip()) == (
        0,
        f"database at revision {head()} (newest {head()})",
    )
    with engine.connect() as connection:
        rows = connection.execute(
            text("SELECT tenant, task_name, package_path, package_bytes FROM jobs")
        ).all()
    engine.dispose()
    assert [tuple(r) for r in rows] == [("acme", "old job", "/data/packages/j1-1.zip", None)]


def test_a_sqlite_database_copied_to_postgresql_keeps_its_rows_and_packages(
    tmp_path: Path, postgres: TempPostgres
) -> None:
    """`armsynth db copy --to`: the key still works, the jobs and events are there, the
    stored package and an earlier release's package file both read back from the
    target, new events follow the copied ones; a second copy is refused (exit 2)."""
    source_url = sqlite_url(tmp_path / "data")
    source = Queue(make_engine(source_url))
    key = source.keys.create("acme")
    done, legacy = (
        source.enqueue(NewJob("tiny", "{}", "{}", name, None, "h", tenant="acme"))[0].id
        for name in ("done", "legacy")
    )
    package = tmp_path / "package.zip"
    package.write_bytes(b"PK" + bytes(range(256)) * 5000)
    old_file = tmp_path / "old.zip"
    old_file.write_bytes(b"PK old")
    assert source.claim("w") is not None and source.claim("w") is not None
    assert source.finish(done, "w", "succeeded", package=package)
    assert source.finish(legacy, "w", "succeeded")
    with source.engine.begin() as conn:  # as the release before kept packages
        conn.execute(text("UPDATE jobs SET package_path = :p WHERE id = :id"),
                     {"p": str(old_file), "id": legacy})  # fmt: skip
    source.engine.dispose()
    target_url = postgres.create_database("copy_target")

    def copy() -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, "-m", "service.cli", "db", "copy", "--database-url", source_url,
             "--to", target_url],
            cwd=ROOT, capture_output=True, text=True, timeout=60,
        )  # fmt: skip

    first, second = copy(), copy()
    assert (first.returncode, first.stdout.strip()) == (
        0,
        "copied 1 api_keys, 2 jobs, 4 job_events, 2 package_chunks, 0 catalog_versions, "
        "1 package_files",
    )
    assert (second.returncode, "copy refused" in second.stderr) == (2, True)
    target = Queue(make_engine(target_url))
    assert target.keys.principal(key) == ("acme", False)
    assert b"".join(read_package(target.engine, done)) == package.read_bytes()
    assert b"".join(read_package(target.engine, legacy)) == b"PK old"
    fresh = target.enqueue(NewJob("tiny", "{}", "{}", "new", None, "h2"))[0].id
    assert target.claim("w2") is not None and target.finish(fresh, "w2", "failed")
    with target.engine.connect() as conn:
        events = conn.execute(text("SELECT job_id, action FROM job_events ORDER BY id")).all()
    target.engine.dispose()
    assert [tuple(e) for e in events] == [
        (done, "claim"),
        (legacy, "claim"),
        (done, "succeeded"),
        (legacy, "succeeded"),
        (fresh, "claim"),
        (fresh, "failed"),
    ]
