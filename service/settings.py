"""The service's settings: one `Settings`, read from ``ARMSYNTH_*`` environment variables
(pydantic-settings), each validated, and an error that names the variable.

The defaults that the API, the workers and the command line share (the lease, the
attempts, the catalog, the time limit, where `serve` listens) are in `core.defaults`.
"""

from __future__ import annotations

from typing import Any

from pydantic import Field, ValidationError, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from core.defaults import DEFAULT_LEASE_S, DEFAULT_MAX_ATTEMPTS
from core.errors import FieldProblem, InvalidInput
from core.model.catalog_archive import ArchiveLimits
from jobs.catalogs import CatalogQuota
from jobs.db import UnknownDatabase, normalise_url, sqlite_url

PREFIX = "ARMSYNTH_"


class InvalidSettings(InvalidInput):
    """An ``ARMSYNTH_*`` variable (or a setting given in code) out of its range."""

    def __init__(self, problems: list[FieldProblem]) -> None:
        super().__init__("settings", problems)


class Settings(BaseSettings):
    """Service limits and locations, each from ``ARMSYNTH_<NAME>`` when set.

    ``database_url``: the database (``sqlite:///PATH`` or
    ``postgresql+psycopg://USER@HOST:PORT/NAME``; default: SQLite in ``data_dir``).
    Bounds: ``max_body_bytes`` per request, ``max_time_limit_s`` per job,
    ``max_job_frames`` frames per job (after resampling), ``max_evaluation_frames`` for
    synchronous evaluations. ``lease_s``: a worker's claim
    without heartbeat (s); ``max_attempts``: claims of a job before it fails.
    ``min_free_disk_bytes``: below this much free space on the data disk, /readyz
    answers 503. ``events_poll_s``: how often an event stream looks at its job;
    ``max_streams``: event streams open at once (``max_streams_per_tenant`` of one
    tenant's); ``rate_per_s`` and ``rate_burst``: a tenant's requests to the job and
    evaluation routes (more answer 429); ``failed_auth_per_s`` and ``failed_auth_burst``:
    requests without a valid key from one address (more answer 429 before any lookup);
    ``max_queued_per_tenant``: a tenant's
    jobs waiting at once (more answer 429 with Retry-After); ``retention_days``: finished
    jobs and their packages are deleted this long after they ended (serve purges hourly;
    ``armsynth purge`` on demand); ``body_timeout_s``: the longest wait for the next
    part of a request body (then 408); ``header_timeout_s``: the longest a request's
    headers may take to arrive (then the connection is closed); ``allowed_hosts``: the
    Host headers served (others get 400; add the names a server beyond loopback answers
    to);
    ``cors_origins``: cross-origin callers allowed (none by default);
    ``max_evaluations``: synchronous evaluations at once (each takes a core; more
    answer 503 with Retry-After); ``max_evaluation_s``: the longest one may take (then a
    422: submit a job for more). A pushed catalog (POST /v1/catalogs): its zip at most
    ``max_catalog_bytes`` (the request body's bound for that route), unpacked at most
    ``max_catalog_unpacked_bytes``, at most ``max_catalog_parts`` parts and
    ``max_catalog_triangles`` mesh triangles; a tenant stores at most
    ``max_catalog_versions_per_tenant`` versions and ``max_catalog_bytes_per_tenant``
    bytes of them.
    """

    model_config = SettingsConfigDict(env_prefix=PREFIX, frozen=True, extra="forbid")

    data_dir: str = Field(default="data", min_length=1)
    database_url: str | None = Field(default=None, min_length=1)
    max_body_bytes: int = Field(default=8_000_000, ge=1024, le=2**31)
    max_time_limit_s: float = Field(default=600.0, gt=0, le=86_400)
    max_job_frames: int = Field(default=4000, ge=1, le=1_000_000)
    max_evaluation_frames: int = Field(default=400, ge=1, le=100_000)
    lease_s: float = Field(default=DEFAULT_LEASE_S, ge=1, le=3600)
    max_attempts: int = Field(default=DEFAULT_MAX_ATTEMPTS, ge=1, le=100)
    min_free_disk_bytes: int = Field(default=200_000_000, ge=0)
    events_poll_s: float = Field(default=0.5, gt=0, le=60)
    max_streams: int = Field(default=200, ge=1, le=100_000)
    max_queued_per_tenant: int = Field(default=100, ge=1, le=1_000_000)
    max_streams_per_tenant: int = Field(default=50, ge=1, le=100_000)
    rate_per_s: float = Field(default=20.0, gt=0, le=100_000)
    rate_burst: float = Field(default=60.0, ge=1, le=1_000_000)
    failed_auth_per_s: float = Field(default=2.0, gt=0, le=100_000)
    failed_auth_burst: float = Field(default=60.0, ge=1, le=1_000_000)
    retention_days: float = Field(default=30.0, gt=0, le=36_500)
    body_timeout_s: float = Field(default=30.0, gt=0, le=3600)
    header_timeout_s: float = Field(default=10.0, gt=0, le=3600)
    allowed_hosts: str = Field(
        default="localhost,127.0.0.1,::1",
        min_length=1,
        description="Host headers served, comma-separated ('*': any)",
    )
    cors_origins: str = Field(
        default="", description="origins allowed cross-origin, comma-separated (none: off)"
    )
    max_evaluations: int = Field(default=2, ge=1, le=256)
    max_evaluation_s: float = Field(default=20.0, gt=0, le=3600)
    max_catalog_bytes: int = Field(default=20_000_000, ge=1024, le=2**31)
    max_catalog_unpacked_bytes: int = Field(default=100_000_000, ge=1024, le=2**33)
    max_catalog_parts: int = Field(default=1000, ge=1, le=100_000)
    max_catalog_triangles: int = Field(default=2_000_000, ge=1, le=100_000_000)
    max_catalog_versions_per_tenant: int = Field(default=50, ge=1, le=100_000)
    max_catalog_bytes_per_tenant: int = Field(default=200_000_000, ge=1024, le=2**40)

    @field_validator("database_url")
    @classmethod
    def _known_database(cls, url: str | None) -> str | None:
        try:
            return None if url is None else normalise_url(url)
        except UnknownDatabase as exc:
            raise ValueError(str(exc)) from None

    def catalog_limits(self) -> ArchiveLimits:
        """The bounds on one pushed catalog."""
        return ArchiveLimits(
            max_zip_bytes=self.max_catalog_bytes,
            max_unpacked_bytes=self.max_catalog_unpacked_bytes,
            max_parts=self.max_catalog_parts,
            max_triangles=self.max_catalog_triangles,
        )

    def catalog_quota(self) -> CatalogQuota:
        """What one tenant may store of catalogs."""
        return CatalogQuota(
            max_versions=self.max_catalog_versions_per_tenant,
            max_bytes=self.max_catalog_bytes_per_tenant,
        )

    def database(self) -> str:
        """The database URL: ``database_url``, else SQLite in ``data_dir``."""
        return self.database_url or sqlite_url(self.data_dir)


def load_settings(**given: Any) -> Settings:
    """The settings from the environment, ``given`` overriding it; raises
    `InvalidSettings` naming each variable at fault (``ARMSYNTH_LEASE_S``)."""
    try:
        return Settings(**given)
    except ValidationError as exc:
        problems = []
        for error in exc.errors():
            name = str(error["loc"][0]) if error["loc"] else ""
            where = name if name in given else f"{PREFIX}{name.upper()}"
            problems.append(FieldProblem(where, error["msg"]))
        raise InvalidSettings(problems) from None
