"""Each coefficient's verdict: its p value and whether the data identified it.

Revision ID: 0002
Revises: 0001
"""

import sqlalchemy as sa
from alembic import op

revision = "0002"
down_revision = "0001"
branch_labels = None
depends_on = None


def upgrade() -> None:
    """Add the p value and the verdict; a coefficient stored before has neither (NULL, 'unknown')."""
    with op.batch_alter_table("coefficients") as batch:
        batch.add_column(sa.Column("p_value", sa.Float))
        batch.add_column(sa.Column("verdict", sa.String(16), nullable=False, server_default="unknown"))
    op.create_index("ix_coefficients_term", "coefficients", ["term"])


def downgrade() -> None:
    """Remove the verdicts."""
    op.drop_index("ix_coefficients_term", "coefficients")
    with op.batch_alter_table("coefficients") as batch:
        batch.drop_column("verdict")
        batch.drop_column("p_value")
