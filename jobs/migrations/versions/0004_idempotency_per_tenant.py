"""Idempotency keys per tenant: one tenant's key no longer blocks or probes another's.

Revision ID: 0004
Revises: 0003
"""

from __future__ import annotations

from alembic import op

revision = "0004"
down_revision = "0003"

# the first revision's unnamed UNIQUE (idempotency_key): PostgreSQL named it itself;
# on SQLite the batch copy names it by this convention to drop it
UNIQUE_NAME = {"postgresql": "jobs_idempotency_key_key"}
CONVENTION = {"uq": "uq_%(table_name)s_%(column_0_name)s"}


def upgrade() -> None:
    name = UNIQUE_NAME.get(op.get_bind().dialect.name, "uq_jobs_idempotency_key")
    with op.batch_alter_table("jobs", naming_convention=CONVENTION) as jobs:
        jobs.drop_constraint(name, type_="unique")
        jobs.create_index("ix_jobs_tenant_idempotency", ["tenant", "idempotency_key"], unique=True)


def downgrade() -> None:
    name = UNIQUE_NAME.get(op.get_bind().dialect.name, "uq_jobs_idempotency_key")
    with op.batch_alter_table("jobs", naming_convention=CONVENTION) as jobs:
        jobs.drop_index("ix_jobs_tenant_idempotency")
        jobs.create_unique_constraint(name, ["idempotency_key"])
