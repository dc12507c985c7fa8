"""The first schema: units, their calibrations, and each calibration's coefficients.

Revision ID: 0001
Revises:
"""

import sqlalchemy as sa
from alembic import op

revision = "0001"
down_revision = None
branch_labels = None
depends_on = None


def upgrade() -> None:
    """Create the three tables and the indexes a serial's history and a lot's statistics use."""
    op.create_table(
        "units",
        sa.Column("serial", sa.String(128), primary_key=True),
        sa.Column("device", sa.String(128), nullable=False),
        sa.Column("lot", sa.String(128)),
        sa.Column("tags", sa.Text, nullable=False, server_default="[]"),
        sa.Column("first_added", sa.String(40), nullable=False),
    )
    op.create_index("ix_units_lot", "units", ["lot"])
    op.create_table(
        "calibrations",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("serial", sa.String(128), sa.ForeignKey("units.serial"), nullable=False),
        sa.Column("sha256", sa.String(64), nullable=False),
        sa.Column("created", sa.String(40), nullable=False),
        sa.Column("added", sa.String(40), nullable=False),
        sa.Column("station", sa.String(128)),
        sa.Column("device", sa.String(128), nullable=False),
        sa.Column("tfgyro_version", sa.String(32), nullable=False),
        sa.Column("model_version", sa.Integer, nullable=False),
        sa.Column("reference_temperature_c", sa.Float, nullable=False),
        sa.Column("conditions", sa.Text, nullable=False),
        sa.Column("not_identifiable", sa.Text, nullable=False),
        sa.Column("document", sa.Text, nullable=False),
        sa.UniqueConstraint("serial", "sha256", name="uq_calibrations_serial_sha256"),
    )
    op.create_index("ix_calibrations_serial_created", "calibrations", ["serial", "created", "id"])
    op.create_table(
        "coefficients",
        sa.Column("calibration_id", sa.Integer, sa.ForeignKey("calibrations.id"), primary_key=True),
        sa.Column("term", sa.String(32), primary_key=True),
        sa.Column("value", sa.Float, nullable=False),
        sa.Column("sigma", sa.Float, nullable=False),
        sa.Column("unit", sa.String(32), nullable=False),
    )


def downgrade() -> None:
    """Drop everything."""
    op.drop_table("coefficients")
    op.drop_table("calibrations")
    op.drop_table("units")
