"""The database: its engine (SQLite, the embedded default, or PostgreSQL, chosen by the
URL) and its tables: jobs, their event log, API keys, finished packages, tenants'
catalogs.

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
        # an Idempotency-Key is a tenant's own (NULLs are distinct: jobs without one)
        Index("ix_jobs_tenant_idempotency", "tenant", "idempotency_key", unique=True),
    )

    id: str = Field(primary_key=True)
    tenant: str = Field(default=OPEN_TENANT, sa_column_kwargs={"server_default": OPEN_TENANT})
    status: str = Field(default=JobStatus.QUEUED)  # a JobStatus value
    catalog: str
    catalog_version: str | None = None  # the content version it runs on (None: before)
    task_json: str
    options_json: str
    task_name: str = ""
    idempotency_key: str | None = None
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
    package_path: str | None = None  # a package file (of jobs that earlier releases ran)
    package_bytes: int | None = None  # the size of the package in `PackageChunk` rows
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


class StoredCatalog(SQLModel, table=True):
    """A version of a tenant's catalog: its zip (`core.model.catalog_archive`), named by
    its content version, immutable; what the listings show of it beside."""

    __tablename__ = "catalog_versions"
    __table_args__ = (Index("ix_catalog_versions_tenant_name", "tenant", "name", "created_at"),)

    tenant: str = Field(primary_key=True)
    name: str = Field(primary_key=True)
    version: str = Field(primary_key=True)
    description: str = ""
    currency: str = "USD"
    extends: str | None = None
    part_count: int
    size_bytes: int
    created_at: float
    data: bytes


class JobEvent(SQLModel, table=True):
    """The log of what happened to jobs: one row a claim, an end, a hand-back."""

    __tablename__ = "job_events"

    id: int | None = Field(default=None, primary_key=True)
    job_id: str = Field(index=True)
    action: str
    worker: str | None = None
    at: float


class PackageChunk(SQLModel, table=True):
    """A finished package (its zip), stored in the database in chunks so that every host
    reads it and a download streams it; written in the transaction that ends the job."""

    __tablename__ = "package_chunks"

    job_id: str = Field(primary_key=True)
    seq: int = Field(primary_key=True)
    data: bytes


SQLITE_FILE = "armsynth.db"
IDLE_IN_TRANSACTION_S = 10  # a PostgreSQL session idle this long in a transaction is ended


class UnknownDatabase(ValueError):
    """A database URL of a kind this service does not run on."""


def sqlite_url(data_dir: str | os.PathLike[str]) -> str:
    """The URL of the embedded default: ``<data_dir>/armsynth.db``."""
    return f"sqlite:///{Path(data_dir).resolve() / SQLITE_FILE}"


def normalise_url(url: str) -> str:
    """``url`` with the driver we use (``postgresql://`` becomes
    ``postgresql+psycopg://``); raises `UnknownDatabase` for any other kind."""
    if url.startswith("sqlite:///"):
        return url
    for prefix in ("postgresql+psycopg://", "postgresql://", "postgres://"):
        if url.startswith(prefix):
            return "postgresql+psycopg://" + url[len(prefix) :]
    raise UnknownDatabase(
        "not a database URL this service runs on: use sqlite:///PATH or "
        "postgresql+psycopg://USER@HOST:PORT/NAME"
    )


def sqlite_path(engine: Engine) -> Path | None:
    """The SQLite file of an engine, or None for PostgreSQL."""
    if engine.dialect.name != "sqlite" or not engine.url.database:
        return None
    return Path(engine.url.database)


def _pragmas(dbapi_connection: Any, _record: Any) -> None:
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA busy_timeout=10000")
    cursor.execute("PRAGMA synchronous=NORMAL")
    cursor.close()


def make_engine(url: str) -> Engine:
    """The engine of a database URL (`normalise_url`; see `sqlite_url`), its schema
    brought to the newest revision (`jobs.migrate`: a no-op when it is there already).

    SQLite runs in WAL mode with a 10 s busy timeout; PostgreSQL with a pool that checks
    a connection before handing it out (a server restart costs one retry, not errors),
    and sessions that the server ends when they sit in a transaction for
    `IDLE_IN_TRANSACTION_S`: every transaction here is short, so such a session's host
    is gone (killed, or its link down, which the server would not notice for hours), and
    the row locks it holds must not keep its job from other workers."""
    url = normalise_url(url)
    if url.startswith("sqlite:"):
        Path(url.removeprefix("sqlite:///")).parent.mkdir(parents=True, exist_ok=True)
        engine = create_engine(url, connect_args={"timeout": 10, "check_same_thread": False})
        event.listen(engine, "connect", _pragmas)
    else:
        engine = create_engine(
            url,
            pool_pre_ping=True,
            pool_size=5,
            max_overflow=10,
            connect_args={
                "connect_timeout": 10,
                "application_name": "armsynth",
                "options": f"-c idle_in_transaction_session_timeout={IDLE_IN_TRANSACTION_S}s",
            },
        )
    from jobs.migrate import upgrade  # (Alembic is imported only here)

    upgrade(engine)
    return engine
