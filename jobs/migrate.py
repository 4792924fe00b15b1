"""Schema migrations (Alembic), run in code: `upgrade` brings a database to the newest
revision. A database the first release made (its tables, no ``alembic_version``) is
recognised and stamped at revision 0001 before upgrading."""

from __future__ import annotations

from pathlib import Path

from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import Engine, inspect, text
from sqlmodel import SQLModel

MIGRATIONS = Path(__file__).resolve().parent / "migrations"
FIRST_RELEASE = "0001"
LOCK_KEY = 0x61726D73  # the advisory lock one upgrade at a time holds (PostgreSQL)


def alembic_config(connection: object) -> Config:
    """Alembic's configuration for our migrations, run on ``connection``."""
    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS))
    config.attributes["connection"] = connection
    return config


def head() -> str:
    """The newest revision."""
    revision = ScriptDirectory.from_config(alembic_config(None)).get_current_head()
    assert revision is not None
    return revision


def current(engine: Engine) -> str | None:
    """The database's revision (None: not under migration yet)."""
    with engine.connect() as connection:
        return MigrationContext.configure(connection).get_current_revision()


def upgrade(engine: Engine) -> str:
    """Bring the database to `head` (creating it when empty); returns the revision."""
    with engine.begin() as connection:
        if engine.dialect.name == "postgresql":  # workers on many hosts start at once
            connection.execute(text("SELECT pg_advisory_xact_lock(:key)"), {"key": LOCK_KEY})
        tables = set(inspect(connection).get_table_names())
        config = alembic_config(connection)
        if "jobs" in tables and "alembic_version" not in tables:
            command.stamp(config, FIRST_RELEASE)  # made by the first release
        command.upgrade(config, "head")
    revision = current(engine)
    assert revision is not None
    return revision


# in this order
COPIED_TABLES = ("api_keys", "jobs", "job_events", "package_chunks", "catalog_versions")


class CopyRefused(Exception):
    """A database copy that would lose or mix data (a target with jobs, a source with
    running ones)."""


def copy_database(source: Engine, target: Engine, batch: int = 500) -> dict[str, int]:
    """Copy every row of ``source`` into ``target`` (both at `head`: `jobs.db.make_engine`
    makes them so), in one transaction on the target: keys, jobs, events, packages,
    tenants' catalogs; a
    package that an earlier release kept as a file goes into the database. Returns the
    rows copied per table. Refused (`CopyRefused`) when the target has jobs or keys, or
    a job of the source is running (stop its server and workers first)."""
    from sqlalchemy import func, insert, select

    from jobs.db import JobStatus  # (and the tables' models)
    from jobs.packages import store_package

    tables = [SQLModel.metadata.tables[name] for name in COPIED_TABLES]
    job_table = SQLModel.metadata.tables["jobs"]
    with source.connect() as src, target.begin() as dst:
        running = src.execute(
            select(func.count())
            .select_from(job_table)
            .where(job_table.c.status == JobStatus.RUNNING)
        ).scalar_one()
        if running:
            raise CopyRefused(f"{running} jobs of the source are running: stop its workers")
        for table in tables[:2]:
            if dst.execute(select(func.count()).select_from(table)).scalar_one():
                raise CopyRefused(f"the target's {table.name} table is not empty")
        copied = {}
        for table in tables:
            copied[table.name] = 0
            rows = src.execute(select(table)).mappings()
            while chunk := rows.fetchmany(batch):
                dst.execute(insert(table), [dict(r) for r in chunk])
                copied[table.name] += len(chunk)
        legacy = src.execute(
            select(job_table.c.id, job_table.c.package_path).where(
                job_table.c.package_bytes.is_(None), job_table.c.package_path.is_not(None)
            )
        ).all()
        for job_id, path in legacy:
            if Path(path).is_file():
                size = store_package(dst, job_id, Path(path))
                dst.execute(
                    job_table.update().where(job_table.c.id == job_id).values(package_bytes=size)
                )
                copied["package_files"] = copied.get("package_files", 0) + 1
        if target.dialect.name == "postgresql":  # the event ids go on after the copied ones
            dst.execute(
                text(
                    "SELECT setval(pg_get_serial_sequence('job_events', 'id'), "
                    "COALESCE((SELECT max(id) FROM job_events), 0) + 1, false)"
                )
            )
    return copied
