"""Finished packages in the database (chunks of their zip), so every host reads them.

Revision ID: 0003
Revises: 0002
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0003"
down_revision = "0002"


def upgrade() -> None:
    op.create_table(
        "package_chunks",
        sa.Column("job_id", sa.String(), nullable=False),
        sa.Column("seq", sa.Integer(), nullable=False),
        sa.Column("data", sa.LargeBinary(), nullable=False),
        sa.PrimaryKeyConstraint("job_id", "seq"),
    )
    with op.batch_alter_table("jobs") as jobs:
        # jobs ended before keep their package_path (a file in the data directory)
        jobs.add_column(sa.Column("package_bytes", sa.Integer(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("jobs") as jobs:
        jobs.drop_column("package_bytes")
    op.drop_table("package_chunks")
