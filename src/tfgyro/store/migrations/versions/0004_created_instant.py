"""Each calibration's creation as an instant (timestamp with time zone, UTC), the order of its history.

The text column ``created`` keeps what the calibration file says (its own offset); ``created_at`` is
that instant in UTC, so that "10:00+02:00" sorts before "09:00+00:00". A stored text without an
offset is taken as UTC, as tfgyro writes it.

Revision ID: 0004
Revises: 0003
"""

from datetime import UTC, datetime

import sqlalchemy as sa
from alembic import op

revision = "0004"
down_revision = "0003"
branch_labels = None
depends_on = None


def upgrade() -> None:
    """Add ``created_at`` and fill it from ``created`` for every calibration stored before."""
    op.add_column("calibrations", sa.Column("created_at", sa.DateTime(timezone=True)))
    table = sa.table("calibrations", sa.column("id", sa.Integer), sa.column("created", sa.String),
                     sa.column("created_at", sa.DateTime(timezone=True)))
    conn = op.get_bind()
    for row in conn.execute(sa.select(table.c.id, table.c.created)).all():
        instant = datetime.fromisoformat(row.created)
        instant = instant.replace(tzinfo=UTC) if instant.tzinfo is None else instant.astimezone(UTC)
        conn.execute(table.update().where(table.c.id == row.id).values(created_at=instant))
    if conn.dialect.name != "sqlite":
        # SQLite changes a column's nullability only by rebuilding the table, which the coefficients'
        # foreign key forbids mid-transaction; there the store writes it on every insert
        op.alter_column("calibrations", "created_at", existing_type=sa.DateTime(timezone=True), nullable=False)
    op.create_index("ix_calibrations_serial_created_at", "calibrations", ["serial", "created_at"])


def downgrade() -> None:
    """Remove the instant (the text column is kept throughout)."""
    op.drop_index("ix_calibrations_serial_created_at", "calibrations")
    with op.batch_alter_table("calibrations") as batch:
        batch.drop_column("created_at")
