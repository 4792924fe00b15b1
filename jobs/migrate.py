"""Schema migrations (Alembic), run in code: `upgrade` brings a database to the newest
revision. A database the first release made (its tables, no ``alembic_version``) is
recognised and stamped at revision 0001 before upgrading."""

from __future__ import annotations

from pathlib import Path

from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import Engine, inspect

MIGRATIONS = Path(__file__).resolve().parent / "migrations"
FIRST_RELEASE = "0001"


def _config(connection: object) -> Config:
    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS))
    config.attributes["connection"] = connection
    return config


def head() -> str:
    """The newest revision."""
    revision = ScriptDirectory.from_config(_config(None)).get_current_head()
    assert revision is not None
    return revision


def current(engine: Engine) -> str | None:
    """The database's revision (None: not under migration yet)."""
    with engine.connect() as connection:
        return MigrationContext.configure(connection).get_current_revision()


def upgrade(engine: Engine) -> str:
    """Bring the database to `head` (creating it when empty); returns the revision."""
    with engine.begin() as connection:
        tables = set(inspect(connection).get_table_names())
        config = _config(connection)
        if "jobs" in tables and "alembic_version" not in tables:
            command.stamp(config, FIRST_RELEASE)  # made by the first release
        command.upgrade(config, "head")
    revision = current(engine)
    assert revision is not None
    return revision
