"""``armsynth keys create --tenant NAME [--admin]``: an API key, printed once;
``armsynth keys list``: the keys (ids, tenants, never the keys); ``armsynth keys revoke
ID``: delete one."""

from __future__ import annotations

import argparse
import time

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


def cmd_keys_list(args: argparse.Namespace) -> int:
    """One line a key: id, tenant, admin or not, when it was made (UTC)."""
    for info in KeyStore(make_engine(database_url_of(args))).list():
        made = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(info.created_at))
        print(f"{info.id}  {info.tenant}  {'admin' if info.admin else 'tenant'}  {made}")
    return EXIT_OK


def cmd_keys_revoke(args: argparse.Namespace) -> int:
    """Delete a key by its id (`keys list`); an unknown id is bad input."""
    info = KeyStore(make_engine(database_url_of(args))).revoke(args.id)
    if info is None:
        raise BadInput(f"ID: no key has id {args.id!r} (armsynth keys list shows them)")
    print(f"revoked {info.id} (tenant {info.tenant})")
    return EXIT_OK


def add_keys_command(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    keys = commands.add_parser("keys", help="API keys and tenants")
    actions = keys.add_subparsers(dest="action", required=True)
    create = actions.add_parser("create", help="make a key for a tenant (printed once)")
    create.add_argument("--tenant", required=True)
    create.add_argument("--admin", action="store_true", help="sees every tenant's jobs")
    add_database_options(create)
    create.set_defaults(func=cmd_keys_create)
    listed = actions.add_parser("list", help="the keys: id, tenant, admin, when made")
    add_database_options(listed)
    listed.set_defaults(func=cmd_keys_list)
    revoke = actions.add_parser("revoke", help="delete a key (its requests get 401)")
    revoke.add_argument("id", metavar="ID", help="the key's id, from keys list")
    add_database_options(revoke)
    revoke.set_defaults(func=cmd_keys_revoke)
