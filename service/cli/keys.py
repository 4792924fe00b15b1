"""``armsynth keys create --tenant NAME [--admin]``: an API key, printed once."""

from __future__ import annotations

import argparse

from jobs.db import make_engine
from jobs.keys import KeyStore
from service.cli.common import EXIT_OK, BadInput, add_database_options, database_url_of


def cmd_keys_create(args: argparse.Namespace) -> int:
    """Make a key for a tenant; the database keeps only its hash, so print it now."""
    tenant = args.tenant.strip()
    if not tenant or len(tenant) > 100:
        raise BadInput("--tenant: a name of 1 to 100 characters")
    key = KeyStore(make_engine(database_url_of(args))).create(tenant, admin=args.admin)
    print(key)
    return EXIT_OK


def add_keys_command(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    keys = commands.add_parser("keys", help="API keys and tenants")
    actions = keys.add_subparsers(dest="action", required=True)
    create = actions.add_parser("create", help="make a key for a tenant (printed once)")
    create.add_argument("--tenant", required=True)
    create.add_argument("--admin", action="store_true", help="sees every tenant's jobs")
    add_database_options(create)
    create.set_defaults(func=cmd_keys_create)
