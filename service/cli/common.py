"""Shared pieces of the command line: reading JSON inputs, exit codes, error output."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

from core.errors import ArmsynthError, InvalidInput

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2


class BadInput(ArmsynthError):
    """A command-line input cannot be read (missing file, not JSON)."""


def read_json(path: str, what: str) -> Any:
    """The decoded JSON of ``path`` (``-`` for standard input)."""
    try:
        text = sys.stdin.read() if path == "-" else Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise BadInput(f"cannot read {what} file {path}: {exc.strerror}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise BadInput(f"{what} file {path} is not JSON: {exc}") from None


def data_dir_of(args: argparse.Namespace) -> str:
    """The data directory: --data-dir, else $ARMSYNTH_DATA_DIR, else ./data."""
    return str(Path(args.data_dir or os.environ.get("ARMSYNTH_DATA_DIR", "data")).resolve())


def database_url_of(args: argparse.Namespace) -> str:
    """The database: --database-url, else $ARMSYNTH_DATABASE_URL, else SQLite in the
    data directory (`data_dir_of`)."""
    from service.settings import load_settings

    given = getattr(args, "database_url", None)
    extra = {} if given is None else {"database_url": given}
    return load_settings(data_dir=data_dir_of(args), **extra).database()


def add_database_options(parser: argparse.ArgumentParser) -> None:
    """--data-dir and --database-url, for the commands that open the database."""
    parser.add_argument(
        "--data-dir", help="the SQLite database's directory (default $ARMSYNTH_DATA_DIR or ./data)"
    )
    parser.add_argument(
        "--database-url",
        help="sqlite:///PATH or postgresql+psycopg://USER@HOST:PORT/NAME "
        "(default $ARMSYNTH_DATABASE_URL, else SQLite in the data directory)",
    )


def report_error(exc: ArmsynthError) -> int:
    """Print an input error to standard error; return the bad-input exit code."""
    if isinstance(exc, InvalidInput):
        print(f"error: invalid {exc.what}:", file=sys.stderr)
        for p in exc.problems:
            print(f"  {p}", file=sys.stderr)
    else:
        print(f"error: {exc}", file=sys.stderr)
    return EXIT_BAD_INPUT
