"""``armsynth evaluate`` and ``armsynth catalog show``."""

from __future__ import annotations

import argparse
import json

from core.catalog import get_catalog, shipped_catalogs
from core.cli.common import EXIT_FAILED, EXIT_OK, read_json
from core.cli.design import add_design_command
from core.cli.report import evaluation_text
from core.design import Design
from core.evaluator import evaluate
from core.prepared import prepare
from core.task import parse_task


def cmd_evaluate(args: argparse.Namespace) -> int:
    """Evaluate a design made by hand; exit 0 when it does the task, 1 when not."""
    catalog = get_catalog(args.catalog)
    design_json = read_json(args.design, "design")
    task = parse_task(read_json(args.task, "task"))
    design = Design.from_json(design_json, catalog)
    evaluation = evaluate(design, prepare(task, catalog))
    if args.json:
        print(json.dumps(evaluation.to_json(), indent=1))
    else:
        print(evaluation_text(evaluation, task.name))
    return EXIT_OK if evaluation.ok else EXIT_FAILED


def cmd_catalog_show(args: argparse.Namespace) -> int:
    """List the shipped catalogs, or the parts of one."""
    if args.name is None:
        for name in shipped_catalogs():
            c = get_catalog(name)
            print(f"{name:10s} {len(c.parts):3d} parts  {c.description}")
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
        elif p.label != p.id:
            notes = p.label
        print(f"{p.id:24s} {p.kind:13s} {p.inertial.mass_kg:8.3f} {p.price:9.2f}  {notes}")
    return EXIT_OK


def add_engine_commands(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the engine's subcommands to the ``armsynth`` parser."""
    ev = commands.add_parser("evaluate", help="evaluate a design on a task")
    ev.add_argument("design", help="design JSON file (- for standard input)")
    ev.add_argument("task", help="task JSON file")
    ev.add_argument("--catalog", default="hebi-x", help="catalog name or directory")
    ev.add_argument("--json", action="store_true", help="print the evaluation as JSON")
    ev.set_defaults(func=cmd_evaluate)
    cat = commands.add_parser("catalog", help="catalogs of parts")
    cat_commands = cat.add_subparsers(dest="catalog_command", required=True)
    show = cat_commands.add_parser("show", help="list catalogs, or one catalog's parts")
    show.add_argument("name", nargs="?", help="catalog name or directory")
    show.set_defaults(func=cmd_catalog_show)
    add_design_command(commands)
