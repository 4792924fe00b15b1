"""Who is asking: API keys (``Authorization: Bearer KEY``) and the tenant each acts for.

With no key in the database the server is open: every request acts for the default
tenant, as an admin (the README's first command, on loopback). Once a key exists, every
request to the jobs and evaluations needs one: without it 401, with another tenant's job
404, and an admin key sees every tenant's jobs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends, Header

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


def principal(queue: QueueDep, authorization: Annotated[str | None, Header()] = None) -> Principal:
    """The request's principal, or a 401 problem."""
    challenge = {"WWW-Authenticate": 'Bearer realm="armsynth"'}
    if authorization is None:
        if not queue.has_keys():
            return Principal(OPEN_TENANT, admin=True)
        raise Problem(
            401,
            "Unauthorized",
            "an API key is needed: Authorization: Bearer KEY",
            headers=challenge,
        )
    scheme, _, key = authorization.partition(" ")
    found = queue.principal(key.strip()) if scheme.lower() == "bearer" else None
    if found is None:
        raise Problem(401, "Unauthorized", "the API key is not valid", headers=challenge)
    return Principal(*found)


PrincipalDep = Annotated[Principal, Depends(principal)]
