"""A simulated unit's truth: its drawn parameters and the coefficients its simulation embodies.

Revision ID: 0003
Revises: 0002
"""

import sqlalchemy as sa
from alembic import op

revision = "0003"
down_revision = "0002"
branch_labels = None
depends_on = None


def upgrade() -> None:
    """Add the truth of simulated units (NULL for real ones, and for every unit stored before)."""
    with op.batch_alter_table("units") as batch:
        batch.add_column(sa.Column("truth", sa.Text))


def downgrade() -> None:
    """Remove the truth."""
    with op.batch_alter_table("units") as batch:
        batch.drop_column("truth")
