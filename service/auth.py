"""Who is asking: API keys (``Authorization: Bearer KEY``) and the tenant each acts for.

With no key in the database a server on loopback is open: every request acts for the
default tenant, as an admin (the README's first command). A server that answers beyond
loopback (unless started --insecure) serves no one without a key, checked on every
request: revoking the last key closes it, it never opens. Once a key exists, every
request to the jobs and evaluations needs one: without it 401, with another tenant's job
404, and an admin key sees every tenant's jobs.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from jobs.db import OPEN_TENANT
from service.deps import QueueDep
from service.problems import Problem


@dataclass(frozen=True, slots=True)
class Principal:
    """The tenant a request acts for, and whether it may see every tenant's jobs."""

    tenant: str
    admin: bool

    @property
    def scope(self) -> str | None:
        """The tenant whose jobs it sees (None: all)."""
        return None if self.admin else self.tenant


class RateLimit:
    """A token bucket per tenant: ``rate_per_s`` requests a second, bursts of ``burst``
    (per API process; a request past it answers 429 with Retry-After)."""

    def __init__(self, rate_per_s: float, burst: float) -> None:
        self.rate, self.burst = rate_per_s, burst
        self.buckets: dict[str, tuple[float, float]] = {}  # tenant: (tokens, at)
        self.lock = threading.Lock()

    def take(self, tenant: str) -> float:
        """0 when the request may go, else the seconds until it may."""
        now = time.monotonic()
        with self.lock:
            tokens, at = self.buckets.get(tenant, (self.burst, now))
            tokens = min(self.burst, tokens + (now - at) * self.rate)
            if tokens >= 1:
                self.buckets[tenant] = (tokens - 1, now)
                return 0.0
            self.buckets[tenant] = (tokens, now)
            return (1 - tokens) / self.rate


BEARER = HTTPBearer(auto_error=False, description="an API key: armsynth keys create")


def principal(
    request: Request,
    queue: QueueDep,
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(BEARER)] = None,
) -> Principal:
    """The request's principal, within its tenant's request rate; else a 401 or a 429."""
    authorization = request.headers.get("authorization")
    who = _identify(queue, authorization, request.app.state.open_without_keys)
    wait = request.app.state.rate_limit.take(who.tenant)
    if wait > 0:
        raise Problem(
            429,
            "Too many requests",
            f"tenant {who.tenant!r} is over its request rate",
            headers={"Retry-After": str(max(1, round(wait + 0.5)))},
        )
    return who


def _identify(queue: QueueDep, authorization: str | None, open_allowed: bool) -> Principal:
    """The principal of a request with ``authorization`` (its header); without a key in
    the database every request acts for the open tenant, as an admin, when
    ``open_allowed`` (a server on loopback, or started --insecure), else none is served."""
    challenge = {"WWW-Authenticate": 'Bearer realm="armsynth"'}
    if authorization is None:
        if not queue.keys.any():
            if not open_allowed:
                raise Problem(
                    503,
                    "No API keys",
                    "this server answers beyond loopback and has no API key: it serves no "
                    "one until one is made (armsynth keys create --tenant NAME)",
                    headers={"Retry-After": "60"},
                )
            return Principal(OPEN_TENANT, admin=True)
        raise Problem(
            401,
            "Unauthorized",
            "an API key is needed: Authorization: Bearer KEY",
            headers=challenge,
        )
    scheme, _, key = authorization.partition(" ")
    found = queue.keys.principal(key.strip()) if scheme.lower() == "bearer" else None
    if found is None:
        raise Problem(401, "Unauthorized", "the API key is not valid", headers=challenge)
    return Principal(*found)


PrincipalDep = Annotated[Principal, Depends(principal)]
