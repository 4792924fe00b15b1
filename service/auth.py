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
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from jobs.db import OPEN_TENANT
from jobs.queue import Queue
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
    """A token bucket per key (a tenant, a client address): ``rate_per_s`` tokens a
    second, bursts of ``burst`` (per API process). `take` spends a token if there is one
    (a request past it answers 429 with Retry-After); `wait_s` only looks and `spend`
    spends one regardless (failed authentications, counted after the fact)."""

    MOST_KEYS = 100_000  # keys long quiet are full again anyway: forgotten past this

    def __init__(self, rate_per_s: float, burst: float) -> None:
        self.rate, self.burst = rate_per_s, burst
        self.buckets: dict[str, tuple[float, float]] = {}  # key: (tokens, at)
        self.lock = threading.Lock()

    def _tokens(self, key: str, now: float) -> float:
        tokens, at = self.buckets.get(key, (self.burst, now))
        return min(self.burst, tokens + (now - at) * self.rate)

    def _set(self, key: str, tokens: float, now: float) -> None:
        if len(self.buckets) > self.MOST_KEYS and key not in self.buckets:
            self.buckets.clear()
        self.buckets[key] = (tokens, now)

    def take(self, key: str) -> float:
        """0 when the request may go (a token spent), else the seconds until it may."""
        now = time.monotonic()
        with self.lock:
            tokens = self._tokens(key, now)
            self._set(key, tokens - 1 if tokens >= 1 else tokens, now)
        return 0.0 if tokens >= 1 else (1 - tokens) / self.rate

    def wait_s(self, key: str) -> float:
        """0 when ``key`` has a token, else the seconds until it has (nothing spent)."""
        with self.lock:
            tokens = self._tokens(key, time.monotonic())
        return 0.0 if tokens >= 1 else (1 - tokens) / self.rate

    def spend(self, key: str) -> None:
        now = time.monotonic()
        with self.lock:
            self._set(key, max(0.0, self._tokens(key, now) - 1), now)


def authenticate(
    queue: Queue,
    failures: RateLimit,
    address: str,
    authorization: str | None,
    open_allowed: bool,
) -> Principal:
    """Whom a request from ``address`` with ``authorization`` (its header) acts for; a
    `Problem` when none (401, or 429 past the address's failed attempts, or 503 on a
    closed server without keys). Blocking: it reads the key store."""
    wait = failures.wait_s(address)
    if wait > 0:
        raise Problem(
            429,
            "Too many failed authentications",
            f"{address} sent too many requests without a valid API key",
            headers={"Retry-After": str(max(1, round(wait + 0.5)))},
        )
    try:
        return _identify(queue, authorization, open_allowed)
    except Problem as exc:
        if exc.status == 401:
            failures.spend(address)
        raise


BEARER = HTTPBearer(auto_error=False, description="an API key: armsynth keys create")


def principal(
    request: Request,
    queue: QueueDep,
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(BEARER)] = None,
) -> Principal:
    """The request's principal (found before its body was read, for a POST:
    `service.app.AuthFirst`), within its tenant's request rate; else a 401, a 429 or a
    503."""
    who: Principal | None = getattr(request.state, "principal", None)
    if who is None:
        who = authenticate(
            queue,
            request.app.state.failed_auth,
            client_address(request.scope),
            request.headers.get("authorization"),
            request.app.state.open_without_keys,
        )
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


def reader(
    request: Request,
    queue: QueueDep,
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(BEARER)] = None,
) -> Principal | None:
    """Who reads the catalogs: `principal` when the request has a key (or the server
    runs open), else None, who sees the shipped catalogs only (they are public)."""
    if request.headers.get("authorization") is None and (
        queue.keys.any() or not request.app.state.open_without_keys
    ):
        return None
    return principal(request, queue, credentials)


ReaderDep = Annotated[Principal | None, Depends(reader)]


def client_address(scope: Mapping[str, Any]) -> str:
    """The address a request came from (its TCP peer; "unknown" without one)."""
    client = scope.get("client")
    return str(client[0]) if client else "unknown"
