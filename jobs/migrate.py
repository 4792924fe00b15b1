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
