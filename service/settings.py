"""One `Settings` object, read from the environment (``ARMSYNTH_*``)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field


def _env(name: str, default: str) -> str:
    return os.environ.get(f"ARMSYNTH_{name}", default)


@dataclass(frozen=True, slots=True)
class Settings:
    """Service limits and locations.

    ``data_dir``: SQLite database and packages. Bounds: ``max_body_bytes`` per request,
    ``max_time_limit_s`` per job, ``max_job_frames`` frames per job (after resampling),
    ``max_evaluation_frames`` for synchronous evaluations, ``max_mesh_bytes`` per mesh.
    ``lease_s``: a worker's claim without heartbeat (s). ``min_free_disk_bytes``: below
    this much free space on the data disk, /readyz answers 503.
    """

    data_dir: str = field(default_factory=lambda: _env("DATA_DIR", "data"))
    max_body_bytes: int = field(default_factory=lambda: int(_env("MAX_BODY_BYTES", "8000000")))
    max_time_limit_s: float = field(default_factory=lambda: float(_env("MAX_TIME_LIMIT_S", "600")))
    max_job_frames: int = field(default_factory=lambda: int(_env("MAX_JOB_FRAMES", "4000")))
    max_evaluation_frames: int = field(
        default_factory=lambda: int(_env("MAX_EVALUATION_FRAMES", "400"))
    )
    lease_s: float = field(default_factory=lambda: float(_env("LEASE_S", "15")))
    max_attempts: int = field(default_factory=lambda: int(_env("MAX_ATTEMPTS", "3")))
    min_free_disk_bytes: int = field(
        default_factory=lambda: int(_env("MIN_FREE_DISK_BYTES", "200000000"))
    )
    events_poll_s: float = 0.5
