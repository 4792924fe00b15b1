"""Tenants' catalogs (each version a zip, named by its content), and the catalog version
each job runs on.

Revision ID: 0005
Revises: 0004
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0005"
down_revision = "0004"


def upgrade() -> None:
    op.create_table(
        "catalog_versions",
        sa.Column("tenant", sa.String(), nullable=False),
        sa.Column("name", sa.String(), nullable=False),
        sa.Column("version", sa.String(), nullable=False),
        sa.Column("description", sa.String(), nullable=False),
        sa.Column("currency", sa.String(), nullable=False),
        sa.Column("extends", sa.String(), nullable=True),
        sa.Column("part_count", sa.Integer(), nullable=False),
        sa.Column("size_bytes", sa.Integer(), nullable=False),
        sa.Column("created_at", sa.Float(), nullable=False),
        sa.Column("data", sa.LargeBinary(), nullable=False),
        sa.PrimaryKeyConstraint("tenant", "name", "version"),
    )
    op.create_index(
        "ix_catalog_versions_tenant_name", "catalog_versions", ["tenant", "name", "created_at"]
    )
    with op.batch_alter_table("jobs") as jobs:
        jobs.add_column(sa.Column("catalog_version", sa.String(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("jobs") as jobs:
        jobs.drop_column("catalog_version")
    op.drop_index("ix_catalog_versions_tenant_name", "catalog_versions")
    op.drop_table("catalog_versions")
