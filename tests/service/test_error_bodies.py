"""Every answer has the error shape and a request id; server exception text stays in the log, not the body."""

from __future__ import annotations

import logging
import re

from fastapi.testclient import TestClient
from sqlalchemy import update

from api.main import create_app
from pipeline.stage import JobParams
from tests.service.conftest import LOCAL_CLIENT, make_settings
from tests.service.servers import free_port
from worker import jobs
from worker.db import Job, session_scope
from worker.execute import StageExecution, TransientError, give_up_stage
from worker.settings import Settings
from worker.store import make_store

HEX_ID = re.compile(r"[0-9a-f]{32}")


def test_every_response_carries_a_request_id_taken_from_the_client_when_sane(client):
    echoed = client.get("/v1/jobs", headers={"X-Request-ID": "trace-42.a:b"})
    assert echoed.status_code == 200 and echoed.headers["x-request-id"] == "trace-42.a:b"
    for insane in ("has space", "x" * 200, "line\tbreak", "-starts-with-dash"):
        fresh = client.get("/v1/jobs", headers={"X-Request-ID": insane})
        assert HEX_ID.fullmatch(fresh.headers["x-request-id"]), insane
    ids = {client.get(path).headers["x-request-id"] for path in ("/healthz", "/v1/jobs", "/v1/jobs/nope", "/nope")}
    assert len(ids) == 4 and all(HEX_ID.fullmatch(i) for i in ids)
    refused = client.post("/v1/jobs", json={"prompt": ""})
    assert refused.status_code == 422 and "x-request-id" in refused.headers


def test_unknown_paths_and_methods_answer_the_error_shape(client):
    missing = client.get("/v1/nothing-here")
    assert missing.status_code == 404 and missing.json()["error"]["code"] == "not_found"
    bad_id = client.get("/v1/jobs/nope")
    assert bad_id.status_code == 404 and bad_id.json()["error"] == {"code": "not_found", "message": "no such job"}


def test_an_unhandled_error_answers_the_error_shape_and_logs_the_details(embedded_config, caplog):
    # a database that is not there: every job route fails inside SQLAlchemy
    dead = Settings(**{**embedded_config, "database_url": f"postgresql+psycopg2://nobody@127.0.0.1:{free_port()}/x"})
    with TestClient(create_app(dead), client=LOCAL_CLIENT, raise_server_exceptions=False) as client:
        with caplog.at_level(logging.ERROR):
            response = client.get("/v1/jobs", headers={"X-Request-ID": "report-me"})
    assert response.status_code == 500 and response.headers["content-type"] == "application/json"
    error = response.json()["error"]
    assert error["code"] == "internal_error" and "report-me" in error["message"]
    assert response.headers["x-request-id"] == "report-me"
    assert "OperationalError" not in response.text and "127.0.0.1" not in response.text
    logged = [r for r in caplog.records if r.name == "api.server_errors" and r.exc_info]
    assert logged and logged[0].request_id == "report-me"
    assert "request_id=report-me" in caplog.text and "OperationalError" in caplog.text


def test_log_lines_written_while_answering_carry_the_request_id(embedded_config, caplog):
    settings = make_settings({**embedded_config, "broker_url": f"redis://127.0.0.1:{free_port()}/0"})
    with TestClient(create_app(settings), client=LOCAL_CLIENT) as client:
        with caplog.at_level(logging.WARNING):
            client.get("/readyz", headers={"X-Request-ID": "ready-1"})
    mine = [r for r in caplog.records if r.name.startswith("api.")]
    assert mine and {r.request_id for r in mine} == {"ready-1"}
    assert all(line.startswith("request_id=ready-1 ") for line in caplog.text.splitlines()
               if "readiness check" in line)


def test_readyz_names_the_failing_part_without_server_exception_text(embedded_config):
    port = free_port()
    settings = make_settings({**embedded_config, "broker_url": f"redis://127.0.0.1:{port}/0"})
    with TestClient(create_app(settings), client=LOCAL_CLIENT) as client:
        ready = client.get("/readyz")
    assert ready.status_code == 503
    assert ready.json()["checks"] == {"database": "ok", "broker": "error", "store": "ok"}
    assert str(port) not in ready.text and "Error" not in ready.text


def test_a_crashing_stage_fails_the_job_without_showing_the_exception(embedded_settings, caplog):
    url = embedded_settings.resolved_database_url()
    with session_scope(url) as session:
        job = jobs.create_job(session, owner="anonymous", params=JobParams(prompt="a red t-shirt"),
                              idempotency_key=None)
        # options that are not an object make the stage's set-up raise an error nobody expects
        session.execute(update(Job).where(Job.id == job.id).values(
            params={**job.params, "options": ["/srv/private/path"]}))
        job_id = job.id
    with caplog.at_level(logging.ERROR):
        StageExecution(embedded_settings, make_store(embedded_settings), job_id, "parse", worker="w@test").run()
    with session_scope(url) as session:
        error = jobs.error_of(jobs.job_by_id(session, job_id))  # what the job's body and its events show
    assert error["code"] == "internal_error" and error["stage"] == "parse"
    assert "parse" in error["message"] and "log" in error["message"]
    assert "Error" not in error["message"] and "sequence" not in error["message"]
    assert "crashed" in caplog.text and "ValueError" in caplog.text


def test_a_job_failed_for_an_unreachable_server_does_not_name_its_host(embedded_settings, caplog):
    url = embedded_settings.resolved_database_url()
    with session_scope(url) as session:
        job_id = jobs.create_job(session, owner="anonymous", params=JobParams(prompt="a red t-shirt"),
                                 idempotency_key=None).id
    with caplog.at_level(logging.ERROR):
        give_up_stage(embedded_settings, job_id, "parse",
                      TransientError("Could not connect to the endpoint URL: http://s3.internal:8333/bucket"))
    with session_scope(url) as session:
        error = jobs.error_of(jobs.job_by_id(session, job_id))
    assert error["code"] == "service_unavailable" and "resubmit" in error["message"]
    assert "s3.internal" not in error["message"] and "s3.internal" in caplog.text
