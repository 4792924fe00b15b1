"""API keys: each acts for a tenant, an admin's for all; the database keeps their hashes."""

from __future__ import annotations

import hashlib
import secrets
import time
import uuid
from collections.abc import Callable
from typing import NamedTuple

from sqlalchemy import Engine
from sqlmodel import Session, col, select

from jobs.db import ApiKey


class KeyInfo(NamedTuple):
    """A key as listed: its id (what `revoke` takes), tenant, admin flag and when it was
    made (s since the epoch); never the key, which is not stored."""

    id: str
    tenant: str
    admin: bool
    created_at: float


class Principal(NamedTuple):
    """Whom a key acts for: its tenant, and whether it is an admin's."""

    tenant: str
    admin: bool


def key_hash(key: str) -> str:
    """The stored form of an API key (SHA-256: keys are random, 256 bits)."""
    return hashlib.sha256(key.encode()).hexdigest()


class KeyStore:
    """The API keys of a database (``engine``), with a clock (s since the epoch)."""

    def __init__(self, engine: Engine, clock: Callable[[], float] = time.time) -> None:
        self.engine, self.clock = engine, clock

    def create(self, tenant: str, admin: bool = False) -> str:
        """A new API key for ``tenant`` (returned once; only its hash is kept)."""
        key = "ak_" + secrets.token_urlsafe(32)
        with Session(self.engine) as session:
            session.add(
                ApiKey(
                    id=uuid.uuid4().hex,
                    key_hash=key_hash(key),
                    tenant=tenant,
                    admin=admin,
                    created_at=self.clock(),
                )
            )
            session.commit()
        return key

    def principal(self, key: str) -> Principal | None:
        """Whom a key acts for, or None for a key the database does not know."""
        with Session(self.engine) as session:
            row = session.exec(select(ApiKey).where(ApiKey.key_hash == key_hash(key))).first()
        return None if row is None else Principal(row.tenant, row.admin)

    def list(self) -> list[KeyInfo]:
        """Every key, oldest first."""
        with Session(self.engine) as session:
            rows = session.exec(
                select(ApiKey).order_by(col(ApiKey.created_at), col(ApiKey.id))
            ).all()
        return [KeyInfo(r.id, r.tenant, r.admin, r.created_at) for r in rows]

    def revoke(self, key_id: str) -> KeyInfo | None:
        """Delete the key ``key_id`` (requests with it get 401 from then on); the key as
        it was, or None when no key has that id."""
        with Session(self.engine) as session:
            row = session.get(ApiKey, key_id)
            if row is None:
                return None
            info = KeyInfo(row.id, row.tenant, row.admin, row.created_at)
            session.delete(row)
            session.commit()
        return info

    def any(self) -> bool:
        """Whether any API key exists (without one, a loopback server runs open)."""
        with Session(self.engine) as session:
            return session.exec(select(ApiKey.id).limit(1)).first() is not None
