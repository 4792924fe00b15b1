"""Schema migrations: an empty database and one the first release made both come to the
newest revision, with the models' schema and their rows kept."""

from __future__ import annotations

import sqlite3
import subprocess
import sys
from pathlib import Path

from sqlalchemy import create_engine, inspect
from sqlmodel import SQLModel

from jobs.db import make_engine
from jobs.migrate import current, head
from tests.helpers import ROOT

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
    inspector = inspect(create_engine(url))
    return {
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


def test_an_empty_database_is_made_at_the_newest_revision_with_the_models_schema(
    tmp_path: Path,
) -> None:
    """Upgraded from nothing, the database's tables, columns and indexes are the models'
    (a model changed without a migration fails here)."""
    engine = make_engine(tmp_path / "new")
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
