"""API keys (only their hashes) and the tenant each job belongs to.

Revision ID: 0002
Revises: 0001
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0002"
down_revision = "0001"


def upgrade() -> None:
    op.create_table(
        "api_keys",
        sa.Column("id", sa.String(), nullable=False),
        sa.Column("key_hash", sa.String(), nullable=False),
        sa.Column("tenant", sa.String(), nullable=False),
        sa.Column("admin", sa.Boolean(), nullable=False),
        sa.Column("created_at", sa.Float(), nullable=False),
        sa.PrimaryKeyConstraint("id"),
        sa.UniqueConstraint("key_hash"),
    )
    with op.batch_alter_table("jobs") as jobs:
        # jobs of the first release belong to the tenant an open server works as
        jobs.add_column(sa.Column("tenant", sa.String(), nullable=False, server_default="default"))
        jobs.create_index("ix_jobs_tenant_created", ["tenant", "created_at"])


def downgrade() -> None:
    with op.batch_alter_table("jobs") as jobs:
        jobs.drop_index("ix_jobs_tenant_created")
        jobs.drop_column("tenant")
    op.drop_table("api_keys")
