"""Finished packages in the database: a zip stored as `PackageChunk` rows of at most
`CHUNK_BYTES`, so that any host with the database URL reads it and a download streams
it one chunk at a time (no shared disk, no whole package in memory)."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from pathlib import Path

from sqlalchemy import Connection, Engine, text

CHUNK_BYTES = 1 << 20

INSERT_CHUNK = text("INSERT INTO package_chunks (job_id, seq, data) VALUES (:id, :seq, :data)")
READ_CHUNK = text("SELECT data FROM package_chunks WHERE job_id = :id AND seq = :seq")


def store_package(conn: Connection, job_id: str, zip_path: Path) -> int:
    """Store a package's zip for a job in ``conn``'s transaction; its size in bytes."""
    conn.execute(text("DELETE FROM package_chunks WHERE job_id = :id"), {"id": job_id})
    size = 0
    with open(zip_path, "rb") as f:
        for seq, chunk in enumerate(iter(lambda: f.read(CHUNK_BYTES), b"")):
            conn.execute(INSERT_CHUNK, {"id": job_id, "seq": seq, "data": chunk})
            size += len(chunk)
    return size


def read_package(engine: Engine, job_id: str) -> Iterator[bytes]:
    """A job's package, chunk by chunk (one short read each)."""
    seq = 0
    while True:
        with engine.connect() as conn:
            row = conn.execute(READ_CHUNK, {"id": job_id, "seq": seq}).first()
        if row is None:
            return
        yield bytes(row[0])
        seq += 1


def delete_packages(conn: Connection, jobs_where: str, params: Mapping[str, object]) -> None:
    """Delete the packages of the jobs that ``jobs_where`` (a condition on ``jobs``)
    selects, in ``conn``'s transaction."""
    conn.execute(
        text(
            f"DELETE FROM package_chunks WHERE job_id IN (SELECT id FROM jobs WHERE {jobs_where})"
        ),
        params,
    )
