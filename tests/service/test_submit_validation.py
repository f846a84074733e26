"""Every option is checked at submit, on SQLite and PostgreSQL alike: finite numbers, known bones, bounded sizes,
a capped body (413); each refusal names its field."""

from __future__ import annotations

import json

import pytest
from fastapi.testclient import TestClient

from api.main import create_app
from pipeline.body.bones import ANNY_BONES
from tests.service.conftest import LOCAL_CLIENT, make_settings


@pytest.fixture(params=["sqlite", "postgresql"])
def api(request, embedded_config):
    config = dict(embedded_config)
    if request.param == "postgresql":
        config["database_url"] = request.getfixturevalue("pg_url")
    with TestClient(create_app(make_settings(config)), client=LOCAL_CLIENT) as client:
        yield client


def _post_raw(client: TestClient, text: str):
    # json.dumps would refuse NaN; a hostile client just writes it
    return client.post("/v1/jobs", content=text.encode(), headers={"Content-Type": "application/json"})


@pytest.mark.parametrize(
    ("options", "field"),
    [
        ('{"drape": true, "pose": {"upperarm01.L": [NaN, 0, 0]}}', "options.pose.upperarm01.L.0"),
        ('{"drape": true, "pose": {"upperarm01.L": [0, Infinity, 0]}}', "options.pose.upperarm01.L.1"),
        ('{"drape": true, "body": {"height": NaN}}', "options.body.height"),
        ('{"drape": true, "tightness": -Infinity}', "options.tightness"),
        ('{"drape": true, "seconds": NaN}', "options.seconds"),
    ],
)
def test_nan_and_infinity_are_refused_naming_the_field(api, options, field):
    before = len(api.get("/v1/jobs", params={"limit": 100}).json()["items"])  # PostgreSQL is shared by the session
    response = _post_raw(api, f'{{"prompt": "a red skirt", "options": {options}}}')
    assert response.status_code == 422, response.text
    error = response.json()["error"]
    assert error["field"] == field and "finite" in error["message"]
    assert len(api.get("/v1/jobs", params={"limit": 100}).json()["items"]) == before  # nothing was stored


@pytest.mark.parametrize(
    ("options", "field", "words"),
    [
        ({"drape": True, "pose": {"tail": [0, 0, 10]}}, "options.pose", "unknown bone 'tail'"),
        ({"drape": True, "pose": {"upperarm01.L": [0, 400, 0]}}, "options.pose", "±180"),
        ({"drape": True, "pose": {"upperarm01.L": [0, 10]}}, "options.pose.upperarm01.L.2", "required"),
        ({"drape": True, "pose": {}}, "options.pose", "bone name"),
        ({"drape": True, "motion": "pose"}, "options.pose", "needs a pose"),
        ({"drape": True, "fabric": "tinfoil"}, "options.fabric", "unknown fabric 'tinfoil'"),
        ({"drape": True, "fps": 61}, "options.fps", "less than or equal to 60"),
        ({"template": "field"}, "options.template", "the distance-field template ('field') is gone"),
        ({"drape": True, "pose": {"x" * 41: [0, 0, 0]}}, "options.pose.", "at most 40 characters"),
        ({"drape": True, "pose": {f"bone{i}": [0, 0, 0] for i in range(len(ANNY_BONES) + 1)}}, "options.pose",
         f"at most {len(ANNY_BONES)}"),
    ],
)
def test_pose_is_checked_against_annys_bones_at_submit(api, options, field, words):
    response = api.post("/v1/jobs", json={"prompt": "a red skirt", "options": options})
    assert response.status_code == 422, response.text
    error = response.json()["error"]
    assert error["field"].startswith(field) and words in error["message"], error
    assert error["message"].startswith(f"{error['field']}: ") or error["message"].startswith("options.pose")


def test_a_good_pose_and_fabric_are_accepted_and_kept(api):
    pose = {"upperarm01.L": [0, -40, 0], "lowerleg01.R": [15.5, 0, 0]}
    options = {"drape": True, "pose": pose, "fabric": "denim", "fps": 48}
    response = api.post("/v1/jobs", json={"prompt": "a red skirt", "options": options})
    assert response.status_code == 202, response.text
    assert response.json()["options"] == options


def test_a_body_over_the_cap_is_refused_with_413_naming_the_limit(embedded_config):
    settings = make_settings({**embedded_config, "max_request_bytes": 4096})
    with TestClient(create_app(settings), client=LOCAL_CLIENT) as client:
        padded = {"prompt": "a red skirt", "options": {"drape": True, "pose": {"upperarm01.L": [0, 0, 0]}},
                  "pad": "x" * 5000}
        declared = client.post("/v1/jobs", json=padded)
        assert declared.status_code == 413
        error = declared.json()["error"]
        assert error["code"] == "request_too_large" and error["field"] == "body"
        assert "4096" in error["message"] and "GARMENTDREAMER_MAX_REQUEST_BYTES" in error["message"]
        assert "x-request-id" in declared.headers

        def chunks():  # no Content-Length: the cap holds while the body arrives
            text = json.dumps(padded).encode()
            for start in range(0, len(text), 1000):
                yield text[start:start + 1000]

        streamed = client.post("/v1/jobs", content=chunks(), headers={"Content-Type": "application/json"})
        assert streamed.status_code == 413 and streamed.json()["error"]["code"] == "request_too_large"
        assert client.get("/v1/jobs").json()["items"] == []
        small = client.post("/v1/jobs", json={"prompt": "a red skirt"})
        assert small.status_code == 202


def test_a_body_that_is_not_utf8_json_gets_422_naming_the_body(api):
    response = api.post("/v1/jobs", content=b'{"prompt": "\xff\xfe"}', headers={"Content-Type": "application/json"})
    assert response.status_code == 422
    assert response.json()["error"] == {"code": "invalid_input", "field": "body",
                                         "message": "body: expected a JSON object in UTF-8"}
