"""Shared pieces of the command line: reading JSON inputs, exit codes, error output."""

from __future__ import annotations

import argparse
import json
import os
import sys
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any, NamedTuple

from core.defaults import DEFAULT_URL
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


class ServerAnswer(NamedTuple):
    """What a server answered: status, headers, body."""

    status: int
    headers: dict[str, str]
    body: bytes

    def problem(self) -> str:
        """The answer's problem in one line (title: detail, and each field's)."""
        try:
            found = json.loads(self.body or b"{}")
        except json.JSONDecodeError:
            found = {}
        if not isinstance(found, dict):
            found = {}
        line = f"{found.get('title', self.status)}: {found.get('detail', '')}"
        fields = [f"\n  {e['field']}: {e['problem']}" for e in found.get("errors") or ()]
        return line + "".join(fields)


class Unreachable(ArmsynthError):
    """The server does not answer."""


def add_server_options(parser: argparse.ArgumentParser) -> None:
    """--url and --key, for the commands that talk to a running service."""
    parser.add_argument("--url", default=DEFAULT_URL, help=f"the service (default {DEFAULT_URL})")
    parser.add_argument(
        "--key", default=None, help="an API key (default $ARMSYNTH_API_KEY; none on an open server)"
    )


def http_request(
    args: argparse.Namespace,
    path: str,
    method: str = "GET",
    body: bytes | None = None,
    headers: dict[str, str] | None = None,
) -> ServerAnswer:
    """A request to the service of ``args`` (--url, with --key or $ARMSYNTH_API_KEY);
    `Unreachable` when it does not answer."""
    base = args.url.rstrip("/")
    key = args.key or os.environ.get("ARMSYNTH_API_KEY")
    sent = {"Authorization": f"Bearer {key}"} if key else {}
    req = urllib.request.Request(
        base + path, data=body, method=method, headers={**sent, **(headers or {})}
    )
    try:
        with urllib.request.urlopen(req, timeout=60) as resp:
            return ServerAnswer(resp.status, dict(resp.headers), resp.read())
    except urllib.error.HTTPError as err:
        return ServerAnswer(err.code, dict(err.headers), err.read())
    except urllib.error.URLError as exc:
        raise Unreachable(f"cannot reach {base}: {exc.reason}") from None


def report_error(exc: ArmsynthError) -> int:
    """Print an input error to standard error; return the bad-input exit code."""
    if isinstance(exc, InvalidInput):
        print(f"error: invalid {exc.what}:", file=sys.stderr)
        for p in exc.problems:
            print(f"  {p}", file=sys.stderr)
    else:
        print(f"error: {exc}", file=sys.stderr)
    return EXIT_BAD_INPUT
