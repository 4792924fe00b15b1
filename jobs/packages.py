"""Finished packages in the database: a zip stored as `PackageChunk` rows of at most
`CHUNK_BYTES`, so that any host with the database URL reads it and a download streams
it one chunk at a time (no shared disk, no whole package in memory)."""

from __future__ import annotations

import io
import threading
import zipfile
from collections import OrderedDict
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


class PackageFiles:
    """The files of finished packages, read from their zips (each package whole, the last
    ``keep`` of them kept in memory: a viewer asks for a package's URDF, then each mesh)."""

    def __init__(self, keep: int = 8) -> None:
        self.keep = keep
        self._zips: OrderedDict[str, zipfile.ZipFile] = OrderedDict()
        self._lock = threading.Lock()

    def _zip(self, engine: Engine, job_id: str, legacy_path: str | None) -> zipfile.ZipFile:
        with self._lock:
            if job_id in self._zips:
                self._zips.move_to_end(job_id)
                return self._zips[job_id]
        data = b"".join(read_package(engine, job_id))
        if not data and legacy_path and Path(legacy_path).is_file():
            data = Path(legacy_path).read_bytes()
        archive = zipfile.ZipFile(io.BytesIO(data))
        with self._lock:
            self._zips[job_id] = archive
            while len(self._zips) > self.keep:
                self._zips.popitem(last=False)
        return archive

    def names(self, engine: Engine, job_id: str, legacy_path: str | None) -> list[str]:
        """The package's file paths, relative to its top folder."""
        return [
            name.split("/", 1)[1]
            for name in self._zip(engine, job_id, legacy_path).namelist()
            if "/" in name and not name.endswith("/")
        ]

    def read(self, engine: Engine, job_id: str, legacy_path: str | None, path: str) -> bytes:
        """One file by its path relative to the package's top folder; KeyError if the
        package has none there."""
        archive = self._zip(engine, job_id, legacy_path)
        tops = {name.split("/", 1)[0] for name in archive.namelist()}
        for top in tops:
            try:
                return archive.read(f"{top}/{path}")
            except KeyError:
                continue
        raise KeyError(path)
