"""The defaults a user meets, in one place: the engine, the job contract, the workers,
the API's settings and the command line all read them here (a setting or a flag
overrides each; `docs/api-and-operations.md` lists the settings)."""

from __future__ import annotations

DEFAULT_CATALOG = "hebi-x"  # the catalog a task or job uses unless it names one
DEFAULT_TIME_LIMIT_S = 60.0  # a search's (and a job's) time limit unless told (s)
DEFAULT_LEASE_S = 15.0  # how long a worker's claim holds without a heartbeat (s)
DEFAULT_MAX_ATTEMPTS = 3  # claims of a job before it fails
DEFAULT_HOST = "127.0.0.1"  # where `armsynth serve` listens (loopback: no key needed)
DEFAULT_PORT = 8000
DEFAULT_URL = f"http://{DEFAULT_HOST}:{DEFAULT_PORT}"  # where `armsynth submit` sends jobs
