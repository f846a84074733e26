"""jobs indexed by (owner, state): the submit's active-job count (and the heavy-job limit) read the key's active
jobs, not its whole history (issue 17, cost per request)

Revision ID: 0007
Revises: 0006
"""

from alembic import op


revision = '0007'
down_revision = '0006'
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_index('ix_jobs_owner_state', 'jobs', ['owner', 'state'], unique=False)


def downgrade() -> None:
    op.drop_index('ix_jobs_owner_state', table_name='jobs')
