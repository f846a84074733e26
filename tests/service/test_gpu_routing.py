"""Issue 17.3: the GPU worker gets the stages that need it, and a model plug-in is offered and accepted only where
a live worker has its model.

Routing runs on real worker processes (Redis + PostgreSQL + S3, as docker-compose runs them): one serving ``cpu``
only, one ``gpu`` only (a CPU machine here; the queue is what is tested, not the device). That ``serve``'s one
embedded worker takes both queues is asserted on the job tests/service/test_cli_service_parity.py runs.
"""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from api.main import create_app
from garmentdreamer_client import Client
from tests.service.conftest import LOCAL_CLIENT, make_settings
from worker import jobs, plugins, routing
from worker.db import WorkerBeat, session_scope, utcnow


def test_a_gpu_stage_runs_on_the_gpu_worker_and_the_rest_on_the_cpu_worker(distributed_config, start_worker,
                                                                             live_server):
    settings = make_settings(distributed_config)
    start_worker(distributed_config, name="cpu@test", queues="cpu")
    start_worker(distributed_config, name="gpu@test", queues="gpu")
    with live_server(settings) as server, Client(server.url) as client:
        job = client.submit("a red t-shirt", seed=0, until="splats")
        final = client.wait(job.id, timeout_s=400)
    assert final.state == "succeeded", final.error
    with session_scope(settings.resolved_database_url()) as session:
        runs = {r.stage: (r.queue, r.worker) for r in jobs.stage_runs(session, job.id)}
    assert runs == {"parse": ("cpu", "cpu@test"), "template": ("cpu", "cpu@test"),
                    "splats": ("gpu", "gpu@test"), "export": ("cpu", "cpu@test")}


def test_without_a_gpu_worker_every_stage_stays_on_its_own_queue():
    assert [routing.queue_for(s, {"cpu"}) for s in ("parse", "splats", "deform", "texture", "export")] == ["cpu"] * 5
    assert [routing.queue_for(s, {"cpu", "gpu"}) for s in ("parse", "splats", "texture")] == ["cpu", "gpu", "gpu"]


def _beat(settings, name: str, offered: list[str]) -> None:
    with session_scope(settings.resolved_database_url()) as session:
        session.merge(WorkerBeat(name=name, queues="gpu", plugins=",".join(offered), seen_at=utcnow()))


def test_a_model_plugin_no_worker_has_is_refused_and_not_offered(embedded_settings, monkeypatch):
    for env in plugins.MODEL_PLUGINS.values():
        monkeypatch.delenv(env, raising=False)
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as client:
        choices = client.get("/v1/choices").json()
        # a capture needs no model folder: the user brings the Gaussians
        assert choices["guidance"] == ["embedded", "capture"] and choices["normals"] == ["embedded"]
        refused = client.post("/v1/jobs", json={"prompt": "a red skirt", "options": {"guidance": "diffusion"}})
        assert refused.status_code == 422
        error = refused.json()["error"]
        assert error["code"] == "plugin_unavailable" and error["field"] == "options.guidance"
        assert "GARMENTDREAMER_SD_MODEL_DIR" in error["message"] and "embedded" in error["message"]
        normals = client.post("/v1/jobs", json={"prompt": "a red skirt", "options": {"normals": "marigold"}})
        assert normals.status_code == 422 and normals.json()["error"]["field"] == "options.normals"
        assert client.post("/v1/jobs", json={"prompt": "a red skirt"}).status_code == 202

        # a live GPU worker that has the Stable Diffusion folder: offered and accepted, though the API has none
        _beat(embedded_settings, "gpu@host", [*plugins.EMBEDDED, "guidance:diffusion"])
        assert client.get("/v1/choices").json()["guidance"] == ["embedded", "diffusion", "capture"]
        accepted = client.post("/v1/jobs", json={"prompt": "a red skirt", "options": {"guidance": "diffusion"}})
        assert accepted.status_code == 202, accepted.text
        assert client.post("/v1/jobs", json={"prompt": "a skirt", "options": {"normals": "marigold"}}).status_code == 422


def test_plugin_folder_variables_are_the_pipelines():
    pytest.importorskip("torch")
    from pipeline.guidance.diffusion.loading import MODEL_DIR_ENV, NORMALS_MODEL_DIR_ENV

    assert plugins.MODEL_PLUGINS == {"guidance:diffusion": MODEL_DIR_ENV, "normals:marigold": NORMALS_MODEL_DIR_ENV}
