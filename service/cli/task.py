"""``armsynth task import-timor``: a task of Timor's format as an armsynth task."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from core.interop.timor_tasks import convert_task
from service.cli.common import EXIT_OK


def cmd_task_import_timor(args: argparse.Namespace) -> int:
    """Convert a Timor task file; the armsynth task to --out (else standard output), the
    conversion's notes to standard error."""
    converted = convert_task(args.task, args.end_effector, args.objective)
    text = json.dumps(converted.task, indent=1) + "\n"
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    for note in converted.notes:
        print(f"note: {note}", file=sys.stderr)
    return EXIT_OK


def add_task_command(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    task = commands.add_parser("task", help="tasks of other formats")
    task_commands = task.add_subparsers(dest="task_command", required=True)
    timor = task_commands.add_parser("import-timor", help="convert a Timor task (JSON)")
    timor.add_argument("task", help="the Timor task file (its assets beside it)")
    timor.add_argument(
        "--end-effector",
        required=True,
        help="the catalog's end effector that does the task (a Timor task names none)",
    )
    timor.add_argument(
        "--objective", default="count", choices=["count", "price", "mass"], help="what to minimise"
    )
    timor.add_argument("--out", help="write the task here (default: standard output)")
    timor.set_defaults(func=cmd_task_import_timor)
