"""The ``armsynth`` command line: one module per command group (design, evaluate,
catalog, serve, worker, submit), with the terminal formatting and exit codes beside them."""

from __future__ import annotations

import argparse
import logging
import os
import sys
from collections.abc import Sequence

from core.errors import ArmsynthError
from service.cli.catalog import add_catalog_command
from service.cli.common import EXIT_OK, report_error
from service.cli.db import add_db_command
from service.cli.design import add_design_command
from service.cli.evaluate import add_evaluate_command
from service.cli.keys import add_keys_command
from service.cli.purge import add_purge_command
from service.cli.serve import add_serve_command
from service.cli.submit import add_submit_command
from service.cli.worker import add_worker_command
from worker.logs import setup_logging


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="armsynth", description="Design task-specific robot arms from modular parts."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    for add in (
        add_design_command,
        add_evaluate_command,
        add_catalog_command,
        add_serve_command,
        add_worker_command,
        add_submit_command,
        add_db_command,
        add_keys_command,
        add_purge_command,
    ):
        add(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; return its exit code (0 ok, 1 task not met, 2 bad input)."""
    setup_logging(logging.WARNING)
    parser = build_parser()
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
