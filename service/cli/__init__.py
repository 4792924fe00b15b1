"""The ``armsynth`` command line: one module per command group (design, evaluate,
catalog, serve, worker, submit), with the terminal formatting and exit codes beside them."""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Sequence

from core.errors import ArmsynthError
from service.cli.common import EXIT_OK, report_error
from worker.logs import setup_logging

# each command's module and the function that adds its parser: only the module of the
# command given is imported (`armsynth keys` does not load the engine; `--help` loads all)
COMMANDS = {
    "design": "service.cli.design:add_design_command",
    "evaluate": "service.cli.evaluate:add_evaluate_command",
    "catalog": "service.cli.catalog:add_catalog_command",
    "task": "service.cli.task:add_task_command",
    "serve": "service.cli.serve:add_serve_command",
    "worker": "service.cli.worker:add_worker_command",
    "submit": "service.cli.submit:add_submit_command",
    "db": "service.cli.db:add_db_command",
    "keys": "service.cli.keys:add_keys_command",
    "purge": "service.cli.purge:add_purge_command",
}


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The parser, with the command ``argv`` names (or, when it names none, every one)."""
    parser = argparse.ArgumentParser(
        prog="armsynth", description="Design task-specific robot arms from modular parts."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    given = list(sys.argv[1:] if argv is None else argv)
    named = [given[0]] if given and given[0] in COMMANDS else list(COMMANDS)
    for name in named:
        module, function = COMMANDS[name].split(":")
        getattr(importlib.import_module(module), function)(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; return its exit code (0 ok, 1 task not met, 2 bad input)."""
    setup_logging(logging.WARNING)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    try:
        code: int = args.func(args)
    except ArmsynthError as exc:
        return report_error(exc)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (`armsynth catalog show | head`)
        # the interpreter's own flush of stdout at exit would raise again: point it away
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
    return code
