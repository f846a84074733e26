"""Fixtures of the service tests: settings on a fresh SQLite folder, PostgreSQL, Redis, S3, workers, live APIs.

Each test session gets its own PostgreSQL database, Redis DB index + key prefix and S3 server, and removes them;
each distributed test gets a PostgreSQL database of its own.
"""

from __future__ import annotations

import os
import random
import uuid
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import pytest
from fastapi.testclient import TestClient

from api.main import create_app
from tests.service.servers import LiveServer, SeaweedS3, WorkerProcess, settings_env
from worker.db import dispose_engine
from worker.migrate import upgrade_database
from worker.settings import Settings

PG_ADMIN_URL = os.environ.get("GARMENTDREAMER_TEST_PG", "postgresql://postgres@127.0.0.1:5432/test")
REDIS_BASE = os.environ.get("GARMENTDREAMER_TEST_REDIS", "redis://127.0.0.1:6379")
LOCAL_CLIENT = ("127.0.0.1", 50000)
"""TestClient's peer address: a loopback one, as the API without keys serves only loopback clients."""


def make_settings(config: dict[str, Any]) -> Settings:
    settings = Settings(**config)
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    upgrade_database(settings.resolved_database_url())
    return settings


@pytest.fixture
def embedded_config(tmp_path: Path) -> dict[str, Any]:
    """Embedded-mode settings (SQLite, local store, filesystem broker) under a fresh folder."""
    return {"data_dir": str(tmp_path / "data"), "web_dir": str(tmp_path / "no-web"),
            "three_dir": str(tmp_path / "no-three"), "spark_dir": str(tmp_path / "no-spark")}


@pytest.fixture
def embedded_settings(embedded_config) -> Settings:
    return make_settings(embedded_config)


@pytest.fixture
def client(embedded_settings) -> TestClient:
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as test_client:
        yield test_client


def _pg_admin():
    import psycopg2

    for url in (PG_ADMIN_URL, PG_ADMIN_URL.replace("postgres@", "root@")):
        try:
            conn = psycopg2.connect(url)
            conn.autocommit = True
            return conn, url
        except psycopg2.OperationalError:
            continue
    pytest.fail(f"PostgreSQL not reachable at {PG_ADMIN_URL} (start it, or set GARMENTDREAMER_TEST_PG)")


@contextmanager
def _fresh_database() -> Iterator[str]:
    """A new PostgreSQL database's URL, dropped on exit."""
    conn, admin_url = _pg_admin()
    name = f"gd_test_{uuid.uuid4().hex[:12]}"
    with conn.cursor() as cur:
        cur.execute(f'CREATE DATABASE "{name}"')
    base = admin_url.rsplit("/", 1)[0].replace("postgresql://", "postgresql+psycopg2://")
    url = f"{base}/{name}"
    try:
        yield url
    finally:
        dispose_engine(url)
        with conn.cursor() as cur:  # FORCE ends the connections still open (a killed worker's, say)
            cur.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
        conn.close()


@pytest.fixture(scope="session")
def pg_url():
    """A fresh PostgreSQL database for this test session, dropped at the end."""
    with _fresh_database() as url:
        yield url


@pytest.fixture
def job_pg_url():
    """A PostgreSQL database of this test alone. A worker sweeps every orphaned or unsent stage in its database,
    so in a shared one it would run what earlier tests left queued (seen: a routing test's workers spent minutes on
    other tests' splats, deform and texture stages, and a metrics count took in their template runs)."""
    with _fresh_database() as url:
        yield url


@pytest.fixture(scope="session")
def redis_url():
    """A Redis DB index and key prefix of this session; its keys are removed at the end."""
    import redis

    index = random.randint(1, 15)
    url = f"{REDIS_BASE}/{index}"
    client = redis.Redis.from_url(url)
    try:
        client.ping()
    except redis.RedisError:
        pytest.fail(f"Redis not reachable at {REDIS_BASE} (start it, or set GARMENTDREAMER_TEST_REDIS)")
    prefix = f"gdtest-{uuid.uuid4().hex[:10]}:"
    yield url, prefix
    for key in client.scan_iter(match=f"{prefix}*", count=500):
        client.delete(key)
    client.close()


@pytest.fixture(scope="session")
def s3_server(tmp_path_factory):
    server = SeaweedS3(tmp_path_factory.mktemp("seaweed"))
    server.start()
    yield server
    server.stop()


@pytest.fixture
def distributed_config(tmp_path, job_pg_url, redis_url, s3_server) -> dict[str, Any]:
    """Settings of the distributed mode: PostgreSQL (a database of the test's own) + Redis broker and fan-out + S3."""
    url, prefix = redis_url
    test_prefix = f"{prefix}{uuid.uuid4().hex[:6]}:"
    return {
        "data_dir": str(tmp_path / "data"),
        "database_url": job_pg_url,
        "broker_url": url,
        "redis_url": url,
        "redis_key_prefix": test_prefix,
        "broker_key_prefix": test_prefix,
        "store": "s3",
        "s3_bucket": "garmentdreamer-test",
        "s3_endpoint_url": s3_server.endpoint,
        "s3_access_key_id": "test",
        "s3_secret_access_key": "test",
        "web_dir": str(tmp_path / "no-web"),
        "three_dir": str(tmp_path / "no-three"),
        "spark_dir": str(tmp_path / "no-spark"),
    }


@pytest.fixture
def start_worker(tmp_path):
    """``start_worker(config, name=...)``: a real worker process for ``config``, stopped after the test."""
    started: list[WorkerProcess] = []

    def start(config: dict[str, Any], name: str = "w1@test", queues: str = "cpu,gpu") -> WorkerProcess:
        worker = WorkerProcess(settings_env(config), tmp_path / f"{name.split('@')[0]}.log", name, queues)
        started.append(worker)
        return worker.start()

    yield start
    for worker in started:
        worker.stop()


@pytest.fixture
def live_server():
    """``live_server(settings)``: the API on a free port (context manager)."""
    return lambda settings: LiveServer(create_app(settings))
