"""``armsynth evaluate``: can this hand-made design do this task, and if not, why."""

from __future__ import annotations

import argparse
import json

from core.defaults import DEFAULT_CATALOG
from core.evaluation.solve import evaluate
from core.kinematics.prepared import prepare
from core.model.catalog import get_catalog
from core.model.design import Design
from core.model.serial import to_json
from core.model.task import parse_task
from service.cli.common import EXIT_FAILED, EXIT_OK, read_json
from service.cli.report import evaluation_text


def cmd_evaluate(args: argparse.Namespace) -> int:
    """Evaluate a design made by hand; exit 0 when it does the task, 1 when not."""
    catalog = get_catalog(args.catalog)
    design_json = read_json(args.design, "design")
    task = parse_task(read_json(args.task, "task"))
    design = Design.from_json(design_json, catalog)
    evaluation = evaluate(design, prepare(task, catalog))
    if args.json:
        print(json.dumps(to_json(evaluation), indent=1))
    else:
        print(evaluation_text(evaluation, task.name))
    return EXIT_OK if evaluation.ok else EXIT_FAILED


def add_evaluate_command(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    ev = commands.add_parser("evaluate", help="evaluate a design on a task")
    ev.add_argument("design", help="design JSON file (- for standard input)")
    ev.add_argument("task", help="task JSON file")
    ev.add_argument("--catalog", default=DEFAULT_CATALOG, help="catalog name or directory")
    ev.add_argument("--json", action="store_true", help="print the evaluation as JSON")
    ev.set_defaults(func=cmd_evaluate)
