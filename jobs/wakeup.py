"""How an idle worker waits for work: on PostgreSQL it listens for the NOTIFY a new
runnable job sends (`jobs.queue.NOTIFY`), so it starts the job within milliseconds; on
SQLite it sleeps a short poll. Either way it looks again at least every ``poll_s`` (a
lost job's lease runs out without a notification)."""

from __future__ import annotations

import contextlib
import logging
import threading

import psycopg
from sqlalchemy import Engine

from jobs.queue import NOTIFY

log = logging.getLogger(__name__)


class Wakeups:
    """Waits for work on one engine's database (`wait`); `close` ends the listening."""

    def __init__(self, engine: Engine, poll_s: float, listen_poll_s: float = 0.5) -> None:
        self.url = engine.url.set(drivername="postgresql")
        self.listening = engine.dialect.name == "postgresql"
        self.poll_s = listen_poll_s if self.listening else poll_s
        self._conn: psycopg.Connection[tuple[object, ...]] | None = None

    def _listener(self) -> psycopg.Connection[tuple[object, ...]]:
        if self._conn is None or self._conn.closed:
            self._conn = psycopg.connect(
                self.url.render_as_string(hide_password=False),
                autocommit=True,
                connect_timeout=10,
            )
            self._conn.execute(f"LISTEN {NOTIFY}")
        return self._conn

    def listen(self) -> None:
        """Start listening now (before the first claim, so no job queued after it is
        missed); a database that does not answer is tried again at the next wait."""
        if self.listening:
            try:
                self._listener()
            except psycopg.Error:
                self.close()

    def wait(self, stop: threading.Event) -> None:
        """Return when a job may be runnable: notified (PostgreSQL), ``poll_s`` gone by,
        or ``stop`` set."""
        if not self.listening:
            stop.wait(self.poll_s)
            return
        try:
            conn = self._listener()
            # one that came in since the last wait (while a job ran) ends this one at once
            for _ in conn.notifies(timeout=self.poll_s, stop_after=1):
                pass
            for _ in conn.notifies(timeout=0):  # drain the rest: one claim answers them
                pass
        except psycopg.Error:
            log.warning("cannot listen for jobs; polling", extra={"action": "listen_error"})
            self.close()
            stop.wait(self.poll_s)

    def close(self) -> None:
        if self._conn is not None:
            with contextlib.suppress(psycopg.Error):
                self._conn.close()
            self._conn = None
