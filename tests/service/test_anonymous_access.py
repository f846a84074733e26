"""Without API keys the API serves only loopback clients, however it was started, unless a setting allows anyone."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from api.embedded import serve
from api.main import create_app
from pipeline.errors import PipelineError
from tests.service.conftest import LOCAL_CLIENT, make_settings

REMOTE = ("203.0.113.9", 41000)  # TEST-NET-3: an address that is not this machine's


def test_no_keys_refuses_remote_clients_of_every_route_that_needs_a_caller(embedded_config):
    # create_app is what `uvicorn --factory api.main:create_app --host 0.0.0.0` serves: the rule lives in the app
    settings = make_settings(embedded_config)
    app = create_app(settings)
    with TestClient(app, client=REMOTE) as remote, TestClient(app, client=LOCAL_CLIENT) as local:
        for method, path in (("GET", "/v1/jobs"), ("POST", "/v1/jobs"), ("GET", "/v1/jobs/abc"),
                             ("GET", "/v1/jobs/abc/events"), ("GET", "/v1/jobs/abc/artifacts")):
            refused = remote.request(method, path, json={"prompt": "a red t-shirt"})
            assert refused.status_code == 403, (method, path)
            error = refused.json()["error"]
            assert error["code"] == "forbidden" and "GARMENTDREAMER_API_KEYS" in error["message"]
        # a header the client writes itself does not make it local
        spoofed = remote.get("/v1/jobs", headers={"X-Forwarded-For": "127.0.0.1", "X-Real-IP": "127.0.0.1"})
        assert spoofed.status_code == 403
        assert remote.get("/healthz").status_code == 200  # liveness probes come from anywhere
        assert local.post("/v1/jobs", json={"prompt": "a red t-shirt"}).status_code == 202
    with TestClient(app, client=("::1", 41000)) as local6:
        assert local6.get("/v1/jobs").status_code == 200


def test_allow_anonymous_serves_remote_clients_and_keys_serve_them_with_a_key(embedded_config):
    anyone = make_settings({**embedded_config, "allow_anonymous": True})
    with TestClient(create_app(anyone), client=REMOTE) as remote:
        assert remote.post("/v1/jobs", json={"prompt": "a red t-shirt"}).status_code == 202
    keyed = make_settings({**embedded_config, "api_keys": "key-a"})
    with TestClient(create_app(keyed), client=REMOTE) as remote:
        assert remote.get("/v1/jobs").status_code == 401
        assert remote.get("/v1/jobs", headers={"Authorization": "Bearer key-a"}).status_code == 200


def test_serve_refuses_a_public_host_without_keys_unless_anonymous_is_allowed(tmp_path, monkeypatch):
    monkeypatch.delenv("GARMENTDREAMER_API_KEYS", raising=False)
    monkeypatch.delenv("GARMENTDREAMER_ALLOW_ANONYMOUS", raising=False)
    monkeypatch.setenv("GARMENTDREAMER_DATA_DIR", str(tmp_path / "data"))  # serve() sets it; restored after
    with pytest.raises(PipelineError) as refused:
        serve(host="0.0.0.0", port=1, data_dir=tmp_path / "data")
    assert refused.value.field == "host" and "GARMENTDREAMER_ALLOW_ANONYMOUS" in refused.value.message
