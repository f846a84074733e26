"""Limits that protect the worker: per-key caps on heavy (high / drape) work, 429; a job's estimated compute
beyond what the deployment allows, 422. Each answer names the request field to change."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from api.main import create_app
from tests.service.conftest import make_settings
from pipeline.presets import PRESETS
from worker import estimates

A = {"Authorization": "Bearer key-a"}
B = {"Authorization": "Bearer key-b"}


@pytest.fixture
def limited(embedded_config):
    def build(**overrides) -> TestClient:
        return TestClient(create_app(make_settings({**embedded_config, "api_keys": "key-a,key-b", **overrides})))
    return build


def _post(client: TestClient, headers, **body):
    return client.post("/v1/jobs", headers=headers, json={"prompt": "a red t-shirt", **body})


def test_each_key_may_have_one_heavy_job_at_a_time(limited):
    with limited(max_heavy_jobs_per_key=1) as client:
        assert _post(client, A, preset="high").status_code == 202
        again = _post(client, A, preset="high")
        assert again.status_code == 429 and int(again.headers["Retry-After"]) >= 1
        error = again.json()["error"]
        assert error["code"] == "too_many_heavy_jobs" and error["field"] == "preset"
        assert error["message"].startswith("preset: ") and "at most 1" in error["message"]
        drape = _post(client, A, options={"drape": True})
        assert drape.status_code == 429 and drape.json()["error"]["field"] == "options.drape"
        assert _post(client, A, preset="draft").status_code == 202  # light work is not capped by it
        assert _post(client, A, preset="draft", options={"drape": True, "until": "texture"}).status_code == 202
        assert _post(client, B, preset="high").status_code == 202  # another key has its own allowance


def test_a_canceled_heavy_job_frees_the_allowance(limited):
    with limited(max_heavy_jobs_per_key=1) as client:
        job = _post(client, A, preset="high").json()["id"]
        assert _post(client, A, preset="high").status_code == 429
        assert client.post(f"/v1/jobs/{job}/cancel", headers=A).json()["state"] == "canceled"
        assert _post(client, A, preset="high").status_code == 202


def test_a_job_beyond_the_deployments_compute_is_refused_naming_the_option(limited):
    with limited(max_heavy_jobs_per_key=5) as client:
        long_drape = _post(client, A, preset="high", options={"drape": True, "seconds": 10.0, "fps": 60.0})
        assert long_drape.status_code == 422
        error = long_drape.json()["error"]
        assert error["code"] == "job_too_large" and error["field"] == "options.seconds"
        assert "601 frames" in error["message"] and "at most 3600 s" in error["message"]
        assert _post(client, A, preset="high", options={"drape": True, "seconds": 1.0, "fps": 6.0}).status_code == 202

    # high drapes by default, and its 2 s walk on a 25k-vertex budget is then the largest part: leave it out here
    full_high = estimates.job_compute("high", {"drape": False}).seconds
    with limited(max_job_compute_s=full_high - 1) as client:  # same folder: key b, which has no job yet
        refused = _post(client, B, preset="high", options={"drape": False})
        assert refused.status_code == 422 and refused.json()["error"]["field"] == "preset"
        assert "use a lighter preset" in refused.json()["error"]["message"]
        assert _post(client, B, preset="high", options={"until": "template"}).status_code == 202


def test_the_estimate_scales_with_frames_and_the_garment_vertex_budget():
    draft = estimates.job_compute("draft", {"drape": True, "seconds": 2.0, "fps": 24.0})
    high = estimates.job_compute("high", {"drape": True, "seconds": 2.0, "fps": 24.0})
    frames = 49
    assert estimates.drape_frames({"seconds": 2.0, "fps": 24.0}) == frames
    assert estimates.drape_frames({"motion": "walk"}) == frames  # the defaults: a 2 s walk at 24 fps
    per_frame_draft = (draft.parts["options.seconds"] - estimates.default_stage_s("drape", "draft")) / frames
    per_frame_high = (high.parts["options.seconds"] - estimates.default_stage_s("drape", "high")) / frames
    # BENCHMARKS (Drape): 0.21-0.37 s a frame per 1k vertices on 2 cores; the estimate takes 0.4. The garment
    # draped is the deformer's remeshed mesh (edges half as long: 4x the template's vertices, up to its cap)
    assert per_frame_draft == pytest.approx(estimates.DRAPE_FRAME_S_PER_1K_VERTICES * 12)
    assert per_frame_high == pytest.approx(estimates.DRAPE_FRAME_S_PER_1K_VERTICES * 50)
    # a job's draft trousers, 2 s walk: the drape took 166-174 s with 8.8k vertices (3.5 s a frame); the estimate
    # must not be below it (the template's 3k vertices gave 89 s)
    assert draft.parts["options.seconds"] >= 174.0
    # a plan without the deformer would drape the template itself
    assert estimates.draped_vertices(PRESETS["draft"], deforms=False) == 3000
    assert estimates.job_compute("draft", {"until": "template"}).field == "preset"
