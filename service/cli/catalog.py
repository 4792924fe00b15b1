"""``armsynth catalog``: ``show`` the shipped catalogs or one catalog's parts (here);
``push`` a catalog directory to a service, ``pull`` one from it, ``list`` and ``delete``
a service's (its API: /v1/catalogs)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from core.interop.timor_modules import convert_modules
from core.model.catalog import get_catalog, shipped_catalogs
from core.model.catalog_archive import ArchiveLimits, extract_archive, pack_catalog
from service.cli.common import (
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    EXIT_OK,
    BadInput,
    add_server_options,
    http_request,
)


def cmd_catalog_show(args: argparse.Namespace) -> int:
    """List the shipped catalogs, or the parts of one."""
    if args.name is None:
        for name in shipped_catalogs():
            c = get_catalog(name)
            print(f"{name:11s} {len(c.parts):3d} parts  {c.description}")
        return EXIT_OK
    catalog = get_catalog(args.name)
    print(f"{catalog.name}: {catalog.description}")
    print(f"{'id':24s} {'kind':13s} {'mass kg':>8s} {'price':>9s}  notes")
    for p in catalog:
        notes = ""
        if p.actuator is not None:
            a = p.actuator
            notes = (
                f"peak {a.peak_torque_nm:g} N·m, continuous {a.continuous_torque_nm:g} N·m, "
                f"{a.max_speed_rad_s:g} rad/s"
            )
        elif p.tool_pose is not None:
            x, y, z = p.tool_pose.xyz_m
            notes = f"tcp (tool point) at ({x:.3f}, {y:.3f}, {z:.3f}) m"
        elif p.cut is not None:
            shortest, longest = p.cut.extension_range_m
            notes = (
                f"cut to length, {shortest:g} to {longest:g} m (as {p.id}@<mm>mm): "
                f"+{p.cut.price_per_m:g} and +{p.cut.mass_per_m:g} kg per m"
            )
        elif p.label != p.id:
            notes = p.label
        print(f"{p.id:24s} {p.kind:13s} {p.inertial.mass_kg:8.3f} {p.price:9.2f}  {notes}")
    return EXIT_OK


def cmd_catalog_push(args: argparse.Namespace) -> int:
    """Pack a catalog directory (checked here first) and push it to the service."""
    data = pack_catalog(args.directory)
    headers = {"Content-Type": "application/zip"}
    answer = http_request(args, "/v1/catalogs", "POST", data, headers)
    if answer.status not in (200, 201):
        print(f"error: {answer.problem()}", file=sys.stderr)
        return EXIT_BAD_INPUT if answer.status == 422 else EXIT_FAILED
    c = json.loads(answer.body)
    state = "new version" if answer.status == 201 else "unchanged: the version stored before"
    print(f"{c['name']}@{c['version']}  {c['part_count']} parts, {c['size_bytes']} bytes ({state})")
    return EXIT_OK


def cmd_catalog_pull(args: argparse.Namespace) -> int:
    """Download a catalog from the service and unpack it into --out/NAME."""
    query = f"?version={args.version}" if args.version else ""
    answer = http_request(args, f"/v1/catalogs/{args.name}/archive{query}")
    if answer.status != 200:
        print(f"error: {answer.problem()}", file=sys.stderr)
        return EXIT_FAILED
    target = Path(args.out) / args.name
    if target.exists() and any(target.iterdir()):
        raise BadInput(f"{target} is there already and not empty: pull into another --out")
    target.mkdir(parents=True, exist_ok=True)
    extract_archive(answer.body, target, ArchiveLimits(max_zip_bytes=len(answer.body)))
    print(f"{target}  ({get_catalog(str(target)).version})")
    return EXIT_OK


def cmd_catalog_list(args: argparse.Namespace) -> int:
    """The service's catalogs: the shipped ones and yours."""
    answer = http_request(args, "/v1/catalogs")
    if answer.status != 200:
        print(f"error: {answer.problem()}", file=sys.stderr)
        return EXIT_FAILED
    for c in json.loads(answer.body):
        versions = f", {c['versions']} versions" if c["versions"] > 1 else ""
        print(
            f"{c['name']:16s} {c['version']}  {c['source']:7s} {c['part_count']:4d} parts"
            f"{versions}  {c['description']}"
        )
    return EXIT_OK


def cmd_catalog_delete(args: argparse.Namespace) -> int:
    """Delete a version of your catalog on the service (without --version: all)."""
    query = f"?version={args.version}" if args.version else ""
    answer = http_request(args, f"/v1/catalogs/{args.name}{query}", "DELETE")
    if answer.status != 204:
        print(f"error: {answer.problem()}", file=sys.stderr)
        return EXIT_FAILED
    print(f"deleted {args.name}" + (f"@{args.version}" if args.version else " (every version)"))
    return EXIT_OK


def cmd_catalog_import_timor(args: argparse.Namespace) -> int:
    """Convert a Timor module database (modules.json) into a catalog directory."""
    converted = convert_modules(args.modules, args.out, args.name, args.skip_unsupported)
    catalog = get_catalog(str(converted.directory))
    print(f"{converted.directory}  {catalog.name}: {len(converted.parts_of)} modules, "
          f"{len(catalog.parts)} parts ({catalog.version})")  # fmt: skip
    for problem in converted.skipped:
        print(f"  skipped {problem}")
    return EXIT_OK


def add_catalog_command(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    cat = commands.add_parser("catalog", help="catalogs of parts")
    cat_commands = cat.add_subparsers(dest="catalog_command", required=True)
    show = cat_commands.add_parser("show", help="list catalogs, or one catalog's parts")
    show.add_argument("name", nargs="?", help="catalog name or directory")
    show.set_defaults(func=cmd_catalog_show)
    push = cat_commands.add_parser("push", help="push a catalog directory to a service")
    push.add_argument("directory")
    add_server_options(push)
    push.set_defaults(func=cmd_catalog_push)
    pull = cat_commands.add_parser("pull", help="download a service's catalog into --out/NAME")
    pull.add_argument("name")
    pull.add_argument("--version", help="the version (default: the newest)")
    pull.add_argument("--out", default=".", help="where the catalog's directory goes")
    add_server_options(pull)
    pull.set_defaults(func=cmd_catalog_pull)
    listed = cat_commands.add_parser("list", help="a service's catalogs: shipped, and yours")
    add_server_options(listed)
    listed.set_defaults(func=cmd_catalog_list)
    delete = cat_commands.add_parser("delete", help="delete your catalog on a service")
    delete.add_argument("name")
    delete.add_argument("--version", help="the version (default: every version)")
    add_server_options(delete)
    delete.set_defaults(func=cmd_catalog_delete)
    timor = cat_commands.add_parser(
        "import-timor", help="convert a Timor module database into a catalog directory"
    )
    timor.add_argument("modules", help="the module database (modules.json; meshes beside it)")
    timor.add_argument("out", help="the catalog directory to write (new)")
    timor.add_argument("--name", help="the catalog's name (default: the database's folder)")
    timor.add_argument(
        "--skip-unsupported",
        action="store_true",
        help="leave out the modules armsynth cannot express (listed), not refuse the database",
    )
    timor.set_defaults(func=cmd_catalog_import_timor)
