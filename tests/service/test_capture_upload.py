"""POST /v1/jobs/capture: the user's own capture as a multipart upload, checked at submit, stored as the job's
input and fetched by the Gaussian stage's worker; every refusal names its field (413 / 422 ``capture``)."""

from __future__ import annotations

import hashlib
import io
import json
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from fastapi.testclient import TestClient

from api.main import create_app
from tests.service.conftest import LOCAL_CLIENT, make_settings

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "guidance"))

from garment_fixtures import skirt_tube  # noqa: E402


@pytest.fixture(scope="module")
def capture_bytes() -> dict[str, bytes]:
    """A small synthetic capture of a pleated skirt (with floaters and a floor), a room without it, and none."""
    import tempfile

    from pipeline.guidance.capture.io import subset
    from pipeline.guidance.capture.synthetic import CaptureRecipe, pleated_skirt, synthetic_capture
    from pipeline.render.splat_ply import SplatCloud, write_splat_ply

    verts, _, openings = skirt_tube()
    cloud, info = synthetic_capture(pleated_skirt(verts, openings["waist"], openings["hem"]),
                                    CaptureRecipe(gaussians=3000, sh_degree=1))
    empty = SplatCloud(torch.zeros(0, 3), torch.zeros(0, 4), torch.ones(0, 3), torch.zeros(0), torch.zeros(0, 1, 3))
    out = {}
    with tempfile.TemporaryDirectory() as folder:
        for name, part in {"good": cloud, "room": subset(cloud, np.arange(info["surface"], len(cloud))),
                           "empty": empty}.items():
            path = Path(folder) / f"{name}.ply"
            write_splat_ply(path, part)
            out[name] = path.read_bytes()
    return out


@pytest.fixture
def api(embedded_config):
    with TestClient(create_app(make_settings({**embedded_config, "max_capture_bytes": 600_000})),
                    client=LOCAL_CLIENT) as client:
        yield client


def _upload(client: TestClient, payload: bytes, job: dict | None = None, name: str = "scan.ply"):
    job = job or {"prompt": "a red pleated skirt", "options": {"guidance": "capture"}}
    return client.post("/v1/jobs/capture", data={"job": json.dumps(job)},
                       files={"capture": (name, io.BytesIO(payload), "application/octet-stream")})


def _job_count(client: TestClient) -> int:
    return len(client.get("/v1/jobs", params={"limit": 100}).json()["items"])


def test_a_capture_is_stored_as_the_jobs_input_and_reaches_the_splats_stage(api, capture_bytes, tmp_path):
    from worker.execute import StageExecution
    from worker.store import make_store

    response = _upload(api, capture_bytes["good"], {"prompt": "a red pleated skirt", "seed": 2, "options": {
        "guidance": "capture", "capture.up": "+y", "capture.offset_m": "0,0.01,0"}})
    assert response.status_code == 202, response.text
    job = response.json()
    assert job["options"] == {"guidance": "capture", "capture": "capture.ply", "capture.up": "+y",
                                        "capture.offset_m": "0,0.01,0"}
    settings = api.app.state.settings
    stage = StageExecution(settings, make_store(settings), job["id"], "splats", "test")
    stage._fetch_inputs(tmp_path)  # what the splats stage's worker finds in its folder
    fetched = (tmp_path / "capture.ply").read_bytes()
    assert hashlib.sha256(fetched).hexdigest() == hashlib.sha256(capture_bytes["good"]).hexdigest()
    deform = StageExecution(settings, make_store(settings), job["id"], "template", "test")
    deform._fetch_inputs(tmp_path / "template")  # a stage that does not read it does not get it
    assert not (tmp_path / "template" / "capture.ply").exists()


@pytest.mark.parametrize(("which", "words"), [
    ("text", "capture: expected a 3D Gaussian splat"),
    ("empty", "capture: the PLY holds no Gaussians"),
    ("room", "capture: no garment-sized object"),
])
def test_bad_captures_are_refused_naming_capture_and_nothing_is_kept(api, capture_bytes, which, words):
    before = _job_count(api)
    payload = b"solid\nfacet normal 0 0 1\n" if which == "text" else capture_bytes[which]
    response = _upload(api, payload)
    assert response.status_code == 422, response.text
    error = response.json()["error"]
    assert error["field"] == "capture" and words in error["message"]
    assert _job_count(api) == before
    data = Path(api.app.state.settings.data_dir)
    assert not any(p.name.startswith("capture") for p in data.rglob("*"))


def test_an_oversized_capture_is_refused_with_413_naming_capture(api):
    response = _upload(api, b"ply\n" + b"\0" * 700_000)
    assert response.status_code == 413
    error = response.json()["error"]
    assert error["field"] == "capture" and "GARMENTDREAMER_MAX_CAPTURE_BYTES" in error["message"]


def test_capture_guidance_without_a_file_and_bad_options_are_refused(api, capture_bytes):
    response = api.post("/v1/jobs", json={"prompt": "a red skirt", "options": {"guidance": "capture"}})
    assert response.status_code == 422 and response.json()["error"]["field"] == "capture"
    assert "/v1/jobs/capture" in response.json()["error"]["message"]
    response = api.post("/v1/jobs", json={"prompt": "a red skirt", "options": {"capture": "/etc/passwd"}})
    assert response.status_code == 422 and response.json()["error"]["field"] == "options.capture"
    response = _upload(api, capture_bytes["good"], {"prompt": "a red skirt", "options": {"guidance": "embedded"}})
    assert response.status_code == 422 and response.json()["error"]["field"] == "capture"
    response = _upload(api, capture_bytes["good"], {"prompt": "a red skirt",
                                                    "options": {"guidance": "capture", "capture.up": "sideways"}})
    assert response.status_code == 422 and response.json()["error"]["field"] == "options.capture.up"
    response = _upload(api, capture_bytes["good"], {"prompt": "", "options": {"guidance": "capture"}})
    assert response.status_code == 422 and response.json()["error"]["field"] == "job.prompt"


def test_the_sdk_uploads_a_capture_with_the_job(embedded_settings, live_server, capture_bytes, tmp_path):
    from garmentdreamer_client import Client
    from garmentdreamer_client.errors import ApiError

    path = tmp_path / "my-skirt.ply"
    path.write_bytes(capture_bytes["good"])
    with live_server(embedded_settings) as server, Client(server.url) as client:
        job = client.submit("a red pleated skirt", until="deform", capture=path)
        assert job.options == {"guidance": "capture", "capture": "capture.ply", "until": "deform"}
        client.cancel(job.id)
        path.write_bytes(b"not a splat")
        with pytest.raises(ApiError) as err:
            client.submit("a red pleated skirt", capture=path)
        assert err.value.status == 422 and err.value.field == "capture"
