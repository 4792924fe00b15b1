"""Named queries on the jobs table: each one a single, short transaction, the same on
SQLite and PostgreSQL.

Workers claim with one atomic UPDATE … RETURNING (on PostgreSQL its row is taken with
``FOR UPDATE SKIP LOCKED``, so claims on many hosts never wait on each other), renew
their lease with a heartbeat that also carries progress and reads the cancel flag, and
write a result only while their lease holds (``lease_owner`` matches and the job is
still running). A success stores the package in the transaction that ends the job.
On PostgreSQL, a job queued or handed back notifies ``armsynth_jobs`` (`jobs.wakeup`).
"""

from __future__ import annotations

import json
import logging
import time
import uuid
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple, TypeVar, cast

from sqlalchemy import Connection, Engine, text
from sqlalchemy.exc import IntegrityError, OperationalError
from sqlalchemy.orm import QueryableAttribute, defer
from sqlmodel import Session, col, select

from core.defaults import DEFAULT_LEASE_S, DEFAULT_MAX_ATTEMPTS
from jobs.catalogs import CatalogStore
from jobs.contract import JobOptions, JobResult
from jobs.db import OPEN_TENANT, Job, JobStatus
from jobs.keys import KeyStore
from jobs.packages import store_package

log = logging.getLogger(__name__)
T = TypeVar("T")

JOB_COLUMNS = (
    "id, tenant, status, catalog, catalog_version, task_json, options_json, task_name, "
    "attempts, max_attempts, lease_owner, lease_expires_at, cancel_requested, created_at, version"
)

REAP_CANCELLED = text("""
UPDATE jobs SET status = 'cancelled', finished_at = :now, updated_at = :now,
       lease_owner = NULL, error = 'cancelled while its worker was lost',
       version = version + 1
WHERE status = 'running' AND lease_expires_at < :now AND cancel_requested
RETURNING id
""")

REAP_EXHAUSTED = text("""
UPDATE jobs SET status = 'failed', finished_at = :now, updated_at = :now,
       lease_owner = NULL, version = version + 1,
       error = 'its worker was lost ' || attempts || ' times (attempt limit ' ||
               max_attempts || ')'
WHERE status = 'running' AND lease_expires_at < :now AND attempts >= max_attempts
RETURNING id
""")

# tenants in turn: of the tenants with a runnable job, the one with the fewest running
# jobs first, then its oldest job. The running jobs are counted once per claim (not once
# per candidate: with thousands queued that took 300 ms, holding SQLite's write lock)
CLAIM = f"""
UPDATE jobs SET status = 'running', lease_owner = :worker,
       lease_expires_at = :now + :lease, attempts = attempts + 1,
       started_at = COALESCE(started_at, :now), updated_at = :now, version = version + 1
WHERE id = (
    SELECT j.id FROM jobs AS j
    LEFT JOIN (SELECT tenant, count(*) AS n FROM jobs
               WHERE status = 'running' AND lease_expires_at >= :now
               GROUP BY tenant) AS busy ON busy.tenant = j.tenant
    WHERE j.status = 'queued'
       OR (j.status = 'running' AND j.lease_expires_at < :now AND NOT j.cancel_requested
           AND j.attempts < j.max_attempts)
    ORDER BY COALESCE(busy.n, 0), j.created_at, j.id
    LIMIT 1 {{lock}}
)
RETURNING {JOB_COLUMNS}
"""
CLAIMS = {
    "sqlite": text(CLAIM.format(lock="")),
    "postgresql": text(CLAIM.format(lock="FOR UPDATE OF j SKIP LOCKED")),
}
NOTIFY = "armsynth_jobs"  # the channel a new runnable job is announced on (PostgreSQL)

HEARTBEAT = text("""
UPDATE jobs SET lease_expires_at = :now + :lease, updated_at = :now,
       progress_json = COALESCE(CAST(:progress AS TEXT), progress_json),
       version = version + CASE WHEN CAST(:progress AS TEXT) IS NULL THEN 0 ELSE 1 END
WHERE id = :id AND lease_owner = :worker AND status = 'running'
RETURNING cancel_requested
""")

# a job whose cancel was accepted ends cancelled, whatever its worker found
FINISH = text("""
UPDATE jobs SET status = CASE WHEN cancel_requested THEN 'cancelled' ELSE :status END,
       finished_at = :now, updated_at = :now,
       lease_owner = NULL, progress_json = COALESCE(CAST(:progress AS TEXT), progress_json),
       result_json = :result, design_json = :design, error = :error,
       package_bytes = CASE WHEN cancel_requested THEN NULL
                            ELSE CAST(:package_bytes AS INTEGER) END,
       version = version + 1
WHERE id = :id AND lease_owner = :worker AND status = 'running'
RETURNING status
""")

HAND_BACK = text("""
UPDATE jobs SET status = 'queued', lease_owner = NULL, lease_expires_at = NULL,
       attempts = attempts - 1, updated_at = :now, version = version + 1
WHERE id = :id AND lease_owner = :worker AND status = 'running' AND NOT cancel_requested
""")

LOG = text("""
INSERT INTO job_events (job_id, action, worker, at) VALUES (:id, :action, :worker, :now)
""")

CANCEL_QUEUED = text("""
UPDATE jobs SET status = 'cancelled', cancel_requested = TRUE, finished_at = :now,
       updated_at = :now, version = version + 1
WHERE id = :id AND status = 'queued'
""")

CANCEL_RUNNING = text("""
UPDATE jobs SET cancel_requested = TRUE, updated_at = :now, version = version + 1
WHERE id = :id AND status = 'running' AND NOT cancel_requested
""")


class IdempotencyConflict(Exception):
    """An Idempotency-Key a job already holds, sent with another request body."""

    def __init__(self, job: Job) -> None:
        super().__init__(f"Idempotency-Key used before with another body (job {job.id})")
        self.job = job


class Enqueued(NamedTuple):
    """A submission's job, and whether it was there already (an Idempotency-Key replay)."""

    job: Job
    replayed: bool


class JobVersion(NamedTuple):
    """A job's version (its ETag) and status."""

    version: int
    status: JobStatus


class Position(NamedTuple):
    """A place in the job list, newest first: after the job created at ``created_at``
    (s since the epoch) with id ``id``."""

    created_at: float
    id: str


class Page(NamedTuple):
    """A page of the job list, and the position after its last job when more follow."""

    jobs: list[Job]
    after: Position | None


@dataclass(frozen=True, slots=True)
class NewJob:
    """What a submission stores: the catalog, the task and options (JSON text), the
    task's name, the Idempotency-Key and the request's hash (for replays)."""

    catalog: str
    task_json: str
    options_json: str
    task_name: str
    idempotency_key: str | None
    request_hash: str
    max_attempts: int = DEFAULT_MAX_ATTEMPTS
    tenant: str = OPEN_TENANT
    catalog_version: str | None = None


@dataclass(frozen=True, slots=True)
class Claimed:
    """A job a worker holds: its inputs and attempt number, its tenant and the version
    of its catalog (None: a job from before versions were recorded)."""

    id: str
    catalog: str
    task: dict[str, Any]
    options: JobOptions
    attempt: int
    tenant: str = OPEN_TENANT
    catalog_version: str | None = None


def new_job_id() -> str:
    """A random job id (32 hex digits)."""
    return uuid.uuid4().hex


class Queue:
    """The named queries, bound to an engine, a lease length (s) and a clock (a function
    giving the time in s since the epoch; tests pass one they advance by hand). ``keys``:
    the database's API keys (`jobs.keys`); ``catalogs``: its tenants' catalogs
    (`jobs.catalogs`, unpacked into the default cache directory)."""

    def __init__(
        self,
        engine: Engine,
        lease_s: float = DEFAULT_LEASE_S,
        clock: Callable[[], float] = time.time,
        retry_s: float = 300.0,
    ) -> None:
        self.engine = engine
        self.backend = engine.dialect.name  # 'sqlite' or 'postgresql'
        self.lease_s = lease_s
        self.clock = clock
        self.retry_s = retry_s
        self.keys = KeyStore(engine, clock)
        self.catalogs = CatalogStore(engine)

    def _retrying(self, what: str, attempt: Callable[[], T]) -> T:
        """``attempt`` (one transaction), again with backoff while the database answers
        an operational error (locked, busy, I/O), for up to ``retry_s``: a job's end must
        not be lost to a lock another process holds for a while."""
        delay = 0.2
        deadline = time.monotonic() + self.retry_s
        while True:
            try:
                return attempt()
            except OperationalError:
                if time.monotonic() + delay > deadline:
                    raise
                log.warning(
                    "%s: database busy, retrying in %.1f s",
                    what,
                    delay,
                    extra={"action": "db_retry", "what": what},
                )
                time.sleep(delay)
                delay = min(delay * 2, 5.0)

    def enqueue(self, new: NewJob) -> Enqueued:
        """Queue a job; the job, and whether it was there already. A key a job holds gives
        that job back when the request's hash matches, and raises `IdempotencyConflict`
        when it does not, also when two submissions race on one key."""
        if new.idempotency_key is not None:
            existing = self.get_by_key(new.idempotency_key, new.tenant)
            if existing is not None:
                return Enqueued(self._replay(existing, new), True)
        now = self.clock()
        job = Job(
            id=new_job_id(),
            catalog=new.catalog,
            catalog_version=new.catalog_version,
            task_json=new.task_json,
            options_json=new.options_json,
            task_name=new.task_name,
            idempotency_key=new.idempotency_key,
            request_hash=new.request_hash,
            created_at=now,
            updated_at=now,
            max_attempts=new.max_attempts,
            tenant=new.tenant,
        )
        with Session(self.engine) as session:
            session.add(job)
            try:
                session.flush()
                self._announce(session.connection())
                session.commit()
            except IntegrityError:
                session.rollback()
                if new.idempotency_key is None:
                    raise
                existing = self.get_by_key(new.idempotency_key, new.tenant)  # the race's winner
                assert existing is not None
                return Enqueued(self._replay(existing, new), True)
            session.refresh(job)
        return Enqueued(job, False)

    def _announce(self, conn: Connection) -> None:
        """Wake the idle workers (PostgreSQL's NOTIFY, sent when ``conn`` commits;
        SQLite's workers poll)."""
        if self.backend == "postgresql":
            conn.execute(text(f"NOTIFY {NOTIFY}"))

    def get_by_key(self, key: str, tenant: str) -> Job | None:
        """The job of ``tenant`` that holds an Idempotency-Key, or None (keys are each
        tenant's own)."""
        with Session(self.engine) as session:
            query = select(Job).where(Job.idempotency_key == key, Job.tenant == tenant)
            return session.exec(query).first()

    @staticmethod
    def _replay(existing: Job, new: NewJob) -> Job:
        if existing.request_hash != new.request_hash:
            raise IdempotencyConflict(existing)
        return existing

    def version(self, job_id: str) -> JobVersion | None:
        """A job's version and status (a light read for watchers), or None."""
        with self.engine.connect() as conn:
            row = conn.execute(
                text("SELECT version, status FROM jobs WHERE id = :id"), {"id": job_id}
            ).first()
        return None if row is None else JobVersion(int(row[0]), JobStatus(row[1]))

    def get(self, job_id: str, tenant: str | None = None) -> Job | None:
        """A job by id (of ``tenant``; None: of any), or None."""
        with Session(self.engine) as session:
            job = session.get(Job, job_id)
        return job if job is not None and tenant in (None, job.tenant) else None

    def queued_count(self, tenant: str) -> int:
        """How many of a tenant's jobs wait in the queue."""
        with self.engine.connect() as conn:
            row = conn.execute(
                text("SELECT count(*) FROM jobs WHERE tenant = :t AND status = 'queued'"),
                {"t": tenant},
            ).first()
        return int(row[0]) if row is not None else 0

    def page(
        self,
        status: JobStatus | None,
        limit: int,
        after: Position | None = None,
        tenant: str | None = None,
    ) -> Page:
        """Jobs (of ``tenant``; None: of all) newest first (by creation, then id),
        ``limit`` of them after the position ``after`` (created_at, id); and the position
        after the last, when more follow. The tasks and designs are not read (a task's
        meshes run to megabytes): those attributes are unloaded on the jobs returned."""
        unread = (cast(QueryableAttribute[Any], c) for c in (Job.task_json, Job.design_json))
        query = select(Job).options(*(defer(c) for c in unread))
        if tenant is not None:
            query = query.where(Job.tenant == tenant)
        if status is not None:
            query = query.where(Job.status == status)
        if after is not None:
            created, job_id = after
            query = query.where(
                (col(Job.created_at) < created)
                | ((col(Job.created_at) == created) & (col(Job.id) < job_id))
            )
        query = query.order_by(col(Job.created_at).desc(), col(Job.id).desc()).limit(limit + 1)
        with Session(self.engine) as session:
            rows = list(session.exec(query))
        if len(rows) <= limit:
            return Page(rows, None)
        last = rows[limit - 1]
        return Page(rows[:limit], Position(last.created_at, last.id))

    def claim(self, worker: str) -> Claimed | None:
        """Take a runnable job, or None: of the tenant with the fewest running jobs, its
        oldest (so one tenant's many jobs do not hold back another's first); reaps lost
        jobs on the way (each end logged, by the ``reaper``)."""
        now = self.clock()
        with self.engine.begin() as conn:
            for query, action in ((REAP_CANCELLED, "cancelled"), (REAP_EXHAUSTED, "failed")):
                for (job_id,) in conn.execute(query, {"now": now}).all():
                    conn.execute(
                        LOG, {"id": job_id, "action": action, "worker": "reaper", "now": now}
                    )
        with self.engine.begin() as conn:
            row = conn.execute(
                CLAIMS[self.backend], {"worker": worker, "now": now, "lease": self.lease_s}
            ).first()
            if row is None:
                return None
            m = row._mapping
            conn.execute(LOG, {"id": m["id"], "action": "claim", "worker": worker, "now": now})
        log.info(
            "claimed job %s",
            m["id"],
            extra={"action": "claim", "job": m["id"], "worker": worker, "attempt": m["attempts"]},
        )
        return Claimed(
            m["id"],
            m["catalog"],
            json.loads(m["task_json"]),
            JobOptions.model_validate_json(m["options_json"]),
            int(m["attempts"]),
            m["tenant"],
            m["catalog_version"],
        )

    def heartbeat(
        self, job_id: str, worker: str, progress: Mapping[str, Any] | None
    ) -> bool | None:
        """Renew the lease; the cancel flag, or None when the lease is lost."""
        payload = None if progress is None else json.dumps(progress)
        with self.engine.begin() as conn:
            row = conn.execute(
                HEARTBEAT,
                {
                    "id": job_id,
                    "worker": worker,
                    "now": self.clock(),
                    "lease": self.lease_s,
                    "progress": payload,
                },
            ).first()
        return None if row is None else bool(row[0])

    def finish(
        self,
        job_id: str,
        worker: str,
        status: JobStatus,
        *,
        result: JobResult | None = None,
        design: Mapping[str, Any] | None = None,
        error: str | None = None,
        package: Path | None = None,
        progress: Mapping[str, Any] | None = None,
    ) -> bool:
        """Record the end of a job (``cancelled`` instead, when its cancel was accepted)
        and, when it succeeded, store its package (a zip file) in the same transaction;
        False when the lease was lost (nothing written)."""
        size = None if package is None else package.stat().st_size
        params = {
            "id": job_id,
            "worker": worker,
            "status": status,
            "now": self.clock(),
            "result": None if result is None else result.model_dump_json(),
            "design": None if design is None else json.dumps(design),
            "error": error,
            "package_bytes": size,
            "progress": None if progress is None else json.dumps(progress),
        }

        def attempt() -> bool:
            with self.engine.begin() as conn:
                row = conn.execute(FINISH, params).first()
                if row is not None:
                    if package is not None and row[0] == JobStatus.SUCCEEDED:
                        store_package(conn, job_id, package)
                    conn.execute(
                        LOG,
                        {"id": job_id, "action": row[0], "worker": worker, "now": params["now"]},
                    )
                return row is not None

        done = self._retrying("finish", attempt)
        if not done:
            log.warning(
                "job %s: lease lost before finishing",
                job_id,
                extra={"action": "lease_lost", "job": job_id, "worker": worker, "status": status},
            )
        return done

    def hand_back(self, job_id: str, worker: str) -> bool:
        """Give a running job back to the queue (warm stop); it keeps its attempts. False
        when the lease is lost or the job's cancel was accepted (it must end cancelled)."""
        now = self.clock()

        def attempt() -> bool:
            with self.engine.begin() as conn:
                params = {"id": job_id, "worker": worker, "now": now}
                done = conn.execute(HAND_BACK, params).rowcount == 1
                if done:
                    conn.execute(LOG, {**params, "action": "hand_back"})
                    self._announce(conn)
                return done

        return self._retrying("hand_back", attempt)

    def cancel(self, job_id: str) -> str | None:
        """Cancel a job: 'cancelled' (was queued), 'requested' (running), None otherwise."""
        now = self.clock()
        with self.engine.begin() as conn:
            if conn.execute(CANCEL_QUEUED, {"id": job_id, "now": now}).rowcount:
                conn.execute(LOG, {"id": job_id, "action": "cancelled", "worker": None, "now": now})
                return "cancelled"
            if conn.execute(CANCEL_RUNNING, {"id": job_id, "now": now}).rowcount:
                return "requested"
        return None
