"""The ``armsynth`` command: engine commands, plus serve, worker and submit."""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence

from core.cli.common import report_error
from core.cli.engine import add_engine_commands
from core.errors import ArmsynthError
from service.serve import add_service_commands
from worker.logs import setup_logging


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="armsynth", description="Design task-specific robot arms from modular parts."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    add_engine_commands(commands)
    add_service_commands(commands)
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
    return code


if __name__ == "__main__":
    sys.exit(main())
