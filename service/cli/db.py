"""``armsynth db upgrade``: the database's schema to the newest revision (Alembic).
``armsynth db copy --to URL``: every row into another database (SQLite to PostgreSQL)."""

from __future__ import annotations

import argparse

from jobs.db import UnknownDatabase, make_engine, normalise_url
from jobs.migrate import CopyRefused, copy_database, current, head
from service.cli.common import EXIT_OK, BadInput, add_database_options, database_url_of


def cmd_db_upgrade(args: argparse.Namespace) -> int:
    """Upgrade the database (created when missing); serve does it too."""
    engine = make_engine(database_url_of(args))  # runs the migrations
    print(f"database at revision {current(engine)} (newest {head()})")
    return EXIT_OK


def cmd_db_copy(args: argparse.Namespace) -> int:
    """Copy the database (--database-url or the data directory's SQLite) into --to."""
    try:
        target_url = normalise_url(args.to)
    except UnknownDatabase as exc:
        raise BadInput(f"--to: {exc}") from None
    source, target = make_engine(database_url_of(args)), make_engine(target_url)
    try:
        copied = copy_database(source, target)
    except CopyRefused as exc:
        raise BadInput(f"copy refused: {exc}") from None
    finally:
        source.dispose()
        target.dispose()
    print("copied " + ", ".join(f"{n} {table}" for table, n in copied.items()))
    return EXIT_OK


def add_db_command(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    db = commands.add_parser("db", help="database maintenance")
    actions = db.add_subparsers(dest="action", required=True)
    upgrade = actions.add_parser("upgrade", help="bring the schema to the newest revision")
    add_database_options(upgrade)
    upgrade.set_defaults(func=cmd_db_upgrade)
    copy = actions.add_parser(
        "copy", help="copy every job, event, key and package into another (empty) database"
    )
    add_database_options(copy)
    copy.add_argument("--to", required=True, help="the target database's URL")
    copy.set_defaults(func=cmd_db_copy)
