"""Tenants' catalogs in the database, beside the jobs: each version a zip named by its
content (`core.model.catalog_archive`), immutable once stored, unpacked on demand into a
cache directory of the host that runs it (the API to check a task against it, a worker
to run a job on it).

A job names a catalog by name (a shipped one, else the tenant's newest version) or by
name and version; `CatalogStore.resolve` turns either into the `ResolvedCatalog` that
the job records and runs on.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

from sqlalchemy import Engine, func
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import defer
from sqlmodel import Session, col, select

from core.errors import ArmsynthError
from core.model.catalog import Catalog, get_catalog, shipped_catalogs
from core.model.catalog_archive import ArchiveLimits, pack_catalog, unpack_catalog
from jobs.db import Job, JobStatus, StoredCatalog
from parts_catalog import CATALOGS_DIR

ACTIVE = (JobStatus.QUEUED, JobStatus.RUNNING)


@dataclass(frozen=True, slots=True)
class CatalogQuota:
    """What one tenant may store: versions, and their zips' bytes in all."""

    max_versions: int = 50
    max_bytes: int = 200_000_000


class CatalogRefused(ArmsynthError):
    """A catalog the store will not take (over the tenant's quota) or give up (a job
    that waits or runs uses it); ``jobs``: the ids of those jobs."""

    def __init__(self, message: str, jobs: tuple[str, ...] = ()) -> None:
        super().__init__(message)
        self.jobs = jobs


class UnknownTenantCatalog(ArmsynthError):
    """Neither a shipped catalog nor one of the tenant's (of that version)."""

    def __init__(self, name: str, version: str | None) -> None:
        self.name, self.version = name, version
        of = f"{name!r} version {version!r}" if version else repr(name)
        super().__init__(
            f"unknown catalog {of}; shipped catalogs: {', '.join(shipped_catalogs())}, "
            "and yours (GET /v1/catalogs)"
        )


@dataclass(frozen=True, slots=True)
class CatalogInfo:
    """A stored catalog version as listed (its zip left in the database)."""

    tenant: str
    name: str
    version: str
    description: str
    currency: str
    extends: str | None
    part_count: int
    size_bytes: int
    created_at: float


@dataclass(frozen=True, slots=True)
class ResolvedCatalog:
    """The catalog a request names: its name, version, directory on this host, and
    whether it ships with armsynth."""

    name: str
    version: str
    directory: Path
    shipped: bool

    @property
    def key(self) -> str:
        """What `core.model.catalog.get_catalog` takes for it: a shipped catalog's name,
        or the directory."""
        return self.name if self.shipped else str(self.directory)

    def load(self) -> Catalog:
        """The catalog (cached per directory)."""
        return get_catalog(self.key)


def _info(row: StoredCatalog) -> CatalogInfo:
    return CatalogInfo(
        row.tenant,
        row.name,
        row.version,
        row.description,
        row.currency,
        row.extends,
        row.part_count,
        row.size_bytes,
        row.created_at,
    )


def default_cache_dir() -> Path:
    """Where a host unpacks stored catalogs when not told: the system's temp directory,
    one folder per user."""
    return Path(tempfile.gettempdir()) / f"armsynth-catalogs-{os.getuid()}"


class CatalogStore:
    """Tenants' catalogs in the database of ``engine``, unpacked into ``cache_dir``."""

    def __init__(
        self,
        engine: Engine,
        cache_dir: str | os.PathLike[str] | None = None,
        limits: ArchiveLimits | None = None,
        quota: CatalogQuota | None = None,
    ) -> None:
        self.engine = engine
        self.cache_dir = Path(cache_dir) if cache_dir is not None else default_cache_dir()
        self.limits = limits or ArchiveLimits()
        self.quota = quota or CatalogQuota()

    def push(self, tenant: str, data: bytes) -> tuple[CatalogInfo, bool]:
        """Store the catalog zip ``data`` for ``tenant`` after checking it
        (`core.model.catalog_archive.unpack_catalog`: `core.errors.InvalidCatalog`
        naming each problem) and the quota
        (`CatalogRefused`); the version, and whether it is new (the same content pushed
        again is the version stored before)."""
        with tempfile.TemporaryDirectory(prefix="armsynth-catalog-") as tmp:
            catalog = unpack_catalog(data, tmp, self.limits)
            with Session(self.engine) as session:
                found = session.get(StoredCatalog, (tenant, catalog.name, catalog.version))
                if found is not None:
                    return _info(found), False
                self._check_quota(session, tenant, len(data))
                row = StoredCatalog(
                    tenant=tenant,
                    name=catalog.name,
                    version=catalog.version,
                    description=catalog.description,
                    currency=catalog.currency,
                    extends=catalog.extends,
                    part_count=len(catalog.parts),
                    size_bytes=len(data),
                    created_at=time.time(),
                    data=data,
                )
                session.add(row)
                try:
                    session.commit()
                except IntegrityError:  # the same content pushed at once: one is kept
                    session.rollback()
                    again = session.get(StoredCatalog, (tenant, catalog.name, catalog.version))
                    assert again is not None
                    return _info(again), False
                info = _info(row)
            self._unpack_into_cache(Path(tmp), catalog.version)
        return info, True

    def _check_quota(self, session: Session, tenant: str, size: int) -> None:
        count, total = session.exec(
            select(func.count(), func.coalesce(func.sum(StoredCatalog.size_bytes), 0)).where(
                StoredCatalog.tenant == tenant
            )
        ).one()
        if count + 1 > self.quota.max_versions:
            raise CatalogRefused(
                f"tenant {tenant!r} stores {count} catalog versions, the most it may: "
                "delete some first"
            )
        if total + size > self.quota.max_bytes:
            raise CatalogRefused(
                f"tenant {tenant!r} stores {total} bytes of catalogs; this one's {size} "
                f"would pass its quota of {self.quota.max_bytes}: delete some first"
            )

    def versions(self, tenant: str, name: str | None = None) -> list[CatalogInfo]:
        """The tenant's catalog versions (of ``name``), by name, newest first."""
        query = (
            select(StoredCatalog)
            .options(defer(StoredCatalog.data))  # type: ignore[arg-type]
            .where(StoredCatalog.tenant == tenant)
            .order_by(col(StoredCatalog.name), col(StoredCatalog.created_at).desc())
        )
        if name is not None:
            query = query.where(StoredCatalog.name == name)
        with Session(self.engine) as session:
            return [_info(r) for r in session.exec(query)]

    def info(self, tenant: str, name: str, version: str | None = None) -> CatalogInfo:
        """One version of the tenant's catalog ``name`` (None: the newest);
        `UnknownTenantCatalog` when there is none."""
        versions = self.versions(tenant, name)
        for v in versions:
            if version is None or v.version == version:
                return v
        raise UnknownTenantCatalog(name, version)

    def archive(self, tenant: str, name: str, version: str | None = None) -> bytes:
        """The zip of a catalog: a shipped one packed now, or the tenant's as pushed."""
        if name in shipped_catalogs() and version in (None, get_catalog(name).version):
            return pack_catalog(CATALOGS_DIR / name)
        info = self.info(tenant, name, version)
        with Session(self.engine) as session:
            row = session.get(StoredCatalog, (tenant, name, info.version))
            if row is None:  # deleted since
                raise UnknownTenantCatalog(name, info.version)
            return row.data

    def users(self, tenant: str, name: str, version: str | None = None) -> tuple[str, ...]:
        """The ids of the tenant's queued or running jobs on ``name`` (of ``version``;
        None: of any)."""
        query = select(Job.id).where(
            Job.tenant == tenant, Job.catalog == name, col(Job.status).in_(ACTIVE)
        )
        if version is not None:
            query = query.where(Job.catalog_version == version)
        with Session(self.engine) as session:
            return tuple(session.exec(query.order_by(col(Job.created_at))))

    def delete(self, tenant: str, name: str, version: str | None = None) -> list[CatalogInfo]:
        """Delete one version of the tenant's catalog (None: every version); the versions
        deleted. `CatalogRefused` naming the jobs when a queued or running job uses
        one, `UnknownTenantCatalog` when there is none."""
        doomed = [v for v in self.versions(tenant, name) if version in (None, v.version)]
        if not doomed:
            raise UnknownTenantCatalog(name, version)
        busy = self.users(tenant, name, version)
        if busy:
            raise CatalogRefused(
                f"catalog {name!r} is used by {len(busy)} queued or running jobs: "
                f"{', '.join(busy[:5])}{' …' if len(busy) > 5 else ''}",
                busy,
            )
        # a job submitted between the check and the delete names a version that is gone
        # on a host that has not unpacked it: it fails, saying so, and loses nothing
        with Session(self.engine) as session:
            for v in doomed:
                row = session.get(StoredCatalog, (tenant, name, v.version))
                if row is not None:
                    session.delete(row)
            session.commit()
        return doomed

    def resolve(self, tenant: str, name: str, version: str | None = None) -> ResolvedCatalog:
        """The catalog a request of ``tenant`` names: a shipped one by its name (its
        version, when given, must be the shipped one's), else the tenant's (the newest
        without ``version``), unpacked here. `UnknownTenantCatalog` otherwise."""
        if name in shipped_catalogs():
            shipped = get_catalog(name)
            if version not in (None, shipped.version):
                raise UnknownTenantCatalog(name, version)
            return ResolvedCatalog(name, shipped.version, Path(shipped.directory), True)
        info = self.info(tenant, name, version)
        return ResolvedCatalog(name, info.version, self.unpacked(tenant, info), False)

    def unpacked(self, tenant: str, info: CatalogInfo) -> Path:
        """The directory of a stored version on this host, unpacked from the database
        when it is not there yet (atomically: a directory is whole or absent)."""
        target = self.cache_dir / info.version
        if (target / "catalog.json").is_file():
            return target
        with Session(self.engine) as session:
            row = session.get(StoredCatalog, (tenant, info.name, info.version))
            if row is None:
                raise UnknownTenantCatalog(info.name, info.version)
            data = row.data
        with tempfile.TemporaryDirectory(prefix="armsynth-catalog-") as tmp:
            unpack_catalog(data, tmp, self.limits)
            self._unpack_into_cache(Path(tmp), info.version)
        return target

    def _unpack_into_cache(self, unpacked: Path, version: str) -> None:
        target = self.cache_dir / version
        if (target / "catalog.json").is_file():
            return
        self.cache_dir.mkdir(parents=True, exist_ok=True)
        staging = self.cache_dir / f".{version}-{uuid.uuid4().hex[:8]}"
        shutil.copytree(unpacked, staging)
        try:
            staging.rename(target)
        except OSError:  # another process put it there first: the same content
            shutil.rmtree(staging, ignore_errors=True)
