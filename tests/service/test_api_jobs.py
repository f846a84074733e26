"""API v1 without a worker: submit, read, list, cancel, idempotency, validation (422), limits (429), auth."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from api.main import create_app
from tests.service.conftest import LOCAL_CLIENT, make_settings


def test_submit_returns_queued_job_with_position_and_plan(client):
    first = client.post("/v1/jobs", json={"prompt": "a red t-shirt", "seed": 7})
    second = client.post("/v1/jobs", json={"prompt": "a blue skirt", "options": {"until": "template"}})
    assert first.status_code == 202 and second.status_code == 202
    body = first.json()
    assert body["state"] == "queued" and body["seed"] == 7 and body["preset"] == "draft"
    assert first.headers["location"] == f"/v1/jobs/{body['id']}"
    assert [s["name"] for s in body["stages"]][0] == "parse"
    assert body["stages"][0]["state"] == "queued" and body["stages"][1]["state"] == "pending"
    assert client.get(f"/v1/jobs/{body['id']}").json()["queue_position"] == 1
    assert client.get(f"/v1/jobs/{second.json()['id']}").json()["queue_position"] == 2
    assert second.json()["options"] == {"until": "template"}


def test_list_is_newest_first_with_cursor_and_state_filter(client):
    ids = [client.post("/v1/jobs", json={"prompt": f"a t-shirt number {i}"}).json()["id"] for i in range(3)]
    client.post(f"/v1/jobs/{ids[0]}/cancel")
    page = client.get("/v1/jobs", params={"limit": 2}).json()
    assert [j["id"] for j in page["items"]] == [ids[2], ids[1]]
    rest = client.get("/v1/jobs", params={"limit": 2, "cursor": page["next_cursor"]}).json()
    assert [j["id"] for j in rest["items"]] == [ids[0]] and rest["next_cursor"] is None
    canceled = client.get("/v1/jobs", params={"state": "canceled"}).json()["items"]
    assert [j["id"] for j in canceled] == [ids[0]]


def test_cancel_queued_job_ends_it_and_its_stages(client):
    job = client.post("/v1/jobs", json={"prompt": "a green hoodie"}).json()
    canceled = client.post(f"/v1/jobs/{job['id']}/cancel").json()
    assert canceled["state"] == "canceled" and canceled["error"]["code"] == "canceled"
    assert {s["state"] for s in canceled["stages"]} == {"canceled"}
    assert canceled["queue_position"] is None
    again = client.post(f"/v1/jobs/{job['id']}/cancel")
    assert again.status_code == 200 and again.json()["state"] == "canceled"


def test_idempotency_key_returns_the_same_job(client):
    headers = {"Idempotency-Key": "order-42"}
    first = client.post("/v1/jobs", json={"prompt": "a red t-shirt"}, headers=headers).json()
    second = client.post("/v1/jobs", json={"prompt": "a red t-shirt"}, headers=headers)
    assert second.status_code == 202 and second.json()["id"] == first["id"]
    assert len(client.get("/v1/jobs").json()["items"]) == 1
    other = client.post("/v1/jobs", json={"prompt": "a blue t-shirt"}, headers=headers)
    assert other.status_code == 409 and other.json()["error"]["field"] == "Idempotency-Key"


@pytest.mark.parametrize(
    ("body", "field", "words"),
    [
        ({"prompt": ""}, "prompt", "empty"),
        ({"prompt": "   "}, "prompt", "empty"),
        ({"prompt": "a" * 501}, "prompt", "at most 500"),
        ({"prompt": 12}, "prompt", "string"),
        ({"prompt": ["a", "shirt"]}, "prompt", "string"),
        ({}, "prompt", "required"),
        ({"prompt": "a shirt", "preset": "ultra"}, "preset", "draft"),
        ({"prompt": "a shirt", "seed": -1}, "seed", "greater than or equal"),
        ({"prompt": "a shirt", "seed": 2**31}, "seed", "less than or equal"),
        ({"prompt": "a shirt", "seed": "3"}, "seed", "integer"),
        ({"prompt": "a shirt", "options": {"colour": "red"}}, "options.colour", "unknown field"),
        ({"prompt": "a shirt", "options": {"until": "nope"}}, "options.until", "unknown stage"),
        ({"prompt": "a shirt", "priority": 1}, "priority", "unknown field"),
    ],
)
def test_bad_submissions_get_422_naming_the_field(client, body, field, words):
    response = client.post("/v1/jobs", json=body)
    assert response.status_code == 422
    error = response.json()["error"]
    assert error["field"] == field
    assert error["message"].startswith(f"{field}: ") and words in error["message"]


def test_bad_list_parameters_get_422(client):
    assert client.get("/v1/jobs", params={"state": "sleeping"}).json()["error"]["field"] == "state"
    assert client.get("/v1/jobs", params={"limit": 0}).json()["error"]["field"] == "limit"
    assert client.get("/v1/jobs", params={"cursor": "abc"}).json()["error"]["field"] == "cursor"


def test_active_job_limit_answers_429_with_retry_after(embedded_config):
    settings = make_settings({**embedded_config, "max_active_jobs_per_key": 2})
    with TestClient(create_app(settings), client=LOCAL_CLIENT) as client:
        ids = [client.post("/v1/jobs", json={"prompt": "a red t-shirt"}).json()["id"] for _ in range(2)]
        refused = client.post("/v1/jobs", json={"prompt": "a red t-shirt"})
        assert refused.status_code == 429 and int(refused.headers["retry-after"]) >= 1
        assert refused.json()["error"]["code"] == "too_many_active_jobs"
        client.post(f"/v1/jobs/{ids[0]}/cancel")
        assert client.post("/v1/jobs", json={"prompt": "a red t-shirt"}).status_code == 202


def test_request_rate_limit_answers_429_with_retry_after(embedded_config):
    settings = make_settings({**embedded_config, "rate_limit_per_minute": 5, "api_keys": "key-a,key-b"})
    with TestClient(create_app(settings), client=LOCAL_CLIENT) as client:
        a = {"Authorization": "Bearer key-a"}
        codes = [client.get("/v1/jobs", headers=a).status_code for _ in range(6)]
        assert codes == [200] * 5 + [429]
        limited = client.get("/v1/jobs", headers=a)
        assert limited.json()["error"]["code"] == "rate_limited"
        assert 1 <= int(limited.headers["retry-after"]) <= 12  # one token refills in 60/5 = 12 s
        assert client.get("/v1/jobs", headers={"Authorization": "Bearer key-b"}).status_code == 200


def test_keys_never_see_each_others_jobs_or_artifacts(embedded_config):
    settings = make_settings({**embedded_config, "api_keys": "key-a,key-b"})
    with TestClient(create_app(settings), client=LOCAL_CLIENT) as client:
        a, b = {"Authorization": "Bearer key-a"}, {"Authorization": "Bearer key-b"}
        assert client.post("/v1/jobs", json={"prompt": "a red t-shirt"}).status_code == 401
        assert client.get("/v1/jobs", headers={"Authorization": "Bearer nope"}).status_code == 401
        job_id = client.post("/v1/jobs", json={"prompt": "a red t-shirt"}, headers=a).json()["id"]
        for path in (f"/v1/jobs/{job_id}", f"/v1/jobs/{job_id}/artifacts", f"/v1/jobs/{job_id}/events",
                     f"/v1/jobs/{job_id}/artifacts/garment.glb"):
            assert client.get(path, headers=b).status_code == 404, path
        assert client.post(f"/v1/jobs/{job_id}/cancel", headers=b).status_code == 404
        assert client.get("/v1/jobs", headers=b).json()["items"] == []
        assert [j["id"] for j in client.get("/v1/jobs", headers=a).json()["items"]] == [job_id]
        assert client.get(f"/v1/jobs/{job_id}", headers=a).json()["state"] == "queued"


def test_artifact_names_cannot_leave_the_job(client):
    job_id = client.post("/v1/jobs", json={"prompt": "a red t-shirt"}).json()["id"]
    for name in ("..%2F..%2Fjobs.sqlite3", "parse/..%2F..%2Fx", "a/b/c", "%2Fetc%2Fpasswd", ".hidden"):
        response = client.get(f"/v1/jobs/{job_id}/artifacts/{name}")
        assert response.status_code == 422, name
        assert response.json()["error"]["field"] == "name"
    assert client.get(f"/v1/jobs/{job_id}/artifacts/garment.glb").status_code == 404


def test_health_ready_and_metrics(client):
    assert client.get("/healthz").json() == {"status": "ok"}
    ready = client.get("/readyz")
    assert ready.status_code == 200 and ready.json()["checks"] == {"database": "ok", "broker": "ok", "store": "ok"}
    client.post("/v1/jobs", json={"prompt": "a red t-shirt"})
    text = client.get("/metrics").text
    assert 'garmentdreamer_jobs{state="queued"} 1.0' in text
    assert 'garmentdreamer_queue_depth{queue="cpu"} 1.0' in text


def test_readyz_reports_an_unreachable_broker(embedded_config):
    settings = make_settings({**embedded_config, "broker_url": "redis://127.0.0.1:1/0"})
    with TestClient(create_app(settings), client=LOCAL_CLIENT) as client:
        ready = client.get("/readyz")
        assert ready.status_code == 503
        assert ready.json()["checks"]["broker"].startswith("error") and ready.json()["checks"]["database"] == "ok"


def test_missing_static_folders_serve_404_not_500(client):
    assert client.get("/").status_code == 404
    assert client.get("/vendor/three/build/three.module.js").status_code == 404
    assert client.get("/vendor/spark/spark.module.js").status_code == 404
    assert client.get("/docs").status_code == 200
    paths = client.get("/openapi.json").json()["paths"]
    assert {"/v1/jobs", "/v1/jobs/{job_id}", "/v1/jobs/{job_id}/events", "/v1/jobs/{job_id}/cancel",
            "/v1/jobs/{job_id}/artifacts", "/v1/jobs/{job_id}/artifacts/{name}", "/healthz", "/readyz",
            "/metrics"} <= set(paths)


def test_static_viewer_three_and_spark_are_served(embedded_config, tmp_path):
    web, three, spark = tmp_path / "web", tmp_path / "three", tmp_path / "spark"
    (three / "build").mkdir(parents=True)
    web.mkdir()
    spark.mkdir()
    (web / "index.html").write_text("<html>viewer</html>")
    (three / "build" / "three.module.js").write_text("export const REVISION = '1';")
    (spark / "spark.module.js").write_text("export class SplatMesh {}")
    settings = make_settings({**embedded_config, "web_dir": str(web), "three_dir": str(three),
                              "spark_dir": str(spark)})
    with TestClient(create_app(settings), client=LOCAL_CLIENT) as client:
        assert client.get("/").text == "<html>viewer</html>"
        assert "REVISION" in client.get("/vendor/three/build/three.module.js").text
        assert "SplatMesh" in client.get("/vendor/spark/spark.module.js").text
        assert client.get("/v1/jobs").status_code == 200


def test_choices_list_what_submit_accepts(client):
    choices = client.get("/v1/choices").json()
    assert choices["default_preset"] in choices["presets"]
    for preset in choices["presets"]:
        assert client.post("/v1/jobs", json={"prompt": "a red t-shirt", "preset": preset}).status_code == 202
    for stage in choices["until_stages"]:
        body = {"prompt": "a red t-shirt", "options": {"until": stage}}
        assert client.post("/v1/jobs", json=body).status_code in (202, 429)  # 429: the active-job limit


def _model_folders(tmp_path, monkeypatch) -> None:
    """Local model folders for the model plug-ins (a diffusers folder is one with model_index.json), so this
    deployment offers them (worker.plugins); their stages are not run here."""
    for env in ("GARMENTDREAMER_SD_MODEL_DIR", "GARMENTDREAMER_MARIGOLD_MODEL_DIR"):
        folder = tmp_path / env.lower()
        folder.mkdir()
        (folder / "model_index.json").write_text("{}")
        monkeypatch.setenv(env, str(folder))


def test_choices_list_the_plugins_and_motions_submit_accepts(client, tmp_path, monkeypatch):
    _model_folders(tmp_path, monkeypatch)
    from pipeline.drape.motion import MOTIONS
    from pipeline.guidance.registry import GUIDANCE
    from pipeline.normals.registry import NORMALS

    choices = client.get("/v1/choices").json()
    assert choices["guidance"][0] == "embedded" and set(choices["guidance"]) == set(GUIDANCE.names())
    assert choices["normals"][0] == "embedded" and set(choices["normals"]) == set(NORMALS.names())
    assert choices["motions"] == list(MOTIONS)
    for key, values in (("guidance", choices["guidance"]), ("normals", choices["normals"])):
        for value in values:
            response = client.post("/v1/jobs", json={"prompt": "a red skirt", "options": {key: value}})
            if value == "capture":  # a capture comes with its file, on the upload route
                assert response.status_code == 422 and "/v1/jobs/capture" in response.text, response.text
                continue
            assert response.status_code in (202, 429), response.text
    for motion in choices["motions"]:
        options = {"drape": True, "motion": motion}
        if motion == "pose":  # the one motion that needs a pose (refused at submit without one)
            options["pose"] = {"upperarm01.L": [0, -40, 0]}
        response = client.post("/v1/jobs", json={"prompt": "a red skirt", "options": options})
        assert response.status_code in (202, 429), response.text
    refused = client.post("/v1/jobs", json={"prompt": "a red skirt", "options": {"drape": True, "motion": "jog"}})
    assert refused.status_code == 422 and refused.json()["error"]["field"] == "options.motion"


def test_drape_options_plan_the_drape_stage(client):
    body = {"prompt": "a red skirt", "options": {"drape": True, "motion": "arms_raised", "body": {"height": 0.7}}}
    job = client.post("/v1/jobs", json=body).json()
    names = [s["name"] for s in job["stages"]]
    assert names.index("drape") == names.index("export") - 1
    assert job["options"] == {"drape": True, "motion": "arms_raised", "body": {"height": 0.7}}
    plain = client.post("/v1/jobs", json={"prompt": "a red skirt"}).json()
    assert "drape" not in [s["name"] for s in plain["stages"]]


@pytest.mark.parametrize(
    "options, field",
    [
        ({"drape": True, "motion": "dance"}, "options.motion"),
        ({"drape": True, "body": {"height": 1.5}}, "options.body.height"),
        ({"drape": True, "body": {"shoe_size": 0.5}}, "options.body.shoe_size"),
        ({"drape": True, "tightness": 2.0}, "options.tightness"),
    ],
)
def test_bad_drape_options_get_422_naming_the_field(client, options, field):
    response = client.post("/v1/jobs", json={"prompt": "a red skirt", "options": options})
    assert response.status_code == 422 and response.json()["error"]["field"] == field


def test_api_motions_are_the_drape_stage_motions():
    from typing import get_args

    from api.schemas import DrapeMotion
    from pipeline.drape.motion import MOTIONS

    assert set(get_args(DrapeMotion)) == set(MOTIONS)


def test_guidance_and_normals_choices_are_the_plugin_registries():
    from typing import get_args

    from api.schemas import JobOptions
    from pipeline.guidance.registry import GUIDANCE
    from pipeline.normals.registry import NORMALS

    def choices(name: str) -> set[str]:
        return {a for a in get_args(get_args(JobOptions.model_fields[name].annotation)[0])}

    assert choices("guidance") == set(GUIDANCE.names())
    assert choices("normals") == set(NORMALS.names())


def test_guidance_choice_is_validated(client, tmp_path, monkeypatch):
    _model_folders(tmp_path, monkeypatch)
    accepted = client.post("/v1/jobs", json={"prompt": "a red skirt", "options": {"guidance": "diffusion"}})
    assert accepted.status_code == 202 and accepted.json()["options"] == {"guidance": "diffusion"}
    refused = client.post("/v1/jobs", json={"prompt": "a red skirt", "options": {"guidance": "dalle"}})
    assert refused.status_code == 422 and refused.json()["error"]["field"] == "options.guidance"
