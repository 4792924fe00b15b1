"""``armsynth worker``: worker processes that claim jobs from the queue."""

from __future__ import annotations

import argparse

from core.defaults import DEFAULT_LEASE_S
from service.cli.common import EXIT_FAILED, EXIT_OK, add_database_options, database_url_of
from service.settings import load_settings
from worker.pool import WorkerOptions, run_workers


def cmd_worker(args: argparse.Namespace) -> int:
    """Worker processes that claim jobs from the database's queue (all a worker host
    needs is the database URL: packages go into the database)."""
    lease_s = args.lease if args.lease is not None else load_settings().lease_s
    stopped = run_workers(
        database_url_of(args), args.concurrency, WorkerOptions(lease_s=lease_s, burst=args.burst)
    )
    return EXIT_OK if stopped else EXIT_FAILED


def add_worker_command(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    worker = commands.add_parser("worker", help="run worker processes")
    worker.add_argument("--concurrency", type=int, default=1)
    add_database_options(worker)
    worker.add_argument(
        "--lease",
        type=float,
        default=None,
        help=f"lease length (s; default ARMSYNTH_LEASE_S, else {DEFAULT_LEASE_S:g})",
    )
    worker.add_argument("--burst", action="store_true", help="stop when the queue is empty")
    worker.set_defaults(func=cmd_worker)
