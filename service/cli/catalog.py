"""``armsynth catalog show``: the shipped catalogs, or one catalog's parts."""

from __future__ import annotations

import argparse

from core.model.catalog import get_catalog, shipped_catalogs
from service.cli.common import EXIT_OK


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


def add_catalog_command(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    cat = commands.add_parser("catalog", help="catalogs of parts")
    cat_commands = cat.add_subparsers(dest="catalog_command", required=True)
    show = cat_commands.add_parser("show", help="list catalogs, or one catalog's parts")
    show.add_argument("name", nargs="?", help="catalog name or directory")
    show.set_defaults(func=cmd_catalog_show)
