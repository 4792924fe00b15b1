"""``armsynth db upgrade``: the database's schema to the newest revision (Alembic)."""

from __future__ import annotations

import argparse

from jobs.db import make_engine
from jobs.migrate import current, head
from service.cli.common import EXIT_OK, add_database_options, database_url_of


def cmd_db_upgrade(args: argparse.Namespace) -> int:
    """Upgrade the database (created when missing); serve does it too."""
    engine = make_engine(database_url_of(args))  # runs the migrations
    print(f"database at revision {current(engine)} (newest {head()})")
    return EXIT_OK


def add_db_command(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    db = commands.add_parser("db", help="database maintenance")
    actions = db.add_subparsers(dest="action", required=True)
    upgrade = actions.add_parser("upgrade", help="bring the schema to the newest revision")
    add_database_options(upgrade)
    upgrade.set_defaults(func=cmd_db_upgrade)
