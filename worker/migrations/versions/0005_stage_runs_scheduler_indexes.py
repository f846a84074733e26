"""stage runs indexed for the scheduler: its queued runs by (state, queue), not every run of the queue, and its
"last served" by (queue, started_at), one day of starts, not a key's whole history (issue 17, cost per request)

Revision ID: 0005
Revises: 0004
"""

from alembic import op


revision = '0005'
down_revision = '0004'
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.drop_index('ix_stage_runs_state', table_name='stage_runs')
    op.create_index('ix_stage_runs_state_queue', 'stage_runs', ['state', 'queue'], unique=False)
    op.create_index('ix_stage_runs_queue_started_at', 'stage_runs', ['queue', 'started_at'], unique=False)


def downgrade() -> None:
    op.drop_index('ix_stage_runs_queue_started_at', table_name='stage_runs')
    op.drop_index('ix_stage_runs_state_queue', table_name='stage_runs')
    op.create_index('ix_stage_runs_state', 'stage_runs', ['state'], unique=False)
