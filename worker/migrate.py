"""Bring the job database to the newest schema: ``python -m worker.migrate`` (the api container runs it first)."""

from __future__ import annotations

from pathlib import Path

from alembic import command
from alembic.config import Config

from worker.db import get_engine
from worker.settings import Settings, get_settings
from worker.store import S3Store

ALEMBIC_INI = Path(__file__).with_name("alembic.ini")


def alembic_config(database_url: str) -> Config:
    config = Config(str(ALEMBIC_INI))
    config.attributes["database_url"] = database_url
    return config


def upgrade_database(database_url: str) -> None:
    """Run every migration not yet applied to ``database_url``."""
    engine = get_engine(database_url)
    with engine.begin() as connection:
        config = alembic_config(database_url)
        config.attributes["connection"] = connection
        command.upgrade(config, "head")


def prepare_store(settings: Settings) -> None:
    """Create the S3 bucket if it is missing, with the viewer's CORS rule (the local store makes its folder on
    first write)."""
    if settings.store == "s3":
        origins = [o.strip() for o in settings.s3_cors_origins.split(",") if o.strip()]
        S3Store(settings).ensure_bucket(origins)


if __name__ == "__main__":
    settings = get_settings()
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    upgrade_database(settings.resolved_database_url())
    prepare_store(settings)
    print("database is at the newest schema; store ready")
