"""Retention: finished jobs, their events and packages deleted once they are old enough."""

from __future__ import annotations

from typing import NamedTuple

from sqlalchemy import Engine, text

from jobs.packages import delete_packages


class Purged(NamedTuple):
    """What a purge deleted: how many jobs, and the package files of jobs that earlier
    releases ran (kept as files, to delete after)."""

    jobs: int
    legacy_files: list[str]


def purge_finished(engine: Engine, finished_before: float) -> Purged:
    """Delete the jobs that ended before ``finished_before`` (s since the epoch), with
    their events and packages."""
    ended = "status IN ('succeeded', 'failed', 'cancelled') AND finished_at < :t"
    cut = {"t": finished_before}
    with engine.begin() as conn:
        rows = conn.execute(text(f"SELECT package_path FROM jobs WHERE {ended}"), cut).all()
        conn.execute(
            text(f"DELETE FROM job_events WHERE job_id IN (SELECT id FROM jobs WHERE {ended})"),
            cut,
        )
        delete_packages(conn, ended, cut)
        conn.execute(text(f"DELETE FROM jobs WHERE {ended}"), cut)
    return Purged(len(rows), [str(p) for (p,) in rows if p])
