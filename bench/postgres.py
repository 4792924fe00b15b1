"""A throwaway PostgreSQL server for the benchmark and the tests: the machine's own
PostgreSQL (Debian's ``postgresql-15``), made by ``initdb`` in a temporary directory and
run by ``pg_ctl`` as the ``postgres`` user when we are root (PostgreSQL refuses to run as
root), with trust authentication on the addresses it is told to listen on.

    with TempPostgres() as pg:
        url = pg.create_database("t1")   # postgresql+psycopg://postgres@127.0.0.1:port/t1
"""

from __future__ import annotations

import contextlib
import glob
import os
import shutil
import socket
import subprocess
import tempfile
import time
from pathlib import Path
from types import TracebackType

import psycopg
from psycopg import sql


def postgres_bin() -> Path | None:
    """The directory of the newest installed PostgreSQL's programs, or None."""
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"), key=_major)
    return Path(found[-1]).parent if found else None


def _major(path: str) -> int:
    part = Path(path).parts[-3]
    return int(part) if part.isdigit() else 0


def free_port(host: str = "127.0.0.1") -> int:
    with socket.socket() as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


class TempPostgres:
    """A PostgreSQL server in a temporary directory, stopped and deleted on exit.

    ``listen``: the addresses it listens on (comma-separated, as ``listen_addresses``);
    ``host``: the one its URLs name; ``prefix``: a command the server runs under (such
    as ``ip netns exec NAME``, to put it on another host of a test network)."""

    def __init__(
        self, listen: str = "127.0.0.1", host: str = "127.0.0.1", prefix: tuple[str, ...] = ()
    ) -> None:
        bin_dir = postgres_bin()
        if bin_dir is None:
            raise RuntimeError("PostgreSQL is not installed (apt-get install postgresql-15)")
        self.bin = bin_dir
        self.listen, self.host, self.prefix = listen, host, prefix
        self.port = free_port()
        self.root = Path(tempfile.mkdtemp(prefix="armsynth-pg-"))
        self.data = self.root / "data"
        self.as_root = os.geteuid() == 0

    def _run(self, *argv: str) -> None:
        command = [str(self.bin / argv[0]), *argv[1:]]
        if self.as_root:
            command = ["runuser", "-u", "postgres", "--", *command]
        subprocess.run([*self.prefix, *command], check=True, capture_output=True, timeout=120)

    def start(self) -> TempPostgres:
        if self.as_root:
            shutil.chown(self.root, "postgres", "postgres")
        self._run("initdb", "-D", str(self.data), "-U", "postgres", "--auth=trust", "-E", "UTF8")
        with open(self.data / "pg_hba.conf", "a", encoding="utf-8") as hba:
            hba.write("host all all 0.0.0.0/0 trust\n")  # the test's own hosts only
        options = (
            f"-c listen_addresses='{self.listen}' -c port={self.port} "
            f"-c unix_socket_directories='{self.root}' -c fsync=off "
            "-c synchronous_commit=off -c full_page_writes=off -c max_connections=200"
        )
        self._run("pg_ctl", "-D", str(self.data), "-o", options, "-l", str(self.root / "log"),
                  "-w", "-t", "60", "start")  # fmt: skip
        return self

    def stop(self) -> None:
        if self.data.exists():
            with contextlib.suppress(subprocess.CalledProcessError):  # not running
                self._run("pg_ctl", "-D", str(self.data), "-m", "immediate", "stop")
        shutil.rmtree(self.root, ignore_errors=True)

    def __enter__(self) -> TempPostgres:
        return self.start()

    def __exit__(
        self,
        _type: type[BaseException] | None,
        _value: BaseException | None,
        _tb: TracebackType | None,
    ) -> None:
        self.stop()

    def url(self, database: str = "postgres", host: str | None = None) -> str:
        """The SQLAlchemy URL of a database (psycopg driver)."""
        return f"postgresql+psycopg://postgres@{host or self.host}:{self.port}/{database}"

    def create_database(self, name: str, template: str | None = None) -> str:
        """A new empty database (a copy of ``template`` when given); its URL."""
        with psycopg.connect(
            f"host={self.host} port={self.port} user=postgres dbname=postgres", autocommit=True
        ) as conn:
            query = sql.SQL("CREATE DATABASE {}").format(sql.Identifier(name))
            if template is not None:
                query += sql.SQL(" TEMPLATE {}").format(sql.Identifier(template))
            deadline = time.monotonic() + 10
            while True:
                try:
                    conn.execute(query)
                    break
                except psycopg.errors.ObjectInUse:  # the template's last session ends
                    if time.monotonic() > deadline:
                        raise
                    time.sleep(0.05)
        return self.url(name)
