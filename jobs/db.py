"""The SQLite database: engine with WAL and a busy timeout, and the jobs table.

The jobs table is the queue and the source of truth. Its status machine:

    queued ──claim──▶ running ──▶ succeeded | failed | cancelled
      │                 │ lease expired (worker died) ──▶ queued again by the next claim,
      │                 │   failed after ``max_attempts``, cancelled if cancel was asked
      └──cancel──▶ cancelled

Every change bumps ``version``, which the API serves as the job's ETag.
"""

from __future__ import annotations

import os
from enum import StrEnum
from pathlib import Path
from typing import Any

from sqlalchemy import Engine, Index, event
from sqlmodel import Field, SQLModel, create_engine

OPEN_TENANT = "default"  # the tenant of an open server (no keys) and of older jobs


class JobStatus(StrEnum):
    """Where a job is in its life (see the module's status machine)."""

    QUEUED = "queued"
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    CANCELLED = "cancelled"

    @property
    def terminal(self) -> bool:
        """Whether the job has ended (nothing changes it any more)."""
        return self in TERMINAL


TERMINAL = frozenset({JobStatus.SUCCEEDED, JobStatus.FAILED, JobStatus.CANCELLED})


class Job(SQLModel, table=True):
    """One design job. Times are Unix seconds (UTC); JSON columns hold text."""

    __tablename__ = "jobs"
    __table_args__ = (
        Index("ix_jobs_status_created", "status", "created_at"),
        Index("ix_jobs_created", "created_at", "id"),
        Index("ix_jobs_tenant_created", "tenant", "created_at"),
    )

    id: str = Field(primary_key=True)
    tenant: str = Field(default=OPEN_TENANT, sa_column_kwargs={"server_default": OPEN_TENANT})
    status: str = Field(default=JobStatus.QUEUED)  # a JobStatus value
    catalog: str
    task_json: str
    options_json: str
    task_name: str = ""
    idempotency_key: str | None = Field(default=None, unique=True)
    request_hash: str | None = None
    created_at: float
    updated_at: float
    started_at: float | None = None
    finished_at: float | None = None
    attempts: int = 0
    max_attempts: int = 3
    lease_owner: str | None = None
    lease_expires_at: float | None = None
    cancel_requested: bool = False
    progress_json: str | None = None
    result_json: str | None = None
    design_json: str | None = None
    error: str | None = None
    package_path: str | None = None
    version: int = 1


class ApiKey(SQLModel, table=True):
    """An API key: its SHA-256 hash (the key itself is shown once, never stored), the
    tenant it acts for, and whether it sees every tenant's jobs."""

    __tablename__ = "api_keys"

    id: str = Field(primary_key=True)
    key_hash: str = Field(unique=True)
    tenant: str
    admin: bool = False
    created_at: float


class JobEvent(SQLModel, table=True):
    """The log of what happened to jobs: one row a claim, an end, a hand-back."""

    __tablename__ = "job_events"

    id: int | None = Field(default=None, primary_key=True)
    job_id: str = Field(index=True)
    action: str
    worker: str | None = None
    at: float


def _pragmas(dbapi_connection: Any, _record: Any) -> None:
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA busy_timeout=10000")
    cursor.execute("PRAGMA synchronous=NORMAL")
    cursor.close()


def make_engine(data_dir: str | os.PathLike[str]) -> Engine:
    """The engine of ``<data_dir>/armsynth.db``, its schema brought to the newest
    revision (`jobs.migrate`: a no-op when it is there already)."""
    path = Path(data_dir)
    path.mkdir(parents=True, exist_ok=True)
    engine = create_engine(
        f"sqlite:///{path / 'armsynth.db'}",
        connect_args={"timeout": 10, "check_same_thread": False},
    )
    event.listen(engine, "connect", _pragmas)
    from jobs.migrate import upgrade  # (Alembic is imported only here)

    upgrade(engine)
    return engine
