"""jobs.preset and jobs.drapes: the scheduler's per-run facts as columns, not JSON read per queued run (issue 17)

Revision ID: 0006
Revises: 0005
"""

import json

from alembic import op
import sqlalchemy as sa


revision = '0006'
down_revision = '0005'
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table('jobs', schema=None) as batch_op:
        batch_op.add_column(sa.Column('preset', sa.String(length=16), nullable=False, server_default='draft'))
        batch_op.add_column(sa.Column('drapes', sa.Boolean(), nullable=False, server_default=sa.false()))
    # the jobs already recorded: their preset and plan as the API wrote them (JSON text on SQLite, json on PG)
    jobs = sa.table('jobs', sa.column('id', sa.String), sa.column('params', sa.JSON), sa.column('plan', sa.JSON),
                    sa.column('preset', sa.String), sa.column('drapes', sa.Boolean))
    connection = op.get_bind()
    for job_id, params, plan in connection.execute(sa.select(jobs.c.id, jobs.c.params, jobs.c.plan)).all():
        params = json.loads(params) if isinstance(params, str) else (params or {})
        plan = json.loads(plan) if isinstance(plan, str) else (plan or [])
        connection.execute(jobs.update().where(jobs.c.id == job_id).values(
            preset=str(params.get('preset', 'draft')), drapes='drape' in plan))


def downgrade() -> None:
    with op.batch_alter_table('jobs', schema=None) as batch_op:
        batch_op.drop_column('drapes')
        batch_op.drop_column('preset')
