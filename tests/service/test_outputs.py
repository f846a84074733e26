"""A finished job lists its main outputs (``outputs`` in the job JSON) with download URLs and their expiry: the
API's own path on the local store (no expiry), presigned URLs on S3 (expiring after ``s3_presign_expiry_s``)."""

from __future__ import annotations

import datetime as dt
import hashlib
import io
import zipfile
from urllib.parse import parse_qs, urlparse

import httpx
import trimesh
from fastapi.testclient import TestClient

from api.main import create_app
from pipeline.stage import JobParams
from tests.service.conftest import LOCAL_CLIENT, make_settings
from worker import jobs
from worker.db import Artifact, session_scope
from worker.execute import StageExecution
from worker.outputs import main_outputs
from worker.store import make_store

EXPORT_OUTPUTS = [("export/garment.glb", "glb"), ("export/garment_obj.zip", "obj_zip"), ("export/garment.obj", "obj"),
                  ("export/garment.mtl", "obj_material"), ("export/preview.png", "preview"),
                  ("template/pattern.json", "pattern_json"), ("template/pattern.svg", "pattern_svg"),
                  ("template/pattern.dxf", "pattern_dxf"), ("template/pattern.pdf", "pattern_pdf")]
"""A job run to export: the GLB first, the sewing pattern's files after the garment's (every template is sewn)."""


def _job(settings, until: str = "template") -> str:
    with session_scope(settings.resolved_database_url()) as session:
        return jobs.create_job(session, owner="anonymous", idempotency_key=None,
                               params=JobParams(prompt="a red t-shirt", seed=0, options={"until": until})).id


def _run_stage(settings, job_id: str, stage: str) -> str | None:
    return StageExecution(settings, make_store(settings), job_id, stage, worker="outputs@test").run()


def _run_all(settings, job_id: str, first: str = "parse") -> None:
    stage: str | None = first
    while stage is not None:
        stage = _run_stage(settings, job_id, stage)


def test_a_finished_job_lists_its_outputs_with_the_apis_download_urls(embedded_settings):
    job_id = _job(embedded_settings)
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as client:
        assert _run_stage(embedded_settings, job_id, "parse") == "template"
        running = client.get(f"/v1/jobs/{job_id}").json()
        assert running["state"] == "running" and running["outputs"] == []  # only an ended job lists them
        _run_all(embedded_settings, job_id, "template")

        body = client.get(f"/v1/jobs/{job_id}").json()
        assert body["state"] == "succeeded"
        assert [(o["name"], o["kind"]) for o in body["outputs"]] == EXPORT_OUTPUTS  # the GLB first
        assert body["retained_until"] is None  # retention is off by default
        for output in body["outputs"]:
            assert output["url"] == f"/v1/jobs/{job_id}/artifacts/{output['name']}"
            assert output["expires_at"] is None  # the API's own URL does not expire
            download = client.get(output["url"])
            assert download.status_code == 200
            assert len(download.content) == output["size"]
            assert hashlib.sha256(download.content).hexdigest() == output["sha256"]
        assert client.get(body["outputs"][0]["url"]).content[:4] == b"glTF"
        listed = client.get("/v1/jobs").json()["items"][0]
        assert listed["id"] == job_id and listed["outputs"] == body["outputs"]


def test_outputs_on_s3_are_presigned_urls_with_their_expiry(distributed_config):
    settings = make_settings({**distributed_config, "s3_presign_expiry_s": 120})
    job_id = _job(settings)
    _run_all(settings, job_id)
    with TestClient(create_app(settings), client=LOCAL_CLIENT) as client:
        before = dt.datetime.now(dt.timezone.utc)
        body = client.get(f"/v1/jobs/{job_id}").json()
        after = dt.datetime.now(dt.timezone.utc)
    assert [(o["name"], o["kind"]) for o in body["outputs"]] == EXPORT_OUTPUTS
    for output in body["outputs"]:
        query = parse_qs(urlparse(output["url"]).query)
        assert output["url"].startswith(settings.s3_endpoint_url) and query["X-Amz-Expires"] == ["120"]
        expires_at = dt.datetime.fromisoformat(output["expires_at"])
        assert before + dt.timedelta(seconds=119) <= expires_at <= after + dt.timedelta(seconds=120)
        content = httpx.get(output["url"]).content  # no API key needed: the URL itself is the permission
        assert len(content) == output["size"] and hashlib.sha256(content).hexdigest() == output["sha256"]


def test_the_obj_zip_output_opens_and_its_obj_loads_with_its_material(embedded_settings, tmp_path):
    """(A textured garment's zip, with its PNGs: tests/export/test_export_texture.py.)"""
    job_id = _job(embedded_settings)
    _run_all(embedded_settings, job_id)
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as client:
        body = client.get(f"/v1/jobs/{job_id}").json()
        output = next(o for o in body["outputs"] if o["kind"] == "obj_zip")
        download = client.get(output["url"])
        obj_alone = client.get(f"/v1/jobs/{job_id}/artifacts/export/garment.obj").content
    assert output["name"] == "export/garment_obj.zip" and download.status_code == 200
    assert hashlib.sha256(download.content).hexdigest() == output["sha256"] and len(download.content) == output["size"]
    archive = zipfile.ZipFile(io.BytesIO(download.content))
    assert archive.testzip() is None
    assert archive.namelist() == ["garment.obj", "garment.mtl"]  # the template has no texture yet
    assert archive.read("garment.obj") == obj_alone  # the same OBJ as the separate download
    archive.extractall(tmp_path / "unzipped")
    mesh = trimesh.load(tmp_path / "unzipped" / "garment.obj", force="mesh", process=False)
    template = trimesh.load(embedded_settings.resolved_store_dir() / "jobs" / job_id / "template" / "template.ply",
                            force="mesh", process=False)
    assert len(mesh.faces) == len(template.faces) > 1000
    colour = mesh.visual.material.main_color[:3]  # garment.mtl's Kd, found beside the OBJ after unzipping
    assert colour[0] > 2 * max(colour[1], colour[2])  # a red t-shirt


def _artifact(name: str, preview: bool = False) -> Artifact:
    stage, file = name.split("/")
    return Artifact(job_id="j", name=name, stage=stage, file=file, key=f"jobs/j/{name}", size_bytes=1, sha256="0" * 64,
                    content_type="application/octet-stream", preview=preview)


def test_outputs_pick_the_files_a_user_downloads_in_a_fixed_order():
    stored = [_artifact(n) for n in ("parse/spec.json", "drape/animation.glb", "splats/gaussians.spz",
                                      "splats/gaussians.ply", "splats/views.npz", "drape/draped.glb",
                                      "export/garment.glb",
                                      "export/metrics.json", "pattern/front.svg", "pattern/back.dxf")]
    stored.append(_artifact("export/preview-1-preview.png", preview=True))
    picked = [(artifact.name, kind) for kind, artifact in main_outputs(stored)]
    assert picked == [("export/garment.glb", "glb"), ("splats/gaussians.ply", "gaussians"),
                      ("splats/gaussians.spz", "gaussians_spz"),
                      ("drape/draped.glb", "draped_glb"), ("drape/animation.glb", "animation_glb"),
                      ("pattern/back.dxf", "pattern"), ("pattern/front.svg", "pattern")]


def test_the_openapi_document_describes_outputs(client):
    schemas = client.get("/openapi.json").json()["components"]["schemas"]
    output = schemas["OutputPublic"]
    assert set(output["required"]) == {"name", "kind", "url", "size", "sha256", "expires_at"}
    assert schemas["JobPublic"]["properties"]["outputs"]["items"] == {"$ref": "#/components/schemas/OutputPublic"}
