"""``armsynth purge``: delete finished jobs, their events and packages past retention."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from jobs.db import make_engine
from jobs.queue import Queue
from jobs.retention import purge_finished
from service.cli.common import EXIT_OK, BadInput, add_database_options, data_dir_of, database_url_of


def purge(queue: Queue, retention_days: float) -> int:
    """Delete what ended more than ``retention_days`` ago; how many jobs went."""
    purged = purge_finished(queue.engine, time.time() - retention_days * 86_400)
    for path in purged.legacy_files:
        Path(path).unlink(missing_ok=True)
    return purged.jobs


def cmd_purge(args: argparse.Namespace) -> int:
    from service.settings import load_settings

    days = args.older_than_days
    if days is None:
        days = load_settings(data_dir=data_dir_of(args)).retention_days
    if not days > 0:
        raise BadInput("--older-than-days: must be > 0")
    queue = Queue(make_engine(database_url_of(args)))
    count = purge(queue, days)
    print(f"purged {count} jobs (and their packages) that ended over {days:g} days ago")
    return EXIT_OK


def add_purge_command(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = commands.add_parser("purge", help="delete finished jobs past their retention")
    p.add_argument("--older-than-days", type=float, help="default $ARMSYNTH_RETENTION_DAYS")
    add_database_options(p)
    p.set_defaults(func=cmd_purge)
