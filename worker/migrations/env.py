"""Alembic environment: the URL comes from the caller (``worker.migrate``) or the service settings."""

from __future__ import annotations

from alembic import context
from sqlalchemy import create_engine

from worker.db import Base
from worker.settings import get_settings

config = context.config
url = config.attributes.get("database_url") or get_settings().resolved_database_url()

connection = config.attributes.get("connection")
if connection is not None:
    context.configure(connection=connection, target_metadata=Base.metadata, render_as_batch=True)
    with context.begin_transaction():
        context.run_migrations()
else:
    engine = create_engine(url)
    with engine.connect() as conn:
        context.configure(connection=conn, target_metadata=Base.metadata, render_as_batch=True)
        with context.begin_transaction():
            context.run_migrations()
    engine.dispose()
